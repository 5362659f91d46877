//! How a fit weighs its residuals: each output's error over the spread of its measured
//! signal, so that the cost is ||r_x||² + ||r_φ||² with ||r_y|| = 1 - fit_y / 100.

use nalgebra::DVector;

use crate::identify::predict::{is_constant, Fits, Prediction};
use crate::measurement::Record;

/// The weighted residual vector of a prediction: [(x̂ - x) / ||x - x̄||, (φ̂ - φ) / ||φ - φ̄||].
/// A constant signal is weighed by 1 (its residuals still steer the fit) and has no fit figure.
pub(crate) struct Weighting {
    weight_x: f64,
    weight_phi: f64,
    constant_x: bool,
    constant_phi: bool,
}

impl Weighting {
    pub(crate) fn new(record: &Record) -> Self {
        let spread = |y: &[f64]| {
            if is_constant(y) {
                return None;
            }
            let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
            let s = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>().sqrt();
            (s > 0.0).then(|| 1.0 / s)
        };
        let (x, phi) = (spread(&record.position_m), spread(&record.angle_rad));
        Self {
            weight_x: x.unwrap_or(1.0),
            weight_phi: phi.unwrap_or(1.0),
            constant_x: x.is_none(),
            constant_phi: phi.is_none(),
        }
    }

    /// The residuals of `prediction`, a prediction of `record`.
    pub(crate) fn residuals_of(&self, prediction: &Prediction, record: &Record) -> DVector<f64> {
        let n = record.len();
        let mut r = DVector::zeros(2 * n);
        for k in 0..n {
            r[k] = (prediction.position_m[k] - record.position_m[k]) * self.weight_x;
            r[n + k] = (prediction.angle_rad[k] - record.angle_rad[k]) * self.weight_phi;
        }
        r
    }

    /// The cost of `prediction`, a prediction of `record`: its residuals' squared norm,
    /// ||r_x||² + ||r_φ||².
    pub(crate) fn cost_of(&self, prediction: &Prediction, record: &Record) -> f64 {
        self.residuals_of(prediction, record).norm_squared()
    }

    /// The fits of weighted residuals `r`, percent; not a number for a constant signal.
    pub(crate) fn fits_of(&self, r: &DVector<f64>) -> Fits {
        let n = r.len() / 2;
        let fit = |constant: bool, part: f64| {
            if constant {
                f64::NAN
            } else {
                100.0 * (1.0 - part)
            }
        };
        Fits {
            fit_x: fit(self.constant_x, r.rows(0, n).norm()),
            fit_phi: fit(self.constant_phi, r.rows(n, n).norm()),
        }
    }
}
