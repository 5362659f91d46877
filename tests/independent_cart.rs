//! The diagnosis on measurement files from a cart this project's code did not simulate:
//! `tests/independent/cart.py`, a textbook cart-pole with a lumped drive, its own interface,
//! controller, parameters and effect models (see its docstring), wrote
//! `tests/independent/data`. The diagnosis must rest on the physics and the signatures, not on
//! knowing pendulab's generator.
//!
//! Measured on these files, ranked by the true prediction as the CLI and the app rank by
//! default: every effect named first, the weak ones too (0.4 N of dry friction, the 3.5 Ω
//! battery, after which a constant force is named second); the strengths the diagnosis reports
//! (the prediction-error fit's) within 12 % (the dead zone 4 % and 0.1 %, the zero error 0.2 %
//! and 0.1 %, the delay 3 % and 11 %, 0.4 N of friction 10 %, the battery 12 %), but 1 N of
//! friction at 0.80 N: each effect's model differs from pendulab's (the dead zone passes the
//! excess, the friction is a smooth tanh without stiction, which our friction's breakaway at
//! 1.5 times its sliding force matches with a lower sliding force). Ranked by the segment fit,
//! the 0.4 N friction and the battery went unnamed.

#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
use pendulab::identify::fit::effect_free;
use pendulab::identify::white_box_model;
use pendulab::measurement::Record;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/independent/data");
/// Relative error within which a named effect's strength must come out.
const STRENGTH_TOLERANCE: f64 = 0.15;

/// Our Coulomb friction's breakaway force over its sliding force, as a fit moves them.
fn stiction_ratio() -> f64 {
    let friction = pendulab::effects::CoulombFriction::default();
    friction.static_force_n / friction.sliding_force_n
}

#[test]
fn diagnose_names_the_effects_of_an_independent_cart() {
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{DATA}/manifest.json")).expect("the manifest"),
    )
    .expect("JSON");
    let cases = manifest.as_array().expect("a list of cases");
    assert!(cases.len() >= 10);
    let mut failures = Vec::new();
    for case in cases {
        let file = case["file"].as_str().expect("file");
        let hidden = case["hidden"]
            .as_str()
            .map(|id| EffectId::from_id(id).expect("an effect id"));
        let weak = case["weak"].as_bool().expect("weak");
        let text = std::fs::read_to_string(format!("{DATA}/{file}")).expect("the file");
        let record = Record::from_csv(&text).expect("a valid measurement file");
        // Ranked as the CLI and the app rank by default.
        let diagnosis = diagnose(&white_box_model(&record), &record, &ranking_by_prediction())
            .expect("a diagnosis");
        let acceptable = diagnosis.verdict == hidden || (weak && diagnosis.verdict.is_none());
        if !acceptable {
            failures.push(format!("{file}: {}", diagnosis.summary));
            continue;
        }
        let (Some(effect), Some(_)) = (hidden, diagnosis.verdict) else {
            continue;
        };
        let truth = case["strength"].as_f64().expect("strength");
        let strength = effect_free(effect).expect("a candidate effect");
        let path = strength[0].path;
        // The strength the diagnosis reports: the prediction-error fit's of the effects found.
        let fitted = diagnosis
            .prediction_fit
            .as_ref()
            .map_or(&diagnosis.candidates[0].params, |refit| &refit.params)
            .iter()
            .find(|p| p.path == path)
            .expect("the fitted strength")
            .value;
        println!("{file}: {path} fitted {fitted} for {truth}");
        // The cart's dry friction has no stiction, ours breaks away at `STICTION_RATIO` times
        // its sliding force: the sliding force that matches it lies between the cart's force
        // over that ratio (the breakaway matched) and the cart's force (the sliding matched).
        let lowest = if effect == EffectId::CoulombFriction {
            truth / stiction_ratio()
        } else {
            truth
        };
        let (lo, hi) = (
            lowest.abs() * (1.0 - STRENGTH_TOLERANCE),
            truth.abs() * (1.0 + STRENGTH_TOLERANCE),
        );
        if !(lo..=hi).contains(&fitted.abs()) || fitted.signum() != truth.signum() {
            failures.push(format!("{file}: {path} fitted {fitted} for {truth}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The files are what the script writes: running it again gives the same bytes.
#[test]
fn the_independent_files_are_the_scripts_output() {
    let out = std::env::temp_dir().join(format!("pendulab-independent-{}", std::process::id()));
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/independent/cart.py");
    let status = std::process::Command::new("python3")
        .arg("-B")
        .arg(script)
        .arg(&out)
        .status()
        .expect("python3 runs (the machine's CPython)");
    assert!(status.success());
    for entry in std::fs::read_dir(DATA).expect("the data") {
        let path = entry.expect("an entry").path();
        let name = path.file_name().expect("a name");
        let committed = std::fs::read(&path).expect("committed file");
        let written = std::fs::read(out.join(name)).expect("regenerated file");
        assert!(
            committed == written,
            "{name:?} differs from the script's output"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}
