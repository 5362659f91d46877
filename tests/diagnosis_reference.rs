//! The diagnoses of the app's bundled mystery carts against the recorded reference
//! `tests/reference/diagnoses.json`: a change meant to leave the identification alone (a
//! refactoring, another least-squares engine) must name the same effect on every cart, rank
//! the candidates the same way, and keep every fit within 0.1 percentage point (an engine's
//! different rounding may move the last digits, not the result).
//!
//! `UPDATE_REFERENCE=1 cargo test --test diagnosis_reference` records a new reference after
//! an intended change of the identification; review the diff before committing it.

#![cfg(not(target_arch = "wasm32"))]

use std::collections::BTreeMap;

use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
use pendulab::identify::generate::{generate, mystery_hidden, MYSTERY_SEEDS};
use pendulab::identify::white_box_model;
use serde::{Deserialize, Serialize};

const REFERENCE: &str = "tests/reference/diagnoses.json";
/// How far a fit may move, percentage points.
const FIT_TOLERANCE_PERCENT: f64 = 0.1;
/// The bundled carts' record length, s (the app's `MYSTERY_SECONDS`).
const SECONDS: f64 = 20.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Outcome {
    verdict: Option<String>,
    /// [fit_x, fit_phi], percent.
    baseline: [f64; 2],
    /// The candidates best first: (effect id, [fit_x, fit_phi]).
    candidates: Vec<(String, [f64; 2])>,
}

fn outcomes() -> BTreeMap<u64, Outcome> {
    MYSTERY_SEEDS
        .iter()
        .map(|&seed| {
            let (_, record) =
                generate(mystery_hidden(seed), seed, SECONDS).expect("a balanced run");
            // Ranked as the app and the CLI rank by default.
            let diagnosis = diagnose(&white_box_model(&record), &record, &ranking_by_prediction())
                .expect("a diagnosis");
            let outcome = Outcome {
                verdict: diagnosis.verdict.map(|e| e.id().to_string()),
                baseline: [diagnosis.baseline.fit_x, diagnosis.baseline.fit_phi],
                candidates: diagnosis
                    .candidates
                    .iter()
                    .map(|c| (c.effect.id().to_string(), [c.fits.fit_x, c.fits.fit_phi]))
                    .collect(),
            };
            (seed, outcome)
        })
        .collect()
}

/// Where `outcome` differs from `recorded` beyond the tolerance, in words.
fn differences(seed: u64, outcome: &Outcome, recorded: &Outcome) -> Vec<String> {
    let mut found = Vec::new();
    if outcome.verdict != recorded.verdict {
        found.push(format!(
            "cart #{seed}: verdict {:?}, recorded {:?}",
            outcome.verdict, recorded.verdict
        ));
    }
    let close = |a: [f64; 2], b: [f64; 2]| {
        (a[0] - b[0]).abs() <= FIT_TOLERANCE_PERCENT && (a[1] - b[1]).abs() <= FIT_TOLERANCE_PERCENT
    };
    if !close(outcome.baseline, recorded.baseline) {
        found.push(format!(
            "cart #{seed}: baseline {:?}, recorded {:?}",
            outcome.baseline, recorded.baseline
        ));
    }
    let order = |o: &Outcome| o.candidates.iter().map(|c| c.0.clone()).collect::<Vec<_>>();
    if order(outcome) != order(recorded) {
        found.push(format!(
            "cart #{seed}: ranking {:?}, recorded {:?}",
            order(outcome),
            order(recorded)
        ));
    }
    for ((effect, fits), (_, recorded_fits)) in outcome.candidates.iter().zip(&recorded.candidates)
    {
        if !close(*fits, *recorded_fits) {
            found.push(format!(
                "cart #{seed} {effect}: fits {fits:?}, recorded {recorded_fits:?}"
            ));
        }
    }
    found
}

#[test]
fn the_bundled_mystery_carts_are_diagnosed_as_recorded() {
    let outcomes = outcomes();
    if std::env::var_os("UPDATE_REFERENCE").is_some() {
        let text = serde_json::to_string_pretty(&outcomes).expect("serializes");
        std::fs::write(REFERENCE, text + "\n").expect("writes the reference");
    }
    let text = std::fs::read_to_string(REFERENCE).expect("reference file");
    let reference: BTreeMap<u64, Outcome> = serde_json::from_str(&text).expect("parses");
    assert_eq!(
        outcomes.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>()
    );
    let found: Vec<String> = outcomes
        .iter()
        .flat_map(|(seed, outcome)| differences(*seed, outcome, &reference[seed]))
        .collect();
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn the_comparison_sees_a_moved_fit_and_a_swapped_ranking() {
    let outcome = Outcome {
        verdict: Some("backlash".into()),
        baseline: [90.0, 40.0],
        candidates: vec![
            ("backlash".into(), [95.0, 45.0]),
            ("dead_zone".into(), [91.0, 41.0]),
        ],
    };
    assert!(differences(1, &outcome, &outcome).is_empty());
    let mut moved = outcome.clone();
    moved.candidates[1].1[1] += 0.11;
    assert_eq!(differences(1, &moved, &outcome).len(), 1);
    let mut swapped = outcome.clone();
    swapped.candidates.swap(0, 1);
    assert!(!differences(1, &swapped, &outcome).is_empty());
}
