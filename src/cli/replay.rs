//! `pendulab replay`: a measured run's experiment on the model of its rig.

use std::io::Write;

use clap::Args;
use serde_json::json;

use crate::identify::replay::replay;

use super::config::CliError;
use super::identify::{load, RecordArgs};

#[derive(Debug, Args, Clone)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub record: RecordArgs,
    /// Seed of the model's sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the simulated run beside the measured one here (CSV: t, the measured x, phi, vc
    /// and the replayed x_model, phi_model, vc_model), to plot them.
    #[arg(long)]
    pub trace: Option<std::path::PathBuf>,
}

/// Replays the record's closed loop (its `state_feedback` gains and `r` column) on the model
/// and reports the fits of the simulated run against the measured one.
pub fn replay_command(args: &ReplayArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, model, _) = load(&args.record)?;
    let replayed = replay(&model, &record, args.seed).map_err(|e| CliError::Io {
        path: args.record.file.display().to_string(),
        message: e.to_string(),
    })?;
    if let Some(path) = &args.trace {
        let mut text = String::from("t,x,phi,vc,x_model,phi_model,vc_model\n");
        for k in 0..record.len() {
            text.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                record.time_secs[k],
                record.position_m[k],
                record.angle_rad[k],
                record.control_v[k],
                replayed.position_m[k],
                replayed.angle_rad[k],
                replayed.control_v[k]
            ));
        }
        std::fs::write(path, text).map_err(|e| CliError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    }
    for warning in &replayed.warnings {
        eprintln!("warning: {warning}");
    }
    let law = &replayed.law;
    if args.record.json {
        let value = json!({
            "fit_x": replayed.fit_x,
            "fit_phi": replayed.fit_phi,
            "fit_vc": replayed.fit_vc,
            "status": replayed.status,
            "samples": record.len(),
            "duration_secs": record.duration_secs(),
            "law": law,
            "warnings": replayed.warnings,
        });
        writeln!(out, "{}", serde_json::to_string(&value)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "replay of {:.2} s (the model's closed loop under the record's gains and reference, from its first state; nothing measured after the start): x {:.1} %, phi {:.1} %, vc {:.1} %",
        record.duration_secs(),
        replayed.fit_x,
        replayed.fit_phi,
        replayed.fit_vc
    )?;
    writeln!(out, "the model's run: {}", replayed.status)?;
    writeln!(
        out,
        "the stated law on the logged signals: {:.4} V rms from the logged command (its spread {:.3} V), velocity filter {:.4} s ({}), the log {} sample(s) behind the law",
        law.residual_v_rms,
        law.command_spread_v_rms,
        law.velocity_filter_secs,
        if law.filter_stated { "stated" } else { "the best fit to the log" },
        law.log_lag_samples
    )?;
    Ok(())
}
