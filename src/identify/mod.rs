//! Model versus measurement (chapters 5 and 6): compare the model with a measured run, see
//! where it fails, fit its physical parameters (gray box), fit black-box ARX and output-error
//! models for comparison, and diagnose which physical effect the model lacks.
//!
//! - [`predict`]: states estimated from the data, k-step-ahead prediction, free run, fit;
//! - [`residuals`]: residuals, whiteness and independence tests, failing segments, signatures;
//! - [`fit`]: the gray-box fit (Levenberg-Marquardt) of chosen physical parameters;
//! - [`diagnose`]: the baseline and one candidate per missing effect, ranked by BIC;
//! - [`arx`]: black-box ARX models of chapter 5 by least squares, with resampling;
//! - [`oe`]: black-box output-error models of chapter 5, by Levenberg-Marquardt from the ARX;
//! - [`generate`]: mystery carts, measurement files with a hidden effect.
//!
//! No egui here: the app's workspace drives these and draws their results.

pub mod arx;
pub mod diagnose;
pub mod fit;
pub mod generate;
pub mod least_squares;
pub mod oe;
pub mod predict;
pub mod residuals;

use crate::effects::{EffectId, Effects};
use crate::error::ParamError;
use crate::measurement::Record;
use crate::params::Params;

/// Why an identification step could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    #[error("model parameters: {0}")]
    Params(#[from] ParamError),
    #[error("`{0}` cannot be fitted: it is not a candidate effect of the diagnosis")]
    NotACandidate(String),
    #[error("the fit did not converge: {0}")]
    NotConverged(String),
    #[error("the record is too short for a horizon of {horizon_samples} samples")]
    HorizonTooLong { horizon_samples: usize },
    #[error("simulation: {0}")]
    Simulation(String),
}

pub use crate::effects::CANDIDATES;

/// The white-box model of chapter 4 for a record: rigid body (eq. 4.1, 4.2), DC motor and gear
/// with viscous friction (eq. 4.8 to 4.12), the known 8-bit interface and sensor noise, and no
/// other effect (section 4.4 leaves the effects of section 3.6 out of the models). The stick
/// length, the sample time and the masses the file states replace the defaults; the stick's
/// mass defaults to an aluminium tube of that length.
pub fn white_box_model(record: &Record) -> Params {
    let mut params = Params::default();
    params.effects = Effects::none();
    params.effects.set_enabled(EffectId::Quantization, true);
    params.effects.set_enabled(EffectId::SensorNoise, true);
    params.stick = crate::params::StickParams::of(
        crate::params::StickMaterial::Aluminium,
        record.stick_length_m,
    );
    if let Some(mass) = record.stick_mass_kg {
        params.stick.mass_kg = mass;
    }
    if let Some(mass) = record.cart_mass_kg {
        params.cart.mass_kg = mass;
    }
    params.interface.sample_time_secs = record.sample_time_secs;
    params.excitation = Default::default();
    params
}
