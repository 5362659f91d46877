//! The library under wasm in headless Chromium:
//! `wasm-pack test --headless --chrome --chromedriver /usr/bin/chromedriver -- --test
//! wasm_browser` (run by `scripts/test`). The cases are in `tests/support/wasm_cases.rs`.

#![cfg(target_arch = "wasm32")]

wasm_bindgen_test::wasm_bindgen_test_configure!(run_in_browser);

#[path = "support/wasm_cases.rs"]
mod cases;
