//! The model-versus-measurement commands: `compare`, `fit`, `diagnose`, `generate`.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use crate::effects::EffectId;
use crate::identify::arx::compare_arx;
use crate::identify::diagnose::diagnose;
use crate::identify::fit::{effect_free, fit, white_box_free, FitOptions};
use crate::identify::generate::generate;
use crate::identify::oe::compare_oe;
use crate::identify::predict::{fit_by_horizon, horizon_samples, predict, CURVE_HORIZONS_SECS};
use crate::identify::residuals::analyse;
use crate::identify::white_box_model;
use crate::measurement::{ColumnMapping, Record, MAX_FILE_BYTES};
use crate::params::Params;

use super::config::{params_from_config_text, CliError};

/// A measurement file and how to read it.
#[derive(Debug, Args, Clone)]
pub struct RecordArgs {
    /// The measurement file (CSV: `t,vc,x,phi` with `# stick_length_m:` and `# sample_time_s:`).
    pub file: PathBuf,
    /// Column and unit mapping for other files: `t=time:ms,vc=u,x=pos:mm,phi=angle:deg`.
    #[arg(long)]
    pub columns: Option<String>,
    /// The model to compare (a configuration JSON). Default: the white-box model of chapter 4
    /// (rigid body, motor and gear with viscous friction, the 8-bit interface, sensor noise).
    #[arg(long)]
    pub model: Option<PathBuf>,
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
}

#[derive(Debug, Args, Clone)]
pub struct GenerateArgs {
    /// The hidden effect's id, or `none`.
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

fn load(args: &RecordArgs) -> Result<(Record, Params, FitOptions), CliError> {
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
    let record = Record::from_csv_mapped(&text, &mapping).map_err(|e| io_error(&args.file, e))?;
    let model = match &args.model {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
            let mut params = params_from_config_text(&text)?;
            params.interface.sample_time_secs = record.sample_time_secs;
            params.validate()?;
            params
        }
        None => white_box_model(&record),
    };
    if !(args.horizon_secs.is_finite() && args.horizon_secs > 0.0) {
        return Err(CliError::BadDuration(args.horizon_secs));
    }
    let options = FitOptions {
        horizon_secs: args.horizon_secs,
        ..FitOptions::default()
    };
    Ok((record, model, options))
}

fn json_line(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    writeln!(out, "{}", serde_json::to_string(value)?)?;
    Ok(())
}

/// `pendulab compare`.
pub fn compare(args: &RecordArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, model, options) = load(args)?;
    let horizon = horizon_samples(&record, options.horizon_secs);
    let prediction = predict(&model, &record, horizon)?;
    let fits = prediction.fits(&record);
    let free_run = predict(&model, &record, record.len())?.fits(&record);
    let by_horizon = fit_by_horizon(&model, &record, &CURVE_HORIZONS_SECS)?;
    let residuals = analyse(&record, &prediction);
    let arx = compare_arx(&record, (4, 4, 1), 2, options.horizon_secs).ok();
    let oe = compare_oe(&record, (4, 4, 1), 2, options.horizon_secs).ok();
    if args.json {
        return json_line(
            out,
            &json!({
                "fit_x": fits.fit_x,
                "fit_phi": fits.fit_phi,
                "horizon_secs": options.horizon_secs,
                "free_run": free_run,
                "by_horizon": by_horizon.iter().map(|(h, f)| json!({"horizon_secs": h, "fit_x": f.fit_x, "fit_phi": f.fit_phi})).collect::<Vec<_>>(),
                "whiteness_failures": {"x": residuals.x.whiteness_failures, "phi": residuals.phi.whiteness_failures},
                "independence_failures": {"x": residuals.x.independence_failures, "phi": residuals.phi.independence_failures},
                "failing_segments": {"x": residuals.x.failing.len(), "phi": residuals.phi.failing.len()},
                "signatures": residuals.signatures,
                "arx": arx.map(|a| json!({"orders": [4, 4, 1], "decimation": 2, "fit_x": a.fit_x, "fit_phi": a.fit_phi})),
                "oe": oe.as_ref().map(|o| json!({"orders": [4, 4, 1], "decimation": 2, "fit_x": o.fit_x, "fit_phi": o.fit_phi, "converged": o.position.converged && o.angle.converged})),
            }),
        );
    }
    writeln!(
        out,
        "fit at {:.2} s ahead: x {:.1} %, phi {:.1} %",
        options.horizon_secs, fits.fit_x, fits.fit_phi
    )?;
    writeln!(
        out,
        "free run: x {:.1} %, phi {:.1} % (the stick is unstable: a free run leaves the data)",
        free_run.fit_x, free_run.fit_phi
    )?;
    for (h, f) in &by_horizon {
        writeln!(
            out,
            "  horizon {h:>4.2} s: x {:6.1} %, phi {:6.1} %",
            f.fit_x, f.fit_phi
        )?;
    }
    writeln!(
        out,
        "residual autocorrelation outside the 99 % band: x {:.0} %, phi {:.0} % of lags",
        100.0 * residuals.x.whiteness_failures,
        100.0 * residuals.phi.whiteness_failures
    )?;
    if let Some(a) = arx {
        writeln!(
            out,
            "black box ARX(4,4,1) at 20 ms: x {:.1} %, phi {:.1} %",
            a.fit_x, a.fit_phi
        )?;
    }
    if let Some(o) = oe {
        writeln!(
            out,
            "black box OE(4,4,1) at 20 ms, fitted {:.2} s ahead: x {:.1} %, phi {:.1} %",
            options.horizon_secs, o.fit_x, o.fit_phi
        )?;
    }
    Ok(())
}

/// `pendulab fit`.
pub fn fit_command(args: &FitArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, mut model, options) = load(&args.record)?;
    let mut free = Vec::new();
    for id in args.effects.iter().filter(|s| !s.trim().is_empty()) {
        let effect = EffectId::from_id(id.trim())?;
        model.effects.set_enabled(effect, true);
        free.extend(effect_free(effect)?);
    }
    free.extend(white_box_free());
    let result = fit(&model, &free, &record, &options)?;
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
        writeln!(
            out,
            "  {} = {:.4e} ± {std} {}{}",
            p.path,
            p.value,
            p.unit,
            if p.at_bound { " (at a bound)" } else { "" }
        )?;
    }
    Ok(())
}

/// `pendulab diagnose`.
pub fn diagnose_command(args: &RecordArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, model, options) = load(args)?;
    let diagnosis = diagnose(&model, &record, &options)?;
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
                "effective_samples": diagnosis.effective_samples,
                "horizon_secs": diagnosis.horizon_secs,
                "summary": diagnosis.summary,
            }),
        );
    }
    writeln!(
        out,
        "baseline: x {:.1} %, phi {:.1} %",
        diagnosis.baseline.fit_x, diagnosis.baseline.fit_phi
    )?;
    for c in &diagnosis.candidates {
        writeln!(
            out,
            "  {:<18} score {:>7.1}  x {:5.1} %  phi {:5.1} %",
            c.effect.id(),
            c.score,
            c.fits.fit_x,
            c.fits.fit_phi
        )?;
    }
    writeln!(out, "{}", diagnosis.summary)?;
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
    let hidden = match args.hidden.trim() {
        "none" => None,
        id => Some(EffectId::from_id(id)?),
    };
    let (cart, record) = generate(hidden, args.seed, args.seconds)?;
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
