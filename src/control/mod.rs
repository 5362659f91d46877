//! The digital controller, sampled at T_s on the (quantized) measurements, as MACS ran it
//! (section 2.5): PID on the angle (chapter 8), plus P or PD on the position, or position
//! control by shifting the angle's zero (section 9.3, Figure 9.4), or LQR; the automatic zero
//! adjustment from the mean angle (section 3.3) and the MACS dead-zone compensation (section 3.4);
//! and state feedback with stated gains, as lab carts run it (`state_feedback`); the position
//! reference those laws track (`reference`).

pub mod lqr;
pub mod pid;
pub mod reference;
pub mod state_feedback;

use std::collections::VecDeque;

use nalgebra::RowVector4;
use serde::{Deserialize, Serialize};

use crate::check::{check_finite, check_non_negative, check_positive};
use crate::effects::DeadZone;
use crate::error::ParamError;
use crate::state_space::StateSpace;
pub use lqr::LqrParams;
pub use pid::PidParams;
pub use reference::{ReferenceParams, ReferenceStep};
pub use state_feedback::{StateFeedbackParams, StatedGains, STATE_FEEDBACK_FACT};

/// Which control law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerMode {
    /// PID on the angle only (chapter 8): balances, but the cart drifts.
    Pid,
    /// PID on the angle plus P (or PD) on the position (section 8.2).
    PidPosition,
    /// PID on the angle whose zero is shifted by the position (section 9.3).
    ZeroShift,
    /// Discrete LQR state feedback on filtered-difference estimates.
    Lqr,
    /// No control: V_c = 0 plus the excitation.
    Off,
    /// State feedback with stated gains on filtered-difference velocity estimates.
    StateFeedback,
}

impl ControllerMode {
    /// Whether the law exists only sampled (LQR and state feedback on filtered differences):
    /// its closed loop is analysed in the z-plane alone.
    pub fn is_sampled_only(self) -> bool {
        matches!(self, ControllerMode::Lqr | ControllerMode::StateFeedback)
    }
}

/// Position feedback added to the PID output: V = k_x x + k_xd ẋ. Positive gains push the cart
/// further out first, which is what makes the stick lean back towards the centre (the
/// non-minimum-phase position loop, eq. 4.7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PositionParams {
    /// Proportional position gain k_x, V/m. Default 1.5 V/m.
    pub kx_v_per_m: f64,
    /// Derivative position gain k_xd, V s/m. Default 1.2 V s/m (0 gives pure P, as chapter 8).
    pub kxd_v_secs_per_m: f64,
    /// Time constant of the filter on the differenced position, s. Default 0.05 s.
    pub velocity_filter_secs: f64,
}

impl Default for PositionParams {
    fn default() -> Self {
        Self {
            kx_v_per_m: 1.5,
            kxd_v_secs_per_m: 1.2,
            velocity_filter_secs: 0.05,
        }
    }
}

/// Position control by the angle's zero (section 9.3): φ_zero = -(k_z x + k_zv ẋ), clamped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZeroShiftParams {
    /// Shift per metre of position, rad/m. Default 0.06 rad/m: through k_p = 25 V/rad this is
    /// the same 1.5 V/m as the position gain of the PID + position preset.
    pub gain_rad_per_m: f64,
    /// Shift per m/s of cart velocity, rad s/m. Default 0.05 rad s/m (1.25 V s/m through k_p).
    /// Without it the shifted loop oscillates slowly and grows (0.03 leaves the track at 16 s).
    pub velocity_gain_rad_secs_per_m: f64,
    /// Largest shift, rad. Default 0.05 rad.
    pub max_shift_rad: f64,
}

impl Default for ZeroShiftParams {
    fn default() -> Self {
        Self {
            gain_rad_per_m: 0.06,
            velocity_gain_rad_secs_per_m: 0.05,
            max_shift_rad: 0.05,
        }
    }
}

/// Automatic zero adjustment (section 3.3): the angle's zero is the mean measured angle over a
/// window of past samples.
///
/// What the simulation shows: with the controller holding the measured angle at its zero, the
/// mean measured angle is that zero itself, so this estimate cannot see the sensor's offset,
/// and it does not stop the wander (`thesis-1m-angle-only` leaves the track at 3.8 s with or
/// without it, measured). Position control by the zero (section 9.3, the `zero-adjust` preset)
/// does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AutoZeroParams {
    /// Whether the zero is adjusted. Default off.
    pub enabled: bool,
    /// Averaging window, s. Default 4 s, several periods of the balancing motion.
    pub window_secs: f64,
}

impl Default for AutoZeroParams {
    fn default() -> Self {
        Self {
            enabled: false,
            window_secs: 4.0,
        }
    }
}

/// MACS dead-zone compensation (section 3.4): add the dead zone to a positive output, subtract
/// it from a negative one, nothing at zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZoneCompensation {
    /// Whether the compensation is on. Default off.
    pub enabled: bool,
    /// The dead zone the controller believes in, V. Default 0.1 V (the `dead_zone` default).
    pub threshold_v: f64,
}

impl Default for DeadZoneCompensation {
    /// Off, set to the `dead_zone` effect's default: what MACS would be told of the cart.
    fn default() -> Self {
        let dead_zone = DeadZone::default();
        Self {
            enabled: false,
            threshold_v: dead_zone.threshold_v,
        }
    }
}

/// Everything the controller is configured by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerParams {
    /// The control law. Default `pid_position`.
    pub mode: ControllerMode,
    /// PID on the angle (all modes but `lqr` and `off`).
    pub pid: PidParams,
    /// Position feedback (`pid_position`).
    pub position: PositionParams,
    /// Position control by the angle's zero (`zero_shift`).
    pub zero_shift: ZeroShiftParams,
    /// Automatic zero adjustment (any mode).
    pub auto_zero: AutoZeroParams,
    /// MACS dead-zone compensation (any mode).
    pub dead_zone_compensation: DeadZoneCompensation,
    /// LQR weights (`lqr`).
    pub lqr: LqrParams,
    /// The stated gains (`state_feedback`).
    pub state_feedback: StateFeedbackParams,
    /// The position reference r(t) (`pid_position`, `zero_shift`, `lqr`, `state_feedback`).
    pub reference: ReferenceParams,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            mode: ControllerMode::PidPosition,
            pid: PidParams::default(),
            position: PositionParams::default(),
            zero_shift: ZeroShiftParams::default(),
            auto_zero: AutoZeroParams::default(),
            dead_zone_compensation: DeadZoneCompensation::default(),
            lqr: LqrParams::default(),
            state_feedback: StateFeedbackParams::default(),
            reference: ReferenceParams::default(),
        }
    }
}

impl ControllerParams {
    pub(crate) fn validate(&self) -> Result<(), ParamError> {
        let finite = [
            ("controller.pid.kp_v_per_rad", self.pid.kp_v_per_rad),
            (
                "controller.pid.ki_v_per_rad_secs",
                self.pid.ki_v_per_rad_secs,
            ),
            (
                "controller.pid.kd_v_secs_per_rad",
                self.pid.kd_v_secs_per_rad,
            ),
            ("controller.position.kx_v_per_m", self.position.kx_v_per_m),
            (
                "controller.position.kxd_v_secs_per_m",
                self.position.kxd_v_secs_per_m,
            ),
            (
                "controller.zero_shift.gain_rad_per_m",
                self.zero_shift.gain_rad_per_m,
            ),
            (
                "controller.zero_shift.velocity_gain_rad_secs_per_m",
                self.zero_shift.velocity_gain_rad_secs_per_m,
            ),
            (
                "controller.state_feedback.kx_v_per_m",
                self.state_feedback.kx_v_per_m,
            ),
            (
                "controller.state_feedback.kphi_v_per_rad",
                self.state_feedback.kphi_v_per_rad,
            ),
            (
                "controller.state_feedback.kxd_v_secs_per_m",
                self.state_feedback.kxd_v_secs_per_m,
            ),
            (
                "controller.state_feedback.kphid_v_secs_per_rad",
                self.state_feedback.kphid_v_secs_per_rad,
            ),
            (
                "controller.reference.square_amplitude_m",
                self.reference.square_amplitude_m,
            ),
            (
                "controller.reference.square_start_secs",
                self.reference.square_start_secs,
            ),
        ];
        for (path, value) in finite {
            check_finite(path, value)?;
        }
        let non_negative = [
            (
                "controller.pid.derivative_filter_secs",
                self.pid.derivative_filter_secs,
            ),
            (
                "controller.position.velocity_filter_secs",
                self.position.velocity_filter_secs,
            ),
            (
                "controller.zero_shift.max_shift_rad",
                self.zero_shift.max_shift_rad,
            ),
            (
                "controller.dead_zone_compensation.threshold_v",
                self.dead_zone_compensation.threshold_v,
            ),
            (
                "controller.lqr.position_weight_per_m2",
                self.lqr.position_weight_per_m2,
            ),
            ("controller.lqr.velocity_weight", self.lqr.velocity_weight),
            (
                "controller.lqr.angle_weight_per_rad2",
                self.lqr.angle_weight_per_rad2,
            ),
            (
                "controller.lqr.angular_velocity_weight",
                self.lqr.angular_velocity_weight,
            ),
            (
                "controller.lqr.velocity_filter_secs",
                self.lqr.velocity_filter_secs,
            ),
            (
                "controller.state_feedback.velocity_filter_secs",
                self.state_feedback.velocity_filter_secs,
            ),
        ];
        for (path, value) in non_negative {
            check_non_negative(path, value)?;
        }
        check_positive("controller.pid.anti_windup_secs", self.pid.anti_windup_secs)?;
        check_positive(
            "controller.auto_zero.window_secs",
            self.auto_zero.window_secs,
        )?;
        check_positive(
            "controller.lqr.voltage_weight_per_v2",
            self.lqr.voltage_weight_per_v2,
        )?;
        check_positive(
            "controller.reference.square_period_secs",
            self.reference.square_period_secs,
        )?;
        if let Some((field, reason)) = self.reference.problem() {
            return Err(ParamError::Invalid(format!(
                "`controller.reference.{field}`: {reason}"
            )));
        }
        if self.auto_zero.window_secs > 600.0 {
            return Err(ParamError::OutOfRange {
                path: "controller.auto_zero.window_secs".into(),
                value: self.auto_zero.window_secs,
                reason: "must be at most 600 s".into(),
            });
        }
        Ok(())
    }
}

/// Why a controller could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("LQR design failed: {0}")]
    Lqr(#[from] lqr::LqrError),
    #[error("LQR design failed: the loop gave no linearized model of the plant")]
    NoModel,
}

/// What a controller is told of the loop it runs in, beside its own settings.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopContext {
    /// T_s, s.
    pub sample_time_secs: f64,
    /// The DAC's range, ± V: the output saturates there.
    pub control_range_v: f64,
    /// The plant linearized around upright and sampled at T_s (zero-order hold), for the
    /// LQR design; needed only in LQR mode.
    pub sampled_model: Option<StateSpace>,
}

/// One sample's measurements as the computer reads them, and its clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// The sample's time from the start of the run, s: where the reference schedule is read.
    pub time_secs: f64,
    pub position_m: f64,
    pub angle_rad: f64,
}

/// One sample's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Control voltage to the DAC, within ±range, V.
    pub control_v: f64,
    /// The angle the controller balances around (auto-zero and shift), rad.
    pub angle_zero_rad: f64,
}

/// First-order low-passed difference: a velocity estimate from a quantized signal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct FilteredDifference {
    previous: Option<f64>,
    rate: f64,
}

impl FilteredDifference {
    /// Starts the estimate at `rate` (the first update, with no previous value, differences
    /// nothing and keeps 1 - α of it).
    fn prime(&mut self, rate: f64) {
        self.previous = None;
        self.rate = rate;
    }

    fn update(&mut self, value: f64, sample_time_secs: f64, filter_secs: f64) -> f64 {
        let previous = self.previous.unwrap_or(value);
        let raw = (value - previous) / sample_time_secs;
        let alpha = sample_time_secs / (filter_secs + sample_time_secs);
        self.rate += alpha * (raw - self.rate);
        self.previous = Some(value);
        self.rate
    }
}

/// The running controller: its configuration and memory.
#[derive(Clone, Debug)]
pub struct Controller {
    params: ControllerParams,
    sample_time_secs: f64,
    range_v: f64,
    pid: pid::PidState,
    lqr_gain: Option<RowVector4<f64>>,
    position_rate: FilteredDifference,
    angle_rate: FilteredDifference,
    zero_window: VecDeque<f64>,
    zero_window_sum: f64,
    zero_estimate_rad: f64,
}

impl Controller {
    /// A controller for validated settings in its loop; the LQR gain is designed here when
    /// needed.
    pub fn new(settings: &ControllerParams, context: &LoopContext) -> Result<Self, ControlError> {
        let mut controller = Self {
            params: settings.clone(),
            sample_time_secs: context.sample_time_secs,
            range_v: context.control_range_v,
            pid: pid::PidState::default(),
            lqr_gain: None,
            position_rate: FilteredDifference::default(),
            angle_rate: FilteredDifference::default(),
            zero_window: VecDeque::new(),
            zero_window_sum: 0.0,
            zero_estimate_rad: 0.0,
        };
        controller.retune(settings, context)?;
        Ok(controller)
    }

    /// Applies new settings live, keeping the controller's memory (no reset).
    pub fn retune(
        &mut self,
        settings: &ControllerParams,
        context: &LoopContext,
    ) -> Result<(), ControlError> {
        let lqr_gain = if settings.mode == ControllerMode::Lqr {
            let model = context
                .sampled_model
                .as_ref()
                .ok_or(ControlError::NoModel)?;
            Some(lqr::discrete_lqr_gain(model, &settings.lqr)?)
        } else {
            None
        };
        self.lqr_gain = lqr_gain;
        self.params = settings.clone();
        self.sample_time_secs = context.sample_time_secs;
        self.range_v = context.control_range_v;
        Ok(())
    }

    /// Sets the velocity estimates as a controller that had been running would hold them
    /// (ẋ, φ̇): a simulation started from a measured run's state does not begin with a kick
    /// from velocities estimated as zero.
    pub fn prime(&mut self, velocity_m_per_s: f64, angular_velocity_rad_per_s: f64) {
        self.position_rate.prime(velocity_m_per_s);
        self.angle_rate.prime(angular_velocity_rad_per_s);
    }

    /// The LQR gain K of u = -K (x, ẋ, φ, φ̇), when the LQR mode is on.
    pub fn lqr_gain(&self) -> Option<[f64; 4]> {
        self.lqr_gain.map(|k| [k[0], k[1], k[2], k[3]])
    }

    /// The gain K of u = -K (x, ẋ, φ, φ̇) of a state-feedback law: the LQR's design, or the
    /// stated gains (K = -k); `None` for the PID modes and off.
    fn state_gain(&self) -> Option<[f64; 4]> {
        match self.params.mode {
            ControllerMode::Lqr => self.lqr_gain(),
            ControllerMode::StateFeedback => Some(self.params.state_feedback.as_lqr_gain()),
            _ => None,
        }
    }

    /// Computes the control voltage for one sample.
    pub fn update(&mut self, measurement: Measurement) -> ControlOutput {
        let ts = self.sample_time_secs;
        let p = &self.params;
        // The filters' time constants on the differenced position and angle.
        let (position_filter_secs, angle_filter_secs) = match p.mode {
            ControllerMode::Lqr => (p.lqr.velocity_filter_secs, p.lqr.velocity_filter_secs),
            ControllerMode::StateFeedback => {
                let secs = p.state_feedback.velocity_filter_secs;
                (secs, secs)
            }
            _ => (p.position.velocity_filter_secs, p.lqr.velocity_filter_secs),
        };
        let velocity = self
            .position_rate
            .update(measurement.position_m, ts, position_filter_secs);
        let angular_velocity = self
            .angle_rate
            .update(measurement.angle_rad, ts, angle_filter_secs);

        if p.auto_zero.enabled {
            let window_len = ((p.auto_zero.window_secs / ts).round() as usize).max(1);
            self.zero_window.push_back(measurement.angle_rad);
            self.zero_window_sum += measurement.angle_rad;
            while self.zero_window.len() > window_len {
                if let Some(old) = self.zero_window.pop_front() {
                    self.zero_window_sum -= old;
                }
            }
            if self.zero_window.len() == window_len {
                self.zero_estimate_rad = self.zero_window_sum / window_len as f64;
            }
        }
        // The position error the position loops feed back: x - r (the PID on the angle alone
        // and the off mode have no position loop).
        let position_error_m = measurement.position_m - p.reference.at(measurement.time_secs);
        let shift_rad = if p.mode == ControllerMode::ZeroShift {
            let z = &p.zero_shift;
            (-(z.gain_rad_per_m * position_error_m + z.velocity_gain_rad_secs_per_m * velocity))
                .clamp(-z.max_shift_rad, z.max_shift_rad)
        } else {
            0.0
        };
        let angle_zero_rad = self.zero_estimate_rad + shift_rad;
        let error_rad = measurement.angle_rad - angle_zero_rad;

        let mut output_v = match p.mode {
            ControllerMode::Off => 0.0,
            ControllerMode::Pid | ControllerMode::ZeroShift => {
                self.pid
                    .output_v(&p.pid, error_rad, measurement.angle_rad, ts)
            }
            ControllerMode::PidPosition => {
                self.pid
                    .output_v(&p.pid, error_rad, measurement.angle_rad, ts)
                    + p.position.kx_v_per_m * position_error_m
                    + p.position.kxd_v_secs_per_m * velocity
            }
            // One form for both, so that equal gains give equal outputs to the bit.
            ControllerMode::Lqr | ControllerMode::StateFeedback => match self.state_gain() {
                Some(k) => {
                    -(k[0] * position_error_m
                        + k[1] * velocity
                        + k[2] * error_rad
                        + k[3] * angular_velocity)
                }
                None => 0.0,
            },
        };
        if p.dead_zone_compensation.enabled && output_v != 0.0 {
            output_v += p.dead_zone_compensation.threshold_v.copysign(output_v);
        }
        let saturated_v = if output_v.is_finite() {
            output_v.clamp(-self.range_v, self.range_v)
        } else {
            0.0
        };
        if matches!(
            p.mode,
            ControllerMode::Pid | ControllerMode::PidPosition | ControllerMode::ZeroShift
        ) {
            self.pid
                .integrate(&p.pid, error_rad, output_v, saturated_v, ts);
        }
        ControlOutput {
            control_v: saturated_v,
            angle_zero_rad,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A controller in the thesis's loop: 10 ms, ±1.5 V (no LQR in these tests).
    fn controller(configure: impl FnOnce(&mut ControllerParams)) -> Controller {
        let mut settings = ControllerParams::default();
        configure(&mut settings);
        let context = LoopContext {
            sample_time_secs: 0.01,
            control_range_v: 1.5,
            sampled_model: None,
        };
        Controller::new(&settings, &context).expect("valid")
    }

    fn at(angle_rad: f64) -> Measurement {
        Measurement {
            time_secs: 0.0,
            position_m: 0.0,
            angle_rad,
        }
    }

    #[test]
    fn dead_zone_compensation_adds_the_dead_zone_away_from_zero() {
        let mut c = controller(|p| {
            p.mode = ControllerMode::Pid;
            p.pid = PidParams {
                kp_v_per_rad: 10.0,
                ki_v_per_rad_secs: 0.0,
                kd_v_secs_per_rad: 0.0,
                ..PidParams::default()
            };
            p.dead_zone_compensation.enabled = true;
            p.dead_zone_compensation.threshold_v = 0.1;
        });
        assert!((c.update(at(0.01)).control_v - 0.2).abs() < 1e-12);
        assert!((c.update(at(-0.01)).control_v + 0.2).abs() < 1e-12);
        assert_eq!(c.update(at(0.0)).control_v, 0.0);
    }

    #[test]
    fn anti_windup_keeps_the_integral_from_running_away_in_saturation() {
        let gains = PidParams::default();
        let run = |tracking: bool| {
            let mut c = controller(|p| {
                p.mode = ControllerMode::Pid;
                p.pid = gains.clone();
                if !tracking {
                    p.pid.anti_windup_secs = 1e9;
                }
            });
            // Five seconds saturated by a large error, then the error reverses; 0.3 s later the
            // derivative's kick has died away and the proportional part asks for -0.5 V.
            for _ in 0..500 {
                c.update(at(0.2));
            }
            (0..30)
                .map(|_| c.update(at(-0.02)).control_v)
                .last()
                .unwrap_or(0.0)
        };
        let with = run(true);
        let without = run(false);
        assert!(
            with < 0.0,
            "with anti-windup the output follows the error: {with} V"
        );
        assert!(
            without > 1.0,
            "a wound-up integral holds it positive: {without} V"
        );
    }

    #[test]
    fn auto_zero_is_the_mean_measured_angle_over_the_window() {
        let mut c = controller(|p| {
            p.mode = ControllerMode::Pid;
            p.auto_zero.enabled = true;
            p.auto_zero.window_secs = 1.0;
        });
        let mut last = None;
        for k in 0..300 {
            // A reading that alternates around 0.012 rad.
            let angle = if k % 2 == 0 { 0.010 } else { 0.014 };
            last = Some(c.update(at(angle)));
        }
        let zero = last.map_or(0.0, |o| o.angle_zero_rad);
        assert!((zero - 0.012).abs() < 1e-12, "zero estimate {zero}");
    }
}
