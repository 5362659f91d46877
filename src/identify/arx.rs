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

use super::predict::{fit_percent, samples_in, Fits};
use super::restarts::{phase_offsets, Pool, RESTART_PHASES};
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

/// Chapter 5's ARX(na, nb, nk) models of x and of φ, each from V_c alone, fitted on `train`
/// resampled by `decimation` (block means): the position's and the angle's, in that order.
pub fn fit_each_output(
    train: &Record,
    orders: (usize, usize, usize),
    decimation: usize,
) -> Result<[Arx; 2], IdentifyError> {
    let (na, nb, nk) = orders;
    let [x, phi, u] = resampled(train, decimation);
    Ok([
        Arx::fit(&u, &x, na, nb, nk, decimation)?,
        Arx::fit(&u, &phi, na, nb, nk, decimation)?,
    ])
}

/// A two-output ARX model of the cart and pendulum (Ljung section 4.2, the multivariable
/// ARX): each output regressed on the past `na` samples of both outputs and `nb` samples of
/// the input from delay `nk`,
/// y_i(t) = -Σ_k a_ik,x x(t-k) - Σ_k a_ik,φ φ(t-k) + Σ_j b_ij u(t-nk-j) + e_i(t),
/// on the record resampled by `decimation` (block means). The coupling through the other
/// output is what a single-input, single-output ARX misses: the pendulum's angle drives the
/// cart's motion in a balancing loop, and the other way round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArxTwoOutputs {
    pub na: usize,
    pub nb: usize,
    pub nk: usize,
    pub decimation: usize,
    /// The sample time of the model, s (the record's times the decimation).
    pub sample_time_secs: f64,
    /// Per output (x, φ): the coefficients, [x lags (na), φ lags (na), input lags (nb)].
    pub theta: [Vec<f64>; 2],
}

/// The three signals of a record resampled by block means: x, φ and V_c.
pub(crate) fn resampled(record: &Record, decimation: usize) -> [Vec<f64>; 3] {
    [
        decimate(&record.position_m, decimation),
        decimate(&record.angle_rad, decimation),
        decimate(&record.control_v, decimation),
    ]
}

impl ArxTwoOutputs {
    fn start(&self) -> usize {
        self.na.max(self.nb + self.nk).max(1)
    }

    /// The regressors at time `t`: the outputs' lags as `past(output, lag)` gives them (0 x,
    /// 1 φ; measured, or predicted inside a prediction's window) and the input `u`'s.
    fn regressors(
        &self,
        past: impl Fn(usize, usize) -> f64,
        u: &[f64],
        t: usize,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        for output in 0..2 {
            out.extend((1..=self.na).map(|k| -past(output, t - k)));
        }
        out.extend((0..self.nb).map(|j| u[t - self.nk - j]));
    }

    /// Fits the model to `record` by linear least squares (nalgebra's SVD).
    pub fn fit(
        record: &Record,
        na: usize,
        nb: usize,
        nk: usize,
        decimation: usize,
    ) -> Result<Self, IdentifyError> {
        let [x, phi, u] = resampled(record, decimation);
        let mut model = Self {
            na,
            nb,
            nk,
            decimation: decimation.max(1),
            sample_time_secs: record.sample_time_secs * decimation.max(1) as f64,
            theta: [Vec::new(), Vec::new()],
        };
        let start = model.start();
        let columns = 2 * na + nb;
        let n = x.len();
        if n <= start + 2 * columns {
            return Err(IdentifyError::HorizonTooLong {
                horizon_samples: start,
            });
        }
        let rows = n - start;
        let mut matrix = DMatrix::zeros(rows, columns);
        let mut row_values = Vec::with_capacity(columns);
        for (row, t) in (start..n).enumerate() {
            model.regressors(|output, i| [&x, &phi][output][i], &u, t, &mut row_values);
            for (column, value) in row_values.iter().enumerate() {
                matrix[(row, column)] = *value;
            }
        }
        let svd = matrix.svd(true, true);
        for (output, signal) in [&x, &phi].into_iter().enumerate() {
            let target = DVector::from_iterator(rows, signal[start..].iter().copied());
            let theta = svd
                .solve(&target, 1e-12)
                .map_err(|e| IdentifyError::NotConverged(format!("ARX least squares: {e}")))?;
            model.theta[output] = theta.iter().copied().collect();
        }
        Ok(model)
    }

    /// The prediction of `record` (resampled as the model is) up to `horizon` samples ahead,
    /// restarted every `horizon` samples from the measured past: each window uses the data
    /// before it and its own predictions only. Returns the resampled measured (x, φ) and the
    /// predictions.
    pub fn predict(&self, record: &Record, horizon: usize) -> ([Vec<f64>; 2], [Vec<f64>; 2]) {
        self.predict_after(record, 0, horizon)
    }

    /// [`ArxTwoOutputs::predict`] with the windows from the model's first sample at or after
    /// the record's sample `first`: the samples before it are the past the first window starts
    /// from (as [`crate::identify::predict::Predictor::predict_after`] gives the physical
    /// model's observer). The samples before the first window are the measured ones.
    pub fn predict_after(
        &self,
        record: &Record,
        first: usize,
        horizon: usize,
    ) -> ([Vec<f64>; 2], [Vec<f64>; 2]) {
        let [x, phi, u] = resampled(record, self.decimation);
        let n = x.len();
        let mut predicted = [x.clone(), phi.clone()];
        let start = self.start().max(self.first_sample_after(first));
        let horizon = horizon.max(1);
        let mut row = Vec::new();
        let mut window_start = start;
        for t in start..n {
            if (t - start) % horizon == 0 {
                window_start = t;
            }
            // Inside a window the outputs before its start are measured, after it predicted.
            let past = |output: usize, i: usize| {
                if i < window_start {
                    [&x, &phi][output][i]
                } else {
                    predicted[output][i]
                }
            };
            self.regressors(past, &u, t, &mut row);
            let values: [f64; 2] = std::array::from_fn(|output| {
                row.iter()
                    .zip(&self.theta[output])
                    .map(|(r, c)| r * c)
                    .sum()
            });
            predicted[0][t] = values[0];
            predicted[1][t] = values[1];
        }
        ([x, phi], predicted)
    }

    /// The fits of the prediction of `record` up to `horizon_secs` ahead, percent.
    pub fn fits(&self, record: &Record, horizon_secs: f64) -> Fits {
        self.fits_after(record, 0, horizon_secs)
    }

    /// The fits of [`ArxTwoOutputs::predict_after`]'s prediction, over the model's samples
    /// from the first at or after the record's sample `first`.
    pub fn fits_after(&self, record: &Record, first: usize, horizon_secs: f64) -> Fits {
        let horizon = samples_in(horizon_secs, self.sample_time_secs);
        let (measured, predicted) = self.predict_after(record, first, horizon);
        let from = self.first_sample_after(first).min(measured[0].len());
        Fits {
            fit_x: fit_percent(&measured[0][from..], &predicted[0][from..]),
            fit_phi: fit_percent(&measured[1][from..], &predicted[1][from..]),
        }
    }

    /// The prediction `horizon_secs` ahead of `record`'s samples from `first` on, pooled over
    /// the grids of restarts [`super::restarts::prediction_fits`] pools the physical model's
    /// over (at the ARX's own rate: offsets of whole model samples).
    pub fn pooled_fits(&self, record: &Record, first: usize, horizon_secs: f64) -> Fits {
        let horizon = samples_in(horizon_secs, self.sample_time_secs);
        let (measured, _) = self.predict_after(record, first, horizon);
        let from = self.first_sample_after(first).min(measured[0].len());
        let mut pool = Pool::new(&measured[0][from..], &measured[1][from..]);
        for offset in phase_offsets(horizon, RESTART_PHASES) {
            let start = (from + offset).min(measured[0].len());
            let (_, predicted) = self.predict_after(record, start * self.decimation, horizon);
            pool.add(
                [&measured[0][start..], &measured[1][start..]],
                [&predicted[0][start..], &predicted[1][start..]],
            );
        }
        pool.fits()
    }

    /// The model's first sample (a block of `decimation` record samples) that begins at or
    /// after the record's sample `first`.
    fn first_sample_after(&self, first: usize) -> usize {
        first.div_ceil(self.decimation.max(1))
    }
}

/// The rates a black box is tried at: decimations giving model sample times of about 2, 5, 10
/// and 20 ms (and the record's own rate), none finer than the record.
pub fn candidate_decimations(sample_time_secs: f64) -> Vec<usize> {
    let mut out: Vec<usize> = [0.0, 0.002, 0.005, 0.01, 0.02]
        .iter()
        .map(|&secs| samples_in(secs, sample_time_secs))
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// The best two-output ARX for predicting `horizon_secs` ahead, with orders `na`, `nb` from 1
/// to `max_order` (delay 1) and the decimations of [`candidate_decimations`], chosen on data it
/// was not fitted on: each candidate is fitted on the first two thirds of `train` and scored
/// (mean of the two fits, pooled over grids of restarts: [`ArxTwoOutputs::pooled_fits`]) on its
/// last third; the winner is refitted on all of `train`.
pub fn best_arx(
    train: &Record,
    max_order: usize,
    horizon_secs: f64,
) -> Result<ArxTwoOutputs, IdentifyError> {
    let duration = train.duration_secs();
    let split = 2.0 * duration / 3.0;
    let estimation = train
        .span(0.0, split)
        .map_err(|e| IdentifyError::Simulation(e.to_string()))?;
    let validation = train
        .span(split, duration + train.sample_time_secs)
        .map_err(|e| IdentifyError::Simulation(e.to_string()))?;
    let mut best: Option<(f64, (usize, usize, usize))> = None;
    for decimation in candidate_decimations(train.sample_time_secs) {
        for na in 1..=max_order {
            for nb in 1..=max_order {
                let Ok(model) = ArxTwoOutputs::fit(&estimation, na, nb, 1, decimation) else {
                    continue;
                };
                let score = model.pooled_fits(&validation, 0, horizon_secs).mean();
                if score.is_finite() && best.is_none_or(|(b, _)| score > b) {
                    best = Some((score, (na, nb, decimation)));
                }
            }
        }
    }
    let Some((_, (na, nb, decimation))) = best else {
        return Err(IdentifyError::NotConverged(
            "no ARX model could be fitted to the record".into(),
        ));
    };
    ArxTwoOutputs::fit(train, na, nb, 1, decimation)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record whose outputs follow a known two-output ARX(1, 1, 1) exactly, driven by a
    /// deterministic pseudo-random input.
    fn known_system(n: usize) -> (Record, [[f64; 3]; 2]) {
        // x(t) = 0.9 x(t-1) + 0.05 φ(t-1) + 0.2 u(t-1); φ(t) = -0.1 x(t-1) + 0.8 φ(t-1) - 0.3 u(t-1)
        // as θ = [a_x, a_φ, b] with the regressors' signs (-x, -φ, u).
        let theta = [[-0.9, -0.05, 0.2], [0.1, -0.8, -0.3]];
        let mut seed = 12345_u64;
        let mut u = Vec::with_capacity(n);
        for _ in 0..n {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            u.push(((seed >> 33) as f64 / (1u64 << 31) as f64) - 0.5);
        }
        let (mut x, mut phi) = (vec![0.0; n], vec![0.0; n]);
        for t in 1..n {
            x[t] = -theta[0][0] * x[t - 1] - theta[0][1] * phi[t - 1] + theta[0][2] * u[t - 1];
            phi[t] = -theta[1][0] * x[t - 1] - theta[1][1] * phi[t - 1] + theta[1][2] * u[t - 1];
        }
        let record = Record {
            rig: Default::default(),
            stick_length_m: 1.0,
            sample_time_secs: 0.01,
            cart_mass_kg: None,
            stick_mass_kg: None,
            facts: Default::default(),
            time_secs: (0..n).map(|k| k as f64 * 0.01).collect(),
            control_v: u,
            position_m: x,
            angle_rad: phi,
            reference_m: None,
            state_feedback: Vec::new(),
        };
        (record, theta)
    }

    #[test]
    fn a_two_output_arx_recovers_a_known_system_and_predicts_from_the_past_only() {
        let (record, theta) = known_system(600);
        let model = ArxTwoOutputs::fit(&record, 1, 1, 1, 1).expect("a fit");
        for (fitted, truth) in model.theta.iter().zip(theta) {
            for (value, expected) in fitted.iter().zip(truth) {
                assert!((value - expected).abs() < 1e-9, "{:?}", model.theta);
            }
        }
        // Exact, so every horizon predicts exactly.
        let fits = model.fits(&record, 0.5);
        assert!(fits.fit_x > 99.999 && fits.fit_phi > 99.999, "{fits:?}");
        // Changing the data from a window's start on leaves every earlier window's prediction.
        let horizon = 10;
        let (_, before) = model.predict(&record, horizon);
        let mut changed = record.clone();
        let from = 1 + 20 * horizon;
        for k in from..changed.len() {
            changed.position_m[k] += 1.0;
        }
        let (_, after) = model.predict(&changed, horizon);
        for k in 0..from + 1 {
            assert_eq!(before[0][k], after[0][k], "sample {k}");
        }
        assert_ne!(before[0][from + horizon + 1], after[0][from + horizon + 1]);
    }

    #[test]
    fn the_best_arx_is_chosen_on_held_out_data() {
        let (record, _) = known_system(900);
        let model = best_arx(&record, 3, 0.1).expect("a model");
        assert_eq!(
            model.decimation, 1,
            "the exact system is at the record's rate"
        );
        assert!(model.fits(&record, 0.1).mean() > 99.9);
        assert_eq!(candidate_decimations(0.001), vec![1, 2, 5, 10, 20]);
        assert_eq!(candidate_decimations(0.01), vec![1, 2]);
    }
}
