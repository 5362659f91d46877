//! Figures of a run: whether it balanced, how far it went, and whether it settled into a
//! limit cycle (section 3.6).

use serde::{Deserialize, Serialize};

use crate::sim::{Sample, Status};

/// A steady oscillation of the angle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitCycle {
    /// Half the peak-to-peak swing (5th to 95th percentile), rad.
    pub amplitude_rad: f64,
    /// Mean period between upward crossings of the mean, s.
    pub period_secs: f64,
}

/// The summary of a run that the CLI prints with `--json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub balanced: bool,
    /// `balanced`, `fell`, `left_track` or `diverged`.
    pub status: String,
    /// The status in words, with the reason for a divergence.
    pub status_message: String,
    pub fell_at_secs: Option<f64>,
    pub ended_at_secs: Option<f64>,
    pub simulated_secs: f64,
    pub max_abs_angle_rad: f64,
    pub max_abs_position_m: f64,
    pub rms_angle_rad: f64,
    /// Mean of the true angle over the second half, rad.
    pub mean_angle_rad: f64,
    pub limit_cycle: Option<LimitCycle>,
    /// Share of samples with the tires slipping.
    pub slip_fraction: f64,
}

/// Summarizes a trace and the status it ended with.
pub fn summarize(trace: &[Sample], status: &Status, sample_time_secs: f64) -> Summary {
    let max_abs = |f: fn(&Sample) -> f64| trace.iter().map(f).fold(0.0_f64, |m, v| m.max(v.abs()));
    let count = trace.len().max(1) as f64;
    let rms_angle_rad =
        (trace.iter().map(|s| s.angle_rad * s.angle_rad).sum::<f64>() / count).sqrt();
    let second_half = &trace[trace.len() / 2..];
    let mean_angle_rad = if second_half.is_empty() {
        0.0
    } else {
        second_half.iter().map(|s| s.angle_rad).sum::<f64>() / second_half.len() as f64
    };
    let angles: Vec<f64> = second_half.iter().map(|s| s.angle_rad).collect();
    Summary {
        balanced: status.is_running(),
        status: match status {
            Status::Balanced => "balanced",
            Status::Fell { .. } => "fell",
            Status::LeftTrack { .. } => "left_track",
            Status::Diverged { .. } => "diverged",
        }
        .into(),
        status_message: status.to_string(),
        fell_at_secs: match status {
            Status::Fell { time_secs } => Some(*time_secs),
            _ => None,
        },
        ended_at_secs: status.ended_at_secs(),
        simulated_secs: trace.len() as f64 * sample_time_secs,
        max_abs_angle_rad: max_abs(|s| s.angle_rad),
        max_abs_position_m: max_abs(|s| s.position_m),
        rms_angle_rad,
        mean_angle_rad,
        limit_cycle: if status.is_running() {
            detect_limit_cycle(&angles, sample_time_secs)
        } else {
            None
        },
        slip_fraction: trace.iter().filter(|s| s.tire_slipping).count() as f64 / count,
    }
}

/// Smallest amplitude counted as a limit cycle, rad: one step of the 8-bit
/// angle ADC (2.73e-3 rad, section 2.4). Below it the angle only jitters by the quantization.
pub const LIMIT_CYCLE_MIN_AMPLITUDE_RAD: f64 = 2.73e-3;

/// Detects a sustained oscillation of the angle about its mean: an amplitude of at least
/// [`LIMIT_CYCLE_MIN_AMPLITUDE_RAD`] and at least three full cycles in the signal, counted as
/// upward crossings with a hysteresis of a third of the amplitude, so that noise does not count.
pub fn detect_limit_cycle(signal: &[f64], sample_time_secs: f64) -> Option<LimitCycle> {
    if signal.len() < 20 {
        return None;
    }
    let mean = signal.iter().sum::<f64>() / signal.len() as f64;
    let mut sorted: Vec<f64> = signal.iter().map(|v| v - mean).collect();
    sorted.sort_by(f64::total_cmp);
    let pick = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let amplitude_rad = 0.5 * (pick(0.95) - pick(0.05));
    if amplitude_rad < LIMIT_CYCLE_MIN_AMPLITUDE_RAD {
        return None;
    }
    let band = amplitude_rad / 3.0;
    let mut below = false;
    let mut crossings = Vec::new();
    for (i, value) in signal.iter().enumerate() {
        let v = value - mean;
        if v < -band {
            below = true;
        } else if v > band && below {
            below = false;
            crossings.push(i as f64 * sample_time_secs);
        }
    }
    if crossings.len() < 4 {
        return None;
    }
    let (first, last) = (crossings[0], crossings[crossings.len() - 1]);
    let period_secs = (last - first) / (crossings.len() - 1) as f64;
    Some(LimitCycle {
        amplitude_rad,
        period_secs,
    })
}
