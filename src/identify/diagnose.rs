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
//! moves the strength and the white-box parameters together; it does so again from the model
//! as given with the same strength, and the better of the two fits stands (the strength trades
//! against the white-box parameters, and the cost has more than one valley).

use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::fit::{
    effect_free_on, white_box_free, FitOptions, FitResult, FitSession, FittedParam, FreeParam,
    Weighting, STEP_SAMPLE_RUNS,
};
use super::information::Shortfall;
use super::predict::{horizon_samples, Fits};
use super::residuals::{analyse, Signatures};
use super::segment::SegmentRun;
use super::{IdentifyError, CANDIDATES};

/// Score over which a candidate is named: a BIC difference of 10.
pub const VERDICT_SCORE: f64 = 10.0;
/// Grid points over a strength parameter's bounds before the local search.
const GRID_POINTS: usize = 6;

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
    /// The sample time the fits ran at, s: the record's, or a multiple of it
    /// ([`fit_decimation`]).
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
    /// The verdict in a sentence.
    pub summary: String,
}

impl Diagnosis {
    /// The model the diagnosis ends with: `model` with the verdict's effect and its fitted
    /// values (the baseline's fit when there is no verdict), and those values.
    pub fn model_with_verdict(
        &self,
        model: &Params,
        record: &Record,
    ) -> Result<(Params, Vec<FittedParam>), IdentifyError> {
        let mut params = model.clone();
        let mut free = white_box_free(&record.rig);
        let fitted = match self
            .verdict
            .and_then(|v| self.candidates.iter().find(|c| c.effect == v))
        {
            Some(best) => {
                params.effects.set_enabled(best.effect, true);
                free.extend(effect_free_on(best.effect, model)?);
                best.params.clone()
            }
            None => self.baseline_params.clone(),
        };
        for value in &fitted {
            if let Some(param) = free.iter().find(|p| p.path == value.path) {
                param.set(&mut params, value.value);
            }
        }
        params.validate()?;
        Ok((params, fitted))
    }
}

/// What a verdict adds when its strength ended on the bound of its search.
fn on_bound_note(strength: &FittedParam) -> String {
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

/// The slowest rate a diagnosis fits at, s: the thesis's 10 ms, at which every candidate is
/// tested on our generator's carts (`tests/identify.rs`), with RK4 steps of 3.3 ms inside a
/// sample; an upright pendulum's unstable pole (4 to 5 rad/s) and a drive's time constants
/// (25 ms and longer) span many samples there.
pub const FIT_SAMPLE_TIME_SECS: f64 = 0.01;

/// The decimation a diagnosis of `record` fits at: the largest whole factor whose coarse
/// sample time is at most [`FIT_SAMPLE_TIME_SECS`] (10 for a 1 kHz record, 1 at 10 ms and
/// slower). The fits and scores are those of the coarse record; `compare` judges the
/// resulting model at the full rate.
pub fn fit_decimation(record: &Record) -> usize {
    ((FIT_SAMPLE_TIME_SECS / record.sample_time_secs) + 1e-9)
        .floor()
        .max(1.0) as usize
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
        EffectId::ConstantForce => format!(
            "the command has a mean of {:.2} of its RMS (a cart pushed along the rail needs a \
             command that is not zero on average to stand)",
            s.vc_bias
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
    let mut session = DiagnoseSession::new(model, record, options)?;
    while session.step()? {}
    session
        .diagnosis()
        .cloned()
        .ok_or_else(|| IdentifyError::NotConverged("the diagnosis did not finish".into()))
}

/// A diagnosis in progress, a small piece of work per [`DiagnoseSession::step`]:
/// [`STEP_SAMPLE_RUNS`] of a grid point's prediction or of a fit's.
pub struct DiagnoseSession {
    /// The model as given, before the baseline's fit: each candidate's second start.
    model: Params,
    /// The white-box parameters every fit estimates (the record's rig's, see
    /// [`white_box_free`]).
    free: Vec<FreeParam>,
    record: Record,
    options: FitOptions,
    weighting: Weighting,
    stage: Stage,
    baseline: Option<Baseline>,
    pending: Vec<EffectId>,
    candidates: Vec<Candidate>,
    diagnosis: Option<Diagnosis>,
    /// How the record as given falls short ([`super::information`]).
    shortfalls: Vec<Shortfall>,
    /// Work of the finished fits and grid points, sample-runs (see [`DiagnoseSession::sample_runs`]).
    sample_runs: usize,
}

struct Baseline {
    result: FitResult,
    bic: f64,
    n_eff: f64,
    signatures: Signatures,
}

enum Stage {
    Baseline(Box<FitSession>),
    /// Trying strengths of `effect` on a grid: `point` of [`GRID_POINTS`], its prediction
    /// `run` under way, the `best` (cost, strength) so far.
    Grid {
        effect: EffectId,
        start: Box<Params>,
        point: usize,
        run: Option<Box<SegmentRun>>,
        best: (f64, f64),
    },
    /// Fitting `effect` from the baseline's fit (`first` still `None`), then from the model
    /// as given (`second_start` taken, `first` the first start's result).
    Fitting {
        effect: EffectId,
        session: Box<FitSession>,
        second_start: Option<Box<Params>>,
        first: Option<Box<FitResult>>,
    },
    Done,
}

impl DiagnoseSession {
    /// A diagnosis of `record`, fitted at the rate [`fit_decimation`] allows (every sample of
    /// a record at 10 ms or slower).
    pub fn new(
        model: &Params,
        record: &Record,
        options: &FitOptions,
    ) -> Result<Self, IdentifyError> {
        let shortfalls = super::information::shortfalls(record, model);
        let factor = fit_decimation(record);
        let (model, record) = if factor > 1 {
            let coarse = record
                .decimated(factor)
                .map_err(|e| IdentifyError::Model(format!("the record at a lower rate: {e}")))?;
            let mut coarse_model = model.clone();
            coarse_model.interface.sample_time_secs = coarse.sample_time_secs;
            coarse_model.integration.steps_per_sample =
                crate::rig::integration_steps(coarse.sample_time_secs);
            (coarse_model, coarse)
        } else {
            (model.clone(), record.clone())
        };
        let (model, record) = (&model, &record);
        let free = white_box_free(&record.rig);
        let baseline = FitSession::new(model, &free, record, options)?;
        Ok(Self {
            model: model.clone(),
            free,
            record: record.clone(),
            options: options.clone(),
            weighting: Weighting::new(record),
            stage: Stage::Baseline(Box::new(baseline)),
            baseline: None,
            pending: CANDIDATES
                .into_iter()
                .filter(|e| !model.effects.is_enabled(*e) && model.motor.drive.has(*e))
                .rev()
                .collect(),
            candidates: Vec::new(),
            diagnosis: None,
            shortfalls,
            sample_runs: 0,
        })
    }

    /// What runs now, in words, and the mean fit of the model being fitted.
    pub fn progress(&self) -> (String, Option<f64>) {
        match &self.stage {
            Stage::Baseline(session) => (
                "fitting the baseline".into(),
                session.fits().map(|f| f.mean()),
            ),
            Stage::Grid { effect, .. } => (format!("trying strengths of {}", effect.label()), None),
            Stage::Fitting {
                effect,
                session,
                first,
                ..
            } => (
                format!(
                    "fitting with {}{}",
                    effect.label(),
                    if first.is_some() {
                        " (second start)"
                    } else {
                        ""
                    }
                ),
                session.fits().map(|f| f.mean()),
            ),
            Stage::Done => ("done".into(), None),
        }
    }

    /// Work done so far, sample-runs: samples integrated by the predictions, each run of the
    /// numerical sensitivities counted (one plain prediction of the record is its length).
    pub fn sample_runs(&self) -> usize {
        self.sample_runs
            + match &self.stage {
                Stage::Baseline(session) | Stage::Fitting { session, .. } => session.sample_runs(),
                Stage::Grid { run, .. } => run.as_ref().map_or(0, |r| r.sample_runs()),
                Stage::Done => 0,
            }
    }

    /// Candidates fitted so far, in the order they were fitted.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// The baseline's fits, once fitted.
    pub fn baseline_fits(&self) -> Option<Fits> {
        self.baseline.as_ref().map(|b| b.result.fits)
    }

    /// The finished diagnosis.
    pub fn diagnosis(&self) -> Option<&Diagnosis> {
        self.diagnosis.as_ref()
    }

    /// One piece of work. Returns whether more remains.
    pub fn step(&mut self) -> Result<bool, IdentifyError> {
        let stage = std::mem::replace(&mut self.stage, Stage::Done);
        self.stage = match stage {
            Stage::Baseline(mut session) => {
                if session.step() {
                    Stage::Baseline(session)
                } else {
                    self.sample_runs += session.sample_runs();
                    let result = session.result()?;
                    let n_eff =
                        (self.record.len() as f64 / result.correlation_time_samples).max(2.0);
                    let bic = bic(result.cost, result.residual_count, n_eff, self.free.len());
                    // The session's own prediction at the fitted parameters, same horizon.
                    let prediction = match session.prediction() {
                        Some(prediction) => prediction,
                        None => return Err(IdentifyError::NotConverged(result.termination)),
                    };
                    let signatures = analyse(&self.record, prediction).signatures;
                    self.baseline = Some(Baseline {
                        result,
                        bic,
                        n_eff,
                        signatures,
                    });
                    self.next_candidate()?
                }
            }
            Stage::Grid {
                effect,
                mut start,
                point,
                run,
                mut best,
            } => {
                let strength = effect_free_on(effect, &self.model)?;
                let main = strength[0];
                let value = main.at_fraction((point as f64 + 0.5) / GRID_POINTS as f64);
                let run = match run {
                    Some(run) => Some(run),
                    None => {
                        let mut trial = (*start).clone();
                        main.set(&mut trial, value);
                        let horizon = horizon_samples(&self.record, self.options.horizon_secs);
                        SegmentRun::new(&trial, &self.record, horizon)
                            .ok()
                            .map(Box::new)
                    }
                };
                // A point the model cannot predict is passed over; one under way goes on at
                // the next step.
                if let Some(mut run) = run {
                    if !run.advance(&self.record, None, STEP_SAMPLE_RUNS) {
                        self.stage = Stage::Grid {
                            effect,
                            start,
                            point,
                            run: Some(run),
                            best,
                        };
                        return Ok(true);
                    }
                    self.sample_runs += run.sample_runs();
                    let r = self.weighting.residuals_of(&run.finish(), &self.record);
                    let cost = r.norm_squared();
                    if cost.is_finite() && cost < best.0 {
                        best = (cost, value);
                    }
                }
                if point + 1 < GRID_POINTS {
                    Stage::Grid {
                        effect,
                        start,
                        point: point + 1,
                        run: None,
                        best,
                    }
                } else {
                    main.set(&mut start, best.1);
                    let mut second_start = self.model.clone();
                    second_start.effects.set_enabled(effect, true);
                    main.set(&mut second_start, best.1);
                    let mut free = strength;
                    free.extend(self.free.iter().copied());
                    let session = FitSession::new(&start, &free, &self.record, &self.options)?;
                    Stage::Fitting {
                        effect,
                        session: Box::new(session),
                        second_start: Some(Box::new(second_start)),
                        first: None,
                    }
                }
            }
            Stage::Fitting {
                effect,
                mut session,
                second_start,
                first,
            } => {
                if session.step() {
                    Stage::Fitting {
                        effect,
                        session,
                        second_start,
                        first,
                    }
                } else {
                    self.sample_runs += session.sample_runs();
                    let result = session.result()?;
                    // The strength and the white-box parameters trade against each other
                    // (Coulomb against viscous friction, say), and the cost has more than one
                    // valley: the candidate is fitted from the baseline's fit and from the
                    // model as given, and keeps the better.
                    match second_start {
                        Some(start) => {
                            let free = effect_free_on(effect, &self.model)?
                                .into_iter()
                                .chain(self.free.iter().copied())
                                .collect::<Vec<_>>();
                            let session =
                                FitSession::new(&start, &free, &self.record, &self.options)?;
                            self.stage = Stage::Fitting {
                                effect,
                                session: Box::new(session),
                                second_start: None,
                                first: Some(Box::new(result)),
                            };
                            return Ok(true);
                        }
                        None => {
                            let better = match first {
                                Some(first) if first.cost <= result.cost => *first,
                                _ => result,
                            };
                            self.add_candidate(effect, &better)?;
                        }
                    }
                    self.next_candidate()?
                }
            }
            Stage::Done => Stage::Done,
        };
        Ok(!matches!(self.stage, Stage::Done))
    }

    fn next_candidate(&mut self) -> Result<Stage, IdentifyError> {
        let Some(baseline) = &self.baseline else {
            return Ok(Stage::Done);
        };
        match self.pending.pop() {
            Some(effect) => {
                let strength = effect_free_on(effect, &self.model)?;
                let mut start = baseline.result.params.clone();
                start.effects.set_enabled(effect, true);
                let value = strength[0].value(&start);
                Ok(Stage::Grid {
                    effect,
                    start: Box::new(start),
                    point: 0,
                    run: None,
                    best: (f64::INFINITY, value),
                })
            }
            None => {
                self.finish();
                Ok(Stage::Done)
            }
        }
    }

    fn add_candidate(&mut self, effect: EffectId, fitted: &FitResult) -> Result<(), IdentifyError> {
        let Some(baseline) = &self.baseline else {
            return Ok(());
        };
        let k = self.free.len() + effect_free_on(effect, &self.model)?.len();
        let score = baseline.bic - bic(fitted.cost, fitted.residual_count, baseline.n_eff, k);
        self.candidates.push(Candidate {
            effect,
            fits: fitted.fits,
            params: fitted.fitted.clone(),
            score,
            converged: fitted.converged,
            physics: effect.physics().to_string(),
            signature: signature_words(effect, &baseline.signatures),
        });
        Ok(())
    }

    fn finish(&mut self) {
        let Some(baseline) = &self.baseline else {
            return;
        };
        let mut candidates = self.candidates.clone();
        candidates.sort_by(|a, b| b.score.total_cmp(&a.score));
        // A record without a moving command, or whose cart and stick both stand, shows no
        // effect: any "verdict" would be the fit of noise.
        let informative = !self.shortfalls.iter().any(|s| {
            matches!(s, Shortfall::ConstantCommand)
                || (matches!(s, Shortfall::CartStill)
                    && self.shortfalls.contains(&Shortfall::StickStill))
        });
        let verdict = candidates
            .first()
            .filter(|c| informative && c.score > VERDICT_SCORE)
            .map(|c| c.effect);
        let base = baseline.result.fits;
        // The strength is the candidate's first fitted parameter.
        let on_bound = verdict
            .and(candidates.first())
            .and_then(|best| best.params.first())
            .filter(|strength| strength.at_bound)
            .cloned();
        let mut summary = match (verdict, candidates.first()) {
            (Some(effect), Some(best)) => format!(
                "missing: {} ({effect}): adding it raises the fit from {:.1} % to {:.1} % (x) \
                 and from {:.1} % to {:.1} % (φ), BIC score {:.0}",
                effect.label(),
                base.fit_x,
                best.fits.fit_x,
                base.fit_phi,
                best.fits.fit_phi,
                best.score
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
            (None, None) | (Some(_), None) => "the model already has every candidate effect".into(),
        };
        if let Some(strength) = &on_bound {
            summary.push_str(&on_bound_note(strength));
        }
        if !self.shortfalls.is_empty() {
            let words: Vec<&str> = self.shortfalls.iter().map(|s| s.words()).collect();
            summary = format!(
                "warning: the record carries too little information ({}); what follows cannot be trusted. {summary}",
                words.join("; ")
            );
        }
        self.diagnosis = Some(Diagnosis {
            baseline: base,
            baseline_params: baseline.result.fitted.clone(),
            candidates,
            verdict,
            effective_samples: baseline.n_eff,
            horizon_secs: self.options.horizon_secs,
            verdict_on_bound: on_bound.is_some(),
            fit_sample_time_secs: self.record.sample_time_secs,
            shortfalls: self.shortfalls.clone(),
            summary,
        });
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
