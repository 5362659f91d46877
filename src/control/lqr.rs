//! Discrete LQR state feedback, the modern comparison to the thesis's PID.
//!
//! The gain minimises Σ xᵀQx + R u² for the zero-order-hold model of the linearized plant at
//! T_s ([`crate::linear`]); it solves the discrete algebraic Riccati equation by iterating the
//! Riccati difference equation to its fixed point (Franklin, Powell and Workman, section 9.3).
//! nalgebra has no DARE solver, and the 4-state iteration converges in a few hundred steps.
//! The states are estimated by filtered differences of the quantized measurements.

use nalgebra::{Matrix4, RowVector4};
use serde::{Deserialize, Serialize};

use crate::state_space::StateSpace;

/// Weights of the LQR cost, and the velocity estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LqrParams {
    /// Weight on the position, 1/m². Default 5: 0.45 m costs as much as 2.2 V (with the voltage
    /// weight). Heavier position weights raise the velocity gain until, while the tires slip,
    /// the wheel encoder's velocity drives the wheels faster still (the `lqr` preset falls).
    pub position_weight_per_m2: f64,
    /// Weight on the cart velocity, s²/m². Default 0.
    pub velocity_weight: f64,
    /// Weight on the angle, 1/rad². Default 400: 0.05 rad costs as much as 0.45 V.
    pub angle_weight_per_rad2: f64,
    /// Weight on the angular velocity, s²/rad². Default 0.
    pub angular_velocity_weight: f64,
    /// Weight on the control voltage, 1/V². Default 5.
    pub voltage_weight_per_v2: f64,
    /// Time constant of the low-pass filter on the differenced position and angle, s.
    /// Default 0.03 s: the position count steps 7.8 mm at a time.
    pub velocity_filter_secs: f64,
}

impl Default for LqrParams {
    fn default() -> Self {
        Self {
            position_weight_per_m2: 5.0,
            velocity_weight: 0.0,
            angle_weight_per_rad2: 400.0,
            angular_velocity_weight: 0.0,
            voltage_weight_per_v2: 5.0,
            velocity_filter_secs: 0.03,
        }
    }
}

/// Why no LQR gain could be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LqrError {
    #[error("the Riccati iteration did not converge (is the model stabilizable?)")]
    NoConvergence,
}

/// The state-feedback gain K of u = -K x for a discrete model.
pub fn discrete_lqr_gain(
    model: &StateSpace,
    weights: &LqrParams,
) -> Result<RowVector4<f64>, LqrError> {
    discrete_lqr_solution(model, weights, None).map(|(gain, _)| gain)
}

/// The gain K and the Riccati solution P, iterated from `start` (a previous solution, for
/// weights close to these) or from Q. The iteration converges from any positive
/// semi-definite start for a stabilizable and detectable model; a close start saves most of
/// its steps, which near expensive control (slow closed-loop poles) number thousands.
pub fn discrete_lqr_solution(
    model: &StateSpace,
    weights: &LqrParams,
    start: Option<&Matrix4<f64>>,
) -> Result<(RowVector4<f64>, Matrix4<f64>), LqrError> {
    let q = Matrix4::from_diagonal(&nalgebra::Vector4::new(
        weights.position_weight_per_m2,
        weights.velocity_weight,
        weights.angle_weight_per_rad2,
        weights.angular_velocity_weight,
    ));
    let r = weights.voltage_weight_per_v2;
    let a = model.a;
    let b = model.b;
    let mut p = start.copied().unwrap_or(q);
    for _ in 0..100_000 {
        let btpb = (b.transpose() * p * b)[(0, 0)];
        let gain = (b.transpose() * p * a) / (r + btpb);
        let next = q + a.transpose() * p * a - a.transpose() * p * b * gain;
        let change = (next - p).abs().max();
        let scale = next.abs().max().max(1.0);
        if !change.is_finite() {
            return Err(LqrError::NoConvergence);
        }
        p = next;
        if change <= 1e-11 * scale {
            let btpb = (b.transpose() * p * b)[(0, 0)];
            return Ok(((b.transpose() * p * a) / (r + btpb), p));
        }
    }
    Err(LqrError::NoConvergence)
}
