//! An experiment that tells two fitted models apart: when a diagnosis cannot tell two
//! candidates apart on the record it has, the excitation under which their closed-loop runs
//! differ most is the next experiment to make (Ljung, *System Identification*, 2nd ed.,
//! chapter 13: an input designed so that the models to be discriminated give different
//! outputs). The search is a grid of random binary commands added to the controller's output
//! (the thesis's own excitation, section 6.2), their amplitude a share of the command's range
//! and their hold time from a few samples to half a second; both models run the same closed
//! loop with the same seed (the same sensor noise), so the difference is the models'. Left
//! out: inputs that are not random binary (sweeps, steps), and the models' uncertainty.

use serde::Serialize;

use crate::excitation::{ExcitationKind, ExcitationParams};
use crate::params::Params;
use crate::sim::Simulation;

use super::observer::sensor_noise;
use super::predict::{fit_percent, Fits};
use super::IdentifyError;

/// Amplitudes tried, as shares of the command's range (the thesis's DAC: ±1.5 V).
const AMPLITUDE_SHARES: [f64; 4] = [0.05, 0.1, 0.2, 0.4];
/// Hold times of each random level tried, s.
const HOLDS_SECS: [f64; 4] = [0.05, 0.1, 0.2, 0.5];
/// When the excitation starts, s: after the start's transient.
const START_SECS: f64 = 0.5;

/// An excitation and how differently the two models answer it.
#[derive(Clone, Debug, Serialize)]
pub struct Design {
    /// The excitation to add to the controller's command.
    pub excitation: ExcitationParams,
    /// Root-mean-square difference of the two models' measured outputs over the run, m and
    /// rad.
    pub difference_x_m: f64,
    pub difference_phi_rad: f64,
    /// The same in units of each sensor's noise (its quantum over √12 and its white noise):
    /// above about 1 the difference shows in a measurement.
    pub difference_in_noise: f64,
    /// The fit of the second model's run to the first's, percent: how alike they look.
    pub fit_between: Fits,
}

/// The excitation of the grid under which `first` and `second` (two fitted models of one
/// rig, each with its controller) differ most over `duration_secs`, both balanced throughout;
/// and how they differ under `first`'s own excitation, for comparison (`None` when that run
/// does not stay balanced). An error when no excitation keeps both balanced.
pub fn design_between(
    first: &Params,
    second: &Params,
    duration_secs: f64,
    seed: u64,
) -> Result<(Design, Option<Design>), IdentifyError> {
    let range_v = first.interface.control_range_v;
    let mut best: Option<Design> = None;
    for share in AMPLITUDE_SHARES {
        for hold_secs in HOLDS_SECS {
            let excitation = ExcitationParams {
                kind: ExcitationKind::RandomBinary,
                amplitude_v: share * range_v,
                start_secs: START_SECS,
                duration_secs: 1e9,
                hold_secs,
            };
            let Some(design) = compare_under(first, second, &excitation, duration_secs, seed)
            else {
                continue;
            };
            if best
                .as_ref()
                .is_none_or(|b| design.difference_in_noise > b.difference_in_noise)
            {
                best = Some(design);
            }
        }
    }
    let best = best.ok_or_else(|| {
        IdentifyError::Simulation(
            "no excitation of the grid keeps both models balanced under their controller".into(),
        )
    })?;
    let own = compare_under(first, second, &first.excitation, duration_secs, seed);
    Ok((best, own))
}

/// Both models' closed-loop runs under `excitation`, compared; `None` when either falls or
/// cannot be simulated.
fn compare_under(
    first: &Params,
    second: &Params,
    excitation: &ExcitationParams,
    duration_secs: f64,
    seed: u64,
) -> Option<Design> {
    let run = |params: &Params| {
        let mut params = params.clone();
        params.excitation = excitation.clone();
        let mut simulation = Simulation::new(params, seed).ok()?;
        let samples = simulation.run(duration_secs);
        if simulation.status().ended_at_secs().is_some() {
            return None;
        }
        let x: Vec<f64> = samples.iter().map(|s| s.measured_position_m).collect();
        let phi: Vec<f64> = samples.iter().map(|s| s.measured_angle_rad).collect();
        Some((x, phi))
    };
    let (x1, phi1) = run(first)?;
    let (x2, phi2) = run(second)?;
    let rms = |a: &[f64], b: &[f64]| {
        let n = a.len().min(b.len()).max(1) as f64;
        (a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / n).sqrt()
    };
    let (dx, dphi) = (rms(&x1, &x2), rms(&phi1, &phi2));
    let (sigma_x, sigma_phi) = sensor_noise(first);
    Some(Design {
        excitation: excitation.clone(),
        difference_x_m: dx,
        difference_phi_rad: dphi,
        difference_in_noise: (dx / sigma_x).hypot(dphi / sigma_phi),
        fit_between: Fits {
            fit_x: fit_percent(&x1, &x2),
            fit_phi: fit_percent(&phi1, &phi2),
        },
    })
}
