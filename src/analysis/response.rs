//! Step and impulse responses of the linear models (Figures 4.4 to 4.6), open loop or closed by
//! the controller, continuous or sampled. The input is the control voltage (or force) added at
//! the plant input, as the excitation of Figure 5.2.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::loops;
use super::model::{LinearModel, ANGLE, POSITION};
use super::AnalysisError;
use crate::control::ControllerParams;

/// Which input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// A unit step.
    Step,
    /// A unit impulse (continuous), a unit pulse of one sample (sampled).
    Impulse,
}

/// Responses of position (m) and angle (rad) to a unit input.
#[derive(Clone, Debug, Serialize)]
pub struct Response {
    pub time_secs: Vec<f64>,
    pub position_m: Vec<f64>,
    pub angle_rad: Vec<f64>,
}

/// The response over `duration_secs`; continuous models are sampled exactly (zero-order hold
/// of the step) every `dt_secs`.
pub fn response(
    model: &LinearModel,
    controller: Option<&ControllerParams>,
    input: Input,
    duration_secs: f64,
    dt_secs: f64,
) -> Result<Response, AnalysisError> {
    let (a, b) = match controller {
        None => (
            super::model::to_dmatrix(&model.state_space.a),
            DVector::from_iterator(4, model.state_space.b.iter().copied()),
        ),
        Some(c) => {
            let m = loops::closed_loop_matrix(model, c)?;
            let n = m.nrows();
            let mut b = DVector::zeros(n);
            for i in 0..4 {
                b[i] = model.state_space.b[i];
            }
            (m, b)
        }
    };
    let n = a.nrows();
    let (ad, bd, step_secs) = match model.sample_time_secs() {
        Some(ts) => (a, b.clone(), ts),
        None => {
            // exp([[A, B], [0, 0]] dt) gives the exact sampled pair.
            let mut augmented = DMatrix::<f64>::zeros(n + 1, n + 1);
            augmented.view_mut((0, 0), (n, n)).copy_from(&a);
            augmented.view_mut((0, n), (n, 1)).copy_from(&b);
            let exp = (augmented * dt_secs).exp();
            (
                exp.view((0, 0), (n, n)).into_owned(),
                exp.view((0, n), (n, 1)).column(0).into_owned(),
                dt_secs,
            )
        }
    };
    let steps = (duration_secs / step_secs).round() as usize;
    let mut x = DVector::<f64>::zeros(n);
    if input == Input::Impulse && model.sample_time_secs().is_none() {
        // A unit impulse sets the state to B at 0+.
        x.rows_mut(0, 4).copy_from(&b.rows(0, 4));
    }
    let mut out = Response {
        time_secs: Vec::with_capacity(steps + 1),
        position_m: Vec::with_capacity(steps + 1),
        angle_rad: Vec::with_capacity(steps + 1),
    };
    for k in 0..=steps {
        out.time_secs.push(k as f64 * step_secs);
        out.position_m.push(x[POSITION]);
        out.angle_rad.push(x[ANGLE]);
        let u = match input {
            Input::Step => 1.0,
            Input::Impulse if model.sample_time_secs().is_some() && k == 0 => 1.0,
            Input::Impulse => 0.0,
        };
        x = &ad * &x + &bd * u;
        if x.iter().any(|v| !v.is_finite()) {
            return Err(AnalysisError::NotFinite);
        }
    }
    Ok(out)
}
