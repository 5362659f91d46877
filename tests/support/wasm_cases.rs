//! The cases run under wasm, in Node (`tests/wasm_node.rs`) and in headless Chromium
//! (`tests/wasm_browser.rs`): the library simulates a preset, computes a root locus, parses
//! measurement files and compares a model with one, and gives the native results (the
//! reference recorded and checked natively by `tests/determinism.rs`) within the stated
//! tolerance.

use wasm_bindgen_test::wasm_bindgen_test;

#[path = "determinism.rs"]
mod determinism;

const REFERENCE: &str = include_str!("../reference/determinism.json");

#[wasm_bindgen_test]
fn wasm_results_match_the_native_reference() {
    let results = determinism::compute().expect("the workloads run");
    let reference: determinism::Results =
        serde_json::from_str(REFERENCE).expect("reference parses");
    let worst = determinism::compare(&results, &reference).unwrap_or_else(|e| panic!("{e}"));
    wasm_bindgen_test::console_log!("largest relative difference to native: {worst:e}");
}

#[wasm_bindgen_test]
fn a_bad_file_is_an_error_in_wasm_too() {
    // The rig's facts are read first (a file without them is refused for that), then the
    // columns.
    let text = "# stick_length_m: 1\n# sample_time_s: 0.01\nt,vc,x\n0,0,0\n";
    let error =
        pendulab::measurement::Record::from_csv(text).expect_err("a missing column is an error");
    assert!(error.to_string().contains("phi"), "{error}");
}

#[wasm_bindgen_test]
fn an_impossible_parameter_is_an_error_in_wasm_too() {
    let mut params = pendulab::Params::default();
    params.stick.length_m = -1.0;
    assert!(pendulab::Simulation::new(params, 1).is_err());
}
