//! The thesis's experiments as it reports them, each statement quoted with its section in the
//! test's doc comment, run through the presets that name them.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::analysis::rlocus::{root_locus, LocusParam, LocusRequest};
use pendulab::control::ControllerMode;
use pendulab::effects::EffectId;
use pendulab::metrics::{self, LimitCycle, Summary};
use pendulab::params::{StickMaterial, StickParams, GRAVITY_M_PER_S2};
use pendulab::{presets, Params, Sample, Simulation};

fn run(params: &Params, seconds: f64, seed: u64) -> (Vec<Sample>, Summary) {
    let mut simulation = Simulation::new(params.clone(), seed).expect("valid");
    let trace = simulation.run(seconds);
    let summary = metrics::summarize(
        &trace,
        simulation.status(),
        params.interface.sample_time_secs,
    );
    (trace, summary)
}

/// Section 3.2: "the friction is so small, that if the stick is placed exactly vertical, it
/// does not remain standing. It starts falling almost immediately after it is turned loose."
/// With the controller off and the pivot's friction on, the 30 cm sticks and the 1 m stick
/// let go near upright fall within a second; the stiction is far below the gravity torque of
/// a 30 cm aluminium stick tilted by 0.03 rad.
#[test]
fn section_3_2_a_stick_let_go_near_upright_falls_at_once() {
    for (material, length_m) in [
        (StickMaterial::Aluminium, 0.3),
        (StickMaterial::Brass, 0.3),
        (StickMaterial::Aluminium, 1.0),
    ] {
        let mut params = presets::find("thesis-1m").expect("preset");
        params.stick = StickParams::of(material, length_m);
        params.controller.mode = ControllerMode::Off;
        params.controller.dead_zone_compensation.enabled = false;
        params.effects.set_enabled(EffectId::PivotFriction, true);
        let friction = params.effects.pivot_friction.clone();
        let gravity_torque_nm = |angle_rad: f64| {
            params.stick.mass_kg * GRAVITY_M_PER_S2 * 0.5 * length_m * angle_rad.sin()
        };
        if length_m < 0.5 && material == StickMaterial::Aluminium {
            assert!(
                friction.static_torque_nm < 0.25 * gravity_torque_nm(0.03),
                "stiction {} N m against {} N m",
                friction.static_torque_nm,
                gravity_torque_nm(0.03)
            );
        }
        for angle_rad in [0.03, 0.01] {
            params.initial.angle_rad = angle_rad;
            let (_, summary) = run(&params, 3.0, 1);
            let fell_at = summary.fell_at_secs.unwrap_or(f64::INFINITY);
            assert!(
                fell_at < 1.5,
                "{material:?} {length_m} m from {angle_rad} rad: {summary:?}"
            );
        }
    }
}

/// Summary and section 8.2 (Figure 8.6): "proportional control action on the position makes
/// it possible to balance the stick and keep the cart within one metre of the initial
/// position". `thesis-1m` has PID on the angle and P alone on the position (no derivative):
/// for 120 s the stick stays up and the cart within ±0.5 m, for five seeds.
#[test]
fn figure_8_6_p_only_position_control_keeps_the_cart_within_half_a_metre() {
    let params = presets::find("thesis-1m").expect("preset");
    assert_eq!(params.controller.mode, ControllerMode::PidPosition);
    assert_eq!(params.controller.position.kxd_v_secs_per_m, 0.0, "P only");
    for seed in 1..=5 {
        let (_, summary) = run(&params, 120.0, seed);
        assert!(
            summary.balanced && summary.max_abs_position_m < 0.5,
            "seed {seed}: {summary:?}"
        );
    }
}

/// The slow position mode's largest pole magnitude in the z-plane (with the simulation's
/// delay), of the configuration.
fn slow_pole_magnitude(params: &Params) -> f64 {
    let request = LocusRequest::default_for(LocusParam::Kx, params, true);
    let locus = root_locus(params, &request).expect("locus");
    locus
        .current_poles
        .iter()
        .filter(|z| z.im.abs() > 1e-9)
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// What makes P-only position control work (the `thesis-1m` preset's description): on the
/// slow manifold φ ≈ ẍ/g, so the angle's integral ∫φ ≈ ẋ/g is the position loop's velocity
/// feedback, and the slow mode's damping is c₁(k_i/g + k_xd) - b, where the motor's back-EMF
/// b works against it. With the integral of the other presets (0.5 V/(rad s)) and no position
/// derivative the slow pair lies outside the unit circle and the cart leaves the track; with
/// `thesis-1m`'s it lies inside; more velocity-proportional loss in the drive (the motor's
/// viscous friction) moves it out again: drive damping is no cure.
#[test]
fn the_angle_integral_is_what_damps_p_only_position_control() {
    let params = presets::find("thesis-1m").expect("preset");
    assert!(slow_pole_magnitude(&params) < 0.999);
    let mut weak_integral = params.clone();
    weak_integral.controller.pid.ki_v_per_rad_secs = 0.5;
    assert!(slow_pole_magnitude(&weak_integral) > 1.0);
    let (_, summary) = run(&weak_integral, 60.0, 1);
    assert_eq!(summary.status, "left_track", "{summary:?}");
    // The bound k_i > g b / c₁ (with k_xd = 0) from the motor's constants, V/(rad s).
    let motor = &params.motor;
    let travel = motor.travel_per_motor_rad_m();
    let b = motor.torque_constant_nm_per_a * motor.back_emf_constant_v_s_per_rad()
        / (motor.armature_resistance_ohm * travel * travel);
    let c1 = motor.driver_gain * motor.torque_constant_nm_per_a
        / (motor.armature_resistance_ohm * travel);
    let bound = GRAVITY_M_PER_S2 * b / c1;
    assert!((bound - 7.4).abs() < 0.1, "{bound}");
    let mut below = params.clone();
    below.controller.pid.ki_v_per_rad_secs = 0.8 * bound;
    assert!(slow_pole_magnitude(&below) > 1.0, "below the bound");
    let mut lossy = params.clone();
    lossy.motor.viscous_friction_nm_s_per_rad *= 30.0;
    assert!(slow_pole_magnitude(&lossy) > slow_pole_magnitude(&params));
}

/// The same integral turns the angle sensor's zero error φ₀ into a steady drift of the cart
/// at k_i φ₀ / k_x (the `thesis-1m` preset's description): with 2 mrad the cart runs at
/// 20 mm/s, within 15 %, and leaves the track within a minute.
#[test]
fn a_zero_error_drives_the_p_only_cart_at_ki_phi0_over_kx() {
    let mut params = presets::find("thesis-1m").expect("preset");
    params.effects.angle_offset.offset_rad = 2e-3;
    let pid = &params.controller.pid;
    let expected_m_per_s = -pid.ki_v_per_rad_secs * 2e-3 / params.controller.position.kx_v_per_m;
    let (trace, summary) = run(&params, 60.0, 1);
    assert_eq!(summary.status, "left_track", "{summary:?}");
    // The mean velocity from 10 s to 30 s, by least squares of the position on time.
    let window: Vec<&Sample> = trace
        .iter()
        .filter(|s| (10.0..30.0).contains(&s.time_secs))
        .collect();
    let n = window.len() as f64;
    let mean_t = window.iter().map(|s| s.time_secs).sum::<f64>() / n;
    let mean_x = window.iter().map(|s| s.position_m).sum::<f64>() / n;
    let slope = window
        .iter()
        .map(|s| (s.time_secs - mean_t) * (s.position_m - mean_x))
        .sum::<f64>()
        / window
            .iter()
            .map(|s| (s.time_secs - mean_t).powi(2))
            .sum::<f64>();
    assert!(
        (slope - expected_m_per_s).abs() < 0.15 * expected_m_per_s.abs(),
        "drift {slope} m/s, expected {expected_m_per_s} m/s"
    );
}

/// The cycle of a preset, with the fraction of samples with the worm locked and how many
/// times it locked, over 120 s.
fn cycle_of(params: &Params, seed: u64) -> (Option<LimitCycle>, Summary, f64, usize) {
    let (trace, summary) = run(params, 120.0, seed);
    let locked = trace.iter().filter(|s| s.worm_locked).count() as f64 / trace.len() as f64;
    let locks = trace
        .windows(2)
        .filter(|w| w[1].worm_locked && !w[0].worm_locked)
        .count();
    (summary.limit_cycle.clone(), summary, locked, locks)
}

/// Section 3.6: "Another cause of limit cycles is that the worm wheel blocks the other gear
/// wheel, and thus the cart wheels, when no motor voltage is applied. This causes the cart
/// wheels to stop abruptly", and "the use of a worm wheel ... is the main cause of limit
/// cycles"; a transmission that "allow[s] the motor shaft to be rotated by the wheels" would
/// reduce them (section 3.6 and 3.8). With the worm (`worm-limit-cycle`) the stick swings
/// about upright in a sustained cycle (measured, seeds 1 and 2: 23 mrad, 7.9 s, the worm
/// locked 31 % of the time, 1 900 locks in 120 s), the worm locking against the load many
/// times a cycle; without it (`no-worm`, back-drivable) there is no cycle (the test: at most
/// half the amplitude); with backlash added to the worm the cycle stays (23 mrad, 7.8 s: a
/// wheel that strikes the worm across the play meets a locked worm, not a back-drivable one).
#[test]
fn section_3_6_the_worm_drives_a_limit_cycle_that_backlash_keeps_and_no_worm_loses() {
    let worm = presets::find("worm-limit-cycle").expect("preset");
    let no_worm = presets::find("no-worm").expect("preset");
    let mut with_backlash = worm.clone();
    with_backlash.effects.set_enabled(EffectId::Backlash, true);
    for seed in [1, 2] {
        let (cycle, summary, locked, locks) = cycle_of(&worm, seed);
        let cycle = cycle.unwrap_or_else(|| panic!("seed {seed}: no cycle: {summary:?}"));
        assert!(summary.balanced, "{summary:?}");
        eprintln!(
            "worm, seed {seed}: {:.1} mrad, {:.2} s, locked {:.0} % of the time, {locks} locks",
            1e3 * cycle.amplitude_rad,
            cycle.period_secs,
            100.0 * locked
        );
        // The cycle is about upright: its mean angle is within a tenth of its amplitude.
        assert!(summary.mean_angle_rad.abs() < 0.1 * cycle.amplitude_rad);
        // The wheels are blocked again and again: many locks every cycle.
        let cycles = 120.0 / cycle.period_secs;
        assert!(
            locks as f64 > 10.0 * cycles,
            "{locks} locks in {cycles} cycles"
        );
        let (no_worm_cycle, no_worm_summary, _, no_worm_locks) = cycle_of(&no_worm, seed);
        assert!(no_worm_summary.balanced && no_worm_locks == 0);
        let no_worm_amplitude = no_worm_cycle.map_or(0.0, |c| c.amplitude_rad);
        assert!(
            no_worm_amplitude <= 0.5 * cycle.amplitude_rad,
            "seed {seed}: no worm {no_worm_amplitude} rad against {} rad",
            cycle.amplitude_rad
        );
        let (backlash_cycle, backlash_summary, _, _) = cycle_of(&with_backlash, seed);
        let backlash_cycle =
            backlash_cycle.unwrap_or_else(|| panic!("seed {seed}: {backlash_summary:?}"));
        assert!(backlash_summary.balanced);
        eprintln!(
            "worm and backlash, seed {seed}: {:.1} mrad, {:.2} s",
            1e3 * backlash_cycle.amplitude_rad,
            backlash_cycle.period_secs
        );
    }
}

/// Known gap (section 3.6, the same statements): the thesis describes the worm's cycle as the
/// wheels' abrupt stops kicking the stick about upright, a fast stick-slip oscillation. The
/// model's clear worm cycle is the slow position-loop oscillation above. At the angle loop's
/// own time scale (the angle less its 2 s centred mean) the worm's oscillation is 4.1 mrad at
/// 0.5 s, the back-drivable drive's 2.2 mrad (measured, seed 1), 0.54 of it, not the half the
/// statement asks; without sensor noise both shrink (2.7 and 1.7 mrad), so the worm's is no
/// clearly self-sustained cycle: quantization, noise and the dead-zone compensation excite
/// both. The reason: the rotor's 1.1 kg at the wheel (section 4.4's τ_f) carries the cart
/// through a lock, which only doubles the deceleration (a / F_m = 1 / (m_rotor + η_b m_cart)
/// against 1 / (m_rotor + m_cart)); an abrupt stop needs a worm that jams,
/// |η_b| m_cart > m_rotor (η_b below -2, a friction angle of 12° on a 4° lead), which the
/// model's worm cannot represent (its efficiency is bounded at -1, and a jam needs an impact
/// law of its own). What would be needed: the worm's jam as a contact that stops the wheel in
/// one impact, and the rotor inertia measured rather than inferred.
#[test]
#[ignore = "known gap: the model's worm does not make the fast stick-slip cycle about upright"]
fn section_3_6_the_wheels_abrupt_stops_kick_the_stick_about_upright() {
    // The amplitude (half the 5 % to 95 % spread) of the angle less its 2 s centred mean.
    let fast_amplitude = |params: &Params| -> f64 {
        let (trace, _) = run(params, 60.0, 1);
        let angle: Vec<f64> = trace.iter().map(|s| s.angle_rad).collect();
        let half = 100;
        let mut fast: Vec<f64> = (half..angle.len() - half)
            .map(|i| {
                let mean = angle[i - half..=i + half].iter().sum::<f64>() / (2 * half + 1) as f64;
                angle[i] - mean
            })
            .skip(1000)
            .collect();
        fast.sort_by(f64::total_cmp);
        let pick = |q: f64| fast[((fast.len() - 1) as f64 * q).round() as usize];
        0.5 * (pick(0.95) - pick(0.05))
    };
    let worm = fast_amplitude(&presets::find("worm-limit-cycle").expect("preset"));
    let no_worm = fast_amplitude(&presets::find("no-worm").expect("preset"));
    assert!(
        no_worm <= 0.5 * worm,
        "worm {worm} rad, no worm {no_worm} rad"
    );
}
