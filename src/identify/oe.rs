//! Black-box output-error models of chapter 5, beside the ARX models of [`super::arx`]:
//! y(t) = B(q)/F(q) u(t - n_k) + e(t) (Ljung, *System Identification*, 2nd ed., eq. 4.25),
//! F = 1 + f_1 q⁻¹ + ... + f_nf q⁻nf, B = b_1 + ... + b_nb q⁻(nb-1), y and u in the units
//! of the record (m or rad, and V).
//!
//! An output-error model's predictor is the simulation ŷ = B/F u (eq. 4.26): its noise is white
//! at the output, so the measured past tells nothing about it, and unlike ARX its parameters
//! are not biased by that noise. The cart's angle and position are unstable from V_c (F has a
//! root outside the unit circle), so a simulation over the whole record diverges. The criterion
//! here is therefore the simulation restarted from the measured past every `horizon` samples
//! (multiple shooting, the k-step restart of [`super::predict`]); with the horizon as long as
//! the record it is the classic output-error criterion (Ljung section 7.3). It is minimized by
//! Levenberg-Marquardt ([`super::least_squares`], the engine the gray-box fit uses) with the
//! exact gradient ψ(t) = ∂ŷ(t)/∂θ, computed by the simulation's own recursion (Ljung eq.
//! 10.54), started from the ARX estimate (F = A).
//!
//! The restarts take the measured past as the initial state, so noise on it biases the estimate
//! (an errors-in-variables effect the white-box predictor avoids by estimating its restart
//! states): in `tests/identify.rs`, an unstable second-order system is recovered to 1e-3 at
//! 0.06 % output noise, while at ten times that noise its unstable pole came out at 1.00
//! instead of 1.04.
//!
//! Left out: Box-Jenkins models (a noise model beside the output error) and the stability
//! projection of F that a free-run criterion needs.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::analysis::poly::Poly;
use crate::measurement::Record;

use super::arx::{resampled, Arx};
use super::least_squares::{
    Evaluated, JacobianSource, LeastSquares, LeastSquaresOptions, SearchState,
};
use super::predict::{fit_percent, samples_in};
use super::IdentifyError;

/// Most iterations of the search.
const MAX_ITERATIONS: usize = 100;
/// Relative tolerance on the cost and the step: MINPACK's and SciPy's default, √ε.
const TOLERANCE: f64 = 1.49012e-8;

/// An output-error model of one output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Oe {
    /// f_1 .. f_nf.
    pub f: Vec<f64>,
    /// b_1 .. b_nb.
    pub b: Vec<f64>,
    /// Input delay, samples (of the resampled record).
    pub nk: usize,
    /// Samples of the original record per sample of the model.
    pub decimation: usize,
    /// Samples per restart the model was estimated with.
    pub horizon_samples: usize,
    /// Whether the search ended by one of its convergence tests.
    pub converged: bool,
    /// Evaluations of the residuals the search made.
    pub evaluations: usize,
}

/// The restarted simulation of B/F and, when `gradient` is given, ψ(t) = ∂ŷ(t)/∂θ for
/// θ = (f_1..f_nf, b_1..b_nb), one row per sample. Samples before the first predictable one
/// (max(nf, nb + nk)) are the measured values, with zero gradient.
fn simulate(
    f: &[f64],
    b: &[f64],
    nk: usize,
    u: &[f64],
    y: &[f64],
    horizon: usize,
    mut gradient: Option<&mut DMatrix<f64>>,
) -> Vec<f64> {
    let n = y.len().min(u.len());
    let start = first_predicted(f.len(), b.len(), nk);
    let horizon = horizon.max(1);
    let mut predicted = y[..n].to_vec();
    let parameters = f.len() + b.len();
    let mut row = vec![0.0; parameters];
    for t in start..n {
        // Within a segment the model's own past replaces the measurement; at a restart (and
        // for lags reaching back before it) the measured past is used, whose gradient is zero.
        let offset = (t - start) % horizon;
        let simulated = |i: usize| i <= offset;
        let mut value = 0.0;
        for (i, fi) in f.iter().enumerate() {
            let lag = i + 1;
            value -= fi
                * if simulated(lag) {
                    predicted[t - lag]
                } else {
                    y[t - lag]
                };
        }
        for (j, bj) in b.iter().enumerate() {
            value += bj * u[t - nk - j];
        }
        predicted[t] = value;
        if let Some(psi) = gradient.as_deref_mut() {
            for (k, entry) in row.iter_mut().enumerate() {
                *entry = if k < f.len() {
                    let lag = k + 1;
                    -if simulated(lag) {
                        predicted[t - lag]
                    } else {
                        y[t - lag]
                    }
                } else {
                    u[t - nk - (k - f.len())]
                };
            }
            for (i, fi) in f.iter().enumerate() {
                let lag = i + 1;
                if simulated(lag) {
                    for (k, entry) in row.iter_mut().enumerate() {
                        *entry -= fi * psi[(t - lag, k)];
                    }
                }
            }
            for (k, entry) in row.iter().enumerate() {
                psi[(t, k)] = *entry;
            }
        }
    }
    predicted
}

fn first_predicted(nf: usize, nb: usize, nk: usize) -> usize {
    nf.max(nb + nk)
}

/// The least-squares problem of a model's output: residuals ŷ(t) - y(t) over the predicted
/// samples and their Jacobian ψ.
struct OeProblem<'a> {
    u: &'a [f64],
    y: &'a [f64],
    nf: usize,
    nk: usize,
    horizon: usize,
}

impl OeProblem<'_> {
    /// The residuals and the Jacobian at θ = (f, b), or `None` where the simulation diverges.
    fn evaluate(&self, theta: &DVector<f64>) -> Option<Evaluated> {
        let (f, b) = theta.as_slice().split_at(self.nf);
        let n = self.y.len().min(self.u.len());
        let start = first_predicted(self.nf, b.len(), self.nk);
        let mut psi = DMatrix::zeros(n, theta.len());
        let predicted = simulate(f, b, self.nk, self.u, self.y, self.horizon, Some(&mut psi));
        let residuals =
            DVector::from_iterator(n - start, (start..n).map(|t| predicted[t] - self.y[t]));
        let finite = residuals.iter().all(|r| r.is_finite()) && psi.iter().all(|v| v.is_finite());
        finite.then(|| (residuals, Some(psi.rows(start, n - start).into_owned())))
    }
}

impl Oe {
    /// Fits orders `nf`, `nb`, delay `nk` to input `u` and output `y` (already resampled), for
    /// the simulation restarted every `horizon` samples, starting from ARX(nf, nb, nk).
    pub fn fit(
        u: &[f64],
        y: &[f64],
        orders: (usize, usize, usize),
        decimation: usize,
        horizon: usize,
    ) -> Result<Self, IdentifyError> {
        let (nf, nb, nk) = orders;
        let start = Arx::fit(u, y, nf, nb, nk, decimation)?;
        Self::fit_from(&start, u, y, horizon)
    }

    /// Fits the output-error model of `start`'s orders, delay and resampling, starting from
    /// the ARX model `start` (F = A) fitted to the same `u` and `y`.
    pub fn fit_from(
        start: &Arx,
        u: &[f64],
        y: &[f64],
        horizon: usize,
    ) -> Result<Self, IdentifyError> {
        let (nf, nb, nk, decimation) = (start.a.len(), start.b.len(), start.nk, start.decimation);
        let theta = DVector::from_iterator(nf + nb, start.a.iter().chain(&start.b).copied());
        let problem = OeProblem {
            u,
            y,
            nf,
            nk,
            horizon: horizon.max(1),
        };
        if problem.evaluate(&theta).is_none() {
            return Err(IdentifyError::NotConverged(
                "output error: the ARX start already diverges over the horizon".into(),
            ));
        }
        let options = LeastSquaresOptions {
            max_iterations: MAX_ITERATIONS,
            tolerance: TOLERANCE,
            jacobian: JacobianSource::Supplied,
            short_retry_ends: false,
        };
        let search = LeastSquares::new(theta, options).run(|theta| problem.evaluate(theta));
        let converged = match search.state() {
            SearchState::Converged(_) => true,
            SearchState::Stopped(_) => false,
            SearchState::Running => false,
        };
        if search.residuals().is_none() {
            return Err(IdentifyError::NotConverged(format!(
                "output error: {:?}",
                search.state()
            )));
        }
        let (f, b) = search.point().as_slice().split_at(nf);
        Ok(Self {
            f: f.to_vec(),
            b: b.to_vec(),
            nk,
            decimation,
            horizon_samples: horizon.max(1),
            converged,
            evaluations: search.evaluations(),
        })
    }

    /// The simulation restarted every `horizon` samples from the measured past.
    pub fn predict(&self, u: &[f64], y: &[f64], horizon: usize) -> Vec<f64> {
        simulate(&self.f, &self.b, self.nk, u, y, horizon, None)
    }

    /// The model's poles as continuous-time rates, (real, imaginary) in rad/s: s = ln z / T
    /// for each root z of F(z) = z^nf + f_1 z^(nf-1) + ... + f_nf, T the model's sample time
    /// `sample_time_secs` (the zero-order-hold correspondence z = e^(sT); a root on the
    /// negative real axis maps to s with imaginary part π / T). What tells a model of the cart
    /// (an upright pendulum has a pole in the right half plane) from one of a closed loop's
    /// response fitted on its data (stable).
    pub fn poles_rad_per_s(&self, sample_time_secs: f64) -> Vec<(f64, f64)> {
        let mut coefficients = vec![1.0];
        coefficients.extend(&self.f);
        Poly::new(coefficients)
            .roots()
            .into_iter()
            .map(|z| {
                let s = z.ln() / sample_time_secs;
                (s.re, s.im)
            })
            .collect()
    }
}

/// Output-error models of both outputs, the ARX models they started from, and both fits at
/// the horizon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OeComparison {
    pub position: Oe,
    pub angle: Oe,
    pub fit_x: f64,
    pub fit_phi: f64,
    /// The fits of the ARX start at the same horizon, percent.
    pub arx_fit_x: f64,
    pub arx_fit_phi: f64,
    pub horizon_secs: f64,
}

/// Fits OE(nf, nb, nk) models of x and φ from V_c after resampling by `decimation`, for the
/// simulation restarted every `horizon_secs`, and their fits there.
pub fn compare_oe(
    record: &Record,
    orders: (usize, usize, usize),
    decimation: usize,
    horizon_secs: f64,
) -> Result<OeComparison, IdentifyError> {
    let (nf, nb, nk) = orders;
    let [x, phi, u] = resampled(record, decimation);
    let horizon = horizon_of(record, decimation, horizon_secs);
    let arx_x = Arx::fit(&u, &x, nf, nb, nk, decimation)?;
    let arx_phi = Arx::fit(&u, &phi, nf, nb, nk, decimation)?;
    let position = Oe::fit_from(&arx_x, &u, &x, horizon)?;
    let angle = Oe::fit_from(&arx_phi, &u, &phi, horizon)?;
    Ok(OeComparison {
        fit_x: fit_percent(&x, &position.predict(&u, &x, horizon)),
        fit_phi: fit_percent(&phi, &angle.predict(&u, &phi, horizon)),
        arx_fit_x: fit_percent(&x, &arx_x.predict(&u, &x, horizon)),
        arx_fit_phi: fit_percent(&phi, &arx_phi.predict(&u, &phi, horizon)),
        position,
        angle,
        horizon_secs,
    })
}

/// The OE(nf, nb, nk) models of x and of φ from V_c alone, fitted on `train` resampled by
/// `decimation` for the simulation restarted every `horizon_secs` (each from its ARX, as
/// [`compare_oe`] fits them): the position's and the angle's, in that order.
pub fn fit_each_output(
    train: &Record,
    orders: (usize, usize, usize),
    decimation: usize,
    horizon_secs: f64,
) -> Result<[Oe; 2], IdentifyError> {
    let [x, phi, u] = resampled(train, decimation);
    let horizon = horizon_of(train, decimation, horizon_secs);
    Ok([
        Oe::fit(&u, &x, orders, decimation, horizon)?,
        Oe::fit(&u, &phi, orders, decimation, horizon)?,
    ])
}

/// `horizon_secs` in samples of `record` resampled by `decimation` (at least one).
fn horizon_of(record: &Record, decimation: usize, horizon_secs: f64) -> usize {
    samples_in(
        horizon_secs,
        record.sample_time_secs * decimation.max(1) as f64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_poles_are_the_roots_of_f_mapped_by_the_sample_time() {
        // F(z) = (z - 0.9)(z - 0.5) at 10 ms: s = ln 0.9 / 0.01 and ln 0.5 / 0.01; and
        // (z - 1.05) is unstable, s = ln 1.05 / 0.01 > 0.
        let model = |f: Vec<f64>| Oe {
            f,
            b: vec![1.0],
            nk: 1,
            decimation: 1,
            horizon_samples: 10,
            converged: true,
            evaluations: 0,
        };
        let mut poles = model(vec![-1.4, 0.45]).poles_rad_per_s(0.01);
        poles.sort_by(|a, b| a.0.total_cmp(&b.0));
        let expected = [0.5_f64.ln() / 0.01, 0.9_f64.ln() / 0.01];
        for ((re, im), want) in poles.iter().zip(expected) {
            assert!((re - want).abs() < 1e-9 && im.abs() < 1e-9, "{poles:?}");
        }
        let unstable = model(vec![-1.05]).poles_rad_per_s(0.01);
        assert!(
            (unstable[0].0 - 1.05_f64.ln() / 0.01).abs() < 1e-9,
            "{unstable:?}"
        );
    }

    #[test]
    fn the_gradient_is_the_derivative_of_the_restarted_simulation() {
        let u: Vec<f64> = (0..120).map(|t| ((t * 7919) % 13) as f64 - 6.0).collect();
        let y: Vec<f64> = (0..120).map(|t| (t as f64 * 0.3).sin()).collect();
        let problem = OeProblem {
            u: &u,
            y: &y,
            nf: 2,
            nk: 1,
            horizon: 9,
        };
        let theta = DVector::from_vec(vec![-1.6, 0.7, 0.05, 0.02]);
        let (_, analytic) = problem.evaluate(&theta).expect("finite");
        let analytic = analytic.expect("a Jacobian");
        // Central differences of the residuals, column by column.
        let step = 1e-6;
        let mut numerical = DMatrix::zeros(analytic.nrows(), analytic.ncols());
        for j in 0..theta.len() {
            let mut plus = theta.clone();
            let mut minus = theta.clone();
            plus[j] += step;
            minus[j] -= step;
            let (r_plus, _) = problem.evaluate(&plus).expect("finite");
            let (r_minus, _) = problem.evaluate(&minus).expect("finite");
            numerical.set_column(j, &((r_plus - r_minus) / (2.0 * step)));
        }
        let error = (&numerical - &analytic).abs().max();
        assert!(error < 1e-6 * analytic.abs().max(), "{error}");
    }

    #[test]
    fn a_diverging_start_is_an_error_not_a_panic() {
        let u = vec![1.0; 60];
        let mut y = vec![0.0; 60];
        for t in 1..60 {
            y[t] = 3.0 * y[t - 1] + u[t - 1];
        }
        y[59] = f64::INFINITY;
        assert!(Oe::fit(&u, &y, (1, 1, 1), 1, 60).is_err());
    }
}
