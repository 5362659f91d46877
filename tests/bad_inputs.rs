//! The catalogue of bad inputs: for every entry point (configuration JSON, parameter values,
//! links, measurement files and mappings, CLI flags, app commands), each bad input gets a clear
//! error, nothing panics, and what was loaded before stays. Each case names the words its
//! message must contain.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::Command;

use pendulab::app::rig_state::RigChoice;
use pendulab::app::{AppCommand, MeasureCommand, PendulabApp};
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::params::Params;
use pendulab::rig::{FactValue, Origin, Rig};

/// Runs `case`, which must return an error message containing `words`, without panicking.
fn refuses(what: &str, words: &str, case: impl FnOnce() -> Result<(), String>) -> usize {
    match catch_unwind(AssertUnwindSafe(case)) {
        Ok(Err(message)) => {
            assert!(
                message.to_lowercase().contains(&words.to_lowercase()),
                "{what}: `{message}` lacks `{words}`"
            );
            1
        }
        Ok(Ok(())) => panic!("{what}: accepted"),
        Err(_) => panic!("{what}: panicked"),
    }
}

fn config(json: &str) -> Result<(), String> {
    Params::from_json(json)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn set(path: &str, value: &str) -> Result<(), String> {
    let mut params = Params::default();
    let before = params.clone();
    let result = params.set(path, value).map_err(|e| e.to_string());
    assert_eq!(params, before, "{path}={value} changed the parameters");
    result
}

#[test]
fn configuration_json_and_parameter_values() {
    let mut count = 0;
    for (json, words) in [
        ("", "EOF"),
        ("{", "EOF"),
        ("[1, 2]", "invalid type"),
        ("{\"cart\": {\"mass_kg\": \"heavy\"}}", "invalid type"),
        ("{\"cart\": {\"mass_kg\": -1}}", "cart.mass_kg"),
        ("{\"stick\": {\"length_m\": 0}}", "stick.length_m"),
        ("{\"wings\": true}", "unknown field"),
        ("{\"effects\": {\"gremlins\": {}}}", "unknown field"),
        ("{\"motor\": {\"gear_ratio\": 1e400}}", "number"),
        ("{\"controller\": {\"mode\": \"fuzzy\"}}", "unknown variant"),
        ("{\"interface\": {\"sample_time_secs\": 0}}", "sample_time"),
        (
            "{\"integration\": {\"steps_per_sample\": 0}}",
            "steps_per_sample",
        ),
    ] {
        count += refuses(&format!("config {json}"), words, || config(json));
    }
    for (path, value, words) in [
        ("cart.mass_kg", "-0.4", "cart.mass_kg"),
        ("cart.mass_kg", "NaN", "cart.mass_kg"),
        ("cart.mass_kg", "heavy", "cart.mass_kg"),
        ("stick.length_m", "inf", "stick.length_m"),
        ("motor.supply_voltage_v", "0", "supply_voltage"),
        ("effects.backlash.play_m", "-1e-3", "play_m"),
        ("effects.dead_zone.enabled", "maybe", "enabled"),
        ("cart.wheels", "4", "cart.wheels"),
        ("cart", "1", "cart"),
        ("interface.sample_time_secs", "-0.01", "sample_time"),
        (
            "interface.computation_delay_samples",
            "-1",
            "computation_delay_samples",
        ),
        (
            "interface.computation_delay_samples",
            "1.5",
            "computation_delay_samples",
        ),
    ] {
        count += refuses(&format!("set {path}={value}"), words, || set(path, value));
    }
    assert!(count >= 22);
}

#[test]
fn links_with_a_bad_configuration() {
    // `?params=` carries the configuration JSON; what the page decodes goes through the same
    // loader, and a bad link leaves the app's saved state (tested in the app tests).
    let mut count = 0;
    for (query, words) in [
        ("%7B%22cart%22%3A", "EOF"),
        ("%7B%22cart%22%3A%7B%22mass_kg%22%3A-5%7D%7D", "mass_kg"),
        ("not-json", "expected"),
    ] {
        let json = percent_encoding::percent_decode_str(query)
            .decode_utf8_lossy()
            .into_owned();
        count += refuses(&format!("link {query}"), words, || config(&json));
    }
    assert_eq!(count, 3);
}

#[test]
fn measurement_files_and_mappings() {
    let mut count = 0;
    let head = "# stick_length_m: 1\n# sample_time_s: 0.01\n";
    for (text, words) in [
        (String::new(), "empty"),
        (format!("{head}t,vc,x\n0,0,0\n"), "no column `phi`"),
        (format!("{head}t,vc,x,phi,phi\n0,0,0,0,0\n"), "twice"),
        (format!("{head}t,vc,x,phi\n0,0,0,zero\n"), "line 4"),
        (format!("{head}t,vc,x,phi\n0,0,0,NaN\n"), "not finite"),
        (format!("{head}t,vc,x,phi\n0,0,0,20\n"), "degrees"),
        (format!("{head}t,vc,x,phi\n0,0,250,0\n"), "mm or cm"),
        (
            format!("{head}t,vc,x,phi\n0,0,0,0\n0,0,0,0\n"),
            "time does not increase",
        ),
        ("t,vc,x,phi\n0,0,0,0\n".to_string(), "stick_length_m"),
        (
            format!("{head}t,vc,x,phi\n0,0,0,0\n0.01,0,0,0\n"),
            "only 2 samples",
        ),
        (
            format!("{head}# state_feedback: kx=1 kphi=2\nt,vc,x,phi\n0,0,0,0\n"),
            "line 3: state_feedback: `kxd` is missing",
        ),
        (
            format!("{head}# state_feedback: kx=1 kphi=2 kxd=3 kphid=4 gain=5\nt,vc,x,phi\n"),
            "unknown key `gain`",
        ),
        (
            format!("{head}t,vc,x,phi,r\n0,0,0,0,far\n"),
            "`far` in column `r`",
        ),
        (format!("{head}t,vc,x,phi,r,r\n0,0,0,0,0,0\n"), "twice"),
    ] {
        count += refuses(&format!("file {text:?}"), words, || {
            Record::from_csv(&text)
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
    }
    for (mapping, words) in [
        ("t=time:fortnights", "s or ms"),
        ("speed=v", "unknown signal"),
    ] {
        count += refuses(&format!("mapping {mapping}"), words, || {
            ColumnMapping::parse(mapping)
                .map(|_| ())
                .map_err(|e| e.to_string())
        });
    }
    assert_eq!(count, 16);
}

fn pendulab(args: &[&str]) -> Result<(), String> {
    let output = Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .map_err(|e| e.to_string())?;
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    if output.status.success() {
        Ok(())
    } else {
        Err(stderr)
    }
}

#[test]
fn cli_flags() {
    let mut count = 0;
    for (args, words) in [
        (&["simulate", "--preset", "thesis-2m"][..], "thesis-2m"),
        (&["simulate", "--seconds", "-1"], "duration"),
        (&["simulate", "--seconds", "lots"], "invalid value"),
        (&["simulate", "--set", "cart.mass_kg"], "PATH=VALUE"),
        (&["simulate", "--set", "cart.mass_kg=-1"], "cart.mass_kg"),
        (&["simulate", "--enable", "gremlins"], "gremlins"),
        (
            &["simulate", "--config", "/nonexistent/config.json"],
            "/nonexistent",
        ),
        (&["rlocus", "--param", "mood"], "mood"),
        (&["rlocus", "--from", "5", "--to", "1"], "5"),
        (&["compare", "/nonexistent.csv"], "/nonexistent.csv"),
        (
            &["fit", "/nonexistent.csv", "--effects", "gremlins"],
            "/nonexistent.csv",
        ),
        (
            &[
                "generate",
                "--hidden",
                "sensor_noise",
                "--out",
                "/tmp/x.csv",
            ],
            "sensor_noise",
        ),
        (
            &[
                "generate",
                "--hidden",
                "none",
                "--seconds",
                "0.5",
                "--out",
                "/tmp/x.csv",
            ],
            "duration",
        ),
        (&["frobnicate"], "unrecognized subcommand"),
        (&["replay", "/nonexistent.csv"], "/nonexistent.csv"),
        (
            // Read on the wrong rig.
            &[
                "replay",
                "tests/data/ucant_pend_set1.csv",
                "--rig",
                "thesis",
            ],
            "outside the DAC",
        ),
        (
            &["fit", "/nonexistent.csv", "--criterion", "wishful"],
            "segment_fit, prediction or replay",
        ),
    ] {
        count += refuses(&format!("pendulab {args:?}"), words, || pendulab(args));
    }
    assert_eq!(count, 17);
}

#[test]
fn app_commands_refused_keep_what_was_loaded() {
    let mut app = PendulabApp::with_params(Params::default());
    let before = app.state.params().clone();
    let mut bad = Params::default();
    bad.cart.mass_kg = -1.0;
    app.state.apply(AppCommand::SetParams(Box::new(bad)));
    assert!(app.state.message().is_some());
    assert_eq!(app.state.params(), &before);
    app.state.apply(AppCommand::SetSpeed(f64::NAN));
    assert!(app.state.message().is_some());
    app.state.apply(AppCommand::LoadPreset("thesis-2m".into()));
    assert!(app.state.message().unwrap_or("").contains("thesis-2m"));
    assert_eq!(app.state.params(), &before);
    // Rig facts no cart has, and a rig that makes no cart: refused, nothing changed.
    for (key, value) in [
        ("cart_mass_kg", FactValue::Number(-1.0)),
        ("sample_time_s", FactValue::Number(10.0)),
        ("gear_ratio", FactValue::Number(f64::NAN)),
        ("drive", FactValue::Number(1.0)),
    ] {
        app.state.apply(AppCommand::SetRigFact {
            key: key.into(),
            value,
        });
        let message = app.state.message().unwrap_or_default().to_string();
        assert!(message.contains(key), "{key}: {message}");
        assert_eq!(app.state.params(), &before);
    }
    let impossible = Rig::parse("stick_com_m: 2.9\nstick_length_m: 0.1\n", Origin::RigFile)
        .expect("each fact is in range");
    app.state.apply(AppCommand::UseRig(Box::new(RigChoice {
        name: "impossible.rig".into(),
        rig: impossible,
    })));
    assert!(app.state.message().unwrap_or("").contains("rig not used"));
    assert_eq!(app.state.params(), &before);
    assert_eq!(app.state.rig().name, "thesis");

    app.measure.apply(MeasureCommand::LoadMystery {
        hidden: None,
        seed: 3,
    });
    let loaded = app.measure.record().map(Record::len);
    assert!(loaded.is_some());
    for command in [
        MeasureCommand::SetHorizon(-1.0),
        MeasureCommand::SetHorizon(f64::INFINITY),
        MeasureCommand::SetEffect(pendulab::effects::EffectId::Quantization, false),
        MeasureCommand::LoadCsv {
            name: "x.csv".into(),
            text: "garbage".into(),
            mapping: ColumnMapping::default(),
        },
        MeasureCommand::SetRig("mars".into()),
        // A mystery cart's record states no controller to replay.
        MeasureCommand::Replay,
        MeasureCommand::LoadModel {
            name: "model.json".into(),
            text: "{\"format\": \"pendulab-model-1\"".into(),
        },
        MeasureCommand::LoadModel {
            name: "model.json".into(),
            text: "{\"format\": \"pendulab-model-9\", \"rig\": {}}".into(),
        },
    ] {
        app.measure.apply(MeasureCommand::DismissMessage);
        app.measure.apply(command.clone());
        assert!(app.measure.message().is_some(), "{command:?} said nothing");
        assert_eq!(app.measure.record().map(Record::len), loaded);
    }
}
