//! The configuration loader (saved JSON and the `?params=` link) on arbitrary text: it
//! returns valid parameters or an error, never panics; valid parameters start a simulation
//! that steps without a panic and survive writing and reading back.

#![no_main]

use libfuzzer_sys::fuzz_target;
use pendulab::{Params, Simulation};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(params) = Params::from_json(text) else {
        return;
    };
    let json = serde_json::to_string(&params).expect("parameters serialize");
    let again = Params::from_json(&json).expect("valid parameters read back");
    assert_eq!(again, params);
    let mut simulation = Simulation::new(params, 1).expect("validated parameters simulate");
    for _ in 0..20 {
        if simulation.step().is_none() {
            break;
        }
    }
});
