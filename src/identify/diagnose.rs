//! Diagnose the missing effect: fit the model as it is (the baseline), then, for each candidate
//! effect it lacks, the model with that effect added; rank the candidates by the Bayesian
//! information criterion and name the best when it removes clearly more than noise.
//!
//! BIC = n_eff ln(RSS / n) + k ln(n_eff) (Schwarz 1978; Ljung section 16.4), with n_eff the
//! residuals' effective sample size n / τ: k-step prediction errors are correlated over the
//! horizon, and counting every sample as independent would make any extra parameter look
//! significant. A candidate's score is BIC_baseline - BIC_candidate; the verdict names the best
//! candidate when its score exceeds [`VERDICT_SCORE`] (Kass and Raftery, 1995: a BIC difference
//! over 10 is "very strong" evidence), and nothing otherwise.
//!
//! Each candidate starts from the baseline's fit with its strength parameter at the best of a
//! coarse grid over its bounds (the cost of a hybrid effect is not convex in its strength: a
//! dead zone smaller than the excitation's step changes nothing), then Levenberg-Marquardt
//! moves the strength and the white-box parameters together.

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::fit::{effect_free, fit, white_box_free, FitOptions, FitResult, FittedParam, Weighting};
use super::predict::{horizon_samples, predict, Fits};
use super::residuals::{analyse, Signatures};
use super::{IdentifyError, CANDIDATES};

/// Score over which a candidate is named: a BIC difference of 10.
pub const VERDICT_SCORE: f64 = 10.0;
/// Grid points over a strength parameter's bounds before the local search.
const GRID_POINTS: usize = 10;

/// A fitted candidate.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Candidate {
    pub effect: EffectId,
    pub fits: Fits,
    /// The candidate's fitted parameters (its strength first, then the white-box ones).
    pub params: Vec<FittedParam>,
    /// BIC of the baseline minus BIC of this candidate: positive is better than the baseline.
    pub score: f64,
    /// Whether the search converged.
    pub converged: bool,
    /// What the effect is, in plain words, and where the thesis describes it.
    pub physics: String,
    /// What in this record points to (or away from) the effect.
    pub signature: String,
}

/// The outcome of a diagnosis.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Diagnosis {
    pub baseline: Fits,
    pub baseline_params: Vec<FittedParam>,
    /// Candidates, best first.
    pub candidates: Vec<Candidate>,
    /// The missing effect, or `None` when no candidate scores over [`VERDICT_SCORE`].
    pub verdict: Option<EffectId>,
    /// Effective number of independent residuals the scores use.
    pub effective_samples: f64,
    pub horizon_secs: f64,
    /// The verdict in a sentence.
    pub summary: String,
}

/// BIC with `n_eff` effective samples of `count` residuals whose squares sum to `cost`.
fn bic(cost: f64, count: usize, n_eff: f64, parameters: usize) -> f64 {
    n_eff * (cost / count.max(1) as f64).max(1e-300).ln() + parameters as f64 * n_eff.ln()
}

/// Where the thesis describes each candidate, and which signature in the residuals points to it.
fn signature_words(effect: EffectId, s: &Signatures) -> String {
    match effect {
        EffectId::DeadZone => format!(
            "position error with |V_c| < 0.15 V is {:.2} times that elsewhere (a dead zone \
             makes small voltages do nothing)",
            s.x_small_input_ratio
        ),
        EffectId::Backlash | EffectId::WormSelfLocking | EffectId::CoulombFriction => format!(
            "position error just after a V_c reversal is {:.2} times that elsewhere (play, \
             the worm's lock and Coulomb friction all act when the drive reverses)",
            s.x_at_reversal_ratio
        ),
        EffectId::TireSlip | EffectId::BatterySag => format!(
            "position error at the largest 10 % of |V_c| is {:.2} times that elsewhere \
             (slip and the battery's voltage drop grow with the drive's effort)",
            s.x_large_input_ratio
        ),
        EffectId::PivotFriction => format!(
            "angle error while the stick nearly stands still (|dφ/dt| < 0.05 rad/s) is {:.2} \
             times that elsewhere (pivot stiction holds the stick)",
            s.phi_slow_pivot_ratio
        ),
        EffectId::AngleOffset => format!(
            "the angle error has a mean of {:.2} of its RMS (a zero error of the sensor is a \
             constant bias)",
            s.phi_bias
        ),
        EffectId::InputDelay => format!(
            "the position error correlates most with the input's steps at lag {} samples (a \
             delay shifts the response behind the input)",
            s.x_input_lag_samples
        ),
        EffectId::Quantization | EffectId::SensorNoise => String::new(),
    }
}

/// Fits `model` and each candidate effect it lacks to `record`. `model` defaults (at the
/// caller) to [`super::white_box_model`].
pub fn diagnose(
    model: &Params,
    record: &Record,
    options: &FitOptions,
) -> Result<Diagnosis, IdentifyError> {
    let base_free = white_box_free();
    let baseline = fit(model, &base_free, record, options)?;
    let n_eff = (record.len() as f64 / baseline.correlation_time_samples).max(2.0);
    let baseline_bic = bic(
        baseline.cost,
        baseline.residual_count,
        n_eff,
        base_free.len(),
    );
    let prediction = predict(
        &baseline.params,
        record,
        horizon_samples(record, options.horizon_secs),
    )?;
    let signatures = analyse(record, &prediction).signatures;
    let mut candidates = Vec::new();
    for effect in CANDIDATES {
        if model.effects.is_enabled(effect) {
            continue;
        }
        let fitted = fit_candidate(&baseline, effect, record, options)?;
        let k = base_free.len() + effect_free(effect)?.len();
        let score = baseline_bic - bic(fitted.cost, fitted.residual_count, n_eff, k);
        candidates.push(Candidate {
            effect,
            fits: fitted.fits,
            params: fitted.fitted,
            score,
            converged: fitted.converged,
            physics: effect.physics().to_string(),
            signature: signature_words(effect, &signatures),
        });
    }
    candidates.sort_by(|a, b| b.score.total_cmp(&a.score));
    let verdict = candidates
        .first()
        .filter(|c| c.score > VERDICT_SCORE)
        .map(|c| c.effect);
    let summary = match (verdict, candidates.first()) {
        (Some(effect), Some(best)) => format!(
            "missing: {effect}: adding it raises the fit from {:.1} % to {:.1} % (x) and from \
             {:.1} % to {:.1} % (φ), BIC score {:.0}",
            baseline.fits.fit_x,
            best.fits.fit_x,
            baseline.fits.fit_phi,
            best.fits.fit_phi,
            best.score
        ),
        (None, Some(best)) => format!(
            "nothing significant is missing: the best candidate, {}, scores {:.1} (below {})",
            best.effect, best.score, VERDICT_SCORE
        ),
        (None, None) | (Some(_), None) => "the model already has every candidate effect".into(),
    };
    Ok(Diagnosis {
        baseline: baseline.fits,
        baseline_params: baseline.fitted,
        candidates,
        verdict,
        effective_samples: n_eff,
        horizon_secs: options.horizon_secs,
        summary,
    })
}

/// The baseline's fit with `effect` added: strength from a grid, then a joint local fit.
pub fn fit_candidate(
    baseline: &FitResult,
    effect: EffectId,
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let strength = effect_free(effect)?;
    let mut start = baseline.params.clone();
    start.effects.set_enabled(effect, true);
    let horizon = horizon_samples(record, options.horizon_secs);
    let weighting = Weighting::new(record);
    if let Some(main) = strength.first() {
        let mut best = (f64::INFINITY, main.value(&start));
        for i in 0..GRID_POINTS {
            let fraction = (i as f64 + 0.5) / GRID_POINTS as f64;
            let value = if main.log {
                (main.lo.ln() + (main.hi.ln() - main.lo.ln()) * fraction).exp()
            } else {
                main.lo + (main.hi - main.lo) * fraction
            };
            let mut trial = start.clone();
            main.set(&mut trial, value);
            if let Ok(r) = weighting.residuals(&trial, record, horizon) {
                let cost = r.norm_squared();
                if cost < best.0 {
                    best = (cost, value);
                }
            }
        }
        main.set(&mut start, best.1);
    }
    let mut free = strength;
    free.extend(white_box_free());
    fit(&start, &free, record, options)
}
