//! Property tests (proptest): the measurement parser and the configuration loader never panic
//! and refuse what they cannot read; the physics keeps its symmetry and the monotone effect of
//! its parameters over random configurations.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::measurement::Record;
use pendulab::params::Params;
use pendulab::plant::Plant;
use pendulab::sim::Simulation;
use proptest::prelude::*;

fn good_file(samples: usize) -> String {
    let mut text = String::from("# stick_length_m: 1\n# sample_time_s: 0.01\nt,vc,x,phi\n");
    for k in 0..samples {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t:.2},{:.3},{:.4},{:.5}\n",
            0.3 * (3.0 * t).sin(),
            0.1 * t.sin(),
            0.01 * (2.0 * t).cos()
        ));
    }
    text
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn any_text_is_read_or_refused_without_a_panic(text in "\\PC{0,400}") {
        let _ = Record::from_csv(&text);
    }

    #[test]
    fn a_corrupted_cell_is_refused_with_its_line(line in 0usize..250, column in 0usize..4,
                                                 junk in "[a-z#%]{1,6}|NaN|inf|-inf|1e999") {
        let text = good_file(250);
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let index = 3 + line;
        let mut cells: Vec<String> = lines[index].split(',').map(str::to_string).collect();
        cells[column] = junk.clone();
        lines[index] = cells.join(",");
        let corrupted = lines.join("\n");
        // A junk cell starting with '#' in the first column turns the line into a comment.
        // Within the file the time steps then jump: refused as irregular rather than by line.
        // The first or the last sample commented out leaves a regular record one sample
        // shorter, which is read.
        if column == 0 && junk.starts_with('#') && (line == 0 || line == 249) {
            let record = Record::from_csv(&corrupted).expect("the other 249 samples are regular");
            prop_assert_eq!(record.time_secs.len(), 249);
            return Ok(());
        }
        let error = Record::from_csv(&corrupted).expect_err("a corrupted file");
        let message = error.to_string();
        prop_assert!(message.contains(&format!("line {}", index + 1)) || message.contains("irregular"),
            "{message}");
    }

    #[test]
    fn any_text_is_a_configuration_or_refused_without_a_panic(text in "\\PC{0,300}") {
        let _ = Params::from_json(&text);
    }

    #[test]
    fn setting_any_value_keeps_the_parameters_valid(
        path_index in 0usize..200, value in "-?[0-9]{0,4}(\\.[0-9]{0,3})?(e-?[0-9])?|true|false|NaN|x"
    ) {
        let mut params = Params::default();
        let paths = params.leaf_paths();
        let path = paths[path_index % paths.len()].clone();
        let _ = params.set(&path, &value);
        prop_assert!(params.validate().is_ok(), "{path}={value} left invalid parameters");
    }

    #[test]
    fn every_run_is_mirror_symmetric(angle in 0.002f64..0.05, seed in 0u64..1000,
                                     effects in proptest::collection::vec(0usize..7, 0..4)) {
        // Backlash is left out: the initial state has the worm engaged on the + side of its
        // play, which is not its own mirror image.
        let candidates = [
            EffectId::DeadZone, EffectId::WormSelfLocking, EffectId::TireSlip,
            EffectId::CoulombFriction, EffectId::PivotFriction, EffectId::BatterySag,
            EffectId::InputDelay,
        ];
        let mut params = Params::default();
        params.effects.set_enabled(EffectId::SensorNoise, false);
        params.effects.set_enabled(EffectId::Quantization, false);
        for e in effects {
            params.effects.set_enabled(candidates[e], true);
        }
        let run = |a: f64| {
            let mut p = params.clone();
            p.initial.angle_rad = a;
            Simulation::new(p, seed).expect("valid").run(2.0)
        };
        let (plus, minus) = (run(angle), run(-angle));
        prop_assert_eq!(plus.len(), minus.len());
        for (a, b) in plus.iter().zip(&minus) {
            prop_assert!((a.angle_rad + b.angle_rad).abs() < 1e-9);
            prop_assert!((a.position_m + b.position_m).abs() < 1e-9);
        }
    }

    #[test]
    fn a_heavier_cart_or_a_wider_dead_zone_moves_less(extra_kg in 0.05f64..0.5,
                                                      voltage in 0.15f64..1.0) {
        // Open loop from rest, the stick held upright by a stiff pivot: 0.3 s of a constant
        // control voltage (eq. 4.8 to 4.12 into eq. 4.1).
        let travel = |params: &Params| {
            let plant = Plant::new(params);
            let mut state = plant.initial_state(0.0, 0.0);
            for _ in 0..30 {
                plant.advance(&mut state, voltage, 0.01, 3).expect("a step");
            }
            state.cart_position_m
        };
        let base = Params::default();
        let mut heavy = base.clone();
        heavy.cart.mass_kg += extra_kg;
        prop_assert!(travel(&heavy) < travel(&base));
        let mut narrow = base.clone();
        narrow.effects.set_enabled(EffectId::DeadZone, true);
        narrow.effects.dead_zone.threshold_v = 0.05;
        let mut wide = narrow.clone();
        wide.effects.dead_zone.threshold_v = 0.12;
        prop_assert!(travel(&wide) < travel(&narrow));
    }
}
