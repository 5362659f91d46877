//! The library under wasm in Node: `wasm-pack test --node -- --test wasm_node` (run by
//! `scripts/test`). The cases are in `tests/support/wasm_cases.rs`.

#![cfg(target_arch = "wasm32")]

#[path = "support/wasm_cases.rs"]
mod cases;
