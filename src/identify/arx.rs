//! Black-box ARX models of chapter 5, for comparison with the gray box: per output
//! A(q) y(t) = B(q) u(t - n_k) + e(t), A = 1 + a_1 q⁻¹ + ... + a_na q⁻na,
//! B = b_1 + ... + b_nb q⁻(nb-1), estimated by linear least squares (Ljung section 10.1; the
//! SVD of nalgebra solves the normal equations' problem without forming them). Resampling
//! (Figure 5.3): the record is first averaged over `decimation` samples and decimated, which
//! lets a low-order model see the slow position dynamics.
//!
//! Left out: the output-error and Box-Jenkins structures of chapter 5 (they need an iterative
//! search) and a noise model.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::measurement::Record;

use super::predict::fit_percent;
use super::IdentifyError;

/// An ARX model of one output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arx {
    /// a_1 .. a_na.
    pub a: Vec<f64>,
    /// b_1 .. b_nb.
    pub b: Vec<f64>,
    /// Input delay, samples (of the resampled record).
    pub nk: usize,
    /// Samples of the original record per sample of the model.
    pub decimation: usize,
}

/// Averages `y` over blocks of `factor` samples.
pub fn decimate(y: &[f64], factor: usize) -> Vec<f64> {
    let factor = factor.max(1);
    y.chunks_exact(factor)
        .map(|c| c.iter().sum::<f64>() / factor as f64)
        .collect()
}

impl Arx {
    /// Fits orders `na`, `nb`, delay `nk` to input `u` and output `y` (already resampled).
    pub fn fit(
        u: &[f64],
        y: &[f64],
        na: usize,
        nb: usize,
        nk: usize,
        decimation: usize,
    ) -> Result<Self, IdentifyError> {
        let start = na.max(nb + nk);
        let n = y.len().min(u.len());
        if n <= start + na + nb {
            return Err(IdentifyError::HorizonTooLong {
                horizon_samples: start,
            });
        }
        let rows = n - start;
        let mut phi = DMatrix::zeros(rows, na + nb);
        let mut target = DVector::zeros(rows);
        for (row, t) in (start..n).enumerate() {
            for i in 0..na {
                phi[(row, i)] = -y[t - 1 - i];
            }
            for j in 0..nb {
                phi[(row, na + j)] = u[t - nk - j];
            }
            target[row] = y[t];
        }
        let theta = phi
            .svd(true, true)
            .solve(&target, 1e-12)
            .map_err(|e| IdentifyError::NotConverged(format!("ARX least squares: {e}")))?;
        Ok(Self {
            a: theta.rows(0, na).iter().copied().collect(),
            b: theta.rows(na, nb).iter().copied().collect(),
            nk,
            decimation,
        })
    }

    /// The `horizon`-step prediction restarted every `horizon` samples from the measured past.
    pub fn predict(&self, u: &[f64], y: &[f64], horizon: usize) -> Vec<f64> {
        let n = y.len().min(u.len());
        let mut predicted = y[..n].to_vec();
        let start = self.a.len().max(self.b.len() + self.nk);
        let horizon = horizon.max(1);
        for t in start..n {
            let restart = (t - start) % horizon == 0;
            let past = |i: usize| {
                if restart || (t - start) % horizon < i {
                    y[t - i]
                } else {
                    predicted[t - i]
                }
            };
            let mut value = 0.0;
            for (i, a) in self.a.iter().enumerate() {
                value -= a * past(i + 1);
            }
            for (j, b) in self.b.iter().enumerate() {
                value += b * u[t - self.nk - j];
            }
            predicted[t] = value;
        }
        predicted
    }
}

/// ARX models of both outputs and their fits at a horizon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArxComparison {
    pub position: Arx,
    pub angle: Arx,
    pub fit_x: f64,
    pub fit_phi: f64,
    pub horizon_secs: f64,
}

/// Fits ARX(na, nb, nk) models of x and φ from V_c after resampling by `decimation`, and their
/// fits over `horizon_secs`.
pub fn compare_arx(
    record: &Record,
    orders: (usize, usize, usize),
    decimation: usize,
    horizon_secs: f64,
) -> Result<ArxComparison, IdentifyError> {
    let (na, nb, nk) = orders;
    let u = decimate(&record.control_v, decimation);
    let x = decimate(&record.position_m, decimation);
    let phi = decimate(&record.angle_rad, decimation);
    let position = Arx::fit(&u, &x, na, nb, nk, decimation)?;
    let angle = Arx::fit(&u, &phi, na, nb, nk, decimation)?;
    let ts = record.sample_time_secs * decimation.max(1) as f64;
    let horizon = ((horizon_secs / ts).round() as usize).max(1);
    Ok(ArxComparison {
        fit_x: fit_percent(&x, &position.predict(&u, &x, horizon)),
        fit_phi: fit_percent(&phi, &angle.predict(&u, &phi, horizon)),
        position,
        angle,
        horizon_secs,
    })
}
