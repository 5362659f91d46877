//! Each effect shows the signature the thesis describes.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::control::ControllerMode;
use pendulab::effects::{EffectId, Effects};
use pendulab::excitation::ExcitationKind;
use pendulab::interface::quantize;
use pendulab::metrics;
use pendulab::params::Params;
use pendulab::plant::{Mesh, Plant, PlantState};
use pendulab::{Command, Simulation};

/// The plant alone, open loop, every effect off but `effects`. The stick is made so light
/// (1 mg) that its fall does not load the drive: these tests look at the drive and the tires.
fn plant_with(effects: &[EffectId]) -> (Params, Plant) {
    let mut params = Params::default();
    params.stick.mass_kg = 1e-6;
    params.effects = Effects::none();
    for &effect in effects {
        params.effects.set_enabled(effect, true);
    }
    let plant = Plant::new(&params);
    (params, plant)
}

/// Advances in 1 ms steps for `secs` at `control_v`, calling `each` after every step.
fn drive(
    plant: &Plant,
    state: &mut PlantState,
    control_v: f64,
    secs: f64,
    mut each: impl FnMut(&PlantState, f64),
) {
    let steps = (secs / 1e-3).round() as usize;
    for _ in 0..steps {
        let report = plant.advance(state, control_v, 1e-3, 1).expect("finite");
        each(state, report.peak_mesh_force_n);
    }
}

#[test]
fn dead_zone_passes_no_motion_below_the_threshold() {
    let (params, plant) = plant_with(&[EffectId::DeadZone]);
    let threshold_v = params.effects.dead_zone.threshold_v;
    let mut below = plant.initial_state(0.0, 0.0);
    drive(&plant, &mut below, 0.9 * threshold_v, 0.5, |_, _| {});
    assert_eq!(below.cart_position_m, 0.0, "moved below the dead zone");
    let mut above = plant.initial_state(0.0, 0.0);
    drive(&plant, &mut above, 2.0 * threshold_v, 0.5, |_, _| {});
    assert!(
        above.cart_position_m > 1e-3,
        "should move above the dead zone, x = {}",
        above.cart_position_m
    );
}

#[test]
fn backlash_runs_free_on_reversal_then_strikes_with_a_torque_peak() {
    let measure = |effects: &[EffectId]| {
        let (_, plant) = plant_with(effects);
        let mut state = plant.initial_state(0.0, 0.0);
        drive(&plant, &mut state, 0.4, 0.3, |_, _| {});
        // Settled mesh force while driving, for comparison.
        let steady_n = plant
            .advance(&mut state, 0.4, 1e-3, 1)
            .expect("finite")
            .mesh_force_n
            .abs();
        let mut free_secs = 0.0;
        let mut peak_n: f64 = 0.0;
        drive(&plant, &mut state, -0.4, 0.2, |s, peak| {
            if s.modes.mesh == Mesh::Free {
                free_secs += 1e-3;
            }
            peak_n = peak_n.max(peak);
        });
        (steady_n, free_secs, peak_n)
    };
    let (steady_n, free_secs, peak_n) = measure(&[EffectId::Backlash]);
    assert!(
        free_secs >= 2e-3,
        "the motor should run free for a while, {free_secs} s"
    );
    assert!(
        peak_n > 5.0 * steady_n,
        "the strike should peak above the steady mesh force: {peak_n} N vs {steady_n} N"
    );
    let (rigid_steady_n, rigid_free_secs, rigid_peak_n) = measure(&[]);
    assert_eq!(rigid_free_secs, 0.0);
    assert!(
        peak_n > 3.0 * rigid_peak_n,
        "without backlash the reversal has no strike: {rigid_peak_n} N (steady {rigid_steady_n} N)"
    );
}

/// The time for the wheels to lose 90 % of their speed after the voltage drops to zero.
fn stopping_time_secs(effects: &[EffectId]) -> (f64, f64) {
    let (_, plant) = plant_with(effects);
    let mut state = plant.initial_state(0.0, 0.0);
    // Below the voltage at which the tires slip while speeding up.
    drive(&plant, &mut state, 0.3, 0.8, |_, _| {});
    let start_m_per_s = state.wheel_velocity_m_per_s;
    assert!(start_m_per_s > 0.2, "should be moving, {start_m_per_s} m/s");
    let mut elapsed_secs = 0.0;
    let mut stopped_at = None;
    let mut slipped_secs = 0.0;
    drive(&plant, &mut state, 0.0, 0.5, |s, _| {
        elapsed_secs += 1e-3;
        if !s.modes.tire.is_holding() {
            slipped_secs += 1e-3;
        }
        if stopped_at.is_none() && s.wheel_velocity_m_per_s < 0.1 * start_m_per_s {
            stopped_at = Some(elapsed_secs);
        }
    });
    (stopped_at.unwrap_or(f64::INFINITY), slipped_secs)
}

#[test]
fn self_locking_worm_stops_the_wheels_abruptly() {
    let (locked_secs, locked_slipped) =
        stopping_time_secs(&[EffectId::WormSelfLocking, EffectId::TireSlip]);
    let (free_secs, free_slipped) = stopping_time_secs(&[EffectId::TireSlip]);
    // Rigid tires would give (M_m - |η_b| m)/(M_m + m) ≈ 0.5 for the ratio of stopping times
    // (rotor 1.1 kg and cart 0.53 kg at the wheel surface, η_b = -0.5); slipping tires let the
    // cart's momentum go through friction instead, so the ratio is nearer 0.6.
    assert!(
        locked_secs < 0.7 * free_secs,
        "self-locking should stop the wheels sooner: {locked_secs} s vs {free_secs} s"
    );
    assert!(
        locked_slipped > 1.5 * free_slipped,
        "the abrupt stop makes the tires slip longer: {locked_slipped} s vs {free_slipped} s"
    );
}

/// A self-locking worm with 2 mm of play at `play`'s place, the motor off and a push of 1 N
/// on the cart toward the open side of the play: the cart's travel over 0.5 s, m, and
/// whether the wheel stood still whenever the play was open.
fn pushed_across_the_play(play: EffectId, self_locking: bool) -> (f64, bool) {
    let mut effects = vec![play, EffectId::ConstantForce];
    if self_locking {
        effects.push(EffectId::WormSelfLocking);
    }
    let (mut params, _) = plant_with(&effects);
    params.effects.backlash.play_m = 2e-3;
    params.effects.constant_force.force_n = 1.0;
    let plant = Plant::new(&params);
    // At rest, the motor pressed against the play's forward flank: the open side is toward
    // +x, where the push goes.
    let mut state = plant.initial_state(0.0, 0.0);
    let mut held_while_open = true;
    drive(&plant, &mut state, 0.0, 0.5, |s, _| {
        if s.modes.mesh == Mesh::Free {
            held_while_open &= s.wheel_velocity_m_per_s == 0.0;
        }
    });
    (state.cart_position_m, held_while_open)
}

#[test]
fn a_self_locking_worm_holds_the_cart_across_a_play_before_it_not_after_it() {
    // After the worm (the thesis's play, section 3.6) the push carries the wheel and the cart
    // across the play until the far flank strikes the locked worm.
    let (after_m, _) = pushed_across_the_play(EffectId::Backlash, true);
    assert!(
        (after_m - 2e-3).abs() < 0.1e-3,
        "the cart should cross the 2 mm play and stop: {after_m} m"
    );
    // Before the worm, the worm stays in the gear and the gear cannot turn it.
    let (before_m, held) = pushed_across_the_play(EffectId::BacklashBeforeWorm, true);
    assert!(
        held,
        "the wheel moved while the play before the worm was open"
    );
    assert!(before_m.abs() < 1e-9, "the cart moved by {before_m} m");
    // With a worm that does not lock, the two places are the same play: the push drives the
    // motor back, and both runs are the same run.
    let (reversible_after_m, _) = pushed_across_the_play(EffectId::Backlash, false);
    let (reversible_before_m, _) = pushed_across_the_play(EffectId::BacklashBeforeWorm, false);
    assert!(reversible_after_m > 2e-3, "{reversible_after_m} m");
    assert_eq!(reversible_after_m, reversible_before_m);
}

#[test]
fn before_a_self_locking_worm_the_wheel_stops_whenever_the_motor_lets_go() {
    let (mut params, _) = plant_with(&[EffectId::BacklashBeforeWorm, EffectId::WormSelfLocking]);
    params.effects.backlash.play_m = 2e-3;
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, 0.0);
    let (mut open_steps, mut moving_while_open) = (0, 0);
    // Reversals of ±0.4 V every 0.1 s: the motor crosses the play at each.
    for k in 0..10 {
        let control_v = if k % 2 == 0 { 0.4 } else { -0.4 };
        drive(&plant, &mut state, control_v, 0.1, |s, _| {
            if s.modes.mesh == Mesh::Free {
                open_steps += 1;
                // The impulse that stops them leaves rounding, 1e-15 m/s.
                let moving = |v: f64| v.abs() > 1e-12;
                if moving(s.wheel_velocity_m_per_s) || moving(s.cart_velocity_m_per_s) {
                    moving_while_open += 1;
                }
            }
        });
    }
    assert!(
        open_steps >= 10,
        "the play should open at the reversals: {open_steps} steps"
    );
    assert_eq!(
        moving_while_open, 0,
        "of {open_steps} steps with the play open"
    );
}

#[test]
fn slip_lowers_the_mean_acceleration_and_the_encoder_leaves_the_true_position() {
    // Figure 3.4: a voltage that reverses every 0.1 s.
    let run = |effects: &[EffectId]| {
        let (_, plant) = plant_with(effects);
        let mut state = plant.initial_state(0.0, 0.0);
        let mut mean_abs_accel = 0.0;
        let mut previous_v = 0.0;
        let mut samples = 0.0;
        for half_period in 0..10 {
            let control_v = if half_period % 2 == 0 { 1.5 } else { -1.5 };
            drive(&plant, &mut state, control_v, 0.1, |s, _| {
                mean_abs_accel += ((s.cart_velocity_m_per_s - previous_v) / 1e-3).abs();
                previous_v = s.cart_velocity_m_per_s;
                samples += 1.0;
            });
        }
        (
            mean_abs_accel / samples,
            (state.wheel_travel_m - state.cart_position_m).abs(),
        )
    };
    let (slip_accel, slip_offset_m) = run(&[EffectId::TireSlip]);
    let (grip_accel, grip_offset_m) = run(&[]);
    assert!(
        slip_accel < 0.8 * grip_accel,
        "mean |acceleration| with slip {slip_accel} m/s² vs without {grip_accel} m/s²"
    );
    assert!(
        slip_offset_m > 5e-3,
        "the encoder should leave the true position: {slip_offset_m} m"
    );
    assert!(
        grip_offset_m < 1e-12,
        "without slip it cannot: {grip_offset_m} m"
    );
}

#[test]
fn angle_offset_makes_the_cart_wander() {
    let run = |offset_enabled: bool| {
        let mut params = Params::default();
        params.controller.mode = ControllerMode::Pid;
        params.effects.sensor_noise.enabled = false;
        params.effects.angle_offset.enabled = offset_enabled;
        params.effects.angle_offset.offset_rad = 0.01;
        let mut simulation = Simulation::new(params, 1).expect("valid");
        let trace = simulation.run(10.0);
        let summary = metrics::summarize(&trace, simulation.status(), 0.01);
        (summary, trace.last().map_or(0.0, |s| s.position_m))
    };
    let (with, _) = run(true);
    let (without, without_end_m) = run(false);
    // PID alone lets the cart drift in any case (chapter 1); the zero error makes it run off.
    assert_eq!(with.status, "left_track", "with the zero error: {with:?}");
    assert!(
        with.ended_at_secs.unwrap_or(f64::INFINITY) < 8.0,
        "{with:?}"
    );
    assert!(
        without.balanced && without_end_m.abs() < 0.9,
        "without it the cart is still on the track at 10 s: {without:?}"
    );
}

/// The limit cycle's amplitude and period in the second half of a two-minute run, averaged
/// over four seeds (0 for a seed without one). The sensor noise stays on: without it stiction
/// can hold the stick still within one ADC step and everything comes to rest. One seed is not
/// enough: the noisy closed loop is chaotic, and single runs scatter by about 20 %.
fn oscillation_with_pivot_stiction(static_torque_nm: Option<f64>) -> (f64, f64, usize) {
    let mut params = Params::default();
    if let Some(torque_nm) = static_torque_nm {
        params.effects.pivot_friction.enabled = true;
        // The whole friction curve scales with the stiction, Coulomb at half of it.
        params.effects.pivot_friction.static_torque_nm = torque_nm;
        params.effects.pivot_friction.coulomb_torque_nm = 0.5 * torque_nm;
    }
    let seeds = [1, 2, 3, 4];
    let (mut amplitude_rad, mut period_secs, mut cycles) = (0.0, 0.0, 0);
    for seed in seeds {
        let mut simulation = Simulation::new(params.clone(), seed).expect("valid");
        let trace = simulation.run(120.0);
        assert!(simulation.status().is_running(), "{}", simulation.status());
        let summary = metrics::summarize(&trace, simulation.status(), 0.01);
        if let Some(cycle) = summary.limit_cycle {
            amplitude_rad += cycle.amplitude_rad / seeds.len() as f64;
            period_secs += cycle.period_secs / seeds.len() as f64;
            cycles += 1;
        }
    }
    (amplitude_rad, period_secs, cycles)
}

#[test]
fn pivot_stiction_causes_a_limit_cycle_that_grows_with_it() {
    let (_, _, none_cycles) = oscillation_with_pivot_stiction(None);
    let (light_rad, light_secs, _) = oscillation_with_pivot_stiction(Some(8e-3));
    let (strong_rad, strong_secs, strong_cycles) = oscillation_with_pivot_stiction(Some(1.4e-2));
    assert_eq!(none_cycles, 0, "no limit cycle without stiction");
    assert_eq!(
        strong_cycles, 4,
        "stiction should cause a limit cycle for every seed"
    );
    assert!(
        strong_rad > 1.5 * light_rad && strong_secs > light_secs,
        "more stiction, bigger and slower limit cycle: {strong_rad} rad, {strong_secs} s vs \
         {light_rad} rad, {light_secs} s"
    );
}

#[test]
fn battery_sag_lowers_the_motor_voltage_with_current() {
    let (params, plain) = plant_with(&[]);
    let (_, sagging) = plant_with(&[EffectId::BatterySag]);
    let stall_v = |plant: &Plant| {
        let current_a = plant.driver().quasi_static_current_a(1.5, 0.0);
        (plant.driver().terminal_voltage_v(1.5, current_a), current_a)
    };
    let (plain_v, _) = stall_v(&plain);
    let (sag_v, sag_a) = stall_v(&sagging);
    assert!((plain_v - params.motor.supply_voltage_v).abs() < 1e-12);
    let expected_v = params.effects.battery_sag.emf_v
        - params.effects.battery_sag.internal_resistance_ohm * sag_a;
    assert!(
        (sag_v - expected_v).abs() < 1e-9 && sag_v < plain_v - 1.0,
        "battery voltage {sag_v} V at {sag_a} A, expected {expected_v} V"
    );
}

#[test]
fn quantization_puts_measurements_on_the_8_bit_grid() {
    let mut params = Params::default();
    params.effects.sensor_noise.enabled = false;
    let mut simulation = Simulation::new(params.clone(), 3).expect("valid");
    let trace = simulation.run(3.0);
    let on_grid = |value: f64, range: f64| (quantize(value, range, 8) - value).abs() < 1e-12;
    assert!(trace.iter().all(|s| on_grid(s.measured_angle_rad, 0.349)
        && on_grid(s.measured_position_m, 1.0)
        && on_grid(s.control_v, 1.5)));
    params.effects.quantization.enabled = false;
    let trace = Simulation::new(params, 3).expect("valid").run(3.0);
    assert!(trace.iter().any(|s| !on_grid(s.measured_angle_rad, 0.349)));
}

#[test]
fn sensor_noise_has_the_set_standard_deviation() {
    let mut params = Params::default();
    params.effects.quantization.enabled = false;
    params.effects.sensor_noise.angle_std_rad = 2e-3;
    let trace = Simulation::new(params, 11).expect("valid").run(20.0);
    let errors: Vec<f64> = trace
        .iter()
        .map(|s| s.measured_angle_rad - s.angle_rad)
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / errors.len() as f64).sqrt();
    assert!((std - 2e-3).abs() < 1e-4, "noise std {std} rad");
    assert!(mean.abs() < 1e-4, "noise mean {mean} rad");
}

#[test]
fn input_delay_holds_back_the_controller_output() {
    // A pulse on the control voltage with the controller off: the motor current answers
    // `delay` later.
    let first_current_sample = |delay: Option<f64>| {
        let mut params = Params::default();
        params.controller.mode = ControllerMode::Off;
        params.effects = Effects::none();
        params.initial.angle_rad = 0.0;
        if let Some(delay_secs) = delay {
            params.effects.input_delay.enabled = true;
            params.effects.input_delay.delay_secs = delay_secs;
        }
        params.excitation.kind = ExcitationKind::Pulse;
        params.excitation.amplitude_v = 0.5;
        params.excitation.start_secs = 0.1;
        let trace = Simulation::new(params, 1).expect("valid").run(0.5);
        trace
            .iter()
            .position(|s| s.motor_current_a.abs() > 1e-6)
            .unwrap_or(usize::MAX)
    };
    // The pulse is computed at sample 10 and written a computation delay later.
    let prompt = first_current_sample(None);
    let computation_delay = Params::default().interface.computation_delay_samples as usize;
    assert_eq!(
        prompt,
        10 + computation_delay,
        "the pulse reaches the driver"
    );
    assert_eq!(first_current_sample(Some(0.03)), prompt + 3);
    // A delay shorter than one sample still reaches the driver within that sample.
    assert_eq!(first_current_sample(Some(0.004)), prompt);
}

#[test]
fn coulomb_friction_holds_the_drive_below_breakaway() {
    let (params, plant) = plant_with(&[EffectId::CoulombFriction]);
    let friction = &params.effects.coulomb_friction;
    // Stall force per control volt at the wheel surface: K_c K_m / (R_m G r_w).
    let motor = &params.motor;
    let force_per_v = motor.driver_gain * motor.torque_constant_nm_per_a
        / (motor.armature_resistance_ohm * motor.travel_per_motor_rad_m());
    let mut held = plant.initial_state(0.0, 0.0);
    drive(
        &plant,
        &mut held,
        0.8 * friction.static_force_n / force_per_v,
        0.5,
        |_, _| {},
    );
    assert!(
        held.cart_position_m.abs() < 1e-12,
        "moved below breakaway: {}",
        held.cart_position_m
    );
    let mut moving = plant.initial_state(0.0, 0.0);
    drive(&plant, &mut moving, 0.3, 0.3, |_, _| {});
    assert!(moving.cart_velocity_m_per_s > 0.05);
    // After the voltage goes, dry friction stops the drive in finite time and holds it.
    let mut stopped_at = None;
    let mut t = 0.0;
    drive(&plant, &mut moving, 0.0, 1.0, |s, _| {
        t += 1e-3;
        if stopped_at.is_none() && s.modes.drive.is_holding() {
            stopped_at = Some(t);
        }
    });
    assert!(stopped_at.is_some(), "dry friction should stop the drive");
    assert!(
        moving.motor_velocity_m_per_s.abs() < 1e-12,
        "held at rest, v = {}",
        moving.motor_velocity_m_per_s
    );
}

#[test]
fn a_nudge_is_caught_by_the_controller() {
    let mut simulation = Simulation::new(Params::default(), 1).expect("valid");
    simulation.run(2.0);
    simulation
        .apply(Command::Nudge {
            angular_velocity_rad_per_s: 0.2,
        })
        .expect("finite nudge");
    let trace = simulation.run(5.0);
    let peak = trace.iter().map(|s| s.angle_rad.abs()).fold(0.0, f64::max);
    assert!(simulation.status().is_running(), "{}", simulation.status());
    assert!(
        peak > 5e-3,
        "the nudge should tilt the stick, peak {peak} rad"
    );
}
