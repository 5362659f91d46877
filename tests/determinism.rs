//! The native half of the native-versus-wasm determinism check (the wasm halves are
//! `tests/wasm_node.rs` and `tests/wasm_browser.rs`): the native results must match the
//! recorded reference, so that the wasm results, checked against the same reference, match
//! the native ones.
//!
//! `UPDATE_REFERENCE=1 cargo test --test determinism` records a new reference after an
//! intended change of the physics; review the diff of the JSON before committing it.

#![cfg(not(target_arch = "wasm32"))]

#[path = "support/determinism.rs"]
mod determinism;

const REFERENCE: &str = "tests/reference/determinism.json";

#[test]
fn native_results_match_the_recorded_reference() {
    let results = determinism::compute().expect("the workloads run");
    if std::env::var_os("UPDATE_REFERENCE").is_some() {
        let text = serde_json::to_string_pretty(&results).expect("serializes");
        std::fs::write(REFERENCE, text + "\n").expect("writes the reference");
    }
    let text = std::fs::read_to_string(REFERENCE).expect("reference file");
    let reference: determinism::Results = serde_json::from_str(&text).expect("reference parses");
    let worst = determinism::compare(&results, &reference).unwrap_or_else(|e| panic!("{e}"));
    eprintln!("largest relative difference to the reference: {worst:e}");
}

#[test]
fn the_comparison_catches_a_changed_result() {
    let results = determinism::compute().expect("the workloads run");
    let mut changed = results.clone();
    changed.closed_loop[10][4] += 1e-6;
    assert!(determinism::compare(&changed, &results).is_err());
    let mut status = results.clone();
    status.closed_loop_status = "Fell".into();
    assert!(determinism::compare(&status, &results).is_err());
    assert_eq!(determinism::compare(&results, &results), Ok(0.0));
}
