//! The position reference r(t) a controller tracks: steps at given times (as a lab's reference
//! schedule, or a measured run's `r` column) plus a square wave (the classic tracking
//! experiment). The laws that use it feed back the position error x - r in place of x:
//! k_x (x - r) in the PID + position and state-feedback laws, the LQR's K₀ (x - r), and the
//! zero shift's k_z (x - r). A reference of 0 everywhere (the default) is regulation about the
//! track's centre, the thesis's experiments.

use serde::{Deserialize, Serialize};

/// The most steps a schedule may have: a reference column of a ten-minute record at 1 kHz
/// that changes every sample.
pub const MAX_REFERENCE_STEPS: usize = 600_000;

/// From `from_secs` on, the reference is `position_m` (plus the square wave).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceStep {
    /// When the step happens, s from the start of the run.
    pub from_secs: f64,
    /// The reference from then on, m.
    pub position_m: f64,
}

/// The reference schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceParams {
    /// Steps in time order; before the first the step part is 0. Default none.
    pub steps: Vec<ReferenceStep>,
    /// Amplitude of the square wave, m: +a for the first half period, -a for the second.
    /// Default 0 (none).
    pub square_amplitude_m: f64,
    /// Period of the square wave, s. Default 10 s: long enough for the slow position loop
    /// of the thesis's cart (a period of about 7 s, section 8.2) to settle between switches.
    pub square_period_secs: f64,
    /// When the square wave begins, s. Default 2 s, after the stick has settled.
    pub square_start_secs: f64,
}

impl Default for ReferenceParams {
    fn default() -> Self {
        Self {
            steps: Vec::new(),
            square_amplitude_m: 0.0,
            square_period_secs: 10.0,
            square_start_secs: 2.0,
        }
    }
}

impl ReferenceParams {
    /// The steps of a sampled reference signal: one wherever it changes (the first sample's
    /// value from its time, if not 0).
    pub fn from_samples(time_secs: &[f64], reference_m: &[f64]) -> Self {
        let mut steps = Vec::new();
        let mut current_m = 0.0;
        for (&t, &r) in time_secs.iter().zip(reference_m) {
            if r != current_m {
                steps.push(ReferenceStep {
                    from_secs: t,
                    position_m: r,
                });
                current_m = r;
            }
        }
        Self {
            steps,
            ..Self::default()
        }
    }

    /// Whether the reference is 0 at all times.
    pub fn is_zero(&self) -> bool {
        self.square_amplitude_m == 0.0 && self.steps.iter().all(|s| s.position_m == 0.0)
    }

    /// r at `time_secs`, m.
    pub fn at(&self, time_secs: f64) -> f64 {
        // The last step at or before the time (steps are in time order, checked by `problem`).
        let taken = self.steps.partition_point(|s| s.from_secs <= time_secs);
        let step_m = taken
            .checked_sub(1)
            .map_or(0.0, |i| self.steps[i].position_m);
        let square_m = if self.square_amplitude_m != 0.0 && time_secs >= self.square_start_secs {
            let phase = ((time_secs - self.square_start_secs) / self.square_period_secs).fract();
            if phase < 0.5 {
                self.square_amplitude_m
            } else {
                -self.square_amplitude_m
            }
        } else {
            0.0
        };
        step_m + square_m
    }

    /// What is wrong with the schedule, as (field, reason), or `None`. The numbers' finiteness
    /// and the period's sign are the caller's checks; this is the steps' order and count.
    pub fn problem(&self) -> Option<(String, String)> {
        if self.steps.len() > MAX_REFERENCE_STEPS {
            return Some((
                "steps".into(),
                format!(
                    "{} steps, more than the {MAX_REFERENCE_STEPS} a schedule may have",
                    self.steps.len()
                ),
            ));
        }
        for (i, step) in self.steps.iter().enumerate() {
            if !step.from_secs.is_finite() || !step.position_m.is_finite() {
                return Some((format!("steps[{i}]"), "must be finite numbers".into()));
            }
            if i > 0 && step.from_secs <= self.steps[i - 1].from_secs {
                return Some((
                    format!("steps[{i}].from_secs"),
                    "the steps must be in increasing time order".into(),
                ));
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steps(list: &[(f64, f64)]) -> ReferenceParams {
        ReferenceParams {
            steps: list
                .iter()
                .map(|&(from_secs, position_m)| ReferenceStep {
                    from_secs,
                    position_m,
                })
                .collect(),
            ..ReferenceParams::default()
        }
    }

    #[test]
    fn a_step_holds_from_its_time_until_the_next() {
        let r = steps(&[(5.289, 0.1), (11.01, 0.0), (15.619, -0.1)]);
        assert_eq!(r.at(0.0), 0.0);
        assert_eq!(r.at(5.288), 0.0);
        assert_eq!(r.at(5.289), 0.1);
        assert_eq!(r.at(11.0), 0.1);
        assert_eq!(r.at(11.01), 0.0);
        assert_eq!(r.at(30.0), -0.1);
        assert!(r.problem().is_none());
    }

    #[test]
    fn the_square_wave_alternates_each_half_period_on_top_of_the_steps() {
        let r = ReferenceParams {
            square_amplitude_m: 0.05,
            square_period_secs: 4.0,
            square_start_secs: 1.0,
            ..steps(&[(0.0, 0.2)])
        };
        assert_eq!(r.at(0.5), 0.2);
        assert!((r.at(1.5) - 0.25).abs() < 1e-15);
        assert!((r.at(3.5) - 0.15).abs() < 1e-15);
        assert!((r.at(5.5) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn a_sampled_reference_becomes_its_changes() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        let r = ReferenceParams::from_samples(&t, &[0.0, 0.0, 0.1, 0.1, 0.0]);
        assert_eq!(r, steps(&[(0.2, 0.1), (0.4, 0.0)]));
        for (time, value) in t.iter().zip([0.0, 0.0, 0.1, 0.1, 0.0]) {
            assert_eq!(r.at(*time), value);
        }
    }

    #[test]
    fn steps_out_of_order_are_a_problem() {
        let problem = steps(&[(2.0, 0.1), (1.0, 0.0)]).problem();
        assert_eq!(
            problem.map(|(field, _)| field).as_deref(),
            Some("steps[1].from_secs")
        );
        assert!(steps(&[(f64::NAN, 0.1)]).problem().is_some());
    }
}
