//! The discrete PID of chapter 8 on the angle, with a filtered derivative and anti-windup.
//!
//! ```text
//! u_k = k_p e_k + k_i I_k + k_d D_k,                     e_k = φ_k - φ_zero,k
//! D_k = (τ_d D_{k-1} + φ_k - φ_{k-1}) / (τ_d + T_s)        backward Euler of s/(τ_d s + 1)
//! I_{k+1} = I_k + T_s (e_k + (u_sat - u_k) / (k_i T_t))     back-calculation (Åström and
//!                                                           Hägglund, Advanced PID Control, 3.5)
//! ```
//!
//! The derivative acts on the measured angle, not on the error, so a moving zero (position
//! control by the zero, automatic zero adjustment) does not kick the output at every encoder
//! count (Åström and Hägglund, section 3.4, "derivative on the process variable").

use serde::{Deserialize, Serialize};

/// PID gains on the angle, V per rad of error (positive: the cart drives towards the lean).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidParams {
    /// Proportional gain k_p, V/rad. Default 25 V/rad (tuned on the 1 m stick, see the
    /// `thesis-1m` preset).
    pub kp_v_per_rad: f64,
    /// Integral gain k_i, V/(rad s). Default 5.
    pub ki_v_per_rad_secs: f64,
    /// Derivative gain k_d, V s/rad. Default 2.
    pub kd_v_secs_per_rad: f64,
    /// Time constant τ_d of the derivative's low-pass filter, s. Default 0.02 s (two samples),
    /// which tames the 2.7 mrad ADC steps without costing much phase at the 5 rad/s crossover.
    pub derivative_filter_secs: f64,
    /// Tracking time T_t of the anti-windup back-calculation, s. Default 0.1 s.
    pub anti_windup_secs: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        Self {
            kp_v_per_rad: 25.0,
            ki_v_per_rad_secs: 5.0,
            kd_v_secs_per_rad: 2.0,
            derivative_filter_secs: 0.02,
            anti_windup_secs: 0.1,
        }
    }
}

/// The PID's memory.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PidState {
    integral_rad_secs: f64,
    derivative_rad_per_s: f64,
    previous_angle_rad: Option<f64>,
}

impl PidState {
    /// The unsaturated output for the error `error_rad` of the measured angle `angle_rad`, V.
    pub fn output_v(
        &mut self,
        gains: &PidParams,
        error_rad: f64,
        angle_rad: f64,
        sample_time_secs: f64,
    ) -> f64 {
        let previous = self.previous_angle_rad.unwrap_or(angle_rad);
        let tau = gains.derivative_filter_secs.max(0.0);
        self.derivative_rad_per_s =
            (tau * self.derivative_rad_per_s + (angle_rad - previous)) / (tau + sample_time_secs);
        self.previous_angle_rad = Some(angle_rad);
        gains.kp_v_per_rad * error_rad
            + gains.ki_v_per_rad_secs * self.integral_rad_secs
            + gains.kd_v_secs_per_rad * self.derivative_rad_per_s
    }

    /// Integrates the error after the output has been saturated to `saturated_v`.
    pub fn integrate(
        &mut self,
        gains: &PidParams,
        error_rad: f64,
        unsaturated_v: f64,
        saturated_v: f64,
        sample_time_secs: f64,
    ) {
        if gains.ki_v_per_rad_secs == 0.0 {
            return;
        }
        let tracking = (saturated_v - unsaturated_v)
            / (gains.ki_v_per_rad_secs * gains.anti_windup_secs.max(sample_time_secs));
        self.integral_rad_secs += sample_time_secs * (error_rad + tracking);
    }
}
