//! What every command shares: the configuration it starts from (a preset or a file, then
//! `--set`, `--enable`, `--disable`) and the errors a command reports.

use clap::Args;

use crate::effects::EffectId;
use crate::error::ParamError;
use crate::params::Params;
use crate::presets;
use crate::sim::SimError;

/// How a configuration is put together: preset or file, then `--set`, `--enable`, `--disable`.
#[derive(Debug, Args, Clone, Default)]
pub struct ConfigArgs {
    /// Start from a preset (see `pendulab presets`). Default: the built-in defaults.
    #[arg(long)]
    pub preset: Option<String>,
    /// Start from a JSON configuration file (as `pendulab params --json` prints it, or the
    /// nested form the app saves). Missing fields take their defaults.
    #[arg(long, conflicts_with = "preset")]
    pub config: Option<std::path::PathBuf>,
    /// Set a parameter: PATH=VALUE, e.g. motor.armature_resistance_ohm=2.5 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Switch an effect on (repeatable), e.g. --enable tire_slip.
    #[arg(long, value_name = "ID")]
    pub enable: Vec<String>,
    /// Switch an effect off (repeatable).
    #[arg(long, value_name = "ID")]
    pub disable: Vec<String>,
}

/// Everything that can go wrong in a command, with a message for the user.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("`{0}` is not PATH=VALUE")]
    BadSet(String),
    #[error("the duration must be a finite number of seconds between 0 and 1e6, got {0}")]
    BadDuration(f64),
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error(transparent)]
    Analysis(#[from] crate::analysis::AnalysisError),
    #[error(transparent)]
    Identify(#[from] crate::identify::IdentifyError),
    #[error("could not write output: {0}")]
    Output(#[from] std::io::Error),
    #[error("could not write JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Arguments that do not go together, in words.
    #[error("{0}")]
    Usage(String),
}

impl ConfigArgs {
    /// Builds and validates the configuration. The first bad argument is reported.
    pub fn build(&self) -> Result<Params, CliError> {
        let mut params = match (&self.preset, &self.config) {
            (Some(name), _) => presets::find(name)?,
            (None, Some(path)) => {
                let text = std::fs::read_to_string(path).map_err(|e| CliError::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
                params_from_config_text(&text)?
            }
            (None, None) => Params::default(),
        };
        for id in &self.enable {
            params.effects.set_enabled(EffectId::from_id(id)?, true);
        }
        for id in &self.disable {
            params.effects.set_enabled(EffectId::from_id(id)?, false);
        }
        for assignment in &self.set {
            let (path, value) = assignment
                .split_once('=')
                .ok_or_else(|| CliError::BadSet(assignment.clone()))?;
            params.set(path.trim(), value.trim())?;
        }
        params.validate()?;
        Ok(params)
    }
}

/// Reads a configuration: either the nested [`Params`] JSON or the flat
/// `{"path": {"value": .., "unit": ..}}` form that `pendulab params --json` prints.
pub fn params_from_config_text(text: &str) -> Result<Params, ParamError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| ParamError::Invalid(e.to_string()))?;
    let is_flat = value
        .as_object()
        .is_some_and(|map| !map.is_empty() && map.values().all(|v| v.get("value").is_some()));
    if !is_flat {
        return Params::from_json(text);
    }
    let mut params = Params::default();
    if let Some(map) = value.as_object() {
        for (path, entry) in map {
            let text = match &entry["value"] {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            params.set(path, &text)?;
        }
    }
    Ok(params)
}
