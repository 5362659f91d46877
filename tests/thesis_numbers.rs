//! The numbers the thesis states, each against the model's defaults or what the model does:
//! the section and the statement are in each test's doc comment.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::analysis::model::motor_position_models;
use pendulab::analysis::poly::{Poly, C64};
use pendulab::control::lqr::{discrete_lqr_gain, LqrParams};
use pendulab::control::ControllerMode;
use pendulab::effects::EffectId;
use pendulab::excitation::ExcitationKind;
use pendulab::linear::StateSpace;
use pendulab::params::GRAVITY_M_PER_S2;
use pendulab::{presets, Params, Simulation};

/// Relative difference.
fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Section 3.4: "the required maximum force F is about 10 N. The transmission ratio of the
/// gears G is 1:19 and the radius of the wheels r_w is about two centimetres. So now the
/// required maximum torque T is T = G r_w F ≈ 1 N cm (3.1)"; "the required maximum velocity v
/// is about 1 m/s. This means that the required maximum angular velocity of the motor shaft
/// ω_m = v / (G r_w) ≈ 950 rad/s ≈ 9000 rpm (3.2)". With the model's wheel (13 cm around,
/// section 2.2.2, r_w = 2.07 cm) the same requirements are 1.09 N cm and 918 rad/s.
#[test]
fn section_3_4_the_motor_requirements_of_eq_3_1_and_3_2() {
    let (force_n, speed_m_per_s, g) = (10.0, 1.0, 1.0 / 19.0);
    let torque_n_cm = |r_w: f64| g * r_w * force_n * 100.0;
    let shaft_rad_per_s = |r_w: f64| speed_m_per_s / (g * r_w);
    assert!(
        relative(torque_n_cm(0.02), 1.0) < 0.06,
        "eq. 3.1 with r_w = 2 cm"
    );
    assert!(relative(shaft_rad_per_s(0.02), 950.0) < 0.01, "eq. 3.2");
    let rpm = shaft_rad_per_s(0.02) * 60.0 / (2.0 * std::f64::consts::PI);
    assert!(relative(rpm, 9000.0) < 0.02, "{rpm} rpm");
    let motor = Params::default().motor;
    assert_eq!(motor.gear_ratio, g);
    assert!(relative(torque_n_cm(motor.wheel_radius_m), 1.09) < 0.01);
    assert!(relative(shaft_rad_per_s(motor.wheel_radius_m), 918.0) < 0.01);
}

/// Table 3.1, the Mabuchi motors (rated voltage, velocity, current, torque), and the choice
/// it supports (section 3.4): "the RS380PH however needs a too high current ... the RS540RH
/// can not deliver the required velocity, while the RS385SH can not deliver the required
/// torque"; and eq. 4.23, K_m = T_m / I_m = 0.88e-2 / 1.34 ≈ 6.57e-3 N m/A, the model's
/// torque constant.
#[test]
fn table_3_1_and_the_motor_choice() {
    // (name, rpm, current A, torque N cm)
    let table: [(&str, f64, f64, f64); 3] = [
        ("RS380PH", 14_150.0, 3.34, 1.17),
        ("RS540RH", 4_700.0, 1.45, 0.98),
        ("RS385SH", 11_975.0, 1.34, 0.88),
    ];
    let (required_rpm, required_n_cm) = (9_000.0, 1.0);
    let [rs380, rs540, rs385] = table;
    assert!(
        rs380.2 > 2.0 * rs540.2.max(rs385.2),
        "the RS380PH draws the most"
    );
    assert!(rs540.1 < required_rpm, "the RS540RH is too slow");
    assert!(
        rs385.1 > required_rpm && rs385.3 < required_n_cm,
        "the RS385SH lacks torque"
    );
    let k_m = rs385.3 * 1e-2 / rs385.2;
    assert!(relative(k_m, 6.57e-3) < 1e-3, "eq. 4.23: {k_m}");
    assert!(relative(Params::default().motor.torque_constant_nm_per_a, k_m) < 1e-3);
}

/// The thesis cart (`thesis-1m`) under the full command from rest, the controller off and the
/// sensors quiet; the stick hangs down, out of the way, over a track long enough for the run.
fn full_command_from_rest() -> Params {
    let mut params = presets::find("thesis-1m").expect("preset");
    params.controller.mode = ControllerMode::Off;
    params.controller.dead_zone_compensation.enabled = false;
    params.effects.set_enabled(EffectId::SensorNoise, false);
    params.excitation.kind = ExcitationKind::Pulse;
    params.excitation.amplitude_v = params.interface.control_range_v;
    params.excitation.start_secs = 0.0;
    params.stick.fall_angle_rad = 4.0;
    params.initial.angle_rad = std::f64::consts::PI;
    params.cart.track_half_length_m = 100.0;
    params
}

/// The load on the driven wheels, N: their axle's share of the cart's and the stick's weight
/// (F_z of eq. 3.3).
fn driven_axle_load_n(params: &Params) -> f64 {
    params.cart.driven_axle_load_fraction
        * (params.cart.mass_kg + params.stick.mass_kg)
        * GRAVITY_M_PER_S2
}

/// What the modelled RS385SH delivers on the thesis cart against section 3.4's requirements
/// (10 N, 1 m/s): the full command from rest. The motor's stall force at the wheel is
/// K_m (V / R_m) / (G r_w) = 24 N, 9.7 N through the worm's forward efficiency, but the tyres
/// cap the traction at eq. 3.3's μ_p F_z = 0.8 × 0.6 × (m_c + m_p) g = 2.48 N, a quarter of
/// the 10 N (the thesis: the motor "can not deliver the required torque", and slip was its main
/// problem, section 3.5): under the full command they slip at once and pass eq. 3.4's sliding
/// 1.86 N. The top speed is the motor's no-load speed at the 9 V supply,
/// K_m V / (K_m K_b + R_m f) × G r_w = 1.42 m/s, above the required 1 m/s (measured: peak
/// traction 1.82 N at the samples, top speed 1.42 m/s in 4 s).
#[test]
fn the_modelled_motor_against_the_requirements_of_section_3_4() {
    let params = full_command_from_rest();
    let motor = params.motor.clone();
    let slip = params.effects.tire_slip.clone();
    let normal_n = driven_axle_load_n(&params);
    // Eq. 3.3 at standstill.
    let traction_limit_n = slip.static_friction_coefficient * normal_n;
    assert!(
        relative(traction_limit_n, 2.48) < 0.01,
        "{traction_limit_n} N"
    );
    let mut simulation = Simulation::new(params, 1).expect("valid");
    let trace = simulation.run(4.0);
    assert!(simulation.status().is_running(), "{}", simulation.status());
    let peak_traction_n = trace
        .iter()
        .map(|s| s.traction_force_n.abs())
        .fold(0.0, f64::max);
    let top_speed_m_per_s = trace.iter().map(|s| s.velocity_m_per_s).fold(0.0, f64::max);
    // The no-load speed with the motor's own viscous friction f:
    // ω = K_m V / (K_m K_b + R_m f), at the wheel × G r_w.
    let no_load_m_per_s = motor.torque_constant_nm_per_a * motor.supply_voltage_v
        / (motor.torque_constant_nm_per_a * motor.back_emf_constant_v_s_per_rad()
            + motor.armature_resistance_ohm * motor.viscous_friction_nm_s_per_rad)
        * motor.travel_per_motor_rad_m();
    eprintln!(
        "peak traction {peak_traction_n:.2} N (required 10 N), top speed \
         {top_speed_m_per_s:.2} m/s (required 1 m/s, no-load {no_load_m_per_s:.2} m/s)"
    );
    let sliding_n = slip.sliding_friction_coefficient * normal_n;
    assert!(peak_traction_n <= traction_limit_n * 1.001);
    assert!(peak_traction_n > 0.9 * sliding_n, "{peak_traction_n} N");
    assert!(
        trace[..5].iter().any(|s| s.tire_slipping),
        "the tyres slip at once"
    );
    assert!(peak_traction_n < 0.3 * 10.0, "far below the required 10 N");
    assert!(top_speed_m_per_s > 1.0, "above the required 1 m/s");
    assert!(relative(top_speed_m_per_s, no_load_m_per_s) < 0.03);
}

/// Section 2.2.2: "the position sensor has to cover a range of two metres. For this range
/// only 8 bits are available. This means 256 stripes for 2 metres. With a circumference of the
/// wheel of 13 centimetres this means that the flag has to contain 16 stripes", and section
/// 2.4: "the accuracy with which the position is measured is theoretically circa ± 7.8 mm".
#[test]
fn section_2_2_2_the_position_sensor() {
    let params = Params::default();
    let [_, position_step_m, angle_step_rad] = params.interface.steps(&params.effects.quantization);
    assert!(
        relative(position_step_m, 7.8e-3) < 0.01,
        "{position_step_m} m"
    );
    let circumference_m = 2.0 * std::f64::consts::PI * params.motor.wheel_radius_m;
    assert!(relative(circumference_m, 0.13) < 1e-9);
    let stripes = 256.0 / (2.0 * params.interface.position_range_m / circumference_m);
    assert!(relative(stripes, 16.0) < 0.05, "{stripes} stripes");
    // 16 stripes give 8.1 mm a count, the 7.8 mm of 256 counts over 2 m within 5 %.
    assert!(relative(circumference_m / 16.0, position_step_m) < 0.05);
    // Section 2.4: the angle's 8 bits over ±0.349 rad, ±2.73e-3 rad.
    assert!(
        relative(angle_step_rad, 2.73e-3) < 0.01,
        "{angle_step_rad} rad"
    );
}

/// Section 4.1: "for small angles φ these approximations are valid: cos(φ) ≈ 1 and
/// sin(φ) ≈ φ. For an angle of 0.349 rad, these approximations give an error of only 6 % and
/// 2 % respectively" (0.349 rad is the angle sensor's range, section 2.2.1).
#[test]
fn section_4_1_the_small_angle_errors() {
    let range_rad = Params::default().interface.angle_range_rad;
    assert_eq!(range_rad, 0.349);
    let cos_error = (1.0 - range_rad.cos()) / range_rad.cos();
    let sin_error = (range_rad - range_rad.sin()) / range_rad.sin();
    assert!((cos_error - 0.06).abs() < 0.005, "cos: {cos_error}");
    assert!((sin_error - 0.02).abs() < 0.005, "sin: {sin_error}");
}

/// Eq. 3.3, F_x,max = μ_p,s F_z, and eq. 3.4, F_x,sliding = μ_s,s F_z: the tyre holds a
/// traction up to the first and slips beyond it with the second. Driven by a command well
/// past the grip, the cart's traction rises to μ_p F_z and falls to the sliding level once the
/// wheel spins.
#[test]
fn eq_3_3_and_3_4_the_tyre_holds_up_to_its_peak_and_slides_below_it() {
    let params = full_command_from_rest();
    let slip = params.effects.tire_slip.clone();
    let normal_n = driven_axle_load_n(&params);
    let mut simulation = Simulation::new(params, 1).expect("valid");
    let trace = simulation.run(1.0);
    let first_slip = trace
        .iter()
        .position(|s| s.tire_slipping)
        .expect("the full command spins the wheel");
    let holding_peak_n = trace[..first_slip]
        .iter()
        .map(|s| s.traction_force_n.abs())
        .fold(0.0, f64::max);
    assert!(holding_peak_n <= slip.static_friction_coefficient * normal_n * 1.001);
    let sliding = &trace[first_slip];
    let speed_fall = 1.0 / (1.0 + sliding.velocity_m_per_s.abs() / slip.speed_scale_m_per_s);
    let expected_n = slip.sliding_friction_coefficient * normal_n * speed_fall;
    assert!(
        relative(sliding.traction_force_n.abs(), expected_n) < 0.02,
        "sliding traction {} N, eq. 3.4 gives {expected_n} N",
        sliding.traction_force_n
    );
}

/// The impulse response of `tf` (distinct poles, proper) at `t`, by residues:
/// h(t) = Σ N(p) / D'(p) e^{p t}.
fn impulse(num: &Poly, den: &Poly, t: f64) -> f64 {
    let derivative = den.derivative();
    den.roots()
        .iter()
        .map(|&p| num.eval(p) / derivative.eval(p) * (p * t).exp())
        .sum::<C64>()
        .re
}

/// Figure 4.6: the impulse responses of the motor-based position model (a, eq. 4.20) and of
/// the angle model built on it (b, eq. 4.22), "in accordance with the expected impulse
/// response": (a) the position rises at once and settles, with the time constant τ_f (section
/// 4.4, "an initial estimate for τ_f of 0.1 s"), at K_f (about 4/3); (b) the angle has the
/// shape the thesis describes for Figure 4.4 (b) and calls "again as expected": "at first the
/// cart accelerates and the stick starts to fall in the direction opposite to the direction in
/// which the cart moves ... in the second part, the cart decelerates, which causes a
/// deceleration of the stick as well. In the third part, gravity accelerates the stick again".
#[test]
fn figure_4_6_the_impulse_responses_of_the_motor_based_models() {
    let (position, angle, k_f, tau_f) = motor_position_models(&Params::default());
    // (a): positive, rising, 63 % of K_f at τ_f, settled within 1 % by 5 τ_f.
    let x = |t: f64| impulse(&position.num, &position.den, t);
    let times: Vec<f64> = (1..=100).map(|k| k as f64 * 0.01).collect();
    assert!(times.windows(2).all(|w| x(w[1]) > x(w[0])), "rising");
    assert!(relative(x(tau_f), k_f * (1.0 - (-1.0_f64).exp())) < 1e-6);
    assert!(relative(x(5.0 * tau_f), k_f) < 0.01);
    assert!(relative(k_f, 4.0 / 3.0) < 0.08 && relative(tau_f, 0.1) < 0.1);
    // (b): the angle goes negative at once (falls back against the cart), its fall slows
    // while the cart decelerates (φ̈ > 0), then gravity takes over (φ̈ < 0) and it diverges
    // at the stick's unstable pole √(3g/(4l)).
    let phi = |t: f64| impulse(&angle.num, &angle.den, t);
    let dt = 1e-4;
    let rate = |t: f64| (phi(t + dt) - phi(t - dt)) / (2.0 * dt);
    let accel = |t: f64| (phi(t + dt) - 2.0 * phi(t) + phi(t - dt)) / (dt * dt);
    assert!(rate(1e-3) < 0.0 && phi(0.01) < 0.0, "falls back at once");
    assert!(
        accel(0.01) > 0.0,
        "the fall slows while the cart decelerates"
    );
    let turn = times
        .iter()
        .copied()
        .find(|&t| accel(t) < 0.0)
        .expect("gravity takes over");
    // The inflection, where gravity's pull g φ matches the cart's deceleration.
    assert!(
        turn > 0.5 * tau_f && turn < 10.0 * tau_f,
        "inflection at {turn} s"
    );
    assert!(times.iter().all(|&t| phi(t) < 0.0), "one-signed");
    let unstable_pole =
        (3.0 * GRAVITY_M_PER_S2 / (4.0 * Params::default().stick.half_length_m())).sqrt();
    let growth = (phi(1.8) / phi(1.5)).ln() / 0.3;
    assert!(
        relative(growth, unstable_pole) < 0.02,
        "grows at {growth}/s"
    );
}

/// Section 4.4 took τ_f ≈ 0.1 s from the literature; with the motor's damping at the wheel,
/// b = K_m K_b / (R_m (G r_w)²) = 16.2 N s/m (eq. 4.12, Table 3.1's K_m, R_m = 2.25 Ω), the
/// motor-based position model's τ_f = m / b (eq. 4.19, 4.20) needs a moving mass m of
/// 1.62 kg, of which the cart and the stick are 0.53 kg: the rotor's inertia seen at the wheel,
/// J / (G r_w)², is the other 1.1 kg, twice the cart. The model's J = 1.3e-6 kg m² is that
/// estimate; it puts the bare motor's mechanical time constant J R_m / (K_m K_b) at 68 ms, the
/// tens of milliseconds of small permanent-magnet motors.
#[test]
fn section_4_4_the_reflected_rotor_inertia_and_the_equivalent_mass() {
    let params = Params::default();
    let motor = &params.motor;
    let travel = motor.travel_per_motor_rad_m();
    let damping_n_s_per_m = motor.torque_constant_nm_per_a * motor.back_emf_constant_v_s_per_rad()
        / (motor.armature_resistance_ohm * travel * travel);
    assert!(
        relative(damping_n_s_per_m, 16.2) < 0.01,
        "{damping_n_s_per_m}"
    );
    let reflected_kg = motor.rotor_inertia_kg_m2 / (travel * travel);
    assert!(relative(reflected_kg, 1.1) < 0.02, "{reflected_kg} kg");
    let from_tau_kg = 0.1 * damping_n_s_per_m - params.cart.mass_kg - params.stick.mass_kg;
    assert!(
        relative(from_tau_kg, reflected_kg) < 0.1,
        "{from_tau_kg} kg"
    );
    let mechanical_secs = motor.rotor_inertia_kg_m2 * motor.armature_resistance_ohm
        / (motor.torque_constant_nm_per_a * motor.back_emf_constant_v_s_per_rad());
    assert!(
        relative(mechanical_secs, 0.068) < 0.02,
        "{mechanical_secs} s"
    );
}

/// The discrete LQR gains (src/control/lqr.rs, the Riccati difference equation iterated to
/// its fixed point) against scipy's `solve_discrete_are` on the same sampled plant, for three
/// sets of weights (tests/reference/make_lqr_fixtures.py made tests/reference/lqr_scipy.json).
#[test]
fn the_lqr_gains_agree_with_scipy() {
    let plant: serde_json::Value =
        serde_json::from_str(include_str!("reference/plant_linearization.json")).expect("json");
    let fixture: serde_json::Value =
        serde_json::from_str(include_str!("reference/lqr_scipy.json")).expect("json");
    let number = |v: &serde_json::Value| v.as_f64().expect("a number");
    let continuous = StateSpace {
        a: nalgebra::Matrix4::from_fn(|i, j| number(&plant["A"][i][j])),
        b: nalgebra::Vector4::from_fn(|i, _| number(&plant["B"][i][0])),
        sample_time_secs: None,
    };
    // The committed plant is today's linearization.
    let today = pendulab::linear::linearize(&{
        let mut params = Params::default();
        params.controller.mode = ControllerMode::Pid;
        params
    })
    .expect("linearizes");
    assert!((today.a - continuous.a).norm() < 1e-9 * continuous.a.norm());
    let ts = number(&fixture["sample_time_secs"]);
    let sampled = continuous.discretize(ts);
    for i in 0..4 {
        assert!((sampled.b[i] - number(&fixture["Bd"][i][0])).abs() < 1e-12);
        for j in 0..4 {
            assert!((sampled.a[(i, j)] - number(&fixture["Ad"][i][j])).abs() < 1e-12);
        }
    }
    let cases = fixture["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), 3);
    for case in cases {
        let weights: LqrParams = serde_json::from_value(case["weights"].clone()).expect("weights");
        let gain = discrete_lqr_gain(&sampled, &weights).expect("converges");
        let scipy: Vec<f64> = case["gain"]
            .as_array()
            .expect("gain")
            .iter()
            .map(number)
            .collect();
        let scale = scipy.iter().map(|k| k * k).sum::<f64>().sqrt();
        for (k, s) in gain.iter().zip(&scipy) {
            assert!(
                (k - s).abs() < 1e-6 * scale,
                "weights {weights:?}: {gain} against scipy's {scipy:?}"
            );
        }
    }
}
