//! Where the model fails: residuals over time with the segments outside a confidence band,
//! residual autocorrelation and cross-correlation with the input with 99 % bands (the whiteness
//! and independence tests of Ljung, *System Identification*, 2nd ed., section 16.6), and the
//! residual binned against the input and the states, where the effects leave their signatures.

use serde::{Deserialize, Serialize};

use crate::measurement::Record;

use super::predict::Prediction;
use super::segment::{half_window, ANGLE_HALF_WINDOW_SECS, POSITION_HALF_WINDOW_SECS};

/// Two-sided 99 % point of the standard normal distribution.
pub const Z_99: f64 = 2.576;

/// Normalized autocorrelation ρ_k of `e` for lags 0..=max_lag (ρ_0 = 1).
pub fn autocorrelation(e: &[f64], max_lag: usize) -> Vec<f64> {
    let e = mean_free(e, e.len());
    let e0 = energy(&e);
    (0..=max_lag)
        .map(|k| lagged_product(&e, &e, k as isize, e0))
        .collect()
}

/// Normalized cross-correlation r_k = Σ a_t b_{t-k} / (||a|| ||b||) of the mean-free signals
/// for k = -max_lag..=max_lag (index k + max_lag). Positive k: `b` leads `a`.
pub fn cross_correlation(a: &[f64], b: &[f64], max_lag: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    let (a, b) = (mean_free(a, n), mean_free(b, n));
    let norm = (energy(&a) * energy(&b)).sqrt();
    let lag = max_lag as isize;
    (-lag..=lag)
        .map(|k| lagged_product(&a, &b, k, norm))
        .collect()
}

/// The first `n` samples of `y` less their mean.
fn mean_free(y: &[f64], n: usize) -> Vec<f64> {
    let mean = y[..n].iter().sum::<f64>() / n.max(1) as f64;
    y[..n].iter().map(|v| v - mean).collect()
}

fn energy(y: &[f64]) -> f64 {
    y.iter().map(|v| v * v).sum()
}

/// Σ_t a_t b_{t-k} / `norm` over the t where both exist (0 for a zero `norm`).
fn lagged_product(a: &[f64], b: &[f64], k: isize, norm: f64) -> f64 {
    if norm == 0.0 {
        return 0.0;
    }
    let n = a.len().min(b.len());
    let shift = k.unsigned_abs().min(n);
    let sum: f64 = if k >= 0 {
        a[shift..n]
            .iter()
            .zip(&b[..n - shift])
            .map(|(x, y)| x * y)
            .sum()
    } else {
        a[..n - shift]
            .iter()
            .zip(&b[shift..n])
            .map(|(x, y)| x * y)
            .sum()
    };
    sum / norm
}

/// The residuals' correlation time, samples: 1 + 2 Σ ρ_k over the lags up to the first
/// non-positive ρ_k (Bartlett's formula for the variance of a mean; n / τ is the effective
/// number of independent samples), at most 200 lags. 1 for white residuals.
pub fn correlation_time_samples(e: &[f64]) -> f64 {
    let max_lag = 200.min(e.len().saturating_sub(1));
    let e = mean_free(e, e.len());
    let e0 = energy(&e);
    let mut tau = 1.0;
    // The lags one at a time: the sum usually stops within a few.
    for k in 1..=max_lag {
        let r = lagged_product(&e, &e, k as isize, e0);
        if r <= 0.0 {
            break;
        }
        tau += 2.0 * r;
    }
    tau
}

/// A stretch of samples where a residual stays outside its band.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub start_secs: f64,
    pub end_secs: f64,
}

/// The residual analysis of one output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputResiduals {
    /// Measured minus predicted, in the output's unit.
    pub residual: Vec<f64>,
    /// Half-width of the confidence band: 99 % of a normal residual with the noise level that
    /// the data themselves show (the spread of the one-step-ahead part), in the output's unit.
    pub band: f64,
    /// Stretches of at least 5 samples outside the band.
    pub failing: Vec<Segment>,
    /// ρ_k for k = 0..=lags.
    pub autocorrelation: Vec<f64>,
    /// Correlation with the input for k = -lags..=lags.
    pub input_correlation: Vec<f64>,
    /// The 99 % band of the correlations of white noise independent of the input: z / √n.
    pub correlation_band: f64,
    /// Share of lags 1..=lags of the autocorrelation outside the band.
    pub whiteness_failures: f64,
    /// Share of lags of the cross-correlation outside the band.
    pub independence_failures: f64,
}

/// How the residual's root-mean-square depends on where the cart is: the signatures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Signatures {
    /// RMS of the position residual within 5 samples after a V_c sign change over the RMS
    /// elsewhere: backlash, the worm's lock and Coulomb friction show at reversals.
    pub x_at_reversal_ratio: f64,
    /// RMS of the position residual with |V_c| below 0.15 V over the RMS above: a dead zone.
    pub x_small_input_ratio: f64,
    /// RMS of the position residual with |V_c| in the top 10 % over the rest: battery sag and
    /// tire slip grow with the current and the acceleration.
    pub x_large_input_ratio: f64,
    /// RMS of the angle residual with |φ̇| below 0.05 rad/s over the rest: pivot stiction.
    pub phi_slow_pivot_ratio: f64,
    /// Mean of the angle residual over its RMS: a constant bias points to a sensor zero error.
    pub phi_bias: f64,
    /// Mean of V_c over its RMS: a balanced cart that something pushes along the rail needs a
    /// command that is not zero on average (a constant force).
    #[serde(default)]
    pub vc_bias: f64,
    /// Lag (samples) of the largest correlation of the position residual with the input's
    /// increments: an unmodelled delay shows at lag 0 or 1.
    pub x_input_lag_samples: i64,
}

/// Residuals, tests and signatures of a prediction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResidualAnalysis {
    /// The cart velocity the data show (the restart estimate's local fit of x), m/s: the axis
    /// against which friction and slip show.
    pub cart_velocity_m_per_s: Vec<f64>,
    pub x: OutputResiduals,
    pub phi: OutputResiduals,
    pub signatures: Signatures,
}

/// Lags shown in the correlation tests: 25 samples (0.25 s at 10 ms).
pub const LAGS: usize = 25;

fn analyse_output(
    measured: &[f64],
    predicted: &[f64],
    input: &[f64],
    time_secs: &[f64],
    horizon: usize,
) -> OutputResiduals {
    let n = measured.len().min(predicted.len());
    let residual: Vec<f64> = (0..n).map(|k| measured[k] - predicted[k]).collect();
    // The noise level: the residual one sample after each restart, where the model has had no
    // time to go wrong.
    let early: Vec<f64> = (1..n)
        .filter(|k| k % horizon == 1)
        .map(|k| residual[k])
        .collect();
    let noise_rms = rms(&early).max(1e-12);
    let band = Z_99 * noise_rms * std::f64::consts::SQRT_2;
    let mut failing = Vec::new();
    let mut start: Option<usize> = None;
    for k in 0..=n {
        let outside = k < n && residual[k].abs() > band;
        match (outside, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if k - s >= 5 {
                    failing.push(Segment {
                        start_secs: time_secs[s],
                        end_secs: time_secs[k - 1],
                    });
                }
                start = None;
            }
            _ => {}
        }
    }
    let lags = LAGS.min(n.saturating_sub(1));
    let autocorrelation = autocorrelation(&residual, lags);
    let input_correlation = cross_correlation(&residual, input, lags);
    let correlation_band = Z_99 / (n.max(1) as f64).sqrt();
    let outside = |values: &[f64]| {
        values.iter().filter(|r| r.abs() > correlation_band).count() as f64
            / values.len().max(1) as f64
    };
    OutputResiduals {
        whiteness_failures: outside(&autocorrelation[1.min(autocorrelation.len())..]),
        independence_failures: outside(&input_correlation),
        residual,
        band,
        failing,
        autocorrelation,
        input_correlation,
        correlation_band,
    }
}

fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// RMS of `values` where `select` holds over the RMS where it does not (1 when either is
/// empty).
fn rms_ratio(values: &[f64], select: impl Fn(usize) -> bool) -> f64 {
    let (inside, outside): (Vec<f64>, Vec<f64>) = {
        let mut inside = Vec::new();
        let mut outside = Vec::new();
        for (k, &v) in values.iter().enumerate() {
            if select(k) {
                inside.push(v);
            } else {
                outside.push(v);
            }
        }
        (inside, outside)
    };
    let (a, b) = (rms(&inside), rms(&outside));
    if inside.is_empty() || outside.is_empty() || b == 0.0 {
        1.0
    } else {
        a / b
    }
}

/// Analyses `prediction` against `record`.
pub fn analyse(record: &Record, prediction: &Prediction) -> ResidualAnalysis {
    let horizon = prediction.horizon_samples.max(1);
    let x = analyse_output(
        &record.position_m,
        &prediction.position_m,
        &record.control_v,
        &record.time_secs,
        horizon,
    );
    let phi = analyse_output(
        &record.angle_rad,
        &prediction.angle_rad,
        &record.control_v,
        &record.time_secs,
        horizon,
    );
    let vc = &record.control_v;
    let n = x.residual.len();
    let reversal_window = half_window(record, 0.05);
    let mut since_reversal = vec![usize::MAX; n];
    let mut last = None;
    for k in 1..n {
        if vc[k] * vc[k - 1] < 0.0 {
            last = Some(k);
        }
        if let Some(l) = last {
            since_reversal[k] = k - l;
        }
    }
    let mut sorted: Vec<f64> = vc.iter().map(|v| v.abs()).collect();
    sorted.sort_by(f64::total_cmp);
    let top = sorted.get(n * 9 / 10).copied().unwrap_or(f64::INFINITY);
    let ts = record.sample_time_secs;
    let angle_half = half_window(record, ANGLE_HALF_WINDOW_SECS);
    let phi_dot: Vec<f64> = (0..n)
        .map(|k| super::segment::local_value_and_slope(&record.angle_rad, k, angle_half, ts).1)
        .collect();
    let dvc: Vec<f64> = (0..n)
        .map(|k| if k == 0 { 0.0 } else { vc[k] - vc[k - 1] })
        .collect();
    let increments = cross_correlation(&x.residual, &dvc, 5);
    let (best_lag, _) = increments
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((5, &0.0));
    let signatures = Signatures {
        // Within 0.05 s of a reversal of V_c (5 samples at 10 ms).
        x_at_reversal_ratio: rms_ratio(&x.residual, |k| since_reversal[k] <= reversal_window),
        x_small_input_ratio: rms_ratio(&x.residual, |k| vc[k].abs() < 0.15),
        x_large_input_ratio: rms_ratio(&x.residual, |k| vc[k].abs() >= top),
        phi_slow_pivot_ratio: rms_ratio(&phi.residual, |k| phi_dot[k].abs() < 0.05),
        phi_bias: {
            let mean = phi.residual.iter().sum::<f64>() / n.max(1) as f64;
            mean / rms(&phi.residual).max(1e-12)
        },
        vc_bias: {
            let mean = vc.iter().sum::<f64>() / vc.len().max(1) as f64;
            mean / rms(vc).max(1e-12)
        },
        x_input_lag_samples: best_lag as i64 - 5,
    };
    ResidualAnalysis {
        cart_velocity_m_per_s: (0..n)
            .map(|k| {
                super::segment::local_value_and_slope(
                    &record.position_m,
                    k,
                    half_window(record, POSITION_HALF_WINDOW_SECS),
                    ts,
                )
                .1
            })
            .collect(),
        x,
        phi,
        signatures,
    }
}
