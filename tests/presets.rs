//! Every preset reproduces the thesis result its documentation names.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::metrics::{self, Summary};
use pendulab::presets;
use pendulab::Simulation;

fn run(name: &str, seconds: f64, seed: u64) -> Summary {
    let params = presets::find(name).expect("preset exists");
    let mut simulation = Simulation::new(params.clone(), seed).expect("valid preset");
    let trace = simulation.run(seconds);
    metrics::summarize(
        &trace,
        simulation.status(),
        params.interface.sample_time_secs,
    )
}

/// Balanced for a minute with the cart within 1 m of its start, for two seeds.
fn assert_balanced_within_1_m(name: &str) {
    for seed in [1, 2] {
        let summary = run(name, 60.0, seed);
        assert!(
            summary.balanced && summary.max_abs_position_m < 1.0,
            "{name}, seed {seed}: {summary:?}"
        );
    }
}

#[test]
fn every_preset_has_a_documented_result() {
    let all = presets::all();
    assert!(all.len() >= 10);
    for preset in all {
        assert!(!preset.reproduces.is_empty());
        (preset.build)().validate().expect("valid");
    }
}

#[test]
fn thesis_1m_balances_with_the_cart_within_1_m() {
    assert_balanced_within_1_m("thesis-1m");
}

#[test]
fn thesis_1m_angle_only_wanders_off_the_track() {
    for seed in [1, 2] {
        let summary = run("thesis-1m-angle-only", 60.0, seed);
        assert_eq!(summary.status, "left_track", "seed {seed}: {summary:?}");
        // It does balance the stick while it runs off: it does not fall.
        assert!(summary.max_abs_angle_rad < 0.1, "seed {seed}: {summary:?}");
    }
}

#[test]
fn thirty_centimetre_sticks_balance_within_1_m() {
    assert_balanced_within_1_m("aluminium-30cm");
    assert_balanced_within_1_m("brass-30cm");
}

#[test]
fn batteries_still_balance_within_1_m() {
    assert_balanced_within_1_m("batteries");
}

#[test]
fn zero_adjust_holds_the_position_that_pid_alone_loses() {
    assert_balanced_within_1_m("zero-adjust");
    let zero_adjust = presets::find("zero-adjust").expect("exists");
    let angle_only = presets::find("thesis-1m-angle-only").expect("exists");
    assert_eq!(
        zero_adjust.effects.angle_offset, angle_only.effects.angle_offset,
        "the same zero error in both"
    );
}

#[test]
fn the_worm_causes_a_limit_cycle_that_shrinks_without_it() {
    for seed in [1, 2] {
        let worm = run("worm-limit-cycle", 120.0, seed);
        let no_worm = run("no-worm", 120.0, seed);
        assert!(worm.balanced && no_worm.balanced, "{worm:?}\n{no_worm:?}");
        let cycle = worm
            .limit_cycle
            .as_ref()
            .expect("a limit cycle with the worm");
        let no_worm_amplitude = no_worm
            .limit_cycle
            .as_ref()
            .map_or(0.0, |c| c.amplitude_rad);
        assert!(
            no_worm_amplitude < 0.5 * cycle.amplitude_rad,
            "seed {seed}: worm {cycle:?}, no worm {:?}",
            no_worm.limit_cycle
        );
        assert!(no_worm.rms_angle_rad < worm.rms_angle_rad);
    }
}

#[test]
fn all_effects_at_once_still_balance_within_1_m() {
    let params = presets::find("all-effects").expect("exists");
    assert_eq!(params.effects.enabled_ids().len(), 11);
    assert_balanced_within_1_m("all-effects");
}

#[test]
fn lqr_balances_within_1_m() {
    assert_balanced_within_1_m("lqr");
}
