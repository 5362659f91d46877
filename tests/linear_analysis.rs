//! Linear analysis: transfer functions, root loci against an independent route, Table 4.1.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::analysis::loops;
use pendulab::analysis::model::{LinearModel, ModelKind, ANGLE, POSITION};
use pendulab::analysis::poly::C64;
use pendulab::analysis::rlocus::{self, LocusParam, LocusRequest};
use pendulab::analysis::table41::{self, DesignParam};
use pendulab::analysis::AnalysisError;
use pendulab::control::ControllerMode;
use pendulab::params::Params;

/// Every eigenvalue of `matrix` has a root within `tolerance` (relative) in `roots`, one to one.
/// The sampled realization keeps the previous angle and position as states: a non-minimal
/// realization whose extra eigenvalues sit at z = 0 and cancel; they are checked and set aside.
fn assert_same_set(roots: &[C64], matrix: &nalgebra::DMatrix<f64>, tolerance: f64, what: &str) {
    let mut eigen: Vec<C64> = matrix.complex_eigenvalues().iter().copied().collect();
    while eigen.len() > roots.len() {
        let (j, smallest) = eigen
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.norm().total_cmp(&b.1.norm()))
            .map(|(j, e)| (j, *e))
            .expect("eigenvalues");
        assert!(
            smallest.norm() < 1e-7,
            "{what}: extra eigenvalue {smallest} is not at 0"
        );
        eigen.remove(j);
    }
    assert_eq!(roots.len(), eigen.len(), "{what}: {roots:?} vs {eigen:?}");
    let mut used = vec![false; eigen.len()];
    for root in roots {
        let (j, distance) = eigen
            .iter()
            .enumerate()
            .filter(|(j, _)| !used[*j])
            .map(|(j, e)| (j, (e - root).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("an eigenvalue left");
        used[j] = true;
        assert!(
            distance <= tolerance * (1.0 + root.norm()),
            "{what}: root {root} is {distance:e} from the nearest eigenvalue\n{roots:?}\n{eigen:?}"
        );
    }
}

fn locus_matches_eigenvalues(params: &Params, param: LocusParam, discrete: bool, delay: u32) {
    let mut request = LocusRequest::default_for(param, params, discrete);
    request.steps = 25;
    request.delay_samples = delay;
    let locus = rlocus::root_locus(params, &request).expect("computes");
    for (k, &value) in locus.values.iter().enumerate() {
        let (p, gain) = match param {
            LocusParam::Gain => (params.clone(), value),
            other => (other.with_value(params, value), 1.0),
        };
        let mut p = p;
        p.controller.pid.kp_v_per_rad *= gain;
        p.controller.pid.ki_v_per_rad_secs *= gain;
        p.controller.pid.kd_v_secs_per_rad *= gain;
        p.controller.position.kx_v_per_m *= gain;
        p.controller.position.kxd_v_secs_per_m *= gain;
        let model = LinearModel::new(ModelKind::Plant, &p).expect("linearizes");
        let model = if discrete {
            model.sampled(p.interface.sample_time_secs, delay)
        } else {
            model
        };
        let matrix = loops::closed_loop_matrix(&model, &p.controller).expect("closed loop");
        let roots: Vec<C64> = locus.branches.iter().map(|b| b[k]).collect();
        // 2e-4: in the z-plane at 10 ms the slow roots cluster within a few thousandths of
        // z = 1, and a double root there (two integrators at k_x = 0) is only fixed by the
        // polynomial's coefficients to about the cube root of their rounding error; the
        // eigenvalues of the closed-loop matrix do better. 2e-4 in z is 0.02 rad/s in s.
        // Elsewhere the routes agree to about 1e-9.
        assert_same_set(
            &roots,
            &matrix,
            2e-4,
            &format!("{param:?} = {value}, z {discrete}"),
        );
    }
}

#[test]
fn root_locus_points_are_the_closed_loop_eigenvalues() {
    let params = Params::default();
    for param in [
        LocusParam::Kp,
        LocusParam::Ki,
        LocusParam::Kd,
        LocusParam::Kx,
        LocusParam::StickLength,
        LocusParam::Gain,
    ] {
        locus_matches_eigenvalues(&params, param, false, 0);
        locus_matches_eigenvalues(&params, param, true, 0);
        locus_matches_eigenvalues(&params, param, true, 1);
    }
    let mut zero_shift = Params::default();
    zero_shift.controller.mode = ControllerMode::ZeroShift;
    locus_matches_eigenvalues(&zero_shift, LocusParam::Kx, false, 0);
    locus_matches_eigenvalues(&zero_shift, LocusParam::Kp, true, 1);
}

#[test]
fn branches_do_not_jump_between_values() {
    let params = Params::default();
    let mut request = LocusRequest::default_for(LocusParam::Kp, &params, false);
    request.steps = 1000;
    let locus = rlocus::root_locus(&params, &request).expect("computes");
    for branch in &locus.branches {
        for pair in branch.windows(2) {
            // Any other branch's point is farther than the step along this one.
            let step = (pair[1] - pair[0]).norm();
            assert!(
                step < 0.5 + 0.05 * pair[0].norm(),
                "jump of {step} at {:?}",
                pair
            );
        }
    }
}

#[test]
fn the_current_poles_of_the_default_loop_are_stable_and_on_the_locus() {
    let params = Params::default();
    for discrete in [false, true] {
        let request = LocusRequest::default_for(LocusParam::Kp, &params, discrete);
        let locus = rlocus::root_locus(&params, &request).expect("computes");
        // PID + position leaves one marginal pole (s = 0, z = 1): the integral of the angle
        // and the position trade against each other, a line of equilibria. The rest are
        // stable.
        let margin = |z: &C64| if discrete { z.norm() - 1.0 } else { z.re };
        let marginal = locus
            .current_poles
            .iter()
            .filter(|z| margin(z).abs() < 1e-6)
            .count();
        assert_eq!(marginal, 1, "{:?}", locus.current_poles);
        assert!(
            locus.current_poles.iter().all(|z| margin(z) < 1e-6),
            "{:?}",
            locus.current_poles
        );
        // The 1 m stick is unstable without control: a crossing into stability exists.
        assert!(
            locus.crossings.iter().any(|c| !c.destabilizing),
            "{:?}",
            locus.crossings
        );
    }
}

#[test]
fn the_kp_locus_crosses_the_boundary_once_each_way_in_the_z_plane_and_once_in_the_s_plane() {
    // The marginal pole at s = 0 (z = 1) is every member's root. Found by root finding among
    // the roots crowding near z = 1, it wandered across the unit circle and counted as 58 of
    // the 62 crossings found, between kp = 2 and 43; it is divided out and put back exactly.
    let params = Params::default();
    let crossings = |discrete| {
        let mut request = LocusRequest::default_for(LocusParam::Kp, &params, discrete);
        request.steps = 400;
        rlocus::root_locus(&params, &request)
            .expect("computes")
            .crossings
    };
    let continuous = crossings(false);
    let sampled = crossings(true);
    // A complex pair becomes stable as kp grows past about 5.5 V/rad.
    assert_eq!(continuous.len(), 2, "{continuous:?}");
    assert!(continuous.iter().all(|c| !c.destabilizing));
    let stabilizing_s = continuous[0].value;
    // Sampled at 10 ms with a sample of delay: the same pair, within a few percent (these
    // poles are slow against 100 Hz), and a second pair that the delay makes unstable at a
    // high gain, which the continuous model cannot show.
    assert_eq!(sampled.len(), 4, "{sampled:?}");
    let (up, down): (Vec<_>, Vec<_>) = sampled.iter().partition(|c| c.destabilizing);
    assert_eq!((up.len(), down.len()), (2, 2), "{sampled:?}");
    for c in &down {
        assert!(
            (c.value / stabilizing_s - 1.0).abs() < 0.05,
            "{} against {stabilizing_s}",
            c.value
        );
    }
    assert!(up.iter().all(|c| c.value > 3.0 * stabilizing_s), "{up:?}");
    for c in &sampled {
        let radius = (c.point[0].powi(2) + c.point[1].powi(2)).sqrt();
        assert!((radius - 1.0).abs() < 1e-3, "on the unit circle: {c:?}");
    }
}

#[test]
fn no_locus_reports_crossings_that_are_only_rounding() {
    // A pole closer to the boundary than root finding can place it (a fixed double root at
    // z = 1 when k_x = 0, a slow root beside the fixed one for a small loop gain) jittered
    // across it: 122 crossings for the angle-only preset's kp, 39 for the gain, 34 for k_x,
    // all in the z-plane. Real crossings here are one or two, each of a pair or a real pole.
    for preset in [
        "thesis-1m",
        "thesis-1m-angle-only",
        "zero-adjust",
        "all-effects",
    ] {
        let params = pendulab::presets::find(preset).expect("preset");
        for param in [
            LocusParam::Gain,
            LocusParam::Kp,
            LocusParam::Ki,
            LocusParam::Kd,
            LocusParam::Kx,
            LocusParam::StickLength,
        ] {
            for discrete in [false, true] {
                let mut request = LocusRequest::default_for(param, &params, discrete);
                request.steps = 400;
                let Ok(locus) = rlocus::root_locus(&params, &request) else {
                    continue;
                };
                let what = format!("{preset} {param:?} z {discrete}");
                assert!(locus.crossings.len() <= 4, "{what}: {:?}", locus.crossings);
                for c in &locus.crossings {
                    let twins = locus
                        .crossings
                        .iter()
                        .filter(|d| (d.value - c.value).abs() < 1e-3 * (1.0 + c.value.abs()))
                        .count();
                    let real = c.point[1].abs() < 1e-6;
                    assert!(
                        twins == if real { 1 } else { 2 },
                        "{what}: a crossing without its conjugate, or a repeat: {:?}",
                        locus.crossings
                    );
                }
            }
        }
    }
}

#[test]
fn the_lqr_design_poles_are_those_of_the_running_gain_and_go_where_the_theory_says() {
    let params = pendulab::presets::find("lqr").expect("preset");
    let locus = pendulab::analysis::lqr_locus::lqr_locus(&params, 30).expect("computes");
    let model = pendulab::linear::linearize(&params)
        .expect("linearizes")
        .discretize(params.interface.sample_time_secs);
    // At the configured weight: the eigenvalues of A - B K with the simulated controller's K.
    let simulation = pendulab::sim::Simulation::new(params.clone(), 1).expect("simulation");
    let k = simulation.controller().lqr_gain().expect("an LQR gain");
    let gain = nalgebra::RowVector4::new(k[0], k[1], k[2], k[3]);
    let closed = model.a - model.b * gain;
    let eigen: Vec<C64> = closed.complex_eigenvalues().iter().copied().collect();
    for pole in &locus.current_poles {
        assert!(
            eigen.iter().any(|e| (e - pole).norm() < 1e-9),
            "{pole} not among {eigen:?}"
        );
    }
    // LQR stabilizes at every weight.
    for branch in &locus.branches {
        assert!(branch.iter().all(|z| z.norm() < 1.0), "{branch:?}");
    }
    // Expensive control keeps the stable open-loop poles and mirrors the unstable one into
    // the circle (z -> 1/z); the marginal pole of the position stays near 1.
    let open: Vec<C64> = model.a.complex_eigenvalues().iter().copied().collect();
    let limit: Vec<C64> = open
        .iter()
        .map(|z| if z.norm() > 1.0 { 1.0 / z } else { *z })
        .collect();
    for branch in &locus.branches {
        let end = branch.last().expect("points");
        assert!(
            limit.iter().any(|z| (z - end).norm() < 0.02),
            "{end} is not near the expensive-control limit {limit:?}"
        );
    }
    // The running loop (velocities by filtered differences) has four more poles, one more for
    // each sample of computation delay, and the preset balances: all inside the circle.
    let delay = params.interface.computation_delay_samples as usize;
    assert_eq!(locus.running_poles.len(), 8 + delay);
    assert!(
        locus.running_poles.iter().all(|z| z.norm() < 1.0),
        "{:?}",
        locus.running_poles
    );
    // Cheap control is faster: the slowest pole is farther inside the circle.
    let slowest = |k: usize| {
        locus
            .branches
            .iter()
            .map(|b| b[k].norm())
            .fold(0.0, f64::max)
    };
    assert!(slowest(0) < slowest(locus.voltage_weights_per_v2.len() - 1));
}

#[test]
fn the_lqr_closed_loop_matrix_follows_the_simulated_loop() {
    // The `lqr` preset with every effect off (no quantization, noise or friction), no
    // excitation and no dead-zone compensation (a relay the linear loop leaves out): after a small kick the simulated nonlinear loop and the linear closed-loop
    // matrix (filtered differences included) must tell the same story.
    let mut params = pendulab::presets::find("lqr").expect("preset");
    params.effects = pendulab::effects::Effects::none();
    params.excitation.kind = pendulab::excitation::ExcitationKind::None;
    params.controller.dead_zone_compensation.enabled = false;
    let ts = params.interface.sample_time_secs;
    // With the simulation's computation delay: the delay line starts at the DAC's 0 V.
    let model = LinearModel::new(ModelKind::Plant, &params)
        .expect("linearizes")
        .sampled(ts, params.interface.computation_delay_samples);
    let m = loops::closed_loop_matrix(&model, &params.controller).expect("closed loop");
    let mut sim = pendulab::sim::Simulation::new(params.clone(), 1).expect("simulation");
    let kick_rad_per_s = 0.05;
    sim.apply(pendulab::sim::Command::Nudge {
        angular_velocity_rad_per_s: kick_rad_per_s,
    })
    .expect("nudge");
    // From the simulation's start (tilted 0.01 rad) and kick; the filters start from the
    // first measurement: previous values equal to it, rates zero.
    let start = sim.state().clone();
    let mut s = nalgebra::DVector::<f64>::zeros(m.nrows());
    s[POSITION] = start.cart_position_m;
    s[1] = start.cart_velocity_m_per_s;
    s[ANGLE] = start.angle_rad;
    s[3] = start.angular_velocity_rad_per_s;
    s[5] = start.angle_rad;
    s[7] = start.cart_position_m;
    let (mut worst_angle, mut largest_angle) = (0.0_f64, 0.0_f64);
    let (mut worst_position, mut largest_position) = (0.0_f64, 0.0_f64);
    for _ in 0..300 {
        let state = sim.state();
        worst_angle = worst_angle.max((state.angle_rad - s[ANGLE]).abs());
        largest_angle = largest_angle.max(state.angle_rad.abs());
        worst_position = worst_position.max((state.cart_position_m - s[POSITION]).abs());
        largest_position = largest_position.max(state.cart_position_m.abs());
        sim.step().expect("runs");
        s = &m * &s;
    }
    assert!(
        largest_angle > 1e-3 && largest_position > 1e-4,
        "the kick shows"
    );
    // Within 0.1 % of the motion (measured: 0.008 % for the angle): the simulation keeps the
    // motor's inductance and the nonlinear geometry that the linearization leaves out.
    assert!(
        worst_angle < 1e-3 * largest_angle,
        "angle off by {worst_angle:e} of {largest_angle:e}"
    );
    assert!(
        worst_position < 1e-3 * largest_position,
        "position off by {worst_position:e} of {largest_position:e}"
    );
    // Under LQR the closed loop exists only sampled.
    let continuous = LinearModel::new(ModelKind::Plant, &params).expect("linearizes");
    assert_eq!(
        loops::closed_loop_matrix(&continuous, &params.controller).err(),
        Some(AnalysisError::LqrIsDiscrete)
    );
}

#[test]
fn placing_a_pole_gives_back_the_gain_that_put_it_there() {
    let params = Params::default();
    let family = rlocus::LocusFamily::new(&params, LocusParam::Kp, false, 0).expect("family");
    let poles = family.characteristic(17.0).expect("poly").roots();
    let mut placed = 0;
    for pole in poles {
        let Ok((value, off_real)) = family.value_for_pole(pole) else {
            // The marginal pole at the origin belongs to every kp.
            assert!(
                pole.norm() < 1e-9,
                "only the fixed pole may be refused: {pole}"
            );
            continue;
        };
        placed += 1;
        assert!(
            (value - 17.0).abs() < 1e-6,
            "pole {pole} gives kp = {value}"
        );
        assert!(off_real < 1e-6);
    }
    assert!(placed >= 6);
}

#[test]
fn bad_requests_get_clear_errors() {
    let params = Params::default();
    assert!(matches!(
        LocusParam::from_name("kq"),
        Err(AnalysisError::UnknownParam { .. })
    ));
    let mut request = LocusRequest::default_for(LocusParam::Kp, &params, false);
    request.from = 10.0;
    request.to = 10.0;
    assert!(matches!(
        rlocus::root_locus(&params, &request),
        Err(AnalysisError::BadRange { .. })
    ));
    request.from = 20.0;
    request.to = 10.0;
    assert!(matches!(
        rlocus::root_locus(&params, &request),
        Err(AnalysisError::BadRange { .. })
    ));
    request.from = 0.0;
    request.to = f64::NAN;
    assert!(rlocus::root_locus(&params, &request).is_err());
    request.to = 10.0;
    request.steps = 1;
    assert!(matches!(
        rlocus::root_locus(&params, &request),
        Err(AnalysisError::BadSteps(1))
    ));
    let mut stick = LocusRequest::default_for(LocusParam::StickLength, &params, false);
    stick.from = -0.5;
    assert!(rlocus::root_locus(&params, &stick).is_err());
    let mut lqr = params.clone();
    lqr.controller.mode = ControllerMode::Lqr;
    let request = LocusRequest::default_for(LocusParam::Kp, &lqr, false);
    assert!(matches!(
        rlocus::root_locus(&lqr, &request),
        Err(AnalysisError::NeedsPid(_))
    ));
    let mut pid_only = params.clone();
    pid_only.controller.mode = ControllerMode::Pid;
    let request = LocusRequest::default_for(LocusParam::Kx, &pid_only, false);
    assert!(matches!(
        rlocus::root_locus(&pid_only, &request),
        Err(AnalysisError::NoEffect(_))
    ));
    let mut impossible = params.clone();
    impossible.cart.mass_kg = -1.0;
    assert!(LinearModel::new(ModelKind::Plant, &impossible).is_err());
}

#[test]
fn transfer_functions_share_the_poles_and_match_the_state_space() {
    let params = Params::default();
    let model = LinearModel::new(ModelKind::Voltage, &params).expect("model");
    let angle = model.transfer_function(ANGLE);
    let position = model.transfer_function(POSITION);
    assert_eq!(angle.den, position.den);
    // Eq. 4.16 is s over a cubic; on the 4-state model (with the position) numerator and
    // denominator share one more s: a double zero at the origin, one cancelling the
    // position's integrator pole. The gain is negative.
    let zeros = angle.zeros();
    assert_eq!(zeros.len(), 2, "{zeros:?}");
    assert!(zeros.iter().all(|z| z.norm() < 1e-9), "{zeros:?}");
    assert!(angle.poles().iter().any(|p| p.norm() < 1e-9));
    assert!(angle.zpk_gain() < 0.0);
    // At a test point the transfer function equals C (sI - A)^-1 B.
    let s = C64::new(0.3, 2.0);
    let a = pendulab::analysis::model::to_complex_resolvent(&model, s);
    let direct = a[ANGLE];
    assert!(
        (angle.eval(s) - direct).norm() < 1e-9 * direct.norm(),
        "{} vs {}",
        angle.eval(s),
        direct
    );
}

/// Table 4.1, row by row, for a 20 % change.
#[test]
fn table_4_1_row_by_row() {
    let params = Params::default();
    let row =
        |param, factor| table41::what_if(ModelKind::Voltage, &params, param, factor).expect("row");
    let unstable = |poles: &[[f64; 2]]| poles.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    let far_stable = |poles: &[[f64; 2]]| poles.iter().map(|p| p[0]).fold(f64::MAX, f64::min);
    // G: decreasing the gear ratio increases the gain.
    let g = row(DesignParam::GearRatio, 0.8);
    assert!(g.gain_after.abs() > g.gain_before.abs(), "{g:?}");
    // l: a longer stick pulls the unstable pole towards the origin and lowers the gain.
    let l = row(DesignParam::HalfLength, 1.2);
    assert!(
        unstable(&l.poles_after) < unstable(&l.poles_before),
        "{l:?}"
    );
    assert!(l.gain_after.abs() < l.gain_before.abs(), "{l:?}");
    // m_c: a heavier cart lowers the gain; the far stable pole moves towards the origin.
    let mc = row(DesignParam::CartMass, 1.2);
    assert!(mc.gain_after.abs() < mc.gain_before.abs(), "{mc:?}");
    assert!(
        far_stable(&mc.poles_after) > far_stable(&mc.poles_before),
        "{mc:?}"
    );
    // m_p: a heavier stick moves the unstable pole away from the origin, lowers the gain.
    let mp = row(DesignParam::StickMass, 1.2);
    assert!(
        unstable(&mp.poles_after) > unstable(&mp.poles_before),
        "{mp:?}"
    );
    assert!(mp.gain_after.abs() < mp.gain_before.abs(), "{mp:?}");
    // r_w: decreasing the wheel radius acts as decreasing G.
    let rw = row(DesignParam::WheelRadius, 0.8);
    assert!(rw.gain_after.abs() > rw.gain_before.abs(), "{rw:?}");
    assert!((rw.gain_after / rw.gain_before - g.gain_after / g.gain_before).abs() < 1e-9);
}

#[test]
fn the_motor_based_position_model_has_the_thesis_constants() {
    let (position, angle, k_f, tau_f) =
        pendulab::analysis::model::motor_position_models(&Params::default());
    // Section 4.4: K_f about 4/3, τ_f about 0.1 s.
    assert!((k_f - 4.0 / 3.0).abs() < 0.1, "K_f = {k_f}");
    assert!((tau_f - 0.1).abs() < 0.01, "τ_f = {tau_f}");
    // Eq. 4.20: one pole at the origin, one at -1/τ_f.
    let poles = position.poles();
    assert!(poles.iter().any(|p| p.norm() < 1e-12));
    assert!(poles.iter().any(|p| (p.re + 1.0 / tau_f).abs() < 1e-9));
    // Eq. 4.22: the stick's poles ±sqrt(3 g / (4 l)) and -1/τ_f.
    let root = (3.0 * 9.81 / (4.0 * 0.5_f64)).sqrt();
    let angle_poles = angle.poles();
    assert!(
        angle_poles.iter().any(|p| (p.re - root).abs() < 1e-9),
        "{angle_poles:?}"
    );
}

#[test]
fn margins_of_a_known_loop() {
    use pendulab::analysis::freq;
    use pendulab::analysis::model::TransferFunction;
    use pendulab::analysis::poly::Poly;
    // L = 8 / (s + 1)^3: phase -180° at ω = sqrt(3), |L| = 1 there, so the gain margin is
    // 0 dB... take L = 4 / (s + 1)^3: gain margin 20 log10(8/4) = 6.02 dB; gain crossover
    // where (1 + ω²)^(3/2) = 4, ω = sqrt(4^(2/3) - 1) = 1.233, phase margin 180 - 3 atan(ω).
    let cube = Poly::linear(1.0, 1.0)
        .mul(&Poly::linear(1.0, 1.0))
        .mul(&Poly::linear(1.0, 1.0));
    let open_loop = TransferFunction {
        num: Poly::constant(4.0),
        den: cube,
    };
    let bode = freq::bode(&open_loop, None, 0.01, 100.0, 4000);
    let margins = freq::margins(&bode);
    let gm = margins.gain_margin_db.expect("a phase crossover");
    assert!(
        (gm - 20.0 * 2.0_f64.log10()).abs() < 0.01,
        "gain margin {gm} dB"
    );
    let wpc = margins
        .phase_crossover_rad_per_s
        .expect("a phase crossover");
    assert!((wpc - 3.0_f64.sqrt()).abs() < 1e-3, "phase crossover {wpc}");
    let wgc = (4.0_f64.powf(2.0 / 3.0) - 1.0).sqrt();
    let pm = margins.phase_margin_deg.expect("a gain crossover");
    assert!(
        (pm - (180.0 - 3.0 * wgc.atan().to_degrees())).abs() < 0.05,
        "phase margin {pm}"
    );
}

#[test]
fn the_impulse_responses_have_the_shapes_of_figures_4_4_and_4_5() {
    use pendulab::analysis::response::{response, Input};
    let params = Params::default();
    // Figure 4.4: the angle after a positive impulse on V_c first goes negative (the cart
    // runs out from under the stick) and then falls away unstably.
    for kind in [ModelKind::Voltage, ModelKind::Plant] {
        let model = LinearModel::new(kind, &params).expect("model");
        let r = response(&model, None, Input::Impulse, 1.5, 1e-3).expect("response");
        let last = r.angle_rad.len() - 1;
        assert!(r.angle_rad[50] < 0.0, "{kind:?}: {}", r.angle_rad[50]);
        assert!(
            r.angle_rad[last].abs() > 10.0 * r.angle_rad[50].abs(),
            "{kind:?}"
        );
        // Figure 4.5 (b): with the motor the position does not stop but runs on.
        assert!(r.position_m[last] > r.position_m[last / 2], "{kind:?}");
    }
}

#[test]
fn the_closed_loop_step_response_settles() {
    use pendulab::analysis::response::{response, Input};
    // The default PID + position loop: its slowest poles, about -0.18 ± 0.8j, decay by e
    // in 5.6 s, so after a minute a voltage impulse has died out in the angle.
    let params = Params::default();
    let model = LinearModel::new(ModelKind::Plant, &params).expect("model");
    let r = response(&model, Some(&params.controller), Input::Impulse, 60.0, 1e-3).expect("closed");
    let last = r.angle_rad.len() - 1;
    let early = r.angle_rad[..500]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(
        r.angle_rad[last].abs() < 1e-3 * early,
        "{} vs {early}",
        r.angle_rad[last]
    );
    let sampled = model.sampled(0.01, 1);
    let r = response(
        &sampled,
        Some(&params.controller),
        Input::Impulse,
        60.0,
        0.01,
    )
    .expect("z");
    let early = r.angle_rad[..50]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let end = r.angle_rad[r.angle_rad.len() - 1];
    assert!(end.abs() < 1e-3 * early, "{end} vs {early}");
}

#[test]
fn asymptotes_and_breakaway_points_follow_the_rules() {
    let mut params = Params::default();
    params.controller.mode = ControllerMode::Pid;
    let request = LocusRequest {
        param: LocusParam::Gain,
        from: 0.0,
        to: 5.0,
        steps: 400,
        discrete: false,
        delay_samples: 0,
    };
    let locus = rlocus::root_locus(&params, &request).expect("locus");
    let asymptotes = locus.asymptotes.as_ref().expect("more poles than zeros");
    let excess = locus.open_loop_poles.len() - locus.open_loop_zeros.len();
    assert_eq!(asymptotes.angles_deg.len(), excess);
    let sum = |v: &[C64]| v.iter().map(|z| z.re).sum::<f64>();
    let centroid = (sum(&locus.open_loop_poles) - sum(&locus.open_loop_zeros)) / excess as f64;
    assert!((asymptotes.centroid - centroid).abs() < 1e-9);
    // For a very large gain the far roots lie along the asymptotes.
    let family = rlocus::LocusFamily::new(&params, LocusParam::Gain, false, 0).expect("family");
    let far: Vec<C64> = family
        .characteristic(1e8)
        .expect("poly")
        .roots()
        .into_iter()
        .filter(|z| z.norm() > 100.0)
        .collect();
    assert_eq!(far.len(), excess, "{far:?}");
    for root in far {
        let angle = (root - C64::new(asymptotes.centroid, 0.0))
            .arg()
            .to_degrees()
            .rem_euclid(360.0);
        let nearest = asymptotes
            .angles_deg
            .iter()
            .map(|a| ((a - angle + 540.0).rem_euclid(360.0) - 180.0).abs())
            .fold(f64::MAX, f64::min);
        assert!(
            nearest < 2.0,
            "root {root} at {angle}° is off {:?}",
            asymptotes.angles_deg
        );
    }
    // At a breakaway point two branches meet: the characteristic polynomial and its
    // derivative vanish there together.
    assert!(
        !locus.breakaway.is_empty(),
        "the PID loop's real poles meet and part"
    );
    for point in &locus.breakaway {
        let poly = family.characteristic(point.value).expect("poly");
        let s = C64::new(point.point[0], 0.0);
        let scale = poly
            .coefficients
            .iter()
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let (value, slope) = poly.eval_with_derivative(s);
        let size = (1.0 + s.norm()).powi(poly.degree() as i32) * scale;
        assert!(
            value.norm() < 1e-8 * size && slope.norm() < 1e-6 * size,
            "{point:?}"
        );
    }
}

#[test]
fn the_lqr_poles_in_the_s_plane_are_those_whose_samples_the_z_plane_poles_are() {
    let params = pendulab::presets::find("lqr").expect("preset");
    let t = params.interface.sample_time_secs;
    let locus = pendulab::analysis::lqr_locus::lqr_locus(&params, 30).expect("computes");
    let plane = locus.in_s_plane(t);
    let fastest_re = -std::f64::consts::PI / t;
    // Each branch point shown is its z-plane point, e^(s T) = z, at the same weight.
    assert_eq!(plane.branches.len(), locus.branches.len());
    for (shown, branch) in plane.branches.iter().zip(&locus.branches) {
        assert!(!shown.is_empty());
        for (weight, s) in shown {
            let k = locus
                .voltage_weights_per_v2
                .iter()
                .position(|r| r == weight)
                .expect("a weight of the sweep");
            assert!(
                ((s * t).exp() - branch[k]).norm() < 1e-12,
                "{s} at {weight}"
            );
            assert!(s.re >= fastest_re && s.im.abs() <= std::f64::consts::PI / t + 1e-9);
        }
    }
    // What is left out is what is faster than the samples show: the running loop's filter
    // and delay states near z = 0.
    let fast = |poles: &[C64]| {
        poles
            .iter()
            .filter(|z| z.norm() < (-std::f64::consts::PI).exp())
            .count()
    };
    assert_eq!(
        plane.left_out,
        fast(&locus.current_poles) + fast(&locus.running_poles)
    );
    assert!(plane.left_out > 0, "{:?}", locus.running_poles);
    assert_eq!(
        plane.current_poles.len() + plane.running_poles.len() + plane.left_out,
        locus.current_poles.len() + locus.running_poles.len()
    );
    // The LQR design is stable at every weight: all on the left.
    assert!(plane.branches.iter().flatten().all(|(_, s)| s.re < 0.0));
    // The z-plane shows every point where it was computed, with its weight.
    let z_plane = locus.in_z_plane();
    assert_eq!(z_plane.left_out, 0);
    assert_eq!(z_plane.current_poles, locus.current_poles);
    assert_eq!(z_plane.running_poles, locus.running_poles);
    for (shown, branch) in z_plane.branches.iter().zip(&locus.branches) {
        let weights: Vec<f64> = shown.iter().map(|p| p.0).collect();
        let points: Vec<C64> = shown.iter().map(|p| p.1).collect();
        assert_eq!(weights, locus.voltage_weights_per_v2);
        assert_eq!(&points, branch);
    }
    // No sample time, nothing shown.
    let none = locus.in_s_plane(0.0);
    assert!(none.current_poles.is_empty() && none.branches.iter().all(Vec::is_empty));
}

/// State feedback with stated gains is the LQR's law with K = -k: given the `lqr` preset's
/// gain and velocity filter, it runs the same closed loop to the bit, and its closed-loop
/// matrix is the LQR's.
#[test]
fn state_feedback_with_the_lqr_gain_is_the_lqr() {
    use pendulab::control::ControllerMode;
    let lqr = pendulab::presets::find("lqr").expect("preset");
    let mut simulation = pendulab::Simulation::new(lqr.clone(), 3).expect("valid");
    let k = simulation.controller().lqr_gain().expect("an LQR gain");
    let lqr_trace = simulation.run(10.0);
    let mut stated = lqr.clone();
    stated.controller.mode = ControllerMode::StateFeedback;
    let law = &mut stated.controller.state_feedback;
    law.kx_v_per_m = -k[0];
    law.kxd_v_secs_per_m = -k[1];
    law.kphi_v_per_rad = -k[2];
    law.kphid_v_secs_per_rad = -k[3];
    law.velocity_filter_secs = lqr.controller.lqr.velocity_filter_secs;
    let stated_trace = pendulab::Simulation::new(stated.clone(), 3)
        .expect("valid")
        .run(10.0);
    assert_eq!(stated_trace, lqr_trace);
    let ts = lqr.interface.sample_time_secs;
    let model = LinearModel::new(ModelKind::Plant, &lqr)
        .expect("linearizes")
        .sampled(ts, lqr.interface.computation_delay_samples);
    let lqr_matrix = loops::closed_loop_matrix(&model, &lqr.controller).expect("closed loop");
    let stated_matrix = loops::closed_loop_matrix(&model, &stated.controller).expect("closed loop");
    assert!((&lqr_matrix - &stated_matrix).norm() < 1e-12 * lqr_matrix.norm());
    // Sampled only: no continuous closed loop.
    let continuous = LinearModel::new(ModelKind::Plant, &stated).expect("linearizes");
    assert_eq!(
        loops::closed_loop_matrix(&continuous, &stated.controller).err(),
        Some(AnalysisError::LqrIsDiscrete)
    );
    // The default gains (the LQR's, rounded) balance the thesis cart for a minute.
    let mut default_law = lqr;
    default_law.controller.mode = ControllerMode::StateFeedback;
    let mut simulation = pendulab::Simulation::new(default_law, 1).expect("valid");
    let trace = simulation.run(60.0);
    let summary = pendulab::metrics::summarize(&trace, simulation.status(), ts);
    assert!(
        summary.balanced && summary.max_abs_position_m < 1.0,
        "{summary:?}"
    );
}

/// The `lqr` preset's gain stated as state feedback: the gain locus at g = 1 is the LQR's
/// running loop, and a small enough gain cannot hold the stick up.
#[test]
fn the_gain_locus_meets_the_lqr_running_loop_at_its_gain_and_is_unstable_when_weak() {
    let mut params = pendulab::presets::find("lqr").expect("preset");
    let lqr = pendulab::analysis::lqr_locus::lqr_locus(&params, 2).expect("the LQR's poles");
    let mut sampled = pendulab::sim::Simulation::new(params.clone(), 1).expect("valid");
    sampled.step();
    let k = sampled.controller().lqr_gain().expect("an LQR gain");
    params.controller.mode = pendulab::control::ControllerMode::StateFeedback;
    params.controller.state_feedback = pendulab::control::StateFeedbackParams {
        kx_v_per_m: -k[0],
        kxd_v_secs_per_m: -k[1],
        kphi_v_per_rad: -k[2],
        kphid_v_secs_per_rad: -k[3],
        velocity_filter_secs: params.controller.lqr.velocity_filter_secs,
    };
    let locus = pendulab::analysis::lqr_locus::gain_locus(&params, 40).expect("the gain locus");
    let magnitudes = |poles: &[pendulab::analysis::poly::C64]| {
        let mut m: Vec<f64> = poles.iter().map(|z| z.norm()).collect();
        m.sort_by(f64::total_cmp);
        m
    };
    let (ours, theirs) = (
        magnitudes(&locus.current_poles),
        magnitudes(&lqr.running_poles),
    );
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs) {
        assert!((a - b).abs() < 1e-9, "{ours:?} against {theirs:?}");
    }
    assert!(ours.iter().all(|m| *m < 1.0));
    let weakest = locus
        .branches
        .iter()
        .map(|b| b[0].norm())
        .fold(0.0, f64::max);
    assert!(
        weakest > 1.0,
        "a tenth of the gain still balances: {weakest}"
    );
}
