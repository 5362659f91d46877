//! The gray-box fits from several starts, for what a model is asked: predicting another run
//! (`fit_for_prediction`: the segment fit, the observer's noise, the prediction-error fit) and
//! replaying a record's experiment (`fit_for_replay`: that, then the replay fit). The hybrid
//! plant's friction and contacts give the costs local minima, so each keeps the lowest cost on
//! the record it fits (the record's own error decides, never another's).

use crate::measurement::Record;
use crate::params::Params;

use super::fit::{fit, Criterion, FitOptions, FitResult, FreeParam};
use super::IdentifyError;

/// The horizon of the prediction-error fit in [`fit_for_prediction`], s: half the doubling
/// time of an upright pendulum's unstable pole at 5 rad/s (0.14 s), so that a start state's
/// error is not yet amplified past the model's own and the fit weighs the dynamics and the
/// observer together. On the shared real run (`BENCHMARKS.md`) the model fitted 0.1 s ahead
/// predicts the held-out half 0.2 and 0.5 s ahead better than the one fitted 0.2 or 0.5 s ahead.
pub const PREDICTION_FIT_HORIZON_SECS: f64 = 0.1;

/// Where in their search ranges [`fit_for_prediction`] starts the white-box parameters besides
/// the given start: every one of them at the same fraction of its range (in log p for those
/// searched in log), a quarter, half and three quarters of the way up.
const SPREAD_START_FRACTIONS: [f64; 3] = [0.25, 0.5, 0.75];

/// The fit for a model's predictions, from several starts: from `params` as given and from the
/// white-box parameters of `free` (every one but the effects' strengths) moved to
/// a quarter, half and three quarters of their ranges, the segment fit of `free` over `options`'s
/// horizon (robust from a poor start), then the observer's noise levels by
/// [`super::predict::fit_noise`]'s grid, then the prediction-error fit
/// ([`Criterion::Prediction`], [`PREDICTION_FIT_HORIZON_SECS`] ahead) of `free` and the noise
/// levels together. The result is the one whose prediction-error cost on `record` is the
/// lowest (the record's own error decides, never another's), with that last fit's history
/// and standard deviations. The hybrid plant's friction and contacts give the cost local
/// minima: on the shared real run one start of four ends at almost twice the others' cost.
pub fn fit_for_prediction(
    params: &Params,
    free: &[FreeParam],
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let mut starts = vec![params.clone()];
    for fraction in SPREAD_START_FRACTIONS {
        let mut start = params.clone();
        for f in free.iter().filter(|f| !f.is_effect_strength()) {
            f.set(&mut start, f.at_fraction(fraction));
        }
        starts.push(start);
    }
    lowest_cost(&starts, |start| {
        fit_for_prediction_from(start, free, record, options)
    })
}

/// The fit of lowest cost of `fit_from` each of `starts`; the last error when none fits.
fn lowest_cost(
    starts: &[Params],
    fit_from: impl Fn(&Params) -> Result<FitResult, IdentifyError>,
) -> Result<FitResult, IdentifyError> {
    let mut best: Option<FitResult> = None;
    let mut last_error = None;
    for start in starts {
        match fit_from(start) {
            Ok(result) => {
                if best.as_ref().is_none_or(|b| result.cost < b.cost) {
                    best = Some(result);
                }
            }
            Err(error) => last_error = Some(error),
        }
    }
    match (best, last_error) {
        (Some(result), _) => Ok(result),
        (None, Some(error)) => Err(error),
        (None, None) => Err(IdentifyError::NotConverged("no start to fit from".into())),
    }
}

/// [`fit_for_prediction`] from one start.
fn fit_for_prediction_from(
    params: &Params,
    free: &[FreeParam],
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let segment_options = FitOptions {
        criterion: Criterion::SegmentFit,
        ..options.clone()
    };
    let segment_fitted = fit(params, free, record, &segment_options)?;
    let start = super::predict::fit_noise(&segment_fitted.params, record)?;
    let mut all = free.to_vec();
    all.extend(super::free::observer_noise_free(params));
    let prediction_options = FitOptions {
        criterion: Criterion::Prediction,
        horizon_secs: PREDICTION_FIT_HORIZON_SECS,
        ..options.clone()
    };
    fit(&start, &all, record, &prediction_options)
}

/// The fit for a model's replays ([`Criterion::Replay`]): [`fit_for_prediction`] first (its
/// starts, robust from a poor model), then the replay fit of `free` from there and from
/// `params` as given, keeping the lower replay cost on `record`. The closed loop's free run
/// through stick-slip friction is rough in the parameters, so the replay fit alone stops
/// near where it starts; the prediction-fitted model is the start that brings it furthest.
///
/// Then the search starts again from the best point while that lowers the cost by more than
/// [`REPLAY_RESTART_GAIN`], at most [`REPLAY_RESTARTS`] times.
pub fn fit_for_replay(
    params: &Params,
    free: &[FreeParam],
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let replay_options = FitOptions {
        criterion: Criterion::Replay,
        ..options.clone()
    };
    let mut starts = vec![params.clone()];
    if let Ok(predicting) = fit_for_prediction(params, free, record, options) {
        starts.push(predicting.params);
    }
    let mut best = lowest_cost(&starts, |start| fit(start, free, record, &replay_options))?;
    // A fresh search from the best point (its damping reset) moves on where the last one
    // stopped at a rough spot.
    for _ in 0..REPLAY_RESTARTS {
        match fit(&best.params, free, record, &replay_options) {
            Ok(result) if result.cost < (1.0 - REPLAY_RESTART_GAIN) * best.cost => best = result,
            Ok(result) => {
                if result.cost < best.cost {
                    best = result;
                }
                break;
            }
            Err(_) => break,
        }
    }
    Ok(best)
}

/// How many times [`fit_for_replay`] searches again from its best point.
pub const REPLAY_RESTARTS: usize = 4;
/// The share of the cost a new search must remove for another to follow: 1 %.
pub const REPLAY_RESTART_GAIN: f64 = 0.01;
