//! Runs as a whole: determinism, save and restore, live changes, and runs that go wrong.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::metrics;
use pendulab::params::Params;
use pendulab::{Command, Simulation, Status};

fn all_effects() -> Params {
    let mut params = Params::default();
    for effect in EffectId::ALL {
        params.effects.set_enabled(effect, true);
    }
    // The battery behind the thesis's linear driver (the PWM one, last on, replaced it).
    params.effects.set_enabled(EffectId::BatterySag, true);
    params.controller.dead_zone_compensation.enabled = true;
    params
}

#[test]
fn the_same_seed_gives_the_same_trace() {
    let a = Simulation::new(all_effects(), 42).expect("valid").run(10.0);
    let b = Simulation::new(all_effects(), 42).expect("valid").run(10.0);
    assert_eq!(a, b);
    let c = Simulation::new(all_effects(), 43).expect("valid").run(10.0);
    assert_ne!(a, c, "another seed, other noise");
}

#[test]
fn save_restore_step_equals_an_uninterrupted_run() {
    let mut uninterrupted = Simulation::new(all_effects(), 5).expect("valid");
    let whole = uninterrupted.run(6.0);
    let mut first = Simulation::new(all_effects(), 5).expect("valid");
    let mut trace = first.run(2.5);
    let saved = first.clone();
    drop(first);
    let mut restored = saved;
    trace.extend(restored.run(3.5));
    assert_eq!(whole, trace);
}

#[test]
fn reset_starts_again_from_the_same_initial_condition() {
    let mut simulation = Simulation::new(all_effects(), 9).expect("valid");
    let first = simulation.run(3.0);
    simulation.apply(Command::Reset).expect("reset");
    assert_eq!(simulation.time_secs(), 0.0);
    assert_eq!(simulation.run(3.0), first);
}

#[test]
fn parameters_change_live_without_a_reset() {
    let mut simulation = Simulation::new(Params::default(), 1).expect("valid");
    simulation.run(2.0);
    let before = simulation.state().clone();
    let mut params = simulation.params().clone();
    params.controller.pid.kp_v_per_rad = 22.0;
    params.effects.tire_slip.enabled = true;
    params.effects.backlash.enabled = true;
    params.stick.length_m = 0.9;
    simulation
        .apply(Command::SetParams(Box::new(params)))
        .expect("valid change");
    assert_eq!(simulation.time_secs(), 2.0, "time goes on");
    assert!((simulation.state().angle_rad - before.angle_rad).abs() < 1e-12);
    simulation.run(10.0);
    assert!(simulation.status().is_running(), "{}", simulation.status());
}

#[test]
fn an_impossible_change_is_refused_and_loses_nothing() {
    let mut simulation = Simulation::new(Params::default(), 1).expect("valid");
    simulation.run(1.0);
    let before_params = simulation.params().clone();
    let before_state = simulation.state().clone();
    let mut bad = before_params.clone();
    bad.cart.mass_kg = -1.0;
    assert!(simulation.apply(Command::SetParams(Box::new(bad))).is_err());
    assert!(simulation
        .apply(Command::Nudge {
            angular_velocity_rad_per_s: f64::INFINITY
        })
        .is_err());
    assert!(simulation
        .apply(Command::Pulse {
            amplitude_v: f64::NAN,
            duration_secs: 1.0
        })
        .is_err());
    assert_eq!(simulation.params(), &before_params);
    assert_eq!(simulation.state(), &before_state);
}

#[test]
fn impossible_parameters_are_refused_by_name() {
    let cases = [
        ("cart.mass_kg", "-1"),
        ("stick.length_m", "0"),
        ("motor.armature_resistance_ohm", "-2.25"),
        ("motor.gear_ratio", "0"),
        ("interface.sample_time_secs", "0"),
        ("effects.tire_slip.sliding_friction_coefficient", "2"),
        ("effects.pivot_friction.static_torque_nm", "-1"),
        ("effects.input_delay.delay_secs", "5"),
        ("initial.angle_rad", "0.5"),
        ("integration.steps_per_sample", "0"),
        ("interface.computation_delay_samples", "11"),
        ("effects.worm_self_locking.forward_efficiency", "0"),
        ("effects.worm_self_locking.forward_efficiency", "1.5"),
    ];
    for (path, value) in cases {
        let mut params = Params::default();
        let error = params.set(path, value).expect_err(path).to_string();
        assert!(error.contains(path), "{path}={value}: {error}");
        assert_eq!(
            params,
            Params::default(),
            "{path}={value} changed the parameters"
        );
    }
}

#[test]
fn a_run_that_falls_ends_with_a_status_and_finite_figures() {
    let mut params = all_effects();
    params.controller.pid.kp_v_per_rad = -25.0;
    let mut simulation = Simulation::new(params, 1).expect("valid");
    let trace = simulation.run(30.0);
    assert!(
        matches!(simulation.status(), Status::Fell { .. }),
        "{}",
        simulation.status()
    );
    assert!(simulation.step().is_none(), "an ended run does not step");
    let summary = metrics::summarize(&trace, simulation.status(), 0.01);
    let json = serde_json::to_string(&summary).expect("serializes");
    assert!(
        !json.contains("NaN") && !json.contains("null,\"ended"),
        "{json}"
    );
    assert!(summary.fell_at_secs.is_some());
    for sample in &trace {
        assert!(sample.angle_rad.is_finite() && sample.motor_current_a.is_finite());
    }
}

#[test]
fn a_diverging_integration_ends_with_a_status_not_nan() {
    // Rotor and wheels a million times too light: the sliding tire leaves the drive a stiff
    // system that 3 RK4 steps per sample cannot follow.
    let mut params = Params::default();
    params.effects.tire_slip.enabled = true;
    params.motor.rotor_inertia_kg_m2 = 1e-12;
    params.motor.wheel_inertia_kg_m2 = 1e-12;
    params.initial.angle_rad = 0.05;
    let mut simulation = Simulation::new(params, 1).expect("valid parameters");
    let trace = simulation.run(5.0);
    assert!(
        matches!(simulation.status(), Status::Diverged { .. }),
        "{}",
        simulation.status()
    );
    let summary = metrics::summarize(&trace, simulation.status(), 0.01);
    assert!(
        summary.status_message.contains("steps_per_sample"),
        "{summary:?}"
    );
    let json = serde_json::to_string(&summary).expect("serializes");
    assert!(!json.contains("NaN"), "{json}");
    assert!(trace
        .iter()
        .all(|s| s.angle_rad.is_finite() && s.position_m.is_finite()));
    assert!(
        simulation.state().angle_rad.is_finite(),
        "the last finite state is kept"
    );
}
