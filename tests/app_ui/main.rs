//! The app driven through its widgets with egui_kittest, by label, asserting on its state:
//! one file per panel, as the app's panels are.

// Native only: under wasm32 the library is tested by `tests/wasm_node.rs` and
// `tests/wasm_browser.rs`.
#![cfg(not(target_arch = "wasm32"))]

mod support;

mod cart;
mod cross_validation;
mod files;
mod labs;
mod lecture;
mod ledger;
mod locus;
mod measurement;
mod rig;
mod run_bar;
mod shell;
mod traces;
mod tuning;
