//! The model-versus-measurement commands `fit`, `diagnose` and `generate`, and what they share
//! with `compare` ([`super::compare`]): a record's arguments, the rig, and the loading.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use crate::effects::EffectId;
use crate::identify::diagnose::diagnose;
use crate::identify::driven_pendulum::AngleSplit;
use crate::identify::fit::{fit, with_effects, Criterion, FitOptions};
use crate::identify::generate::{generate, generate_hiding};
use crate::identify::saved::SavedModel;
use crate::identify::starts::{fit_for_prediction, fit_for_replay};
use crate::identify::white_box_model;
use crate::measurement::{ColumnMapping, Record, MAX_FILE_BYTES};
use crate::params::Params;
use crate::rig::{Origin, Rig};

use super::config::{params_from_config_text, CliError};

/// A measurement file and how to read it.
#[derive(Debug, Args, Clone)]
pub struct RecordArgs {
    /// The measurement file (CSV: `t,vc,x,phi` with `# stick_length_m:` and `# sample_time_s:`).
    pub file: PathBuf,
    /// Column and unit mapping for other files: `t=time:ms,vc=u,x=pos:mm,phi=angle:deg`.
    #[arg(long)]
    pub columns: Option<String>,
    /// The rig the run was recorded on: a built-in rig (`thesis`, the default, or `enme403`)
    /// or a rig file of `key: value` lines. The file's `# key: value` header overrides it.
    #[arg(long)]
    pub rig: Option<String>,
    /// The model to compare: a model saved by `fit --save` or `diagnose --save` (of the same
    /// rig), or a configuration JSON. Default: the white-box model of the rig (chapter 4: rigid
    /// body, motor and gear with viscous friction, the rig's interface and sensor noise).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Use only this stretch of the record, s from its first sample: `0:12.3` (fit on one
    /// part, compare on another).
    #[arg(long, value_parser = parse_span)]
    pub span: Option<(f64, f64)>,
    /// `compare`: fit the black boxes on this stretch of the file instead of the record they
    /// are compared on (`--span 12.3:24.6 --black-box-span 0:12.3`: both models fitted on the
    /// first half, both judged on the second).
    #[arg(long, value_parser = parse_span)]
    pub black_box_span: Option<(f64, f64)>,
    /// Prediction horizon, s.
    #[arg(long, default_value_t = 0.5)]
    pub horizon_secs: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args, Clone)]
pub struct FitArgs {
    #[command(flatten)]
    pub record: RecordArgs,
    /// Effects to add to the model and fit with the white-box parameters, comma separated.
    #[arg(long, value_delimiter = ',')]
    pub effects: Vec<String>,
    /// Save the fitted model here (JSON, for `compare --model` on another run).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// The error the fit minimizes: `segment_fit` (each segment from a start fitted to its own
    /// data) or `prediction` (that fit first, then the true prediction from the model's
    /// observer 0.1 s ahead, with the observer's noise levels fitted too: the model for
    /// predicting another run), or `replay` (the record's own experiment replayed on the model,
    /// the closed loop's free run under the gains and reference the record states: the model
    /// for `replay`).
    #[arg(long, default_value = "segment_fit", value_parser = parse_criterion)]
    pub criterion: Criterion,
}

fn parse_criterion(text: &str) -> Result<Criterion, String> {
    match text {
        "segment_fit" => Ok(Criterion::SegmentFit),
        "prediction" => Ok(Criterion::Prediction),
        "replay" => Ok(Criterion::Replay),
        _ => Err(format!(
            "`{text}` is not a criterion: segment_fit, prediction or replay"
        )),
    }
}

#[derive(Debug, Args, Clone)]
pub struct DiagnoseArgs {
    #[command(flatten)]
    pub record: RecordArgs,
    /// Save the model with the effect found (the baseline when none) here (JSON).
    #[arg(long)]
    pub save: Option<PathBuf>,
    /// What ranks the candidates: `prediction` (the true prediction 0.1 s ahead, from the
    /// model's observer: it finds the frictions and sags the segment fit's start states take
    /// up) or `segment_fit` (each segment from a start fitted to its own data, over
    /// `--horizon-secs`: about half the time, and more of the sets hidden missed).
    #[arg(long, default_value = "prediction", value_parser = parse_ranking)]
    pub rank_by: Criterion,
}

fn parse_ranking(text: &str) -> Result<Criterion, String> {
    match parse_criterion(text)? {
        Criterion::Replay => Err("a diagnosis ranks by `segment_fit` or `prediction`".into()),
        criterion => Ok(criterion),
    }
}

/// `FROM:TO` in seconds.
fn parse_span(text: &str) -> Result<(f64, f64), String> {
    let (from, to) = text
        .split_once(':')
        .ok_or_else(|| format!("`{text}` is not FROM:TO (seconds)"))?;
    let number = |part: &str| {
        part.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{part}` in `{text}` is not a number of seconds"))
    };
    let (from, to) = (number(from)?, number(to)?);
    if !(from >= 0.0 && to > from && to.is_finite()) {
        return Err(format!("`{text}`: FROM must be at least 0 and below TO"));
    }
    Ok((from, to))
}

#[derive(Debug, Args, Clone)]
pub struct GenerateArgs {
    /// The hidden effect's id, several ids separated by commas (hidden at once), or `none`.
    #[arg(long)]
    pub hidden: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length of the record, s.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Where to write the measurement file.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the cart's secret (hidden effect, strength, parameters) as JSON here.
    #[arg(long)]
    pub answer: Option<PathBuf>,
}

fn io_error(path: &Path, error: impl std::fmt::Display) -> CliError {
    CliError::Io {
        path: path.display().to_string(),
        message: error.to_string(),
    }
}

/// The rig `--rig` names: a built-in rig by name, else a rig file.
pub(crate) fn rig_of(name_or_path: Option<&str>) -> Result<Rig, CliError> {
    let Some(name) = name_or_path else {
        return Ok(Rig::thesis());
    };
    if Rig::built_in_names().contains(&name) {
        return Rig::built_in(name).map_err(|e| io_error(Path::new(name), e));
    }
    let path = Path::new(name);
    let text = std::fs::read_to_string(path).map_err(|e| {
        io_error(
            path,
            format!(
                "{e} (not a built-in rig either: {})",
                Rig::built_in_names().join(", ")
            ),
        )
    })?;
    Rig::parse(&text, Origin::RigFile).map_err(|e| io_error(path, e))
}

pub(crate) fn load(args: &RecordArgs) -> Result<(Record, Params, FitOptions), CliError> {
    let loaded = load_for_compare(args)?;
    Ok((loaded.record, loaded.model, loaded.options))
}

/// What `compare` loads: [`load`]'s record (the `--span` of the file), model and options, the
/// record the black boxes are fitted on (`--black-box-span`, else the compared record itself),
/// and the file up to the span's end with where the span begins in it (the past the
/// predictions start from; the compared record itself without `--span`).
pub(crate) struct Loaded {
    pub record: Record,
    pub black_box_record: Record,
    pub with_past: (Record, usize),
    pub model: Params,
    pub options: FitOptions,
}

pub(crate) fn load_for_compare(args: &RecordArgs) -> Result<Loaded, CliError> {
    let mapping = match &args.columns {
        Some(text) => ColumnMapping::parse(text).map_err(|e| io_error(&args.file, e))?,
        None => ColumnMapping::default(),
    };
    let size = std::fs::metadata(&args.file)
        .map_err(|e| io_error(&args.file, e))?
        .len();
    if size > MAX_FILE_BYTES as u64 {
        return Err(io_error(
            &args.file,
            format!("{size} bytes is over the limit of {MAX_FILE_BYTES} bytes"),
        ));
    }
    let bytes = std::fs::read(&args.file).map_err(|e| io_error(&args.file, e))?;
    let text = String::from_utf8(bytes).map_err(|_| io_error(&args.file, "not UTF-8 text"))?;
    let rig = rig_of(args.rig.as_deref())?;
    let record = Record::from_csv_on(&text, &mapping, &rig).map_err(|e| io_error(&args.file, e))?;
    for warning in record.rig.warnings() {
        eprintln!("warning: {}: {warning}", args.file.display());
    }
    let black_box_record = match args.black_box_span {
        Some((from, to)) => Some(record.span(from, to).map_err(|e| io_error(&args.file, e))?),
        None => None,
    };
    let (record, with_past) = match args.span {
        Some((from, to)) => (
            record.span(from, to).map_err(|e| io_error(&args.file, e))?,
            record
                .span_with_past(from, to)
                .map_err(|e| io_error(&args.file, e))?,
        ),
        None => (record.clone(), (record, 0)),
    };
    let black_box_record = black_box_record.unwrap_or_else(|| record.clone());
    let model = match &args.model {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
            if SavedModel::is_saved_model(&text) {
                SavedModel::from_json(&text)
                    .and_then(|saved| saved.model_for(&record))
                    .map_err(|e| io_error(path, e))?
            } else {
                let mut params = params_from_config_text(&text)?;
                params.interface.sample_time_secs = record.sample_time_secs;
                params.validate()?;
                params
            }
        }
        None => white_box_model(&record),
    };
    for shortfall in crate::identify::information::shortfalls(&record, &model) {
        eprintln!("warning: {}: {}", args.file.display(), shortfall.words());
    }
    if !(args.horizon_secs.is_finite() && args.horizon_secs > 0.0) {
        return Err(CliError::BadDuration(args.horizon_secs));
    }
    let options = FitOptions {
        horizon_secs: args.horizon_secs,
        ..FitOptions::default()
    };
    Ok(Loaded {
        record,
        black_box_record,
        with_past,
        model,
        options,
    })
}

pub(crate) fn json_line(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    writeln!(out, "{}", serde_json::to_string(value)?)?;
    Ok(())
}

/// `pendulab fit`.
pub fn fit_command(args: &FitArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, model, options) = load(&args.record)?;
    let effects = args
        .effects
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|id| EffectId::from_id(id.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    let (model, free) = with_effects(&model, &effects, &record.rig)?;
    let result = match args.criterion {
        Criterion::SegmentFit => fit(&model, &free, &record, &options)?,
        Criterion::Prediction => fit_for_prediction(&model, &free, &record, &options)?,
        Criterion::Replay => fit_for_replay(&model, &free, &record, &options)?,
    };
    let noise = match &args.save {
        Some(path) => Some(save_model(
            path,
            &result.params,
            &result.fitted,
            &record,
            args.record.span,
            args.criterion != Criterion::Prediction,
        )?),
        None => None,
    };
    if args.record.json {
        return json_line(
            out,
            &json!({
                "params": result.fitted,
                "fit_x": result.fits.fit_x,
                "fit_phi": result.fits.fit_phi,
                "horizon_secs": options.horizon_secs,
                "converged": result.converged,
                "termination": result.termination,
                "history": result.history,
                "observer_noise": noise.map(|(force_n, torque_nm)| json!({
                    "cart_force_n": force_n,
                    "pivot_torque_nm": torque_nm,
                })),
            }),
        );
    }
    writeln!(
        out,
        "fit: x {:.1} %, phi {:.1} % ({})",
        result.fits.fit_x, result.fits.fit_phi, result.termination
    )?;
    for p in &result.fitted {
        let std = p
            .std
            .map_or("undetermined".to_string(), |s| format!("{s:.3e}"));
        let bound = if !p.at_bound {
            String::new()
        } else if (p.value - p.lo).abs() < (p.value - p.hi).abs() {
            format!(" (at its lower bound {:.4e}: the data want less)", p.lo)
        } else {
            format!(" (at its upper bound {:.4e}: the data want more)", p.hi)
        };
        writeln!(
            out,
            "  {} = {:.4e} ± {std} {}{bound}",
            p.path, p.value, p.unit
        )?;
    }
    if let Some((force_n, torque_nm)) = noise {
        let (how, ahead_secs) = match args.criterion {
            Criterion::SegmentFit | Criterion::Replay => (
                "on the same record after the fit",
                crate::identify::predict::NOISE_FIT_HORIZON_SECS,
            ),
            Criterion::Prediction => (
                "with the model",
                crate::identify::starts::PREDICTION_FIT_HORIZON_SECS,
            ),
        };
        writeln!(
            out,
            "observer noise, fitted {how} {ahead_secs:.2} s ahead: {force_n:.3e} N on the cart, {torque_nm:.3e} N m at the pivot"
        )?;
    }
    Ok(())
}

/// Writes a saved model, with its observer's noise fitted on the same record
/// ([`crate::identify::predict::fit_noise`]); a failure to write is an error the user sees.
/// Returns the noise levels fitted (N on the cart, N m at the pivot).
fn save_model(
    path: &Path,
    params: &Params,
    fitted: &[crate::identify::fit::FittedParam],
    record: &Record,
    span: Option<(f64, f64)>,
    fit_noise: bool,
) -> Result<(f64, f64), CliError> {
    let params = if fit_noise {
        crate::identify::predict::fit_noise(params, record)?
    } else {
        params.clone()
    };
    let text = SavedModel::new(&params, fitted, record, span)
        .to_json()
        .map_err(|e| io_error(path, e))?;
    std::fs::write(path, text + "\n").map_err(|e| io_error(path, e))?;
    Ok(crate::identify::observer::process_noise_levels(&params))
}

/// `pendulab diagnose`.
pub fn diagnose_command(args: &DiagnoseArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let save = &args.save;
    let rank_by = args.rank_by;
    let args = &args.record;
    let (record, model, options) = load(args)?;
    let options = match rank_by {
        // Its own horizon: the prediction-error fit's.
        Criterion::Prediction => crate::identify::diagnose::ranking_by_prediction(),
        _ => options,
    };
    let diagnosis = diagnose(&model, &record, &options)?;
    let found = diagnosis.model_with_effects(&model, &record)?;
    if let Some(path) = save {
        let (params, fitted) = &found;
        save_model(path, params, fitted, &record, args.span, true)?;
    }
    // When something else is missing: whether the angle's error is the cart's model's, by the
    // model with the effects found on the record at its full rate.
    let angle_split = diagnosis
        .remaining
        .filter(|remaining| remaining.something_else)
        .and_then(|_| AngleSplit::of(&found.0, &record));
    if args.json {
        return json_line(
            out,
            &json!({
                "baseline": diagnosis.baseline,
                "baseline_params": diagnosis.baseline_params,
                "candidates": diagnosis.candidates.iter().map(|c| json!({
                    "effect": c.effect.id(),
                    "fit_x": c.fits.fit_x,
                    "fit_phi": c.fits.fit_phi,
                    "params": c.params.iter().map(|p| (p.path.clone(), json!({"value": p.value, "std": p.std, "unit": p.unit}))).collect::<serde_json::Map<_, _>>(),
                    "score": c.score,
                    "converged": c.converged,
                    "physics": c.physics,
                    "signature": c.signature,
                })).collect::<Vec<_>>(),
                "verdict": diagnosis.verdict.map(|e| e.id()),
                "effects": diagnosis.effects.iter().map(|e| e.id()).collect::<Vec<_>>(),
                "steps": diagnosis.steps.iter().map(|s| json!({
                    "effect": s.effect.id(),
                    "before": s.before,
                    "after": s.after,
                    "score": s.score,
                    "on_bound": s.on_bound,
                    "runner_up": s.runners_up.first().map(|c| json!({"effect": c.effect.id(), "score": c.score})),
                    "cannot_tell_from": s.cannot_tell_from.iter().map(|e| e.id()).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
                "verdict_on_bound": diagnosis.verdict_on_bound,
                "fit_sample_time_secs": diagnosis.fit_sample_time_secs,
                "effective_samples": diagnosis.effective_samples,
                "horizon_secs": diagnosis.horizon_secs,
                "shortfalls": diagnosis.shortfalls,
                "rebased": diagnosis.rebased,
                "ranked_by": diagnosis.ranked_by,
                "prediction_fit": diagnosis.prediction_fit.as_ref().map(|refined| json!({
                    "fit_x": refined.fits.fit_x,
                    "fit_phi": refined.fits.fit_phi,
                    "horizon_secs": refined.horizon_secs,
                    "converged": refined.converged,
                    "params": refined.params.iter().map(|p| (p.path.clone(), json!({"value": p.value, "std": p.std, "unit": p.unit}))).collect::<serde_json::Map<_, _>>(),
                })),
                "remaining": diagnosis.remaining,
                "angle_split": angle_split,
                "summary": diagnosis.summary,
            }),
        );
    }
    if diagnosis.fit_sample_time_secs > 1.5 * record.sample_time_secs {
        writeln!(
            out,
            "fitted at {} ms, every {}th sample of the record (segment fits at that rate; `compare` judges a saved model at the full rate)",
            diagnosis.fit_sample_time_secs * 1e3,
            (diagnosis.fit_sample_time_secs / record.sample_time_secs).round()
        )?;
    }
    writeln!(
        out,
        "baseline ({}): x {:.1} %, phi {:.1} %",
        diagnosis.fits_are(),
        diagnosis.baseline.fit_x,
        diagnosis.baseline.fit_phi
    )?;
    for c in &diagnosis.candidates {
        writeln!(
            out,
            "  {:<18} score {:>7.1}  x {:5.1} %  phi {:5.1} %{}",
            c.effect.id(),
            c.score,
            c.fits.fit_x,
            c.fits.fit_phi,
            if c.at_off {
                "  (its fits ended above the baseline: stands at strength off)"
            } else {
                ""
            }
        )?;
    }
    for (i, step) in diagnosis.steps.iter().enumerate() {
        writeln!(
            out,
            "step {}: + {:<18} x {:5.1} -> {:5.1} %  phi {:5.1} -> {:5.1} %  score {:.1}{}",
            i + 1,
            step.effect.id(),
            step.before.fit_x,
            step.after.fit_x,
            step.before.fit_phi,
            step.after.fit_phi,
            step.score,
            step.runners_up
                .first()
                .map(|c| format!("  (next best {} at {:.1})", c.effect.id(), c.score))
                .unwrap_or_default()
        )?;
    }
    writeln!(out, "{}", diagnosis.summary)?;
    if let Some(split) = angle_split {
        writeln!(out, "where the rest lies: {}", split.words())?;
    }
    if let Some(best) = diagnosis.candidates.first() {
        writeln!(out, "{}: {}", best.effect, best.physics)?;
        writeln!(out, "signature: {}", best.signature)?;
    }
    Ok(())
}

/// `pendulab generate`.
pub fn generate_command(args: &GenerateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    if !(args.seconds.is_finite() && (2.0..=3600.0).contains(&args.seconds)) {
        return Err(CliError::BadDuration(args.seconds));
    }
    let (cart, record) = match args.hidden.trim() {
        "none" => generate(None, args.seed, args.seconds)?,
        ids => {
            let hidden = ids
                .split(',')
                .map(|id| EffectId::from_id(id.trim()))
                .collect::<Result<Vec<_>, _>>()?;
            generate_hiding(&hidden, args.seed, args.seconds)?
        }
    };
    std::fs::write(&args.out, record.to_csv()).map_err(|e| io_error(&args.out, e))?;
    if let Some(path) = &args.answer {
        let text = serde_json::to_string_pretty(&cart)?;
        std::fs::write(path, text).map_err(|e| io_error(path, e))?;
    }
    writeln!(
        out,
        "wrote {} samples to {}",
        record.len(),
        args.out.display()
    )?;
    Ok(())
}
