//! One computation delay everywhere: the simulation writes each output one sample after the
//! measurement it answers (MACS at 10 ms, section 2.5; `interface.computation_delay_samples`),
//! and the root locus, which assumes the same delay, predicts how the simulated small-signal
//! closed loop decays and oscillates.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use nalgebra::{DMatrix, DVector};
use pendulab::analysis::poly::C64;
use pendulab::analysis::rlocus::{root_locus, LocusParam, LocusRequest};
use pendulab::effects::Effects;
use pendulab::{presets, Params, Simulation};

/// The preset with every effect off (the rigid plant the locus linearizes), without the
/// dead-zone compensation (a relay, which no linear analysis has), and a small start.
fn small_signal(preset: &str, initial_angle_rad: f64) -> Params {
    let mut params = presets::find(preset).expect("preset");
    params.effects = Effects::none();
    params.controller.dead_zone_compensation.enabled = false;
    params.initial.angle_rad = initial_angle_rad;
    params
}

/// The z-plane closed-loop poles the root locus gives for the configuration.
fn locus_poles(params: &Params) -> Vec<C64> {
    let request = LocusRequest::default_for(LocusParam::Kx, params, true);
    assert_eq!(
        request.delay_samples,
        params.interface.computation_delay_samples
    );
    root_locus(params, &request).expect("locus").current_poles
}

/// The s-plane pole s = ln z / T_s of a z-plane pole.
fn s_plane(z: C64, ts: f64) -> C64 {
    z.ln() / ts
}

/// The complex pair of the locus with the largest magnitude (slowest decay), and the one of
/// highest frequency, in the s-plane.
fn slowest_and_fastest_pairs(poles: &[C64], ts: f64) -> (C64, C64) {
    let pairs: Vec<C64> = poles.iter().filter(|z| z.im > 1e-9).copied().collect();
    let slowest = pairs
        .iter()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .expect("a complex pair");
    let fastest = pairs
        .iter()
        .max_by(|a, b| a.im.total_cmp(&b.im))
        .expect("a complex pair");
    (s_plane(*slowest, ts), s_plane(*fastest, ts))
}

/// The modes of a signal by linear prediction (Prony's method; Ljung, *System
/// Identification*, section 10.2): the least-squares recurrence y_{k+n} = Σ a_j y_{k+j} over
/// samples `every` apart, and its characteristic roots as s-plane poles. An order above the
/// modes present lets spare roots take the residue, which they put far from the signal's.
fn prony_modes(signal: &[f64], every: usize, order: usize, ts: f64) -> Vec<C64> {
    let y: Vec<f64> = signal.iter().step_by(every).copied().collect();
    let rows = y.len() - order;
    let a = DMatrix::from_fn(rows, order, |r, c| y[r + c]);
    let b = DVector::from_fn(rows, |r, _| y[r + order]);
    let coefficients = a.svd(true, true).solve(&b, 1e-14).expect("solve");
    // The companion matrix of z^n - a_{n-1} z^{n-1} - ... - a_0.
    let companion = DMatrix::from_fn(order, order, |r, c| {
        if r == order - 1 {
            coefficients[c]
        } else if c == r + 1 {
            1.0
        } else {
            0.0
        }
    });
    let dt = ts * every as f64;
    companion
        .complex_eigenvalues()
        .iter()
        .map(|z| s_plane(C64::new(z.re, z.im), dt))
        .collect()
}

/// The simulated mode nearest the locus's pole.
fn nearest(modes: &[C64], pole: C64) -> C64 {
    *modes
        .iter()
        .min_by(|a, b| (*a - pole).norm().total_cmp(&(*b - pole).norm()))
        .expect("modes")
}

/// Whether the simulated mode decays (σ = -Re s) and oscillates (ω = Im s) as the locus's pole
/// says, each within `tolerance` (relative).
fn assert_mode_matches(what: &str, simulated: C64, locus: C64, tolerance: f64) {
    for (quantity, sim, loc) in [
        ("decay rate σ, 1/s", -simulated.re, -locus.re),
        ("damped frequency ω, rad/s", simulated.im, locus.im),
    ] {
        let error = (sim - loc).abs() / loc.abs();
        assert!(
            error < tolerance,
            "{what}, {quantity}: simulated {sim:.5}, locus {loc:.5} ({:.1} % apart)",
            100.0 * error
        );
    }
}

/// `thesis-1m`'s slow position mode: the cart's swing after a small tilt, simulated on the
/// nonlinear plant with its delay, against the locus's slowest pair (the position loop's:
/// period 6.8 s, damping ratio 0.24).
#[test]
fn the_simulated_position_mode_decays_and_swings_as_the_locus_says() {
    let params = small_signal("thesis-1m", 0.002);
    let ts = params.interface.sample_time_secs;
    let (slowest, _) = slowest_and_fastest_pairs(&locus_poles(&params), ts);
    let mut simulation = Simulation::new(params, 1).expect("valid");
    let trace = simulation.run(20.0);
    // From 3 s to 20 s (while the swing is well above the integration's rounding) only the
    // slow modes are left: the pair, and a slow real mode of the integrators.
    let position: Vec<f64> = trace[300..].iter().map(|s| s.position_m).collect();
    let modes = prony_modes(&position, 20, 4, ts);
    assert_mode_matches("position mode", nearest(&modes, slowest), slowest, 0.05);
}

/// `thesis-1m`'s fast angle mode, the lightly damped pair (41 rad/s, damping ratio 0.12) that
/// the computation delay makes of the PID's: the stick's swing in the first 1.5 s after a
/// small tilt, against the locus. Without the delay in the simulation the same mode decays
/// three times faster, so the test tells the conventions apart.
#[test]
fn the_simulated_angle_mode_decays_and_swings_as_the_locus_says() {
    let params = small_signal("thesis-1m", 0.002);
    let ts = params.interface.sample_time_secs;
    let (_, fastest) = slowest_and_fastest_pairs(&locus_poles(&params), ts);
    let simulated_mode = |delay_samples: u32| {
        let mut params = params.clone();
        params.interface.computation_delay_samples = delay_samples;
        let mut simulation = Simulation::new(params, 1).expect("valid");
        let trace = simulation.run(1.5);
        let angle: Vec<f64> = trace[5..].iter().map(|s| s.angle_rad).collect();
        nearest(&prony_modes(&angle, 1, 6, ts), fastest)
    };
    assert_mode_matches("angle mode", simulated_mode(1), fastest, 0.05);
    let undelayed = simulated_mode(0);
    assert!(
        -undelayed.re > 2.0 * -fastest.re,
        "without the delay the mode decays at {:.2}/s, the locus's at {:.2}/s",
        -undelayed.re,
        -fastest.re
    );
}

/// The output computed at a tick is written `computation_delay_samples` ticks later, and the
/// record's `vc` is what was written: an excitation step at 1 s shows one sample late.
#[test]
fn the_output_is_written_one_sample_after_the_measurement_it_answers() {
    let mut params = Params::default();
    params.controller.mode = pendulab::control::ControllerMode::Off;
    params.excitation.kind = pendulab::excitation::ExcitationKind::Pulse;
    params.excitation.amplitude_v = 0.5;
    params.excitation.start_secs = 1.0;
    for (delay, first_index) in [(1, 101), (0, 100), (3, 103)] {
        params.interface.computation_delay_samples = delay;
        let mut simulation = Simulation::new(params.clone(), 1).expect("valid");
        let trace = simulation.run(1.1);
        let first = trace.iter().position(|s| s.control_v != 0.0);
        assert_eq!(first, Some(first_index), "delay {delay}");
    }
}
