//! Model versus measurement (chapters 5 and 6): compare the model with a measured run, see
//! where it fails, fit its physical parameters (gray box), fit black-box ARX and output-error
//! models for comparison, and diagnose which physical effect the model lacks.
//!
//! - [`observer`]: the model's state at each sample from the data up to it (a Kalman filter);
//! - [`predict`]: the true k-step-ahead prediction from the observer's states, free run, fit;
//! - [`segment`]: the segment fit, each segment restarted from a state fitted to its own data;
//! - [`residuals`]: residuals, whiteness and independence tests, failing segments, signatures;
//! - [`fit`]: the gray-box fit (Levenberg-Marquardt) of chosen physical parameters;
//! - [`free`]: what a fit may move: the rig's unknowns and the effects' strengths, with bounds;
//! - [`diagnose`]: the baseline and one candidate per missing effect, ranked by BIC;
//! - [`arx`]: black-box ARX models of chapter 5 by least squares, with resampling;
//! - [`oe`]: black-box output-error models of chapter 5, by Levenberg-Marquardt from the ARX;
//! - [`saved`]: a fitted model saved as JSON, loaded for another run of the same rig;
//! - [`generate`]: mystery carts, measurement files with a hidden effect.
//!
//! No egui here: the app's workspace drives these and draws their results.

pub mod arx;
mod candidate;
pub mod design;
pub mod diagnose;
pub mod diagnosis;
pub mod driven_pendulum;
pub mod fit;
pub mod free;
pub mod generate;
pub mod information;
pub mod least_squares;
pub mod observer;
pub mod oe;
pub mod predict;
mod rebase;
pub mod replay;
pub mod residuals;
pub mod restarts;
pub mod saved;
pub mod segment;
pub mod starts;
mod work;

use crate::error::ParamError;
use crate::measurement::Record;
use crate::params::Params;

/// `f` of each of `items` on up to `threads` threads at once, each thread taking the next item
/// as it finishes one; the results in the items' order (so that what follows is the same as
/// one thread's). Native only: the browser runs the work a step a frame instead.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn map_on_threads<T: Send, R: Send>(
    items: Vec<T>,
    threads: usize,
    f: impl Fn(T) -> R + Sync,
) -> Vec<R> {
    let count = items.len();
    let queue = std::sync::Mutex::new(items.into_iter().enumerate());
    let done = std::sync::Mutex::new(Vec::with_capacity(count));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, count.max(1)) {
            scope.spawn(|| loop {
                let next = queue.lock().ok().and_then(|mut q| q.next());
                let Some((index, item)) = next else {
                    break;
                };
                let result = f(item);
                if let Ok(mut done) = done.lock() {
                    done.push((index, result));
                }
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_default();
    done.sort_by_key(|(index, _)| *index);
    done.into_iter().map(|(_, result)| result).collect()
}

/// Why an identification step could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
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
    #[error("saved model: {0}")]
    Model(String),
}

pub use crate::effects::CANDIDATES;

/// The white-box model of chapter 4 for a record: rigid body (eq. 4.1, 4.2, the general
/// pendulum where the rig gives its centre of mass and inertia), the rig's drive (the DC motor
/// and gear with viscous friction, eq. 4.8 to 4.12), the rig's interface and sensor noise, and
/// no other effect (section 4.4 leaves the effects of section 3.6 out of the models): the
/// record's rig, [`crate::rig::Rig::model`]. A record parsed from a file always has a rig that
/// makes a cart (the parse checks it); for one built in code whose rig does not, the thesis's
/// cart with the record's stick length, masses and sample time.
pub fn white_box_model(record: &Record) -> Params {
    if let Ok(params) = record.rig.model() {
        return params;
    }
    let mut params = crate::rig::Rig::thesis().model().unwrap_or_default();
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
    params
}
