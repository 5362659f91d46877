//! What a diagnosis ([`super::diagnose`]) finds: the candidates of each forward-selection
//! step, the effects found in order, and the model with them.

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::fit::{observer_noise_free, with_effects, Criterion, FittedParam};
use super::information::Shortfall;
use super::predict::Fits;
use super::residuals::Signatures;
use super::IdentifyError;

/// A fitted candidate.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Candidate {
    pub effect: EffectId,
    pub fits: Fits,
    /// The candidate's fitted parameters (its strength first, then the white-box ones and the
    /// strengths of the effects found before it).
    pub params: Vec<FittedParam>,
    /// BIC of the step's baseline minus BIC of this candidate: positive is better than the
    /// baseline.
    pub score: f64,
    /// Whether the search converged.
    pub converged: bool,
    /// Whether the candidate's own fits ended above its baseline's cost, so that it stands as
    /// the baseline with its strength off: a model that contains the baseline can always do
    /// as well as it, and a search that did not is reported at that limit.
    #[serde(default)]
    pub at_off: bool,
    /// What the effect is, in plain words, and where the thesis describes it.
    pub physics: String,
    /// What in this record points to (or away from) the effect.
    pub signature: String,
}

/// One step of the forward selection: the effect it added to the model and what that did.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SelectionStep {
    pub effect: EffectId,
    /// The fits of the model before the step (the baseline, then the model with the effects
    /// found so far).
    pub before: Fits,
    /// The fits with the effect added.
    pub after: Fits,
    /// The step's BIC score (its baseline's BIC minus the model's with the effect).
    pub score: f64,
    /// Whether the effect's strength ended on the bound of its search.
    pub on_bound: bool,
    /// The candidates of the step that scored below the effect added, best first.
    pub runners_up: Vec<Candidate>,
    /// Runners-up the data cannot tell from the effect added: significant too, and within
    /// [`ALIKE_SCORE`] of its score. The step adds the best of them, and says so.
    #[serde(default)]
    pub cannot_tell_from: Vec<EffectId>,
    /// The fitted values of the model with the effect (its strength first, then the white-box
    /// ones and the strengths of the effects found before it), as a candidate's.
    #[serde(default)]
    pub params: Vec<FittedParam>,
}

/// Score over which a candidate is named: a BIC difference of 10 ("very strong" evidence,
/// Kass and Raftery, 1995).
pub const VERDICT_SCORE: f64 = 10.0;

/// Two candidates whose scores differ by less than this explain the data alike: a BIC
/// difference under 2 is "not worth more than a bare mention" (Kass and Raftery, 1995).
pub const ALIKE_SCORE: f64 = 2.0;

/// The outcome of a diagnosis.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Diagnosis {
    pub baseline: Fits,
    pub baseline_params: Vec<FittedParam>,
    /// The first step's candidates (each effect added to the baseline alone), best first.
    pub candidates: Vec<Candidate>,
    /// The first effect found, or `None` when no candidate scores over
    /// [`VERDICT_SCORE`].
    pub verdict: Option<EffectId>,
    /// Every effect the forward selection found, in the order found (the verdict first).
    #[serde(default)]
    pub effects: Vec<EffectId>,
    /// The forward selection's steps, one per effect found.
    #[serde(default)]
    pub steps: Vec<SelectionStep>,
    /// The fitted values of the model with every effect found (the baseline's when none).
    #[serde(default)]
    pub final_params: Vec<FittedParam>,
    /// Effective number of independent residuals the scores use.
    pub effective_samples: f64,
    pub horizon_secs: f64,
    /// The error the candidates were fitted and ranked by: the segment fit's, or the true
    /// prediction's ([`super::diagnose::ranking_by_prediction`]); the fits of the baseline,
    /// the candidates and the steps are of that kind.
    #[serde(default)]
    pub ranked_by: Criterion,
    /// The sample time the fits ran at, s: the record's, or a multiple of it
    /// ([`super::diagnose::fit_decimation`]).
    #[serde(default)]
    pub fit_sample_time_secs: f64,
    /// Whether the verdict's strength ended on the bound of its search: the data want more (or
    /// less) than the search allows, and the verdict says so.
    #[serde(default)]
    pub verdict_on_bound: bool,
    /// How the record falls short of what a fit needs ([`super::information`]), checked before
    /// any fit; empty for a usable record. The summary begins with them.
    #[serde(default)]
    pub shortfalls: Vec<Shortfall>,
    /// What the model with every effect found still leaves, against what the sensors alone
    /// would.
    #[serde(default)]
    pub remaining: Option<Remaining>,
    /// The model with every effect found fitted again by the true prediction; `None` when
    /// none was found (or that fit could not start).
    #[serde(default)]
    pub prediction_fit: Option<PredictionFit>,
    /// The steps whose baseline was fitted again from a candidate's point, its own search
    /// having stopped short (`identify::rebase`); the summary says so.
    #[serde(default)]
    pub rebased: Vec<RebasedBaseline>,
    /// The verdict in a sentence.
    pub summary: String,
}

/// A step's baseline fitted again from a candidate's point: the step (1 for the first) and
/// the baseline's fits before and after, of the kind the diagnosis ranks by.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RebasedBaseline {
    pub step: usize,
    pub before: Fits,
    pub after: Fits,
}

impl RebasedBaseline {
    /// The fact in words.
    pub fn words(&self) -> String {
        format!(
            "step {}'s baseline was fitted again from a candidate's point with its effect off, \
             where its own search had stopped short (x {:.1} → {:.1} %, φ {:.1} → {:.1} %), and \
             the step's candidates again from it",
            self.step, self.before.fit_x, self.after.fit_x, self.before.fit_phi, self.after.fit_phi
        )
    }
}

/// The model with every effect a diagnosis found, fitted again by the true prediction
/// (the prediction-error method, [`super::fit::Criterion::Prediction`]; Ljung, *System
/// Identification*, 2nd ed., section 7.2): each segment predicted from the observer's state on
/// the data before it, the observer's noise levels fitted with the physics. Its strengths are
/// the ones to read: the segment fit's start states take up part of some effects.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PredictionFit {
    /// The fitted values: the effects' strengths, the white-box parameters and the observer's
    /// noise levels.
    pub params: Vec<FittedParam>,
    /// The true prediction's fits over `horizon_secs`, percent.
    pub fits: Fits,
    pub horizon_secs: f64,
    pub converged: bool,
}

/// What fits by `criterion` over `horizon_secs` are, in words (see [`Diagnosis::fits_are`]).
pub(crate) fn fits_are(criterion: Criterion, horizon_secs: f64) -> String {
    match criterion {
        Criterion::SegmentFit => "segment fit".into(),
        _ => format!("prediction {horizon_secs:.1} s ahead"),
    }
}

impl PredictionFit {
    /// The strength of each of `effects` in words, beside the selection's (`selection`, the
    /// fitted values of the fit that ranked, named by `ranked_by`: "segment fit" or
    /// "prediction 0.1 s ahead", [`Diagnosis::fits_are`]).
    pub fn words(
        &self,
        effects: &[EffectId],
        selection: &[FittedParam],
        ranked_by: &str,
    ) -> String {
        let strengths: Vec<String> = effects
            .iter()
            .filter_map(|effect| {
                let path = effect.spec().strength?.param.path;
                let fitted = self.params.iter().find(|p| p.path == path)?;
                let deviation = fitted
                    .std
                    .map(|std| format!(" ± {std:.2e}"))
                    .unwrap_or_default();
                let beside = selection
                    .iter()
                    .find(|p| p.path == path)
                    .map(|p| format!(" (by the {ranked_by}: {:.3e})", p.value))
                    .unwrap_or_default();
                Some(format!(
                    "{} {:.3e}{deviation} {}{beside}",
                    effect.label(),
                    fitted.value,
                    fitted.unit
                ))
            })
            .collect();
        format!(
            "By the prediction-error fit (the true prediction {:.1} s ahead, the observer's \
             noise fitted with it: x {:.1} %, φ {:.1} %): {}",
            self.horizon_secs,
            self.fits.fit_x,
            self.fits.fit_phi,
            strengths.join(", ")
        )
    }
}

/// The error a model leaves against the noise floor: what the sensors' steps and noise alone
/// leave a perfect model (a uniform error of a quantum's width, q / √12, and the stated white
/// noise, over every sample: ||e|| = σ √n), so that a user sees how much any model could still
/// gain. The segment fit's start states are fitted to each segment's data, so a right model
/// comes near the floor there.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Remaining {
    /// The fits a perfect model would reach, percent.
    pub noise_floor: Fits,
    /// The model's error over the floor's, per output (1 at the floor).
    pub error_over_floor_x: f64,
    pub error_over_floor_phi: f64,
    /// Whether either output's error is more than [`SOMETHING_ELSE_RATIO`] times its floor's.
    pub something_else: bool,
}

/// An error this many times the noise floor's is more than the sensors explain: something the
/// model lacks (or a disturbance it has no term for) is still in the residuals.
pub const SOMETHING_ELSE_RATIO: f64 = 3.0;

impl Remaining {
    /// The floor of `record` under `model`'s sensors (the rig's quanta and noise), and how
    /// far `fits` are from it.
    pub fn of(record: &Record, model: &Params, fits: &Fits) -> Self {
        let (sigma_x, sigma_phi) = super::observer::sensor_noise(model);
        let n = record.len().max(1) as f64;
        let spread = |y: &[f64]| {
            let mean = y.iter().sum::<f64>() / n;
            y.iter().map(|v| (v - mean).powi(2)).sum::<f64>().sqrt()
        };
        let floor = |sigma: f64, y: &[f64]| 100.0 * (1.0 - sigma * n.sqrt() / spread(y));
        let noise_floor = Fits {
            fit_x: floor(sigma_x, &record.position_m),
            fit_phi: floor(sigma_phi, &record.angle_rad),
        };
        let over = |fit: f64, floor: f64| (100.0 - fit) / (100.0 - floor).max(1e-12);
        let error_over_floor_x = over(fits.fit_x, noise_floor.fit_x);
        let error_over_floor_phi = over(fits.fit_phi, noise_floor.fit_phi);
        Self {
            noise_floor,
            error_over_floor_x,
            error_over_floor_phi,
            something_else: error_over_floor_x > SOMETHING_ELSE_RATIO
                || error_over_floor_phi > SOMETHING_ELSE_RATIO,
        }
    }

    /// In words, for the summary.
    pub fn words(&self) -> String {
        let verdict = if self.something_else {
            "something else is missing (or a disturbance the model has no term for)"
        } else {
            "within the sensors' reach: little is left for any model to gain"
        };
        format!(
            "The model leaves {:.1} (x) and {:.1} (φ) times the error of the sensors' steps and \
             noise alone (their floor: x {:.1} %, φ {:.1} %): {verdict}",
            self.error_over_floor_x,
            self.error_over_floor_phi,
            self.noise_floor.fit_x,
            self.noise_floor.fit_phi
        )
    }
}

impl Diagnosis {
    /// What the fits of the baseline, the candidates and the steps are, in words: "segment
    /// fit" or "prediction 0.1 s ahead".
    pub fn fits_are(&self) -> String {
        fits_are(self.ranked_by, self.horizon_secs)
    }

    /// The fitted strength of `effect`, one the diagnosis found: its prediction-error fit's,
    /// or the selection step's where that fit is missing; `None` for an effect not found (or
    /// one without a strength).
    pub fn strength(&self, effect: EffectId) -> Option<&FittedParam> {
        let path = effect.spec().strength?.param.path;
        let step = self.steps.iter().find(|s| s.effect == effect)?;
        self.prediction_fit
            .as_ref()
            .and_then(|refined| refined.params.iter().find(|p| p.path == path))
            .or_else(|| step.params.iter().find(|p| p.path == path))
    }

    /// The model the diagnosis ends with: `model` with every effect found and the fitted
    /// values of its prediction-error fit (the last step's where there is none, the baseline's
    /// fit when no effect was found), and those values.
    pub fn model_with_effects(
        &self,
        model: &Params,
        record: &Record,
    ) -> Result<(Params, Vec<FittedParam>), IdentifyError> {
        let fitted = match &self.prediction_fit {
            Some(refined) => refined.params.clone(),
            None if self.final_params.is_empty() => self.baseline_params.clone(),
            None => self.final_params.clone(),
        };
        let params = with_fitted(model, record, &self.effects, &fitted)?;
        Ok((params, fitted))
    }

    /// The models a step could not tell apart: the effect it added and each runner-up in
    /// [`SelectionStep::cannot_tell_from`], each as `model` with the effects found before the
    /// step, its own, and its fitted values. Empty for a step that told its candidates apart
    /// (or one that does not exist).
    pub fn alike_models(
        &self,
        step: usize,
        model: &Params,
        record: &Record,
    ) -> Result<Vec<(EffectId, Params)>, IdentifyError> {
        let Some(chosen) = self.steps.get(step) else {
            return Ok(Vec::new());
        };
        if chosen.cannot_tell_from.is_empty() {
            return Ok(Vec::new());
        }
        let before = &self.effects[..step.min(self.effects.len())];
        let model_of = |effect: EffectId, fitted: &[FittedParam]| {
            let effects: Vec<EffectId> = before.iter().copied().chain([effect]).collect();
            with_fitted(model, record, &effects, fitted).map(|params| (effect, params))
        };
        let mut models = vec![model_of(chosen.effect, &chosen.params)?];
        for other in &chosen.cannot_tell_from {
            if let Some(candidate) = chosen.runners_up.iter().find(|c| c.effect == *other) {
                models.push(model_of(*other, &candidate.params)?);
            }
        }
        Ok(models)
    }
}

/// `model` with `effects` on and the `fitted` values of the parameters a fit of them frees.
fn with_fitted(
    model: &Params,
    record: &Record,
    effects: &[EffectId],
    fitted: &[FittedParam],
) -> Result<Params, IdentifyError> {
    let (mut params, mut free) = with_effects(model, effects, &record.rig)?;
    free.extend(observer_noise_free(model));
    for value in fitted {
        if let Some(param) = free.iter().find(|p| p.path == value.path) {
            param.set(&mut params, value.value);
        }
    }
    params.validate()?;
    Ok(params)
}

/// What a verdict adds when its strength ended on the bound of its search.
pub(crate) fn on_bound_note(strength: &FittedParam) -> String {
    let (side, bound) =
        if (strength.value - strength.lo).abs() < (strength.value - strength.hi).abs() {
            ("lower", strength.lo)
        } else {
            ("upper", strength.hi)
        };
    format!(
        "; but its strength ends on the {side} bound of its search ({} = {bound:.4e} {}): the \
         data do not fix it inside the range a plausible rig has, so the effect may stand in \
         for another one, the data may not determine its strength, or the rig's facts may be \
         wrong",
        strength.path, strength.unit
    )
}

/// The diagnosis in sentences: the first step's verdict (or why there is none), a strength on
/// its bound, effects the data cannot tell apart, the later steps, and the record's shortfalls
/// first.
pub(crate) fn summary(
    steps: &[SelectionStep],
    candidates: &[Candidate],
    on_bound: Option<&FittedParam>,
    informative: bool,
    shortfalls: &[Shortfall],
) -> String {
    let first = steps.first();
    let mut summary = match (first, candidates.first()) {
        (Some(step), _) => format!(
            "missing: {} ({}): adding it raises the fit from {:.1} % to {:.1} % (x) \
             and from {:.1} % to {:.1} % (φ), BIC score {:.0}",
            step.effect.label(),
            step.effect,
            step.before.fit_x,
            step.after.fit_x,
            step.before.fit_phi,
            step.after.fit_phi,
            step.score
        ),
        (None, Some(_)) if !informative => {
            "no verdict: the record cannot show a missing effect".into()
        }
        (None, Some(best)) => format!(
            "nothing significant is missing: the best candidate, {} ({}), scores {:.1} \
             (below {})",
            best.effect.label(),
            best.effect,
            best.score,
            VERDICT_SCORE
        ),
        (None, None) => "the model already has every candidate effect".into(),
    };
    if let Some(strength) = on_bound {
        summary.push_str(&on_bound_note(strength));
    }
    for step in steps {
        if !step.cannot_tell_from.is_empty() {
            let alike: Vec<String> = step
                .cannot_tell_from
                .iter()
                .map(|e| format!("{} ({e})", e.label()))
                .collect();
            let first_alike = step.cannot_tell_from[0];
            summary.push_str(&format!(
                "; the data cannot tell {} from {} (scores within {ALIKE_SCORE}): `pendulab \
                 design FILE --between {},{first_alike}` proposes the experiment that would \
                 separate them",
                step.effect,
                alike.join(", "),
                step.effect
            ));
        }
    }
    for step in steps.iter().skip(1) {
        summary.push_str(&format!(
            "; then {} ({}): x {:.1} → {:.1} %, φ {:.1} → {:.1} %, score {:.0}{}",
            step.effect.label(),
            step.effect,
            step.before.fit_x,
            step.after.fit_x,
            step.before.fit_phi,
            step.after.fit_phi,
            step.score,
            if step.on_bound {
                " (its strength on a bound)"
            } else {
                ""
            }
        ));
    }
    if !shortfalls.is_empty() {
        let words: Vec<&str> = shortfalls.iter().map(|s| s.words()).collect();
        summary = format!(
            "warning: the record carries too little information ({}); what follows cannot be trusted. {summary}",
            words.join("; ")
        );
    }
    summary
}

/// Where the thesis describes each candidate, and which signature in the residuals points to it.
pub(crate) fn signature_words(effect: EffectId, s: &Signatures) -> String {
    match effect {
        EffectId::DeadZone => format!(
            "position error with |V_c| < 0.15 V is {:.2} times that elsewhere (a dead zone \
             makes small voltages do nothing)",
            s.x_small_input_ratio
        ),
        EffectId::Backlash
        | EffectId::BacklashBeforeWorm
        | EffectId::WormSelfLocking
        | EffectId::CoulombFriction => format!(
            "position error just after a V_c reversal is {:.2} times that elsewhere (play, \
             the worm's lock and Coulomb friction all act when the drive reverses)",
            s.x_at_reversal_ratio
        ),
        EffectId::TireSlip | EffectId::BatterySag | EffectId::BatterySagPwm => format!(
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
        EffectId::ConstantForce => format!(
            "the command has a mean of {:.2} of its RMS (a cart pushed along the rail needs a \
             command that is not zero on average to stand)",
            s.vc_bias
        ),
        EffectId::Quantization | EffectId::SensorNoise => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_strength_on_its_bound_is_named_with_the_side_and_the_bound() {
        let strength = |value: f64| FittedParam {
            path: "effects.coulomb_friction.sliding_force_n".into(),
            value,
            std: None,
            unit: "N".into(),
            lo: 0.01,
            hi: 17.9,
            at_bound: true,
        };
        let upper = on_bound_note(&strength(17.9));
        assert!(
            upper.contains("upper bound") && upper.contains("1.7900e1 N"),
            "{upper}"
        );
        let lower = on_bound_note(&strength(0.01));
        assert!(
            lower.contains("lower bound") && lower.contains("1.0000e-2 N"),
            "{lower}"
        );
    }
}
