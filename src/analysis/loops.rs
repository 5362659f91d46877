//! The closed loops the controller makes with a linear model: the controller's transfer
//! functions (continuous, or exactly the difference equations of [`crate::control`] when
//! sampled), the closed-loop characteristic polynomial, and, by a separate route, the
//! closed-loop state-space matrix whose eigenvalues must be its roots.
//!
//! The loop is u = C_φ φ + C_x x (no reference: the stick is held upright at x = 0). With the
//! plant φ/u = N_φ/D, x/u = N_x/D and the controllers over one common denominator,
//! C_φ = P_φ/Q, C_x = P_x/Q, the characteristic polynomial is D Q - N_φ P_φ - N_x P_x. The
//! common denominator is the least one: with position control by the zero the angle and
//! position paths share the PID's integrator, which a plain product of denominators would
//! count twice (a false pole at s = 0).

use nalgebra::DMatrix;

use super::model::{LinearModel, TransferFunction, ANGLE, POSITION};
use super::poly::Poly;
use super::AnalysisError;
use crate::control::{ControllerMode, ControllerParams};

/// The controller as numerators from the angle and from the position to u over a common
/// denominator.
#[derive(Clone, Debug)]
pub struct LoopControllers {
    pub angle: Poly,
    pub position: Poly,
    pub den: Poly,
}

impl LoopControllers {
    /// Both paths multiplied by `gain`.
    pub fn scaled(&self, gain: f64) -> Self {
        Self {
            angle: self.angle.scale(gain),
            position: self.position.scale(gain),
            den: self.den.clone(),
        }
    }
}

fn s() -> Poly {
    Poly::linear(1.0, 0.0)
}

/// The PID's (k_p V/rad, k_i V/(rad s), k_d V s/rad, derivative filter s).
fn pid_terms(controller: &ControllerParams) -> (f64, f64, f64, f64) {
    let pid = &controller.pid;
    (
        pid.kp_v_per_rad,
        pid.ki_v_per_rad_secs,
        pid.kd_v_secs_per_rad,
        pid.derivative_filter_secs,
    )
}

/// The controller's transfer functions for a continuous model (s) or a sampled one (z with
/// the sample time `ts`).
pub fn controllers(
    controller: &ControllerParams,
    sample_time_secs: Option<f64>,
) -> Result<LoopControllers, AnalysisError> {
    let (kp, ki, kd, tau) = pid_terms(controller);
    // Building blocks: the integral and the filtered derivative, continuous or as the
    // difference equations of `control::pid`.
    let (integral, derivative) = match sample_time_secs {
        None => (
            TransferFunction {
                num: Poly::constant(1.0),
                den: s(),
            },
            TransferFunction {
                num: s(),
                den: Poly::linear(tau, 1.0),
            },
        ),
        Some(ts) => (
            // I_{k+1} = I_k + T e_k  ->  T / (z - 1).
            TransferFunction {
                num: Poly::constant(ts),
                den: Poly::linear(1.0, -1.0),
            },
            // D_k = (τ D_{k-1} + φ_k - φ_{k-1}) / (τ + T)  ->  (z - 1) / ((τ + T) z - τ).
            TransferFunction {
                num: Poly::linear(1.0, -1.0),
                den: Poly::linear(tau + ts, -tau),
            },
        ),
    };
    // The filtered velocity of the position.
    let velocity_filter = |tau_v: f64| match sample_time_secs {
        None => TransferFunction {
            num: s(),
            den: Poly::linear(tau_v, 1.0),
        },
        // v_k = v_{k-1} + α ((x_k - x_{k-1})/T - v_{k-1}), α = T/(τ + T)
        //   ->  (α/T)(z - 1) / (z - (1 - α)).
        Some(ts) => {
            let alpha = ts / (tau_v + ts);
            TransferFunction {
                num: Poly::linear(alpha / ts, -alpha / ts),
                den: Poly::linear(1.0, -(1.0 - alpha)),
            }
        }
    };
    // P + I + D over the common denominator.
    let combine = |terms: &[(f64, &TransferFunction)], constant: f64| {
        let den = terms
            .iter()
            .fold(Poly::constant(1.0), |d, (_, tf)| d.mul(&tf.den));
        let mut num = den.scale(constant);
        for (i, (gain, tf)) in terms.iter().enumerate() {
            let mut term = tf.num.scale(*gain);
            for (j, (_, other)) in terms.iter().enumerate() {
                if i != j {
                    term = term.mul(&other.den);
                }
            }
            num = num.add(&term);
        }
        TransferFunction { num, den }
    };
    let angle_pid = combine(&[(ki, &integral), (kd, &derivative)], kp);
    Ok(match controller.mode {
        ControllerMode::Pid => LoopControllers {
            angle: angle_pid.num,
            position: Poly::constant(0.0),
            den: angle_pid.den,
        },
        ControllerMode::PidPosition => {
            let position = &controller.position;
            let v = velocity_filter(position.velocity_filter_secs);
            let cx = combine(&[(position.kxd_v_secs_per_m, &v)], position.kx_v_per_m);
            LoopControllers {
                angle: angle_pid.num.mul(&cx.den),
                position: cx.num.mul(&angle_pid.den),
                den: angle_pid.den.mul(&cx.den),
            }
        }
        ControllerMode::ZeroShift => {
            // The error e = φ + k_z x + k_zv v passes the P and I parts (the D part acts on
            // the measured angle alone): C_x = (k_p + k_i I) S with S = k_z + k_zv V.
            // Over Q = I_den D_den S_den the angle path is the PID times S_den and the
            // position path (k_p I_den + k_i I_num) S_num D_den.
            let shift = &controller.zero_shift;
            let v = velocity_filter(controller.position.velocity_filter_secs);
            let shift_tf = combine(
                &[(shift.velocity_gain_rad_secs_per_m, &v)],
                shift.gain_rad_per_m,
            );
            let pi_num = integral.den.scale(kp).add(&integral.num.scale(ki));
            LoopControllers {
                angle: angle_pid.num.mul(&shift_tf.den),
                position: pi_num.mul(&shift_tf.num).mul(&derivative.den),
                den: angle_pid.den.mul(&shift_tf.den),
            }
        }
        ControllerMode::Lqr | ControllerMode::StateFeedback | ControllerMode::Off => {
            return Err(AnalysisError::NeedsPid(controller.mode));
        }
    })
}

/// The closed-loop characteristic polynomial of a model with the controllers.
pub fn characteristic(model: &LinearModel, controllers: &LoopControllers) -> Poly {
    let angle = model.transfer_function(ANGLE);
    let position = model.transfer_function(POSITION);
    characteristic_from(&angle, &position, controllers)
}

/// As [`characteristic`], from the plant's two transfer functions (with the same
/// denominator).
pub fn characteristic_from(
    angle: &TransferFunction,
    position: &TransferFunction,
    controllers: &LoopControllers,
) -> Poly {
    angle
        .den
        .mul(&controllers.den)
        .sub(&angle.num.mul(&controllers.angle))
        .sub(&position.num.mul(&controllers.position))
}

/// The open loop broken at the plant input, L = -(C_φ φ/u + C_x x/u): 1 + L = 0 is the
/// characteristic equation.
pub fn open_loop(model: &LinearModel, controllers: &LoopControllers) -> TransferFunction {
    let angle = model.transfer_function(ANGLE);
    let position = model.transfer_function(POSITION);
    TransferFunction {
        num: angle
            .num
            .mul(&controllers.angle)
            .add(&position.num.mul(&controllers.position))
            .scale(-1.0),
        den: angle.den.mul(&controllers.den),
    }
}

/// The closed-loop system matrix built from the state-space model and the controller's own
/// state equations, the route independent of [`characteristic`]: its eigenvalues are the
/// closed-loop poles. Continuous controller states: the integral, the derivative filter, the
/// position filter; sampled ones: the same difference equations as [`crate::control`], plus
/// the delay's stored inputs.
pub fn closed_loop_matrix(
    model: &LinearModel,
    controller: &ControllerParams,
) -> Result<DMatrix<f64>, AnalysisError> {
    let (kp, ki, kd, tau) = pid_terms(controller);
    let tau_v = controller.position.velocity_filter_secs;
    let (kx, kxd, kz, kzv) = match controller.mode {
        ControllerMode::Pid => (0.0, 0.0, 0.0, 0.0),
        ControllerMode::PidPosition => (
            controller.position.kx_v_per_m,
            controller.position.kxd_v_secs_per_m,
            0.0,
            0.0,
        ),
        ControllerMode::ZeroShift => (
            0.0,
            0.0,
            controller.zero_shift.gain_rad_per_m,
            controller.zero_shift.velocity_gain_rad_secs_per_m,
        ),
        ControllerMode::Lqr => return lqr_closed_loop_matrix(model, controller),
        ControllerMode::StateFeedback => {
            let law = &controller.state_feedback;
            return gain_closed_loop_matrix(model, law.as_lqr_gain(), law.velocity_filter_secs);
        }
        ControllerMode::Off => return Err(AnalysisError::NoController),
    };
    let a = &model.state_space.a;
    let b = &model.state_space.b;
    // Row vectors over the plant state for the measured signals.
    let mut angle_row = [0.0; 4];
    angle_row[ANGLE] = 1.0;
    let mut position_row = [0.0; 4];
    position_row[POSITION] = 1.0;
    match model.sample_time_secs() {
        None => {
            if tau <= 0.0 || tau_v <= 0.0 {
                return Err(AnalysisError::NeedsFilter);
            }
            // States: plant (4), integral I, derivative filter ξ, position filter η.
            // v = (x - η)/τ_v, D = (φ - ξ)/τ, e = φ + k_z x + k_zv v,
            // u = k_p e + k_i I + k_d D + k_x x + k_xd v.
            let n = 7;
            let mut row_u = vec![0.0; n];
            let mut row_e = vec![0.0; n];
            let mut row_v = vec![0.0; n];
            row_v[POSITION] = 1.0 / tau_v;
            row_v[6] = -1.0 / tau_v;
            for k in 0..n {
                row_e[k] = if k < 4 {
                    angle_row[k] + kz * position_row[k]
                } else {
                    0.0
                } + kzv * row_v[k];
            }
            let mut row_d = vec![0.0; n];
            row_d[ANGLE] = 1.0 / tau;
            row_d[5] = -1.0 / tau;
            for k in 0..n {
                let x = if k < 4 { position_row[k] } else { 0.0 };
                row_u[k] = kp * row_e[k] + kd * row_d[k] + kx * x + kxd * row_v[k];
            }
            row_u[4] += ki;
            let mut m = DMatrix::<f64>::zeros(n, n);
            plant_rows(&mut m, a, b, &row_u);
            for j in 0..n {
                m[(4, j)] = row_e[j];
            }
            m[(5, ANGLE)] = 1.0 / tau;
            m[(5, 5)] = -1.0 / tau;
            m[(6, POSITION)] = 1.0 / tau_v;
            m[(6, 6)] = -1.0 / tau_v;
            Ok(m)
        }
        Some(ts) => {
            // States s_k: plant x_k (4), integral I_k, derivative D_{k-1}, previous angle
            // φ_{k-1}, velocity v_{k-1}, previous position x_{k-1}, then the `delay` stored
            // inputs (oldest last). From s_k the controller forms D_k, v_k, e_k and u_k, all
            // linear in s_k, exactly as `control` computes them.
            let delay = model.delay_samples as usize;
            let n = 9 + delay;
            let beta = tau / (tau + ts);
            let alpha = ts / (tau_v + ts);
            let mut row_d = vec![0.0; n];
            row_d[5] = beta;
            row_d[ANGLE] += (1.0 - beta) / ts;
            row_d[6] -= (1.0 - beta) / ts;
            let mut row_v = vec![0.0; n];
            row_v[7] = 1.0 - alpha;
            row_v[POSITION] += alpha / ts;
            row_v[8] -= alpha / ts;
            let mut row_e = vec![0.0; n];
            row_e[ANGLE] = 1.0;
            row_e[POSITION] += kz;
            for k in 0..n {
                row_e[k] += kzv * row_v[k];
            }
            let mut row_u = vec![0.0; n];
            for k in 0..n {
                row_u[k] = kp * row_e[k] + kd * row_d[k] + kxd * row_v[k];
            }
            row_u[POSITION] += kx;
            row_u[4] += ki;
            let mut m = DMatrix::<f64>::zeros(n, n);
            plant_and_delay_rows(&mut m, a, b, &row_u, 9, delay);
            for j in 0..n {
                m[(4, j)] = if j == 4 { 1.0 } else { 0.0 } + ts * row_e[j];
                m[(5, j)] = row_d[j];
                m[(7, j)] = row_v[j];
            }
            m[(6, ANGLE)] = 1.0;
            m[(8, POSITION)] = 1.0;
            Ok(m)
        }
    }
}

/// The closed loop of the sampled plant with the LQR controller as [`crate::control`] runs it:
/// u_k = -K (x_k, v_k, φ_k, ω_k), K from [`crate::control::lqr`] for this sampled model, with
/// the velocities v_k and ω_k the low-pass filtered differences of the position and angle
/// (v_k = (1 - α) v_{k-1} + α (x_k - x_{k-1})/T_s, α = T_s/(τ + T_s)). LQR is designed and run
/// in discrete time, so a continuous model is refused. States: plant (4), ω_{k-1}, φ_{k-1},
/// v_{k-1}, x_{k-1}, then the `delay` stored inputs. Leaves out, as for PID, the quantization,
/// the dead-zone compensation and the angle's zero adjustment.
fn lqr_closed_loop_matrix(
    model: &LinearModel,
    controller: &ControllerParams,
) -> Result<DMatrix<f64>, AnalysisError> {
    model
        .sample_time_secs()
        .ok_or(AnalysisError::LqrIsDiscrete)?;
    let k = crate::control::lqr::discrete_lqr_gain(&model.state_space, &controller.lqr)
        .map_err(|e| AnalysisError::Lqr(e.to_string()))?;
    gain_closed_loop_matrix(
        model,
        [k[0], k[1], k[2], k[3]],
        controller.lqr.velocity_filter_secs,
    )
}

/// The closed loop of the sampled plant under u_k = -K (x_k, v_k, φ_k, ω_k) with the
/// velocities filtered differences of time constant `velocity_filter_secs` (see
/// [`lqr_closed_loop_matrix`]): the LQR's gain, or the state feedback's stated one (K = -k).
fn gain_closed_loop_matrix(
    model: &LinearModel,
    k: [f64; 4],
    velocity_filter_secs: f64,
) -> Result<DMatrix<f64>, AnalysisError> {
    let ts = model
        .sample_time_secs()
        .ok_or(AnalysisError::LqrIsDiscrete)?;
    let a = &model.state_space.a;
    let b = &model.state_space.b;
    let delay = model.delay_samples as usize;
    let n = 8 + delay;
    let alpha = ts / (velocity_filter_secs + ts);
    let (omega, previous_angle, velocity, previous_position) = (4, 5, 6, 7);
    let rate_row = |state: usize, previous: usize, filtered: usize| {
        let mut row = vec![0.0; n];
        row[filtered] = 1.0 - alpha;
        row[state] += alpha / ts;
        row[previous] -= alpha / ts;
        row
    };
    let row_w = rate_row(ANGLE, previous_angle, omega);
    let row_v = rate_row(POSITION, previous_position, velocity);
    let mut row_u = vec![0.0; n];
    for j in 0..n {
        row_u[j] = -(k[1] * row_v[j] + k[3] * row_w[j]);
    }
    row_u[POSITION] -= k[0];
    row_u[ANGLE] -= k[2];
    let mut m = DMatrix::<f64>::zeros(n, n);
    plant_and_delay_rows(&mut m, a, b, &row_u, 8, delay);
    for j in 0..n {
        m[(omega, j)] = row_w[j];
        m[(velocity, j)] = row_v[j];
    }
    m[(previous_angle, ANGLE)] = 1.0;
    m[(previous_position, POSITION)] = 1.0;
    Ok(m)
}

/// Fills the plant's rows with the input that reaches it, u_k = `row_u` · s now or, with a
/// delay, the oldest of the `delay` stored inputs (states `stored..stored + delay`, newest
/// first), and the delay line's rows: the newest stored input is u_k, each shifts by one.
fn plant_and_delay_rows(
    m: &mut DMatrix<f64>,
    a: &nalgebra::Matrix4<f64>,
    b: &nalgebra::Vector4<f64>,
    row_u: &[f64],
    stored: usize,
    delay: usize,
) {
    let applied: Vec<f64> = if delay == 0 {
        row_u.to_vec()
    } else {
        let mut r = vec![0.0; row_u.len()];
        r[stored + delay - 1] = 1.0;
        r
    };
    plant_rows(m, a, b, &applied);
    for d in 0..delay {
        if d == 0 {
            for (j, u) in row_u.iter().enumerate() {
                m[(stored, j)] = *u;
            }
        } else {
            m[(stored + d, stored + d - 1)] = 1.0;
        }
    }
}

/// Fills the plant's rows of a closed-loop matrix: A x + B u with the input u = `input` · s
/// over the closed-loop state s.
fn plant_rows(
    m: &mut DMatrix<f64>,
    a: &nalgebra::Matrix4<f64>,
    b: &nalgebra::Vector4<f64>,
    input: &[f64],
) {
    for i in 0..4 {
        for j in 0..4 {
            m[(i, j)] = a[(i, j)];
        }
        for (j, u) in input.iter().enumerate() {
            m[(i, j)] += b[i] * u;
        }
    }
}
