//! Whether a record can tell a model anything: the checks before any fit. A record whose
//! command never changes carries nothing about the drive; one whose stick or cart never moves
//! beyond its sensor's step, nothing about their dynamics; a cart that never reverses cannot
//! separate friction or play from the drive's gain (they show at the changes of direction:
//! section 3.6's stick-slip and backlash). Ljung, *System Identification*, 2nd ed., section
//! 13.2: an input must be persistently exciting of the model's order for its parameters to be
//! determined; these are the simplest failures of that condition, checked on the measured
//! signals themselves, with the rig's quanta as the scale of "moves".

use crate::measurement::Record;
use crate::params::Params;

/// A way in which a record carries too little information for a fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shortfall {
    /// The command V_c is constant.
    ConstantCommand,
    /// The position never moves beyond two of its sensor's steps.
    CartStill,
    /// The angle never moves beyond two of its sensor's steps.
    StickStill,
    /// The cart moves but never changes direction.
    CartNeverReverses,
}

impl Shortfall {
    /// What the shortfall means for a fit, in words.
    pub fn words(self) -> &'static str {
        match self {
            Shortfall::ConstantCommand => {
                "the command vc is constant: the record carries nothing about the drive"
            }
            Shortfall::CartStill => {
                "the cart never moves beyond two of its sensor's steps: nothing about the cart's dynamics"
            }
            Shortfall::StickStill => {
                "the stick never moves beyond two of its sensor's steps: nothing about the pendulum's dynamics"
            }
            Shortfall::CartNeverReverses => {
                "the cart never changes direction: friction and play cannot be told from the drive's gain"
            }
        }
    }
}

/// The scale below which a signal has not moved when its sensor states no step: a
/// floating-point number's relative resolution at the signal's size, many times over.
const NO_STEP_RELATIVE: f64 = 1e-9;

/// The ways `record` falls short, judged with the quanta of `model`'s interface (the rig's).
/// Empty for a record a fit can use.
pub fn shortfalls(record: &Record, model: &Params) -> Vec<Shortfall> {
    let [control_step, position_step, angle_step] =
        model.interface.steps(&model.effects.quantization);
    let span = |y: &[f64]| {
        let (lo, hi) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(*v), hi.max(*v))
            });
        (hi - lo).max(0.0)
    };
    let moved = |y: &[f64], step: f64, steps: f64| {
        let scale = y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let threshold = (steps * step).max(NO_STEP_RELATIVE * scale.max(1e-12));
        span(y) > threshold
    };
    let mut found = Vec::new();
    if !moved(&record.control_v, control_step, 0.5) {
        found.push(Shortfall::ConstantCommand);
    }
    let cart_moves = moved(&record.position_m, position_step, 2.0);
    if !cart_moves {
        found.push(Shortfall::CartStill);
    }
    if !moved(&record.angle_rad, angle_step, 2.0) {
        found.push(Shortfall::StickStill);
    }
    if cart_moves && reversals(&record.position_m, 2.0 * position_step.max(1e-9)) == 0 {
        found.push(Shortfall::CartNeverReverses);
    }
    found
}

/// Changes of direction of `y` by more than `hysteresis` (a turning point counts once the
/// signal has come back that far from its extreme).
fn reversals(y: &[f64], hysteresis: f64) -> usize {
    let Some(&first) = y.first() else {
        return 0;
    };
    let (mut extreme, mut direction, mut count) = (first, 0_i8, 0);
    for &v in &y[1..] {
        match direction {
            0 if (v - extreme).abs() > hysteresis => {
                direction = if v > extreme { 1 } else { -1 };
                extreme = v;
            }
            0 => {}
            1 if v > extreme => extreme = v,
            -1 if v < extreme => extreme = v,
            _ if (v - extreme).abs() > hysteresis => {
                direction = -direction;
                extreme = v;
                count += 1;
            }
            _ => {}
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversals_count_the_turns_beyond_the_hysteresis() {
        let ramp: Vec<f64> = (0..100).map(f64::from).collect();
        assert_eq!(reversals(&ramp, 2.0), 0);
        let wave: Vec<f64> = (0..400).map(|k| (f64::from(k) * 0.05).sin()).collect();
        // sin over 20 rad turns at π/2 + nπ: six turns.
        assert_eq!(reversals(&wave, 0.1), 6);
        let jitter: Vec<f64> = (0..100).map(|k| f64::from(k % 2) * 0.01).collect();
        assert_eq!(reversals(&jitter, 0.1), 0);
    }
}
