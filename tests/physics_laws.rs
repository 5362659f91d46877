//! Physics as laws that must hold: energy, equilibrium, symmetry, agreement with the linear
//! models of chapter 4, and the thesis's own numbers.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::control::ControllerMode;
use pendulab::effects::{EffectId, Effects};
use pendulab::linear::{self, StateSpace};
use pendulab::params::Params;
use pendulab::plant::Plant;
use pendulab::Simulation;

/// A plant with every effect off, the motor disconnected and no viscous friction: nothing but
/// the cart, the stick and the drive's inertia.
fn conservative_params() -> Params {
    let mut params = Params::default();
    params.effects = Effects::none();
    params.motor.connected = false;
    params.motor.viscous_friction_nm_s_per_rad = 0.0;
    params
}

#[test]
fn energy_is_conserved_with_motor_friction_and_effects_off() {
    let params = conservative_params();
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, 0.3);
    let initial_j = plant.energy_j(&state);
    let mut worst_j: f64 = 0.0;
    // Two seconds of the stick swinging through large angles (the fall is not stopped here).
    for _ in 0..2000 {
        plant.advance(&mut state, 0.0, 1e-3, 1).expect("finite");
        worst_j = worst_j.max((plant.energy_j(&state) - initial_j).abs());
    }
    assert!(
        state.angle_rad.abs() > 1.0,
        "the stick should have fallen far, angle {} rad",
        state.angle_rad
    );
    assert!(
        worst_j < 1e-8 * initial_j.abs().max(1.0),
        "energy drifted by {worst_j:e} J from {initial_j} J"
    );
}

#[test]
fn switching_contacts_never_add_energy() {
    // Backlash (at either place), slip and the self-locking worm switch modes; with the motor
    // off they can only dissipate. The drive starts spinning against the resting cart to make
    // them switch.
    for play in [EffectId::Backlash, EffectId::BacklashBeforeWorm] {
        contacts_dissipate_with(play);
    }
}

fn contacts_dissipate_with(play: EffectId) {
    let mut params = conservative_params();
    for effect in [
        play,
        EffectId::TireSlip,
        EffectId::WormSelfLocking,
        EffectId::CoulombFriction,
        EffectId::PivotFriction,
    ] {
        params.effects.set_enabled(effect, true);
    }
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, 0.05);
    state.motor_velocity_m_per_s = 0.8;
    state.wheel_velocity_m_per_s = 0.8;
    // The wheel spins on the resting floor: the tyre starts sliding (a holding tyre with a
    // slip velocity would do work it cannot).
    state.modes.tire = pendulab::plant::Contact::Sliding { direction: 1.0 };
    let mut previous_j = plant.energy_j(&state);
    let mut events = 0;
    for step in 0..1500 {
        let report = plant.advance(&mut state, 0.0, 1e-3, 1).expect("finite");
        events += report.events;
        let energy_j = plant.energy_j(&state);
        assert!(
            energy_j <= previous_j + 1e-9,
            "{play}: energy rose from {previous_j} J to {energy_j} J at step {step}"
        );
        previous_j = energy_j;
    }
    assert!(
        events > 0,
        "{play}: the contacts should have switched at least once"
    );
}

#[test]
fn upright_at_rest_is_an_equilibrium_with_every_deterministic_effect() {
    let mut params = every_effect_but_noise();
    params.effects.set_enabled(EffectId::AngleOffset, false);
    // A constant force on the cart is a push, not a friction: the cart at rest under it moves
    // (tests/rigs.rs checks where it goes).
    params.effects.set_enabled(EffectId::ConstantForce, false);
    params.initial.angle_rad = 0.0;
    let mut simulation = Simulation::new(params, 1).expect("valid");
    let trace = simulation.run(10.0);
    let worst = trace
        .iter()
        .map(|s| s.angle_rad.abs() + s.position_m.abs())
        .fold(0.0, f64::max);
    assert!(simulation.status().is_running());
    assert_eq!(worst, 0.0, "upright at rest moved by {worst}");
}

/// The default cart with every effect switched on (of two kinds of one effect, the one
/// switched on last) but the sensors' noise.
fn every_effect_but_noise() -> Params {
    let mut params = Params::default();
    for effect in EffectId::ALL {
        params.effects.set_enabled(effect, true);
    }
    params.effects.set_enabled(EffectId::SensorNoise, false);
    params
}

/// No force depends on where the cart stands on the rail: the same run from a start shifted
/// by 0.137 m is the run shifted, x by 0.137 m and φ not at all, with every effect on, under a
/// command that reverses (the frictions stick and slide, the play opens and closes). The
/// segment fit writes that sensitivity down instead of differencing it
/// (`identify::segment`).
#[test]
fn a_run_from_a_shifted_position_is_the_same_run_shifted() {
    let plant = Plant::new(&every_effect_but_noise());
    let shift_m = 0.137;
    let run = |position_m: f64| {
        let mut state = plant.initial_state(position_m, 0.02);
        state.cart_velocity_m_per_s = 0.1;
        state.wheel_velocity_m_per_s = 0.1;
        state.motor_velocity_m_per_s = 0.1;
        state.angular_velocity_rad_per_s = -0.05;
        plant.reconcile(&mut state);
        (0..300)
            .map(|k| {
                let control_v = 1.2 * (0.07 * k as f64).sin();
                plant
                    .advance(&mut state, control_v, 0.01, 3)
                    .expect("a step");
                (state.wheel_travel_m, state.cart_position_m, state.angle_rad)
            })
            .collect::<Vec<_>>()
    };
    let (from_zero, shifted) = (run(0.0), run(shift_m));
    for (k, (a, b)) in from_zero.iter().zip(&shifted).enumerate() {
        assert!((b.0 - a.0 - shift_m).abs() < 1e-9, "wheel at sample {k}");
        assert!((b.1 - a.1 - shift_m).abs() < 1e-9, "cart at sample {k}");
        assert!(
            (b.2 - a.2).abs() < 1e-12,
            "φ at sample {k}: {} vs {}",
            a.2,
            b.2
        );
    }
    let travel_m = from_zero.iter().map(|s| s.0.abs()).fold(0.0, f64::max);
    assert!(travel_m > 1e-3, "the cart should move: {travel_m} m");
}

/// The mirror image of a run is a run: x → -x, φ → -φ.
#[test]
fn the_cart_is_mirror_symmetric() {
    let mut params = Params::default();
    for effect in [
        EffectId::DeadZone,
        EffectId::WormSelfLocking,
        EffectId::TireSlip,
        EffectId::CoulombFriction,
        EffectId::PivotFriction,
        EffectId::Quantization,
        EffectId::InputDelay,
        EffectId::BatterySag,
    ] {
        params.effects.set_enabled(effect, true);
    }
    params.effects.set_enabled(EffectId::SensorNoise, false);
    params.controller.dead_zone_compensation.enabled = true;
    let run = |angle_rad: f64| {
        let mut p = params.clone();
        p.initial.angle_rad = angle_rad;
        Simulation::new(p, 7).expect("valid").run(5.0)
    };
    let plus = run(0.012);
    let minus = run(-0.012);
    assert_eq!(plus.len(), minus.len());
    for (a, b) in plus.iter().zip(&minus) {
        assert!(
            (a.angle_rad + b.angle_rad).abs() < 1e-9 && (a.position_m + b.position_m).abs() < 1e-9,
            "not mirrored at t = {}: φ {} vs {}, x {} vs {}",
            a.time_secs,
            a.angle_rad,
            b.angle_rad,
            a.position_m,
            b.position_m
        );
    }
    assert!(
        plus.iter().any(|s| s.position_m.abs() > 1e-3),
        "the cart should move"
    );
}

fn max_relative_difference(a: &StateSpace, b: &StateSpace) -> f64 {
    let scale = a.a.abs().max().max(a.b.abs().max());
    ((a.a - b.a).abs().max().max((a.b - b.b).abs().max())) / scale
}

/// With the rotor and wheel inertias and the motor friction made negligible, the plant's own
/// linearization is the thesis's eq. 4.15.
#[test]
fn numerical_linearization_matches_eq_4_15() {
    let mut params = Params::default();
    params.motor.rotor_inertia_kg_m2 = 1e-15;
    params.motor.wheel_inertia_kg_m2 = 1e-15;
    params.motor.viscous_friction_nm_s_per_rad = 0.0;
    let numerical = linear::linearize(&params).expect("linearizes");
    let analytic = linear::voltage_model_eq_4_15(&params);
    let difference = max_relative_difference(&numerical, &analytic);
    assert!(
        difference < 1e-6,
        "relative difference {difference:e}\nnumerical {numerical:?}\nanalytic {analytic:?}"
    );
}

/// With the motor disconnected, the input-free part of the plant is eq. 4.5's A.
#[test]
fn disconnected_plant_matches_eq_4_5() {
    let mut params = conservative_params();
    params.motor.rotor_inertia_kg_m2 = 1e-15;
    params.motor.wheel_inertia_kg_m2 = 1e-15;
    let numerical = linear::linearize(&params).expect("linearizes");
    let analytic = linear::force_model_eq_4_5(&params);
    let difference = (numerical.a - analytic.a).abs().max() / analytic.a.abs().max();
    assert!(difference < 1e-6, "relative difference {difference:e}");
}

/// A small-angle run of the nonlinear plant follows the linear model's matrix exponential.
#[test]
fn small_angle_run_agrees_with_the_linear_model() {
    let mut params = Params::default();
    params.effects = Effects::none();
    params.controller.mode = ControllerMode::Off;
    let model = linear::linearize(&params).expect("linearizes");
    let plant = Plant::new(&params);
    let initial_rad = 1e-4;
    let mut state = plant.initial_state(0.0, initial_rad);
    let duration_secs = 0.8;
    plant
        .advance(&mut state, 0.0, duration_secs, 800)
        .expect("finite");
    let x0 = nalgebra::Vector4::new(0.0, 0.0, initial_rad, 0.0);
    let predicted = (model.a * duration_secs).exp() * x0;
    let relative = (state.angle_rad - predicted[2]).abs() / predicted[2].abs();
    assert!(
        relative < 1e-3,
        "nonlinear φ {} rad vs linear {} rad",
        state.angle_rad,
        predicted[2]
    );
    let relative_x = (state.cart_position_m - predicted[0]).abs() / predicted[0].abs();
    assert!(
        relative_x < 1e-3,
        "nonlinear x {} m vs linear {} m",
        state.cart_position_m,
        predicted[0]
    );
}

/// The default integration agrees with a fine one through every kind of contact switch: a
/// second of open-loop drive by a ±1 V random binary voltage, the stick let fall freely.
#[test]
fn default_steps_agree_with_a_fine_integration_through_contact_switches() {
    let run = |effect: Option<EffectId>, steps: u32| {
        let mut params = Params::default();
        params.effects = Effects::none();
        if let Some(effect) = effect {
            params.effects.set_enabled(effect, true);
        }
        params.controller.mode = ControllerMode::Off;
        params.excitation.kind = pendulab::excitation::ExcitationKind::RandomBinary;
        params.excitation.amplitude_v = 1.0;
        params.excitation.start_secs = 0.0;
        params.initial.angle_rad = 0.0;
        params.stick.fall_angle_rad = 1.5;
        params.cart.track_half_length_m = 100.0;
        params.integration.steps_per_sample = steps;
        Simulation::new(params, 3).expect("valid").run(0.9)
    };
    let default_steps = Params::default().integration.steps_per_sample;
    for effect in [
        None,
        Some(EffectId::TireSlip),
        Some(EffectId::Backlash),
        Some(EffectId::WormSelfLocking),
        Some(EffectId::CoulombFriction),
        Some(EffectId::PivotFriction),
    ] {
        let fine = run(effect, 100);
        let coarse = run(effect, default_steps);
        assert_eq!(fine.len(), coarse.len());
        let worst_m = fine
            .iter()
            .zip(&coarse)
            .map(|(a, b)| (a.position_m - b.position_m).abs())
            .fold(0.0, f64::max);
        let worst_rad = fine
            .iter()
            .zip(&coarse)
            .map(|(a, b)| (a.angle_rad - b.angle_rad).abs())
            .fold(0.0, f64::max);
        assert!(
            worst_m < 2e-5 && worst_rad < 2e-4,
            "{effect:?}: {default_steps} steps are off by {worst_m:e} m and {worst_rad:e} rad"
        );
    }
}

#[test]
fn the_thesis_numbers_follow_from_the_defaults() {
    let motor = Params::default().motor;
    // Eq. 3.1: T = G r_w F is about 1 N cm for F = 10 N.
    let torque_nm = motor.gear_ratio * motor.wheel_radius_m * 10.0;
    assert!(
        (torque_nm - 0.01).abs() < 0.0015,
        "eq. 3.1 gives {torque_nm} N m"
    );
    // Eq. 3.2: ω_m = v / (G r_w) is about 950 rad/s for 1 m/s (the thesis used r_w = 2 cm;
    // the 13 cm circumference gives 918 rad/s).
    let speed_rad_per_s = 1.0 / (motor.gear_ratio * motor.wheel_radius_m);
    assert!(
        (speed_rad_per_s - 950.0).abs() < 50.0,
        "eq. 3.2 gives {speed_rad_per_s} rad/s"
    );
    // Eq. 4.23: K_m = 0.88 N cm / 1.34 A.
    let k_m = 0.88e-2 / 1.34;
    assert!((motor.torque_constant_nm_per_a - k_m).abs() < 1e-5);
    // Section 4.4: the motor-based position model's gain K_f about 4/3 m/(V s): the
    // steady-state speed per control voltage of the linear model.
    let model = linear::linearize(&Params::default()).expect("linearizes");
    let k_f = -model.b[1] / model.a[(1, 1)];
    assert!((k_f - 4.0 / 3.0).abs() < 0.1, "K_f = {k_f}");
}
