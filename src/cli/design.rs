//! `pendulab design`: the experiment that would tell two candidate effects apart.

use std::io::Write;

use clap::Args;
use serde_json::json;

use crate::effects::EffectId;
use crate::identify::design::design_between;
use crate::identify::fit::{fit, with_effects};

use super::config::CliError;
use super::identify::{load, RecordArgs};

#[derive(Debug, Args, Clone)]
pub struct DesignArgs {
    #[command(flatten)]
    pub record: RecordArgs,
    /// The two effects to tell apart, comma separated: `backlash,input_delay`.
    #[arg(long, value_delimiter = ',', required = true)]
    pub between: Vec<String>,
    /// Length of the designed experiment, s (default: the record's).
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// `pendulab design`: fits the record's model with each of the two effects, then searches
/// the excitation under which the two fitted models' closed loops differ most.
pub fn design_command(args: &DesignArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let (record, model, options) = load(&args.record)?;
    let effects = args
        .between
        .iter()
        .map(|id| EffectId::from_id(id.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    let [first, second] = effects[..] else {
        return Err(CliError::Usage(format!(
            "--between names two effects, not {}",
            effects.len()
        )));
    };
    let seconds = args.seconds.unwrap_or(record.duration_secs());
    if !(seconds.is_finite() && (2.0..=600.0).contains(&seconds)) {
        return Err(CliError::Usage(format!(
            "--seconds must be between 2 and 600, got {seconds}"
        )));
    }
    // A kind that differs from its other kind only with a partner effect (the play before the
    // worm, with the worm's lock) is fitted with that partner, in both models alike.
    let partners: Vec<EffectId> = [first, second]
        .iter()
        .filter_map(|e| e.spec().distinct_only_with)
        .filter(|partner| !model.effects.is_enabled(*partner) && ![first, second].contains(partner))
        .collect();
    let fitted = |effect: EffectId| -> Result<_, CliError> {
        let with: Vec<EffectId> = partners.iter().copied().chain([effect]).collect();
        let (start, free) = with_effects(&model, &with, &record.rig)?;
        Ok(fit(&start, &free, &record, &options)?)
    };
    let (a, b) = (fitted(first)?, fitted(second)?);
    let with_partners = if partners.is_empty() {
        String::new()
    } else {
        let ids: Vec<&str> = partners.iter().map(|p| p.id()).collect();
        format!(
            " (both with {}, without which one of them fits as the other)",
            ids.join(", ")
        )
    };
    let (design, own) = design_between(&a.params, &b.params, seconds, 1)?;
    if args.record.json {
        return super::identify::json_line(
            out,
            &json!({
                "between": [first.id(), second.id()],
                "both_with": partners.iter().map(|p| p.id()).collect::<Vec<_>>(),
                "fits": [a.fits, b.fits],
                "design": design,
                "under_the_models_own_excitation": own,
            }),
        );
    }
    writeln!(
        out,
        "fitted on the record{with_partners}: with {first} x {:.1} %, phi {:.1} %; with {second} x {:.1} %, phi {:.1} %",
        a.fits.fit_x, a.fits.fit_phi, b.fits.fit_x, b.fits.fit_phi
    )?;
    let e = &design.excitation;
    writeln!(
        out,
        "to tell them apart, add a random binary command of ±{:.3} V, each level held {:.2} s, from {:.1} s ({seconds:.0} s in all):",
        e.amplitude_v, e.hold_secs, e.start_secs
    )?;
    writeln!(
        out,
        "  the two models' runs then differ by {:.2e} m and {:.2e} rad RMS, {:.1} times the sensors' noise (fit of one to the other: x {:.1} %, phi {:.1} %)",
        design.difference_x_m,
        design.difference_phi_rad,
        design.difference_in_noise,
        design.fit_between.fit_x,
        design.fit_between.fit_phi
    )?;
    match own {
        Some(own) => writeln!(
            out,
            "  under the model's own excitation they differ by {:.1} times the noise",
            own.difference_in_noise
        )?,
        None => writeln!(
            out,
            "  (under the model's own excitation one of them does not stay balanced)"
        )?,
    }
    writeln!(
        out,
        "as settings: --set excitation.kind=random_binary --set excitation.amplitude_v={:.4} --set excitation.hold_secs={} --set excitation.start_secs={}",
        e.amplitude_v, e.hold_secs, e.start_secs
    )?;
    Ok(())
}
