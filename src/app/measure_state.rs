//! The model-versus-measurement workspace's model (no egui): the loaded record, the model as
//! it grows effect by effect, the comparison, the residual analysis, the effect ledger with its
//! history, the running fit, diagnosis or design (stepped within a frame budget), the mystery-cart
//! lab, the rig files are read on, and the replay of a record's own experiment.

use crate::control::StatedGains;
use crate::effects::EffectId;
use crate::identify::design::{DesignSearch, Found};
use crate::identify::diagnose::{ranking_by_prediction, DiagnoseSession, Diagnosis};
use crate::identify::fit::{effect_free_on, white_box_free, FitOptions, FitSession, FittedParam};
use crate::identify::generate::{generate, MysteryCart};
use crate::identify::oe::{compare_oe, OeComparison};
use crate::identify::predict::{horizon_samples, Fits, Prediction, CURVE_HORIZONS_SECS};
use crate::identify::replay::{replay, Replay};
use crate::identify::residuals::{analyse, ResidualAnalysis};
use crate::identify::segment::segment_predict;
use crate::identify::{white_box_model, CANDIDATES};
use crate::measurement::{ColumnMapping, Record};
use crate::params::Params;
use crate::rig::Rig;

use super::workers::{Helpers, Wake};

pub mod cross_validation;
pub mod curve;
mod design;
mod work;

/// Where the bundled real run came from, as the workspace names it.
pub const REAL_RUN_SOURCE: &str = "ENME403 lab cart, University of Canterbury, 2019-05-08 \
                                   (mcdiarmid/enme403-control-systems-lab)";

/// Length of a bundled mystery cart's record, s: the 20 s at 100 Hz the diagnosis is
/// benchmarked on.
pub const MYSTERY_SECONDS: f64 = 20.0;

/// What the user asks of the workspace.
#[derive(Clone, Debug, PartialEq)]
pub enum MeasureCommand {
    /// A measurement file's text (dropped, picked or read), with its name and column mapping.
    LoadCsv {
        name: String,
        text: String,
        mapping: ColumnMapping,
    },
    /// A bundled mystery cart: `hidden` secret, `seed` for its parameters and run.
    LoadMystery { hidden: Option<EffectId>, seed: u64 },
    /// Add or remove an effect from the model (at its current strength).
    SetEffect(EffectId, bool),
    /// Fit the white-box parameters and the strengths of the model's effects.
    Fit,
    /// Rank the effects the model lacks.
    Diagnose,
    /// Rank a diagnosis's candidates by the true prediction (`true`) or the segment fit.
    RankByPrediction(bool),
    /// Stop the running fit or diagnosis (the model keeps its last values).
    Cancel,
    /// Prediction horizon, s.
    SetHorizon(f64),
    /// Back to the white-box model of chapter 4.
    ResetModel,
    /// The student's answer to the mystery-cart lab.
    Guess(Option<EffectId>),
    /// Fit the black-box ARX and output-error models of chapter 5 for comparison.
    FitBlackBox,
    /// Something to tell the user in the workspace (a file that did not arrive).
    Report(String),
    /// The user has read the message.
    DismissMessage,
    /// Read the files opened from now on on this built-in rig (`thesis`, `enme403`).
    SetRig(String),
    /// Read the files opened from now on on this rig (a rig file), shown by `name`.
    UseRig { name: String, rig: Box<Rig> },
    /// The bundled real run's text (`files::fetch_real_run`), read on its rig.
    LoadRealRun(String),
    /// Replay the record's experiment (its stated gains and reference) on the model.
    Replay,
    /// Replay it with these gains in place of the stated ones: what the cart would have done.
    ReplayWithGains(Vec<StatedGains>),
    /// Judge the model on this stretch of the loaded record (the model stays).
    UseStretch(Stretch),
    /// Make the model's file (the CLI's model JSON) for the app to save.
    SaveModel,
    /// A saved model's text, with its file's name, to be judged on the record in use.
    LoadModel { name: String, text: String },
    /// Hand the model to the simulator, under the record's stated controller when it has one.
    RunInSimulator,
    /// Search the experiment that tells the effect a diagnosis step added from `other`, one
    /// it could not tell it from (`pendulab design`).
    Design { step: usize, other: EffectId },
    /// Hand the first of the two models, under the designed excitation, to the simulator.
    DesignInSimulator,
}

/// The workspace's model made ready for the simulator ([`MeasureCommand::RunInSimulator`]):
/// its rig with the fitted facts marked, and its configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelForSimulator {
    /// What the simulator's Rig panel calls it.
    pub name: String,
    pub rig: Rig,
    pub params: Params,
    /// Whether `params` carry the record's stated controller and reference (otherwise the
    /// simulator keeps its own controller).
    pub with_record_controller: bool,
}

/// The stretch of the loaded record the model is judged on: fit on one half, judge on the
/// other (`cross_validation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Stretch {
    #[default]
    Whole,
    FirstHalf,
    SecondHalf,
}

/// Where the model in the workspace came from, when it was loaded from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedModel {
    /// The file it was loaded from.
    pub name: String,
    pub fitted_on: crate::identify::saved::FittedOn,
    /// How many values its fit estimated.
    pub fitted_count: usize,
}

/// Orders (n_a or n_f, n_b, n_k) and resampling of the workspace's black boxes: fourth order
/// at 20 ms, as the CLI's `compare` (two poles each for the cart and the stick, Table 4.1).
pub const BLACK_BOX_ORDERS: (usize, usize, usize) = (4, 4, 1);
pub const BLACK_BOX_DECIMATION: usize = 2;

/// One line of the ledger's history: what was done and the segment fits after it (what the
/// fit and the diagnosis minimise, so the error visibly falls as effects are added).
#[derive(Clone, Debug, PartialEq)]
pub struct LedgerEntry {
    pub label: String,
    pub fits: Fits,
}

/// A running job, stepped once a frame.
pub enum Job {
    Fit(Box<FitSession>),
    Diagnose(Box<DiagnoseSession>),
    /// The search for the experiment that tells two models apart, and what they are.
    Design(Box<(DesignSearch, DesignPair)>),
}

/// The two models a design tells apart: each effect and its model, the step's first.
#[derive(Clone, Debug)]
pub struct DesignPair {
    pub effects: [EffectId; 2],
    pub first_model: Params,
}

/// A finished design: the two models and what the search found.
#[derive(Clone, Debug)]
pub struct DesignOutcome {
    pub pair: DesignPair,
    pub found: Found,
}

/// The workspace. Read through its accessors; changed only by [`MeasureState::apply`] (and
/// the frame's work, [`MeasureState::tick`]).
pub struct MeasureState {
    record: Option<Record>,
    source: String,
    model: Params,
    horizon_secs: f64,
    /// Whether the next diagnosis ranks by the true prediction ([`ranking_by_prediction`]).
    rank_by_prediction: bool,
    prediction: Option<Prediction>,
    analysis: Option<ResidualAnalysis>,
    /// The φ residual of the model before its last change, drawn behind the present one.
    ghost_residual: Option<Vec<f64>>,
    /// The φ residual plot's half-range, rad: set by the record's first analysis (the white
    /// box's) and kept while effects are added, so that the error's fall shows.
    residual_scale_rad: Option<f64>,
    fits: Option<Fits>,
    /// The segment fit of the current model (each segment's start fitted to its own data).
    segment_fits: Option<Fits>,
    /// The fits at the horizon, pooled over grids of restarts, and at 0.05 to 2 s (how fast
    /// the model leaves the data), a grid at a time by [`MeasureState::tick`] after a change.
    curve: curve::Curve,
    ledger: Vec<LedgerEntry>,
    job: Option<Job>,
    diagnosis: Option<Diagnosis>,
    /// The model the last diagnosis started from (its steps add effects to it).
    diagnosed_from: Option<Params>,
    /// The last experiment designed between two models a diagnosis could not tell apart.
    design: Option<DesignOutcome>,
    /// The loaded mystery cart's secret, for the lab's check.
    mystery: Option<MysteryCart>,
    lab_verdict: Option<String>,
    /// The black-box comparison of the loaded record, once asked for, at its horizon.
    black_box: Option<OeComparison>,
    message: Option<String>,
    /// The rig files are read on (a built-in one, or a rig file), and its name.
    rig_name: String,
    rig: Rig,
    /// The replay of the record's experiment, once asked for, with the gains it ran.
    replay: Option<(Replay, Vec<StatedGains>)>,
    /// The record as loaded; `record` is the stretch of it in use.
    whole: Option<Record>,
    stretch: Stretch,
    /// The values the last fit estimated (or the loaded model's), for its saved file.
    fitted: Vec<FittedParam>,
    /// The loaded model's file and what it was fitted on, until the model changes otherwise.
    loaded_model: Option<LoadedModel>,
    /// The model's file, made and waiting for the app to save it.
    model_file: Option<(String, String)>,
    /// The model made ready for the simulator, waiting for the app to hand it over.
    for_simulator: Option<ModelForSimulator>,
    /// What does a diagnosis's work away from the frame, started by the first one.
    helpers: Option<Helpers>,
    /// What the helpers call to have the app draw a frame ([`MeasureState::set_wake`]).
    wake: Option<Wake>,
}

impl Default for MeasureState {
    fn default() -> Self {
        Self {
            record: None,
            source: String::new(),
            model: Params::default(),
            horizon_secs: FitOptions::default().horizon_secs,
            rank_by_prediction: true,
            prediction: None,
            analysis: None,
            ghost_residual: None,
            residual_scale_rad: None,
            fits: None,
            segment_fits: None,
            curve: curve::Curve::default(),
            ledger: Vec::new(),
            job: None,
            diagnosis: None,
            diagnosed_from: None,
            design: None,
            mystery: None,
            lab_verdict: None,
            black_box: None,
            message: None,
            rig_name: "thesis".into(),
            rig: Rig::thesis(),
            replay: None,
            whole: None,
            stretch: Stretch::Whole,
            fitted: Vec::new(),
            loaded_model: None,
            model_file: None,
            for_simulator: None,
            helpers: None,
            wake: None,
        }
    }
}

impl MeasureState {
    /// The loaded record.
    pub fn record(&self) -> Option<&Record> {
        self.record.as_ref()
    }

    /// Where the record came from (a file's name, a mystery cart).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The model compared with the record: the white box and the effects added to it.
    pub fn model(&self) -> &Params {
        &self.model
    }

    /// The prediction horizon, s.
    pub fn horizon_secs(&self) -> f64 {
        self.horizon_secs
    }

    /// Whether the next diagnosis ranks by the true prediction.
    pub fn rank_by_prediction(&self) -> bool {
        self.rank_by_prediction
    }

    /// The model's prediction of the record at the horizon.
    pub fn prediction(&self) -> Option<&Prediction> {
        self.prediction.as_ref()
    }

    /// The residuals' analysis of that prediction.
    pub fn analysis(&self) -> Option<&ResidualAnalysis> {
        self.analysis.as_ref()
    }

    /// The φ residual before the model's last change, when there was one for this record.
    pub fn ghost_residual(&self) -> Option<&[f64]> {
        self.ghost_residual.as_deref()
    }

    /// The φ residual plot's fixed half-range, rad, once the record has been analysed.
    pub fn residual_scale_rad(&self) -> Option<f64> {
        self.residual_scale_rad
    }

    /// The true prediction's fits (the state at each restart from the data before it, the
    /// whole record's before a stretch): one grid of restarts just after a change, then pooled
    /// over grids as `pendulab compare` pools them once the next frames have predicted them.
    pub fn fits(&self) -> Option<Fits> {
        self.fits
    }

    /// The segment fit's fits (each segment's start fitted to its own data; not a prediction).
    pub fn segment_fits(&self) -> Option<Fits> {
        self.segment_fits
    }

    /// The fits at horizons of 0.05 to 2 s and the driven angle, as far as they are computed.
    pub fn curve(&self) -> &curve::Curve {
        &self.curve
    }

    /// The effect ledger: what was done to the model and the fits after each step.
    pub fn ledger(&self) -> &[LedgerEntry] {
        &self.ledger
    }

    /// The fit or diagnosis under way.
    pub fn job(&self) -> Option<&Job> {
        self.job.as_ref()
    }

    /// The last diagnosis.
    pub fn diagnosis(&self) -> Option<&Diagnosis> {
        self.diagnosis.as_ref()
    }

    /// The last experiment designed to tell two look-alike models apart.
    pub fn design(&self) -> Option<&DesignOutcome> {
        self.design.as_ref()
    }

    /// The loaded mystery cart's secret.
    pub fn mystery(&self) -> Option<&MysteryCart> {
        self.mystery.as_ref()
    }

    /// The mystery-cart lab's verdict on the last answer.
    pub fn lab_verdict(&self) -> Option<&str> {
        self.lab_verdict.as_deref()
    }

    /// The black-box comparison, once asked for.
    pub fn black_box(&self) -> Option<&OeComparison> {
        self.black_box.as_ref()
    }

    /// The last refusal or report.
    pub fn message(&self) -> Option<&str> {
        self.message.as_deref()
    }

    /// The name of the rig files are read on (a built-in rig's, or a rig file's).
    pub fn rig_name(&self) -> &str {
        &self.rig_name
    }

    /// The replay of the record's experiment and the gains it ran with, once asked for.
    pub fn replay(&self) -> Option<&(Replay, Vec<StatedGains>)> {
        self.replay.as_ref()
    }

    /// The stretch of the record the model is judged on.
    pub fn stretch(&self) -> Stretch {
        self.stretch
    }

    /// The loaded model's file and what it was fitted on, while it is the model.
    pub fn loaded_model(&self) -> Option<&LoadedModel> {
        self.loaded_model.as_ref()
    }

    /// Whether the model has fitted values to save.
    pub fn has_fitted(&self) -> bool {
        !self.fitted.is_empty()
    }

    /// The model's file (name and JSON) made by [`MeasureCommand::SaveModel`], for the app to
    /// save; taken once.
    pub fn take_model_file(&mut self) -> Option<(String, String)> {
        self.model_file.take()
    }

    /// The model made ready for the simulator by [`MeasureCommand::RunInSimulator`]; taken
    /// once.
    pub fn take_for_simulator(&mut self) -> Option<ModelForSimulator> {
        self.for_simulator.take()
    }

    fn options(&self) -> FitOptions {
        FitOptions {
            horizon_secs: self.horizon_secs,
            ..FitOptions::default()
        }
    }

    /// Applies a command. A bad file or an impossible request leaves everything as it was and
    /// says why in `message`.
    pub fn apply(&mut self, command: MeasureCommand) {
        match command {
            MeasureCommand::LoadCsv {
                name,
                text,
                mapping,
            } => match Record::from_csv_on(&text, &mapping, &self.rig) {
                Ok(record) => {
                    self.load(record, name);
                    self.mystery = None;
                }
                Err(error) => self.message = Some(format!("{name} not loaded: {error}")),
            },
            MeasureCommand::SetRig(name) => match Rig::built_in(&name) {
                Ok(rig) => {
                    self.rig_name = name;
                    self.rig = rig;
                }
                Err(error) => self.message = Some(error.to_string()),
            },
            MeasureCommand::UseRig { name, rig } => {
                self.rig_name = name;
                self.rig = *rig;
            }
            MeasureCommand::LoadRealRun(text) => {
                let loaded = Rig::built_in("enme403")
                    .map_err(|e| e.to_string())
                    .and_then(|rig| {
                        Record::from_csv_on(&text, &ColumnMapping::default(), &rig)
                            .map(|record| (rig, record))
                            .map_err(|e| e.to_string())
                    });
                match loaded {
                    Ok((rig, record)) => {
                        self.rig_name = "enme403".into();
                        self.rig = rig;
                        self.load(record, REAL_RUN_SOURCE.into());
                        self.mystery = None;
                    }
                    Err(error) => self.message = Some(format!("the real run not loaded: {error}")),
                }
            }
            MeasureCommand::Replay => {
                let stated = self
                    .record
                    .as_ref()
                    .map(|r| r.state_feedback.clone())
                    .unwrap_or_default();
                self.run_replay(stated);
            }
            MeasureCommand::ReplayWithGains(gains) => self.run_replay(gains),
            MeasureCommand::UseStretch(stretch) => self.use_stretch(stretch),
            MeasureCommand::SaveModel => self.prepare_model_file(),
            MeasureCommand::LoadModel { name, text } => self.load_model(name, &text),
            MeasureCommand::RunInSimulator => self.prepare_for_simulator(),
            MeasureCommand::Design { step, other } => self.start_design(step, other),
            MeasureCommand::DesignInSimulator => self.prepare_design_for_simulator(),
            MeasureCommand::LoadMystery { hidden, seed } => {
                match generate(hidden, seed, MYSTERY_SECONDS) {
                    Ok((cart, record)) => {
                        self.load(record, format!("mystery cart #{seed}"));
                        self.mystery = Some(cart);
                    }
                    Err(error) => self.message = Some(format!("mystery cart not made: {error}")),
                }
            }
            MeasureCommand::SetEffect(effect, enabled) => {
                if !CANDIDATES.contains(&effect) {
                    self.message = Some(format!("{} is part of every model", effect.label()));
                    return;
                }
                self.job = None;
                self.model.effects.set_enabled(effect, enabled);
                self.refresh();
                let sign = if enabled { "+" } else { "−" };
                self.push_ledger(format!("{sign} {}", effect.label()));
            }
            MeasureCommand::Fit => self.start_fit(),
            MeasureCommand::RankByPrediction(on) => self.rank_by_prediction = on,
            MeasureCommand::Diagnose => match &self.record {
                Some(record) => match DiagnoseSession::new(&self.model, record, &{
                    if self.rank_by_prediction {
                        ranking_by_prediction()
                    } else {
                        self.options()
                    }
                }) {
                    Ok(session) => {
                        self.start_helpers();
                        self.diagnosis = None;
                        self.design = None;
                        self.diagnosed_from = Some(self.model.clone());
                        self.job = Some(Job::Diagnose(Box::new(session)));
                    }
                    Err(error) => self.message = Some(format!("cannot diagnose: {error}")),
                },
                None => self.message = Some("load a measurement first".into()),
            },
            MeasureCommand::Cancel => self.job = None,
            MeasureCommand::SetHorizon(secs) => {
                if secs.is_finite() && (0.02..=5.0).contains(&secs) {
                    self.horizon_secs = secs;
                    self.refresh();
                } else {
                    self.message = Some(format!("a horizon of {secs} s is outside 0.02 to 5 s"));
                }
            }
            MeasureCommand::ResetModel => {
                if let Some(record) = &self.record {
                    self.model = white_box_model(record);
                    self.fitted.clear();
                    self.loaded_model = None;
                    self.job = None;
                    self.refresh();
                    self.push_ledger("white box (chapter 4)".into());
                }
            }
            MeasureCommand::FitBlackBox => match &self.record {
                Some(record) => {
                    match compare_oe(
                        record,
                        BLACK_BOX_ORDERS,
                        BLACK_BOX_DECIMATION,
                        self.horizon_secs,
                    ) {
                        Ok(comparison) => self.black_box = Some(comparison),
                        Err(error) => self.message = Some(format!("black boxes: {error}")),
                    }
                }
                None => self.message = Some("load a measurement first".into()),
            },
            MeasureCommand::Guess(guess) => {
                self.lab_verdict = self.mystery.as_ref().map(|cart| {
                    let name = |e: Option<EffectId>| e.map_or("no hidden effect", |e| e.label());
                    if guess == cart.hidden {
                        format!("Right: the cart had {}.", name(cart.hidden))
                    } else {
                        format!("Not {}: look again at the residuals.", name(guess))
                    }
                });
            }
            MeasureCommand::Report(message) => self.message = Some(message),
            MeasureCommand::DismissMessage => self.message = None,
        }
    }

    fn load(&mut self, record: Record, name: String) {
        self.model = white_box_model(&record);
        self.whole = Some(record.clone());
        self.record = Some(record);
        self.stretch = Stretch::Whole;
        self.fitted.clear();
        self.loaded_model = None;
        self.source = name;
        self.forget_results();
        self.lab_verdict = None;
        self.ledger.clear();
        self.message = None;
        self.refresh();
        self.push_ledger("white box (chapter 4)".into());
    }

    /// Forgets what was worked out on the record in use (for a new record or stretch): the
    /// running job, the diagnosis and its design, the black boxes, the replay, and the residual analysis with
    /// its scale and ghost.
    fn forget_results(&mut self) {
        self.job = None;
        self.diagnosis = None;
        self.design = None;
        self.black_box = None;
        self.replay = None;
        self.analysis = None;
        self.ghost_residual = None;
        self.residual_scale_rad = None;
    }

    /// Replays the record's experiment on the model with `gains` in place of the stated ones
    /// (the same times, lines and filters); a record that states none gets the replay's error.
    fn run_replay(&mut self, gains: Vec<StatedGains>) {
        let Some(record) = &self.record else {
            self.message = Some("load a measurement first".into());
            return;
        };
        let mut trial = record.clone();
        if !gains.is_empty() {
            trial.state_feedback = gains.clone();
        }
        match replay(&self.model, &trial, 0) {
            Ok(replayed) => self.replay = Some((replayed, trial.state_feedback)),
            Err(error) => self.message = Some(format!("cannot replay: {error}")),
        }
    }

    fn push_ledger(&mut self, label: String) {
        if let Some(fits) = self.segment_fits {
            self.ledger.push(LedgerEntry { label, fits });
        }
    }

    fn start_fit(&mut self) {
        let Some(record) = &self.record else {
            self.message = Some("load a measurement first".into());
            return;
        };
        let mut free = Vec::new();
        for effect in CANDIDATES {
            if self.model.effects.is_enabled(effect) {
                if let Ok(strength) = effect_free_on(effect, &self.model) {
                    free.extend(strength);
                }
            }
        }
        free.extend(white_box_free(&record.rig));
        match FitSession::new(&self.model, &free, record, &self.options()) {
            Ok(session) => self.job = Some(Job::Fit(Box::new(session))),
            Err(error) => self.message = Some(format!("cannot fit: {error}")),
        }
    }

    /// Recomputes the comparison and the residual analysis of the current model.
    pub fn refresh(&mut self) {
        let Some(record) = &self.record else {
            return;
        };
        let horizon = horizon_samples(record, self.horizon_secs);
        self.segment_fits = segment_predict(&self.model, record, horizon)
            .ok()
            .map(|segments| segments.fits(record));
        // One observer run along the stretch and its past serves the prediction here and the
        // pooled figures and the curve in the next frames.
        let mut curve = curve::Curve::default();
        match self.stretch_predictor() {
            Ok((predictor, with_past, first)) => {
                let prediction = predictor.predict_after(&with_past, first, horizon);
                curve = curve::Curve::after_change(
                    (predictor, with_past, first),
                    self.horizon_secs,
                    &CURVE_HORIZONS_SECS,
                );
                self.fits = Some(prediction.fits(record));
                let analysis = analyse(record, &prediction);
                if self.residual_scale_rad.is_none() {
                    self.residual_scale_rad = residual_scale(&analysis);
                }
                self.ghost_residual = self.analysis.take().map(|a| a.phi.residual);
                self.analysis = Some(analysis);
                self.prediction = Some(prediction);
            }
            Err(error) => self.message = Some(format!("the model cannot predict: {error}")),
        }
        // A replay on show follows the model.
        if let Some((_, gains)) = self.replay.take() {
            self.run_replay(gains);
        }
        self.curve = curve;
    }
}

/// The φ residual plot's half-range for a first analysis, rad: a tenth above the largest
/// residual, and at least the 99 % band's; `None` for residuals that are not finite or zero.
fn residual_scale(analysis: &ResidualAnalysis) -> Option<f64> {
    let largest =
        analysis.phi.residual.iter().fold(
            0.0_f64,
            |m, r| if r.is_finite() { m.max(r.abs()) } else { m },
        );
    let scale = (1.1 * largest).max(analysis.phi.band);
    (scale.is_finite() && scale > 0.0).then_some(scale)
}
