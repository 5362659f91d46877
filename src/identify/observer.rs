//! The model's state at each sample of a record from the record up to that sample only: what
//! a true k-step-ahead prediction starts from (the System Identification Toolbox's `predict`,
//! Ljung, *System Identification*, 2nd ed., section 3.3: the predictor uses past outputs and
//! inputs only).
//!
//! A Kalman filter with a constant gain (an extended filter whose gain is the steady-state
//! one of the model linearized at rest, Simon, *Optimal State Estimation*, sections 7.3 and
//! 13.2): the time update runs the full nonlinear hybrid plant one sample on the measured V_c
//! (zero-order hold, the model's input delay), so its contacts, slip and stiction are those of
//! the model; the measurement update corrects (x, ẋ, φ, φ̇) by K (y - ŷ). The gain is taken
//! at upright or hanging (φ = π) as the estimate's angle is nearer, so swings and swing-ups
//! are followed too.
//!
//! Noise levels:
//! - measurement: each sensor's quantum as a uniform error (step / √12) and the angle sensor's
//!   noise, from the model's interface (the rig's facts);
//! - process: a white force on the cart and a white torque at the pivot, each held over a
//!   sample. Stated by default: the force 0.1 times the cart's and pendulum's weight (about
//!   the Coulomb friction of a cart on a rail or of a small gear train, which the white-box
//!   model leaves out, section 3.6), the torque 1 % of the pendulum's gravity torque at one
//!   radian. A model fitted to a record has them fitted too (on a grid by
//!   [`super::predict::fit_noise`], or with the physics by the prediction-error fit,
//!   [`super::starts::fit_for_prediction`]): the steady-state gain is then the one that predicts
//!   that record best, as the innovations form of a prediction-error model estimates its K
//!   (Ljung, section 4.3), and a held-out record judges it. Left out: correlation between the disturbances and the measurement noise.

use nalgebra::{Matrix2, Matrix4, Matrix4x2, RowVector4, Vector2, Vector4};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::{Params, GRAVITY_M_PER_S2};
use crate::plant::{Plant, PlantState};
use crate::sim::DelaySplit;

use super::IdentifyError;

/// Smallest measurement noise the filter assumes, m or rad: a sensor without steps or noise
/// is still read as a floating-point number.
const NOISE_FLOOR: f64 = 1e-7;
/// The unmodelled force on the cart as a share of the weight (see the module's text).
const FORCE_NOISE_PER_WEIGHT: f64 = 0.1;
/// The unmodelled pivot torque as a share of the gravity torque at one radian.
const TORQUE_NOISE_PER_GRAVITY_TORQUE: f64 = 0.01;

/// The measurement noise of the model's sensors, standard deviations (m, rad): each sensor's
/// quantum as a uniform error and the angle sensor's white noise, from the interface the model
/// (the rig) states.
pub fn sensor_noise(params: &Params) -> (f64, f64) {
    let effects = &params.effects;
    let [_, position_step, angle_step] = if effects.is_enabled(EffectId::Quantization) {
        params.interface.steps(&effects.quantization)
    } else {
        [0.0; 3]
    };
    let angle_noise = if effects.is_enabled(EffectId::SensorNoise) {
        effects.sensor_noise.angle_std_rad
    } else {
        0.0
    };
    let uniform = |step: f64| step / 12_f64.sqrt();
    (
        uniform(position_step).max(NOISE_FLOOR),
        uniform(angle_step).hypot(angle_noise).max(NOISE_FLOOR),
    )
}

/// The model's sensor offset at `time_secs`, rad (zero without `angle_offset`).
pub(crate) fn angle_offset_rad(params: &Params, time_secs: f64) -> f64 {
    let offset = &params.effects.angle_offset;
    if params.effects.is_enabled(EffectId::AngleOffset) {
        offset.offset_rad + offset.drift_rad_per_s * time_secs
    } else {
        0.0
    }
}

/// One sample of the plant on the record's V_c: what the filter and the prediction both run.
pub(crate) struct Stepper<'a> {
    pub plant: &'a Plant,
    pub record: &'a Record,
    pub split: DelaySplit,
    pub steps: u32,
}

impl<'a> Stepper<'a> {
    pub fn new(plant: &'a Plant, params: &Params, record: &'a Record) -> Self {
        let ts = record.sample_time_secs;
        let steps = params.integration.steps_per_sample;
        let delay_secs = if params.effects.is_enabled(EffectId::InputDelay) {
            params.effects.input_delay.delay_secs
        } else {
            0.0
        };
        Self {
            plant,
            record,
            split: DelaySplit::new(delay_secs, ts, steps),
            steps,
        }
    }

    /// Advances `state` from sample `k` to `k + 1` with the V_c the record sent (the one of
    /// `whole + 1` samples ago for the early part of the sample when the delay is fractional).
    pub fn advance(&self, state: &mut PlantState, k: usize) -> Result<(), String> {
        let (plant, record, split) = (self.plant, self.record, self.split);
        let ts = record.sample_time_secs;
        let sent = |age: usize| k.checked_sub(age).map_or(0.0, |i| record.control_v[i]);
        if split.early_steps > 0 {
            plant
                .advance(
                    state,
                    sent(split.whole + 1),
                    split.early_secs,
                    split.early_steps,
                )
                .map_err(|e| e.to_string())?;
        }
        let late_steps = self.steps.saturating_sub(split.early_steps).max(1);
        plant
            .advance(state, sent(split.whole), ts - split.early_secs, late_steps)
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// The filter's constant gains, at upright and hanging.
#[derive(Clone, Debug)]
pub struct Observer {
    upright: Matrix4x2<f64>,
    hanging: Matrix4x2<f64>,
}

impl Observer {
    /// The gains for `params` at the record's sample time.
    pub fn new(params: &Params, sample_time_secs: f64) -> Result<Self, IdentifyError> {
        let (sigma_x, sigma_phi) = sensor_noise(params);
        let r = Matrix2::new(sigma_x * sigma_x, 0.0, 0.0, sigma_phi * sigma_phi);
        let gain_at = |angle_rad: f64| -> Result<Matrix4x2<f64>, IdentifyError> {
            let continuous = crate::linear::linearize_at(params, angle_rad)
                .map_err(|e| IdentifyError::Simulation(e.to_string()))?;
            let discrete = continuous.discretize(sample_time_secs);
            let q = process_noise(params, angle_rad, sample_time_secs)?;
            Ok(steady_state_gain(&discrete.a, &q, &r))
        };
        Ok(Self {
            upright: gain_at(0.0)?,
            hanging: gain_at(std::f64::consts::PI)?,
        })
    }

    /// The filtered state at every sample of `record`: entry k uses the record's samples
    /// 0 ..= k only. The first is the first measurement at rest.
    pub fn filter(
        &self,
        params: &Params,
        plant: &Plant,
        record: &Record,
    ) -> Result<Vec<PlantState>, IdentifyError> {
        let mut states = Vec::with_capacity(record.len());
        self.filter_until(params, plant, record, &mut states, record.len());
        Ok(states)
    }

    /// Extends `states`, the filtered states of the record's first `states.len()` samples
    /// (none at first), to its first `until` (at most the record's length): [`Observer::filter`]
    /// a piece at a time.
    pub fn filter_until(
        &self,
        params: &Params,
        plant: &Plant,
        record: &Record,
        states: &mut Vec<PlantState>,
        until: usize,
    ) {
        let until = until.min(record.len());
        if until == 0 {
            return;
        }
        let stepper = Stepper::new(plant, params, record);
        let mut state = match states.last() {
            Some(last) => last.clone(),
            None => {
                let first_angle =
                    record.angle_rad[0] - angle_offset_rad(params, record.time_secs[0]);
                let first = plant.initial_state(record.position_m[0], first_angle);
                states.push(first.clone());
                first
            }
        };
        for k in states.len() - 1..until - 1 {
            if stepper.advance(&mut state, k).is_err() || !state_is_finite(&state) {
                // The model could not follow the record (a singular contact solve, a blow-up):
                // restart from the measurement, which is what the data alone say.
                let angle =
                    record.angle_rad[k + 1] - angle_offset_rad(params, record.time_secs[k + 1]);
                state = plant.initial_state(record.position_m[k + 1], angle);
            }
            let innovation = Vector2::new(
                record.position_m[k + 1] - state.wheel_travel_m,
                record.angle_rad[k + 1]
                    - (state.angle_rad + angle_offset_rad(params, record.time_secs[k + 1])),
            );
            let gain = if state.angle_rad.cos() >= 0.0 {
                &self.upright
            } else {
                &self.hanging
            };
            correct(plant, &mut state, &(gain * innovation));
            states.push(state.clone());
        }
    }
}

fn state_is_finite(state: &PlantState) -> bool {
    [
        state.cart_position_m,
        state.cart_velocity_m_per_s,
        state.angle_rad,
        state.angular_velocity_rad_per_s,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// Adds the correction δ (x, ẋ, φ, φ̇) to a plant state: the drive's positions and velocities
/// move with the cart's (slip and play as they were), and the contacts are made consistent
/// again (a stuck pivot or drive takes the corrected velocity as an impulse it absorbs).
fn correct(plant: &Plant, state: &mut PlantState, delta: &Vector4<f64>) {
    state.cart_position_m += delta[0];
    state.wheel_travel_m += delta[0];
    state.cart_velocity_m_per_s += delta[1];
    state.wheel_velocity_m_per_s += delta[1];
    state.motor_velocity_m_per_s += delta[1];
    state.angle_rad += delta[2];
    state.angular_velocity_rad_per_s += delta[3];
    plant.reconcile(state);
}

/// The process noise's levels of `params`: the force on the cart, N, and the torque at the
/// pivot, N m, as the model states them or by default (see the module's text).
pub fn process_noise_levels(params: &Params) -> (f64, f64) {
    let pendulum = crate::plant::pendulum_of(&params.stick);
    let weight_n = (params.cart.mass_kg + pendulum.mass_kg) * GRAVITY_M_PER_S2;
    let gravity_torque_nm = pendulum.first_moment_kg_m() * GRAVITY_M_PER_S2;
    let estimation = &params.estimation;
    (
        estimation
            .cart_force_noise_n
            .unwrap_or(FORCE_NOISE_PER_WEIGHT * weight_n),
        estimation
            .pivot_torque_noise_nm
            .unwrap_or(TORQUE_NOISE_PER_GRAVITY_TORQUE * gravity_torque_nm),
    )
}

/// The process noise over one sample at rest at `angle_rad`: a white force on the cart and a
/// white torque at the pivot, each held over the sample, through the inverse mass matrix of
/// eq. 4.1 and 4.2 into velocity increments (positions neglected: they are a sample's
/// integral of these, T_s/2 smaller).
fn process_noise(params: &Params, angle_rad: f64, ts: f64) -> Result<Matrix4<f64>, IdentifyError> {
    let pendulum = crate::plant::pendulum_of(&params.stick);
    let (force_std_n, torque_std_nm) = process_noise_levels(params);
    let mass = crate::plant::cart_stick::CartStickMass::new(
        params.cart.mass_kg
            + params.motor.rotor_inertia_kg_m2 / params.motor.travel_per_motor_rad_m().powi(2),
        &pendulum,
        angle_rad,
    );
    let by_force = mass.solve([1.0, 0.0]);
    let by_torque = mass.solve([0.0, 1.0]);
    let column = |a: [f64; 2], std: f64| Vector4::new(0.0, a[0] * std * ts, 0.0, a[1] * std * ts);
    let f = column(by_force, force_std_n);
    let t = column(by_torque, torque_std_nm);
    let q = f * f.transpose() + t * t.transpose();
    if q.iter().all(|v| v.is_finite()) {
        Ok(q)
    } else {
        Err(IdentifyError::Simulation(
            "the model's process noise is not finite".into(),
        ))
    }
}

/// The steady-state Kalman gain of x⁺ = A x + w, y = C x + v (C picks x and φ), cov w = Q,
/// cov v = R: K = P Cᵀ (C P Cᵀ + R)⁻¹ from the fixed point P of the filter Riccati equation
/// P = A P Aᵀ - A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q (Anderson and Moore, *Optimal Filtering*,
/// section 4.4), solved by the structure-preserving doubling algorithm (Chu, Fan and Lin,
/// "A structure-preserving doubling algorithm for discrete-time algebraic Riccati equations",
/// *Linear Algebra Appl.* 396, 2005) on its control form (A -> Aᵀ, B -> Cᵀ):
///
/// A₀ = Aᵀ, G₀ = Cᵀ R⁻¹ C, H₀ = Q; W = (I + G_k H_k)⁻¹,
/// A_{k+1} = A_k W A_k, G_{k+1} = G_k + A_k W G_k A_kᵀ, H_{k+1} = H_k + A_kᵀ H_k W A_k,
///
/// with H_k -> P. Step k of the doubling is step 2^k of the plain recursion from P = Q, so it
/// converges in a few dozen steps where the recursion, for a process noise a thousandth of
/// the stated one, took up to 10^5 (18 ms natively per filter, most of a diagnosis step).
/// Written here, not taken from a crate: nalgebra has no Riccati solver and the Rust control
/// crates we know solve the continuous case only; it is a few lines on 4 x 4 matrices, and
/// converges for the detectable (A, C) of a cart whose position and angle are both measured.
fn steady_state_gain(a: &Matrix4<f64>, q: &Matrix4<f64>, r: &Matrix2<f64>) -> Matrix4x2<f64> {
    let c = measured_outputs();
    let gain_of = |p: &Matrix4<f64>| {
        (c * p * c.transpose() + r)
            .try_inverse()
            .map_or_else(Matrix4x2::zeros, |s_inverse| p * c.transpose() * s_inverse)
    };
    let Some(r_inverse) = r.try_inverse() else {
        return Matrix4x2::zeros();
    };
    let (mut a_k, mut g_k, mut h_k) = (a.transpose(), c.transpose() * r_inverse * c, *q);
    for _ in 0..64 {
        let Some(w) = (Matrix4::identity() + g_k * h_k).try_inverse() else {
            break;
        };
        let next_h = h_k + a_k.transpose() * h_k * w * a_k;
        let next_g = g_k + a_k * w * g_k * a_k.transpose();
        let next_a = a_k * w * a_k;
        let change = (next_h - h_k).abs().max() / next_h.abs().max().max(f64::MIN_POSITIVE);
        h_k = 0.5 * (next_h + next_h.transpose());
        g_k = 0.5 * (next_g + next_g.transpose());
        a_k = next_a;
        if change < 1e-14 || !h_k.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    gain_of(&h_k)
}

/// C: the position and the angle of (x, ẋ, φ, φ̇).
fn measured_outputs() -> nalgebra::Matrix2x4<f64> {
    nalgebra::Matrix2x4::from_rows(&[
        RowVector4::new(1.0, 0.0, 0.0, 0.0),
        RowVector4::new(0.0, 0.0, 1.0, 0.0),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gain_of_a_measured_random_walk_is_the_textbook_one() {
        // A scalar random walk x⁺ = x + w measured as y = x + v with q = r: the steady-state
        // posterior gain is (√5 - 1)/2 (the golden ratio's inverse). Embedded in the 4-state
        // form on the position channel, the others decoupled.
        let a = Matrix4::identity();
        let mut q = Matrix4::zeros();
        q[(0, 0)] = 1.0;
        q[(2, 2)] = 1.0;
        let r = Matrix2::identity();
        let gain = steady_state_gain(&a, &q, &r);
        let golden = (5_f64.sqrt() - 1.0) / 2.0;
        assert!((gain[(0, 0)] - golden).abs() < 1e-9, "{gain}");
        assert!((gain[(2, 1)] - golden).abs() < 1e-9, "{gain}");
        assert!(gain[(0, 1)].abs() < 1e-12);
    }

    /// The filter Riccati recursion from P = Q, step by step to its fixed point (Anderson and
    /// Moore, section 4.4): what the doubling must agree with.
    fn gain_by_recursion(a: &Matrix4<f64>, q: &Matrix4<f64>, r: &Matrix2<f64>) -> Matrix4x2<f64> {
        let c = measured_outputs();
        let mut p = *q;
        for _ in 0..1_000_000 {
            let s_inverse = (c * p * c.transpose() + r)
                .try_inverse()
                .expect("invertible");
            let posterior = (Matrix4::identity() - p * c.transpose() * s_inverse * c) * p;
            let next = a * posterior * a.transpose() + q;
            let change = (next - p).abs().max() / next.abs().max();
            p = 0.5 * (next + next.transpose());
            if change < 1e-15 {
                break;
            }
        }
        p * c.transpose()
            * (c * p * c.transpose() + r)
                .try_inverse()
                .expect("invertible")
    }

    #[test]
    fn the_doubling_agrees_with_the_riccati_recursion_upright_and_hanging() {
        // The thesis cart linearized at upright (one unstable pole) and hanging, sampled at
        // 10 ms, with its process noise at a hundredth, once and a hundred times the stated
        // level (a thousandth takes the recursion 10^5 steps).
        let params = Params::default();
        let (sigma_x, sigma_phi) = sensor_noise(&params);
        let r = Matrix2::new(sigma_x * sigma_x, 0.0, 0.0, sigma_phi * sigma_phi);
        for angle_rad in [0.0, std::f64::consts::PI] {
            let discrete = crate::linear::linearize_at(&params, angle_rad)
                .expect("a linearization")
                .discretize(0.01);
            for factor in [0.01, 1.0, 100.0] {
                let mut noisy = params.clone();
                let (force_n, torque_nm) = process_noise_levels(&params);
                noisy.estimation.cart_force_noise_n = Some(factor * force_n);
                noisy.estimation.pivot_torque_noise_nm = Some(factor * torque_nm);
                let q = process_noise(&noisy, angle_rad, 0.01).expect("a process noise");
                let doubled = steady_state_gain(&discrete.a, &q, &r);
                let recursed = gain_by_recursion(&discrete.a, &q, &r);
                let error = (doubled - recursed).abs().max() / recursed.abs().max();
                assert!(error < 1e-9, "at {angle_rad} rad, x{factor}: {error:e}");
            }
        }
    }
}
