//! Replay: the experiment a measured run records, run again on a model of its rig. The model's
//! closed loop under the controller that ran (the state-feedback gains the file states, in
//! force from their times, and the file's position reference `r`), from the file's first
//! state, for the file's whole length, through the rig's sensors (their quanta) and command
//! limit; then the simulated run against the measured one, fit % of x, φ and V_c.
//!
//! Not a prediction: after its start the replay uses nothing measured, only what the
//! experimenter set (gains and reference), so it is the free run of the closed loop, the
//! hardest test of a model and the one a student sees: "would the real cart have done this?".
//! Unstable as the stick is, the loop is stable, so the free run stays comparable for the
//! whole record (Ljung, *System Identification*, 2nd ed., section 16.6: simulation as model
//! validation).
//!
//! The velocity filter of the real-time program is often not stated. The stated law is then
//! checked against the logged command on the logged signals, V_c = k_x (x - r) + k_φ φ +
//! k_xd ẋ + k_φd φ̇ with the filtered differences of `control::state_feedback`, and the
//! filter's time constant (and how many samples the log lags the law) is the one that
//! reproduces the logged command best; how well it does is reported, and a law that does not
//! reproduce the command (wrong gains, another sign convention) is warned of.

use crate::control::{ControllerMode, ControllerParams, ReferenceParams};
use crate::excitation::ExcitationKind;
use crate::measurement::Record;
use crate::params::Params;
use crate::plant::Plant;
use crate::sim::{Command, Simulation, Status};

use super::predict::fit_percent;
use super::segment::estimated_state;

/// The longest velocity filter a replay searches, s.
pub const MAX_FILTER_SECS: f64 = 1.0;
/// The most samples the logged command may lag the law computed from the same sample's
/// signals (the computation delay the log shows).
pub const MAX_LOG_LAG_SAMPLES: usize = 3;
/// Above this share of the command's spread, the stated law does not reproduce the logged
/// command, and the replay warns: 20 %.
pub const LAW_MISMATCH_SHARE: f64 = 0.2;

/// Why a record cannot be replayed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReplayError {
    #[error(
        "the record states no controller: a replay needs `# state_feedback: from_s=0 kx=... kphi=... kxd=... kphid=...` lines (the gains in V/m, V/rad, V s/m, V s/rad in force from that time on) before the header"
    )]
    NoController,
    #[error(
        "line {line}: the first gains are in force from {from_secs} s, after the record's start at {start_secs} s; state the gains in force from the start"
    )]
    StartsLate {
        line: usize,
        from_secs: f64,
        start_secs: f64,
    },
    #[error(
        "the model samples every {model_secs} s and the record every {record_secs} s: use a model of this rig"
    )]
    SampleTime { model_secs: f64, record_secs: f64 },
    #[error("the replay could not start: {0}")]
    Simulation(String),
}

/// How well the stated law reproduces the logged command from the logged signals.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LawCheck {
    /// The velocity filter's time constant the replay uses, s: stated, or the best found.
    pub velocity_filter_secs: f64,
    /// Whether the file stated the filter (on every gains line).
    pub filter_stated: bool,
    /// How many samples the logged command lags the law of the same sample's signals.
    pub log_lag_samples: usize,
    /// RMS of logged command minus the law, V (unsaturated samples after the first 5 %).
    pub residual_v_rms: f64,
    /// RMS of the logged command about its mean over the same samples, V.
    pub command_spread_v_rms: f64,
}

/// A replayed run.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// The record's clock, s.
    pub time_secs: Vec<f64>,
    /// The simulated run as its sensors read it and as the log records the command:
    /// x (m), φ (rad), V_c (V); after a simulated run ended, held at its last values.
    pub position_m: Vec<f64>,
    pub angle_rad: Vec<f64>,
    pub control_v: Vec<f64>,
    /// How the simulated run went (balanced to the end, or fell, left the track, diverged).
    pub status: Status,
    /// Fit % of the simulated against the measured run, over the whole record.
    pub fit_x: f64,
    pub fit_phi: f64,
    pub fit_vc: f64,
    pub law: LawCheck,
    /// What the replay assumed or doubts, in words.
    pub warnings: Vec<String>,
}

/// What a replay runs: the model under the record's first stated gains and its reference,
/// which gains line is in force at each sample, the law's check, and the warnings so far.
struct Setup {
    params: Params,
    in_force: Vec<usize>,
    law: LawCheck,
    warnings: Vec<String>,
}

fn setup(model: &Params, record: &Record) -> Result<Setup, ReplayError> {
    let schedule = &record.state_feedback;
    if schedule.is_empty() {
        return Err(ReplayError::NoController);
    }
    let ts = record.sample_time_secs;
    let start_secs = record.time_secs.first().copied().unwrap_or(0.0);
    // The gains in force at each sample (a stretch of a record may start after a change).
    let in_force = gains_at_samples(record);
    let first = &schedule[in_force.first().copied().unwrap_or(0)];
    if first.from_secs > start_secs + 0.5 * ts {
        return Err(ReplayError::StartsLate {
            line: first.line,
            from_secs: first.from_secs,
            start_secs,
        });
    }
    let model_secs = model.interface.sample_time_secs;
    if (model_secs - ts).abs() > 1e-9 * ts {
        return Err(ReplayError::SampleTime {
            model_secs,
            record_secs: ts,
        });
    }
    let mut warnings = Vec::new();
    let reference_m = match &record.reference_m {
        Some(reference_m) => reference_m.clone(),
        None => {
            warnings.push("the record has no `r` column: the reference is taken as 0".into());
            vec![0.0; record.len()]
        }
    };
    let law = check_law(
        record,
        &in_force,
        &reference_m,
        model.interface.control_range_v,
    );
    if law.residual_v_rms > LAW_MISMATCH_SHARE * law.command_spread_v_rms {
        warnings.push(format!(
            "the stated gains do not reproduce the logged command: {:.3} V rms apart, against a spread of {:.3} V (check the gains, their times and the signs: φ > 0 leaning towards +x, V_c > 0 pushing towards +x)",
            law.residual_v_rms, law.command_spread_v_rms
        ));
    }
    if schedule
        .iter()
        .any(|g| g.from_secs > start_secs + record.duration_secs())
    {
        warnings.push("gains in force only after the record's end are ignored".into());
    }

    // The controller is what the record states and nothing else (no dead-zone compensation, no
    // automatic zero: a model's settings for its own simulations do not carry over).
    let mut params = model.clone();
    params.controller = ControllerParams {
        mode: ControllerMode::StateFeedback,
        state_feedback: first.params(law.velocity_filter_secs),
        ..ControllerParams::default()
    };
    // The steps happen between samples: half a sample before the first sample of each value.
    let relative_secs: Vec<f64> = record
        .time_secs
        .iter()
        .map(|t| t - start_secs - 0.5 * ts)
        .collect();
    params.controller.reference = ReferenceParams::from_samples(&relative_secs, &reference_m);
    params.excitation.kind = ExcitationKind::None;
    Ok(Setup {
        params,
        in_force,
        law,
        warnings,
    })
}

/// The record's experiment as a configuration for the simulator: `model` under the first
/// gains the record states (with the velocity filter its law's check finds where unstated)
/// and its reference, from its first measured position and angle. Later gains lines are not
/// in it (a configuration has one set of gains; [`replay`] switches them).
pub fn experiment(model: &Params, record: &Record) -> Result<Params, ReplayError> {
    let mut params = setup(model, record)?.params;
    params.initial.position_m = record.position_m.first().copied().unwrap_or(0.0);
    params.initial.angle_rad = record.angle_rad.first().copied().unwrap_or(0.0);
    params
        .validate()
        .map_err(|e| ReplayError::Simulation(e.to_string()))?;
    Ok(params)
}

/// Replays `record` on `model` (a model of the record's rig), with the sensor noise drawn
/// from `seed`.
pub fn replay(model: &Params, record: &Record, seed: u64) -> Result<Replay, ReplayError> {
    let Setup {
        mut params,
        in_force,
        law,
        mut warnings,
    } = setup(model, record)?;
    let schedule = &record.state_feedback;
    let plant = Plant::new(&params);
    let state = estimated_state(&plant, &params, record, 0, [0.0; 4]);
    let mut simulation = Simulation::from_state(params.clone(), seed, state)
        .map_err(|e| ReplayError::Simulation(e.to_string()))?;

    let n = record.len();
    let (mut x, mut phi, mut written_v) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let mut current = in_force.first().copied().unwrap_or(0);
    for &line in &in_force {
        if line != current {
            current = line;
            params.controller.state_feedback = schedule[line].params(law.velocity_filter_secs);
            simulation
                .apply(Command::SetParams(Box::new(params.clone())))
                .map_err(|e| ReplayError::Simulation(e.to_string()))?;
        }
        let Some(sample) = simulation.step() else {
            break;
        };
        x.push(sample.measured_position_m);
        phi.push(sample.measured_angle_rad);
        written_v.push(sample.control_v);
    }
    let status = simulation.status().clone();
    if let Some(ended) = status.ended_at_secs() {
        warnings.push(format!(
            "the model's run ended ({status}) at {:.2} s of the record's {:.2} s; its last values are held after",
            ended,
            record.duration_secs()
        ));
    }
    // The command as the log records it: the law's output `log_lag_samples` after its
    // signals, where the simulation records what the DAC wrote `delay` samples after.
    let delay = params.interface.computation_delay_samples as usize;
    let control_v: Vec<f64> = (0..written_v.len())
        .map(|k| {
            let shifted = (k + delay).saturating_sub(law.log_lag_samples);
            written_v[shifted.min(written_v.len() - 1)]
        })
        .collect();
    let hold = |mut values: Vec<f64>| {
        let last = values.last().copied().unwrap_or(0.0);
        values.resize(n, last);
        values
    };
    let (position_m, angle_rad, control_v) = (hold(x), hold(phi), hold(control_v));
    Ok(Replay {
        fit_x: fit_percent(&record.position_m, &position_m),
        fit_phi: fit_percent(&record.angle_rad, &angle_rad),
        fit_vc: fit_percent(&record.control_v, &control_v),
        time_secs: record.time_secs.clone(),
        position_m,
        angle_rad,
        control_v,
        status,
        law,
        warnings,
    })
}

/// Which of `record`'s gains lines is in force at each sample: the last from before the
/// sample's time (half a sample's tolerance), or the first where none is yet.
fn gains_at_samples(record: &Record) -> Vec<usize> {
    let ts = record.sample_time_secs;
    let mut index = 0;
    record
        .time_secs
        .iter()
        .map(|&t| {
            while record
                .state_feedback
                .get(index + 1)
                .is_some_and(|g| g.from_secs <= t + 0.5 * ts)
            {
                index += 1;
            }
            index
        })
        .collect()
}

/// The stated law on the logged signals against the logged command: the filter (stated, or
/// searched over 0 to [`MAX_FILTER_SECS`]) and the log's lag (0 to [`MAX_LOG_LAG_SAMPLES`])
/// that reproduce it best. Called with a non-empty gains schedule.
fn check_law(record: &Record, in_force: &[usize], reference_m: &[f64], limit_v: f64) -> LawCheck {
    let stated = record
        .state_feedback
        .iter()
        .all(|g| g.velocity_filter_secs.is_some());
    let residual = |filter_secs: f64, lag: usize| {
        law_residual(record, reference_m, in_force, filter_secs, lag, limit_v)
    };
    let lags = 0..=MAX_LOG_LAG_SAMPLES;
    let (velocity_filter_secs, log_lag_samples) = if stated {
        let secs = record.state_feedback[0].velocity_filter_secs.unwrap_or(0.0);
        let lag = lags
            .min_by(|a, b| residual(secs, *a).0.total_cmp(&residual(secs, *b).0))
            .unwrap_or(0);
        (secs, lag)
    } else {
        // A log-spaced grid from 0.1 ms, then golden-section refinement around the best.
        let grid: Vec<f64> = std::iter::once(0.0)
            .chain((0..=40).map(|i| 1e-4 * (MAX_FILTER_SECS / 1e-4).powf(f64::from(i) / 40.0)))
            .collect();
        let mut best = (f64::INFINITY, 0.0, 0);
        for lag in lags {
            for (i, &secs) in grid.iter().enumerate() {
                let cost = residual(secs, lag).0;
                if cost < best.0 {
                    best = (cost, i as f64, lag);
                }
            }
        }
        let (_, index, lag) = best;
        let index = index as usize;
        let (mut lo, mut hi) = (
            grid[index.saturating_sub(1)],
            grid[(index + 1).min(grid.len() - 1)],
        );
        let golden = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..30 {
            let a = hi - golden * (hi - lo);
            let b = lo + golden * (hi - lo);
            if residual(a, lag).0 < residual(b, lag).0 {
                hi = b;
            } else {
                lo = a;
            }
        }
        (0.5 * (lo + hi), lag)
    };
    let (residual_v_rms, command_spread_v_rms) = residual(velocity_filter_secs, log_lag_samples);
    LawCheck {
        velocity_filter_secs,
        filter_stated: stated,
        log_lag_samples,
        residual_v_rms,
        command_spread_v_rms,
    }
}

/// RMS of the logged command minus the law (with this filter, the log lagging `lag` samples),
/// and the logged command's spread, V, over the unsaturated samples after the first 5 % (the
/// filters' start).
fn law_residual(
    record: &Record,
    reference_m: &[f64],
    in_force: &[usize],
    filter_secs: f64,
    lag: usize,
    limit_v: f64,
) -> (f64, f64) {
    let ts = record.sample_time_secs;
    let alpha = ts / (filter_secs + ts);
    let n = record.len();
    let skip = n / 20;
    let (mut velocity, mut angular_velocity) = (0.0, 0.0);
    let (mut squares, mut sum, mut sum_squares, mut count) = (0.0, 0.0, 0.0, 0usize);
    for k in 0..n.saturating_sub(lag) {
        if k > 0 {
            let raw_x = (record.position_m[k] - record.position_m[k - 1]) / ts;
            let raw_phi = (record.angle_rad[k] - record.angle_rad[k - 1]) / ts;
            velocity += alpha * (raw_x - velocity);
            angular_velocity += alpha * (raw_phi - angular_velocity);
        }
        let logged_v = record.control_v[k + lag];
        if k < skip || logged_v.abs() >= 0.999 * limit_v {
            continue;
        }
        let g = &record.state_feedback[in_force[k]];
        let law_v = g.kx_v_per_m * (record.position_m[k] - reference_m[k])
            + g.kphi_v_per_rad * record.angle_rad[k]
            + g.kxd_v_secs_per_m * velocity
            + g.kphid_v_secs_per_rad * angular_velocity;
        squares += (logged_v - law_v).powi(2);
        sum += logged_v;
        sum_squares += logged_v * logged_v;
        count += 1;
    }
    if count == 0 {
        return (f64::INFINITY, 0.0);
    }
    let count = count as f64;
    let mean = sum / count;
    (
        (squares / count).sqrt(),
        (sum_squares / count - mean * mean).max(0.0).sqrt(),
    )
}
