//! Each effect's specification against the configuration it describes: every path it names
//! is the parameter its accessors read and write, with the unit the name carries.

use pendulab::effects::SPECS;
use pendulab::params::path::unit_of;
use pendulab::params::Params;

#[test]
fn every_path_names_the_parameter_it_reads_and_writes() {
    let mut params = Params::default();
    for spec in SPECS {
        let strengths = spec.strength.iter().map(|s| s.param);
        for param in strengths.chain(spec.sliders.iter().map(|s| s.param)) {
            let default = (param.read)(&params.effects);
            let by_path = params.get(param.path).expect("a valid path");
            assert_eq!(by_path, serde_json::json!(default), "{}", param.path);
            let moved = default * 0.5 + 1e-3;
            (param.write)(&mut params.effects, moved);
            assert_eq!(
                params.get(param.path).expect("path"),
                serde_json::json!(moved),
                "{}",
                param.path
            );
            // `unit_of` reads the unit off the name, where a ratio's is "-" and ohms are
            // spelt out.
            let unit = match param.unit {
                "" => "-",
                "Ω" => "ohm",
                unit => unit,
            };
            assert_eq!(unit_of(param.path), unit, "{}", param.path);
            params = Params::default();
        }
    }
}
