//! State feedback with the user's gains, the law lab carts commonly run:
//! V_c = k_x x + k_φ φ + k_xd ẋ + k_φd φ̇, the velocities estimated from the sampled
//! measurements by filtered differences (v_k = (1 - α) v_{k-1} + α (y_k - y_{k-1}) / T_s,
//! α = T_s / (τ + T_s)), as a real-time program estimates them. An LQR design is one choice of
//! the gains (k = -K); here they are stated, as a rig's controller facts give them.

use serde::{Deserialize, Serialize};

/// The gains and the velocity estimator of the state-feedback law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StateFeedbackParams {
    /// Position gain k_x, V/m. Default 0.9.
    pub kx_v_per_m: f64,
    /// Angle gain k_φ, V/rad. Default 12.
    pub kphi_v_per_rad: f64,
    /// Velocity gain k_xd, V s/m. Default 2.4.
    pub kxd_v_secs_per_m: f64,
    /// Angular velocity gain k_φd, V s/rad. Default 2.3.
    pub kphid_v_secs_per_rad: f64,
    /// Time constant of the low-pass filter on the differenced position and angle, s.
    /// Default 0.03 s, the LQR's.
    pub velocity_filter_secs: f64,
}

impl Default for StateFeedbackParams {
    /// The thesis cart's LQR gain at the default weights (`pendulab simulate --preset lqr`:
    /// K = (-0.93, -2.44, -12.1, -2.28)), negated and rounded: a law known to balance it.
    fn default() -> Self {
        Self {
            kx_v_per_m: 0.9,
            kphi_v_per_rad: 12.0,
            kxd_v_secs_per_m: 2.4,
            kphid_v_secs_per_rad: 2.3,
            velocity_filter_secs: 0.03,
        }
    }
}

impl StateFeedbackParams {
    /// The gain as the LQR's K of u = -K (x, ẋ, φ, φ̇).
    pub fn as_lqr_gain(&self) -> [f64; 4] {
        [
            -self.kx_v_per_m,
            -self.kxd_v_secs_per_m,
            -self.kphi_v_per_rad,
            -self.kphid_v_secs_per_rad,
        ]
    }
}
