//! The angle from the cart's measured motion: the pendulum's equation alone (eq. 4.2), driven
//! by the cart's motion as the encoder measured it instead of the model's cart, restarted
//! every horizon from the same start states as the model's true prediction ([`Predictor`]). It separates where an
//! angle's prediction fails: when the angle follows the measured cart well and the model's
//! own prediction of it does not, the error comes from the cart's model (the drive, its
//! friction, the command's path), since the pendulum only sees the cart's acceleration; when
//! even the measured cart cannot carry the angle, it comes from the pendulum's model (its
//! facts, the pivot, the angle sensor) or from the start state, which the upright pendulum's
//! unstable pole amplifies whatever drives it.
//!
//! Not a prediction: it reads the cart's measured motion over each horizon, after the
//! moment it starts from (and a window of it on either side for the acceleration).
//!
//! With the cart's acceleration ẍ (m/s²) given, eq. 4.2 divided by m_p l_c is
//! L_e φ̈ = g sin φ - ẍ cos φ + τ / (m_p l_c), with L_e = J_p / (m_p l_c) the equivalent
//! simple pendulum's length (m) and τ the pivot's torque (N m), here none. Integrated as it
//! stands it would take the measured position's second derivative twice over, and a sampled
//! acceleration misses how it moves within a sample. So it is integrated for
//! ψ = L_e φ + c x, with c = ±1 the sign of cos φ at the segment's start, exactly:
//! ψ̈ = g sin φ - ẍ (cos φ - c), φ = (ψ - c x) / L_e. Near upright (or hanging, with c = -1)
//! the acceleration's term is small, and the cart's motion enters through its position,
//! interpolated within a sample from its smoothed values and velocities (cubic Hermite). The
//! position, velocity and acceleration are those of least-squares parabolas through centred
//! windows of the measured position (Savitzky and Golay, *Analytical Chemistry* 36, 1964),
//! as wide as the position sensor's noise needs ([`acceleration_half_window`]). Left out: the
//! pivot's friction (`pivot_friction`); on a drive whose tyres slip, the encoder reads the
//! wheel, whose motion is not the cart's.

use serde::{Deserialize, Serialize};

use crate::measurement::Record;
use crate::params::{Params, GRAVITY_M_PER_S2};

use super::observer::{angle_offset_rad, sensor_noise};
use super::predict::{horizon_samples, samples_in, Fits, Predictor};
use super::restarts::{phase_offsets, prediction_fits, Pool, RESTART_PHASES};

/// How much better (percentage points) the angle from the cart's measured motion must follow
/// the angle than the model's prediction does for the angle's error to be the cart's model's:
/// a tenth of the fit's scale, well above the point or two the two differ by with a right
/// model (`tests/identify.rs`).
pub const CART_SHARE_POINTS: f64 = 10.0;

/// Where a model's error in the angle lies: its true prediction of the angle beside the angle
/// from the cart's measured motion, at [`AngleSplit::horizon_secs_for`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleSplit {
    pub horizon_secs: f64,
    /// The model's true prediction of the angle, percent (pooled over the grids of restarts).
    pub predicted_fit_phi: f64,
    /// The angle from the cart's measured motion ([`angle_fit`]), percent.
    pub driven_fit_phi: f64,
}

impl AngleSplit {
    /// The horizon the split is judged at, s: two time constants of the upright pendulum's
    /// unstable pole, 2 √(L_e / g) (0.41 s for the shared real run's 0.42 m, 0.52 s for the
    /// thesis's 1 m stick), over which a start state's error grows e² ≈ 7.4 times; a cart's
    /// model that is wrong has shown by then, and the start state has not yet swamped it.
    pub fn horizon_secs_for(model: &Params) -> f64 {
        2.0 * (model.stick.equivalent_length_m() / GRAVITY_M_PER_S2).sqrt()
    }

    /// The split for `model` on `record` (its whole length), or `None` when the observer
    /// cannot run or the angle is constant.
    pub fn of(model: &Params, record: &Record) -> Option<Self> {
        let horizon_secs = Self::horizon_secs_for(model);
        let predictor = Predictor::new(model, record).ok()?;
        let horizon = horizon_samples(record, horizon_secs);
        let split = Self {
            horizon_secs,
            predicted_fit_phi: prediction_fits(&predictor, record, 0, horizon).fit_phi,
            driven_fit_phi: angle_fit(&predictor, record, 0, horizon),
        };
        (split.predicted_fit_phi.is_finite() && split.driven_fit_phi.is_finite()).then_some(split)
    }

    /// Whether the angle's error is the cart's model's: the measured cart carries the angle
    /// at least [`CART_SHARE_POINTS`] better than the model's own cart.
    pub fn in_the_cart(&self) -> bool {
        self.driven_fit_phi - self.predicted_fit_phi >= CART_SHARE_POINTS
    }

    /// In words, for a diagnosis's summary: the figures and [`AngleSplit::reading`].
    pub fn words(&self) -> String {
        format!(
            "{:.2} s ahead the pendulum follows the cart's measured motion at {:.1} % where the \
             model predicts the angle at {:.1} %: {}",
            self.horizon_secs,
            self.driven_fit_phi,
            self.predicted_fit_phi,
            self.reading()
        )
    }

    /// Whose the angle's error is, in words.
    pub fn reading(&self) -> String {
        if self.in_the_cart() {
            format!(
                "the cart's model (its drive, friction or command path) costs the angle's \
                 prediction {:.1} points; what the measured cart leaves is the pendulum's (its \
                 facts, its pivot, the angle sensor) or the start state's",
                self.driven_fit_phi - self.predicted_fit_phi
            )
        } else {
            "the angle's error is not the cart's model's but the pendulum's (its facts, its \
             pivot, the angle sensor) or the start state's"
                .to_string()
        }
    }
}

/// The most noise the position sensor's quantum and noise may leave on the cart's fitted
/// acceleration, m/s² (standard deviation): a twenty-fifth of the shared real run's
/// acceleration, 0.53 m/s² rms (median 0.21 m/s²), and a five-hundredth of g.
pub const ACCELERATION_NOISE_M_PER_S2: f64 = 0.02;

/// The narrowest and the widest half-width of the centred window the acceleration is fitted
/// over, s. A balancing cart's motion changes over a tenth of a second or more, so a window
/// of ±20 ms follows it; ±0.25 s is as wide as a coarse sensor gets (an 8-bit counter's
/// 7.8 mm steps at 10 ms need about ±0.3 s for the noise above).
pub const ACCELERATION_HALF_WINDOW_SECS: (f64, f64) = (0.02, 0.25);

/// The half-width of the acceleration's window, samples: the narrowest from the first of
/// [`ACCELERATION_HALF_WINDOW_SECS`] whose noise from a position error of
/// `position_noise_m` (standard deviation, white) is at most [`ACCELERATION_NOISE_M_PER_S2`],
/// and at most the second. The fitted acceleration's noise is 2 σ / (√(Σ w_k²) T²), with
/// w_k the window's weights (`parabola_weights`).
pub fn acceleration_half_window(position_noise_m: f64, sample_time_secs: f64) -> usize {
    let (narrowest, widest) = ACCELERATION_HALF_WINDOW_SECS;
    let (lo, hi) = (
        samples_in(narrowest, sample_time_secs),
        samples_in(widest, sample_time_secs),
    );
    (lo..hi)
        .find(|&half| {
            let (_, norm) = parabola_weights(half);
            2.0 * position_noise_m / (norm.sqrt() * sample_time_secs.powi(2))
                <= ACCELERATION_NOISE_M_PER_S2
        })
        .unwrap_or(hi.max(lo))
}

/// The weights of the k² coefficient of a least-squares parabola over k = -M ..= M, and the
/// sum of their squares: w_k = k² - M (M + 1) / 3 (k² less its mean; odd powers drop out of
/// a centred window), the coefficient Σ w_k y_k / Σ w_k².
fn parabola_weights(half: usize) -> (Vec<f64>, f64) {
    let m = half as f64;
    let mean_square = m * (m + 1.0) / 3.0;
    let weights: Vec<f64> = (-(half as i64)..=half as i64)
        .map(|k| (k * k) as f64 - mean_square)
        .collect();
    let norm = weights.iter().map(|w| w * w).sum();
    (weights, norm)
}

/// The measured position smoothed: at each sample, the value, slope and second derivative of
/// the least-squares parabola through the `2 half + 1` samples centred on it (near the ends,
/// the nearest centred window that fits), m, m/s and m/s². A record shorter than three
/// samples keeps its values, with no motion.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CartMotion {
    pub position_m: Vec<f64>,
    pub velocity_m_per_s: Vec<f64>,
    pub acceleration_m_per_s2: Vec<f64>,
}

impl CartMotion {
    pub(crate) fn of(position_m: &[f64], sample_time_secs: f64, half: usize) -> Self {
        let n = position_m.len();
        let half = half.max(1).min(n.saturating_sub(1) / 2);
        if half == 0 {
            return Self {
                position_m: position_m.to_vec(),
                velocity_m_per_s: vec![0.0; n],
                acceleration_m_per_s2: vec![0.0; n],
            };
        }
        let (weights, norm) = parabola_weights(half);
        let m = half as f64;
        let mean_square = m * (m + 1.0) / 3.0;
        // Σ k² over the window, for the slope Σ k y_k / Σ k².
        let sum_squares = (2.0 * m + 1.0) * mean_square;
        let ts = sample_time_secs;
        let mut motion = Self {
            position_m: Vec::with_capacity(n),
            velocity_m_per_s: Vec::with_capacity(n),
            acceleration_m_per_s2: Vec::with_capacity(n),
        };
        for i in 0..n {
            let centre = i.clamp(half, n - 1 - half);
            let window = &position_m[centre - half..=centre + half];
            let mean = window.iter().sum::<f64>() / window.len() as f64;
            let curvature = weights.iter().zip(window).map(|(w, y)| w * y).sum::<f64>() / norm;
            let slope = window
                .iter()
                .enumerate()
                .map(|(j, y)| (j as f64 - m) * y)
                .sum::<f64>()
                / sum_squares;
            // The parabola c₀ + c₁ k + c₂ k² at this sample's k (0 unless near an end).
            let k = i as f64 - centre as f64;
            let value = mean - curvature * mean_square + slope * k + curvature * k * k;
            motion.position_m.push(value);
            motion
                .velocity_m_per_s
                .push((slope + 2.0 * curvature * k) / ts);
            motion
                .acceleration_m_per_s2
                .push(2.0 * curvature / (ts * ts));
        }
        motion
    }

    /// The position a fraction `s` (0 to 1) of the way from sample `k` to `k + 1`: the cubic
    /// Hermite curve through the two samples' values and velocities.
    fn position_between(&self, k: usize, s: f64, sample_time_secs: f64) -> f64 {
        let (p0, p1) = (self.position_m[k], self.position_m[k + 1]);
        let (v0, v1) = (
            self.velocity_m_per_s[k] * sample_time_secs,
            self.velocity_m_per_s[k + 1] * sample_time_secs,
        );
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * v0
            + (-2.0 * s3 + 3.0 * s2) * p1
            + (s3 - s2) * v1
    }
}

/// The angle of `record` from sample `first` on, restarted every `horizon` samples from the
/// predictor's start states (the estimate from the data before each restart) and driven by
/// the cart's measured motion, pooled over [`RESTART_PHASES`] grids as the true
/// prediction is ([`super::restarts::prediction_fits`]). Returns the angle's fit, percent
/// (not a number for a constant angle).
pub fn angle_fit(predictor: &Predictor, record: &Record, first: usize, horizon: usize) -> f64 {
    let ts = record.sample_time_secs;
    let (position_noise_m, _) = sensor_noise(predictor.params());
    let half = acceleration_half_window(position_noise_m, ts);
    let motion = CartMotion::of(&record.position_m, ts, half);
    let n = record.len().min(predictor.filtered().len());
    let first = first.min(n);
    let mut pool = Pool::new(&record.position_m[first..n], &record.angle_rad[first..n]);
    for offset in phase_offsets(horizon, RESTART_PHASES) {
        let start = (first + offset).min(n);
        let angle = driven_angle(predictor, record, &motion, start, n, horizon);
        pool.add(
            [&record.position_m[start..n], &record.angle_rad[start..n]],
            [&record.position_m[start..n], &angle],
        );
    }
    let Fits { fit_phi, .. } = pool.fits();
    fit_phi
}

/// The driven angle of samples `from .. n`, as measured (with the model's sensor offset),
/// each segment of `horizon` from the start state of the sample before it, as the model's
/// prediction starts ([`Predictor::predict_after`]): the angle, its rate and the cart's
/// velocity the observer's (ψ̇ = L_e φ̇ + c ẋ grows any error of ẋ as one of φ̇), the cart's
/// motion from there the smoothed measured one. A segment whose state leaves the finite
/// numbers holds its last finite angle.
fn driven_angle(
    predictor: &Predictor,
    record: &Record,
    motion: &CartMotion,
    from: usize,
    n: usize,
    horizon: usize,
) -> Vec<f64> {
    let params = predictor.params();
    let length_m = params.stick.equivalent_length_m();
    let ts = record.sample_time_secs;
    let filtered = predictor.filtered();
    let horizon = horizon.max(1);
    let mut out = Vec::with_capacity(n - from);
    let mut start = from;
    while start < n {
        let end = (start + horizon).min(n);
        let mut k = start.saturating_sub(1);
        let (angle, rate) = (
            filtered[k].angle_rad,
            filtered[k].angular_velocity_rad_per_s,
        );
        if start == 0 {
            out.push(angle + angle_offset_rad(params, record.time_secs[0]));
        }
        let c = if angle.cos() < 0.0 { -1.0 } else { 1.0 };
        // ψ = L_e φ + c x and its rate.
        let mut psi = [
            length_m * angle + c * motion.position_m[k],
            length_m * rate + c * filtered[k].cart_velocity_m_per_s,
        ];
        let mut last_angle = angle;
        while k + 1 < end {
            let (a0, a1) = (
                motion.acceleration_m_per_s2[k],
                motion.acceleration_m_per_s2[k + 1],
            );
            // ψ̈ at a fraction s of the sample.
            let psi_rate = |state: [f64; 2], s: f64| {
                let x = motion.position_between(k, s, ts);
                let angle = (state[0] - c * x) / length_m;
                let acceleration = a0 + (a1 - a0) * s;
                [
                    state[1],
                    GRAVITY_M_PER_S2 * angle.sin() - acceleration * (angle.cos() - c),
                ]
            };
            let along =
                |state: [f64; 2], d: [f64; 2], h: f64| [state[0] + h * d[0], state[1] + h * d[1]];
            let k1 = psi_rate(psi, 0.0);
            let k2 = psi_rate(along(psi, k1, 0.5 * ts), 0.5);
            let k3 = psi_rate(along(psi, k2, 0.5 * ts), 0.5);
            let k4 = psi_rate(along(psi, k3, ts), 1.0);
            let next = [
                psi[0] + ts / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                psi[1] + ts / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            ];
            k += 1;
            let angle = (next[0] - c * motion.position_m[k]) / length_m;
            if angle.is_finite() && next[1].is_finite() {
                psi = next;
                last_angle = angle;
            }
            out.push(last_angle + angle_offset_rad(params, record.time_secs[k]));
        }
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parabolas_motion_is_exact_to_the_ends() {
        let ts = 0.01;
        let y: Vec<f64> = (0..50)
            .map(|k| {
                let t = k as f64 * ts;
                1.0 - 0.3 * t + 2.5 * t * t
            })
            .collect();
        for half in [1, 4, 10] {
            let motion = CartMotion::of(&y, ts, half);
            for (k, ((p, v), a)) in motion
                .position_m
                .iter()
                .zip(&motion.velocity_m_per_s)
                .zip(&motion.acceleration_m_per_s2)
                .enumerate()
            {
                let t = k as f64 * ts;
                assert!((p - y[k]).abs() < 1e-9, "half {half}, sample {k}: {p}");
                assert!(
                    (v - (-0.3 + 5.0 * t)).abs() < 1e-7,
                    "half {half}, sample {k}: {v}"
                );
                assert!((a - 5.0).abs() < 1e-6, "half {half}, sample {k}: {a}");
            }
            // Between samples the Hermite curve of a parabola is the parabola.
            let between = motion.position_between(7, 0.3, ts);
            let t = 7.3 * ts;
            assert!((between - (1.0 - 0.3 * t + 2.5 * t * t)).abs() < 1e-12);
        }
        let short = CartMotion::of(&[1.0, 2.0], ts, 4);
        assert_eq!(short.acceleration_m_per_s2, vec![0.0, 0.0]);
    }

    #[test]
    fn the_window_widens_with_the_position_sensors_noise() {
        // A 1 kHz encoder of 56 µm counts: σ = 16 µm; a 10 ms sample of an 8-bit counter over
        // ±1 m: 7.8 mm steps, σ = 2.3 mm.
        let fine = acceleration_half_window(56e-6 / 12_f64.sqrt(), 1e-3);
        let coarse = acceleration_half_window(7.8e-3 / 12_f64.sqrt(), 1e-2);
        assert!((20..=30).contains(&fine), "{fine}");
        assert_eq!(coarse, 25, "capped at ±0.25 s");
        // Noise-free data keep the narrowest window.
        assert_eq!(acceleration_half_window(1e-9, 1e-3), 20);
    }
}
