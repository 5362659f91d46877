//! The model against a record: states estimated from the data, k-step-ahead prediction over a
//! horizon restarted along the record, free run, and the fit of the System Identification
//! Toolbox (Ljung, *System Identification*, 2nd ed., section 16.4: `compare`).
//!
//! The plant is unstable, so a free run driven by the measured V_c leaves the data within a
//! second. The prediction therefore restarts every `horizon` samples from the state estimated
//! from the data at that sample, and runs the nonlinear plant open loop with the measured V_c
//! (zero-order hold, the model's input delay) over the horizon: each sample is predicted 1 to
//! `horizon` samples ahead. The estimated state is the local quadratic least-squares fit of the
//! measured x and φ around the restart (value and slope); the drive is taken as rolling with
//! the cart (no slip at the restart), the backlash engaged on the side the last V_c pushed.

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;
use crate::plant::{Contact, Mesh, Plant, PlantState};
use crate::sim::DelaySplit;

use super::IdentifyError;

/// Half-width of the local fit for the position's value and slope, samples: ±0.15 s at 10 ms,
/// long enough to average the 7.8 mm encoder steps, short against the position loop's seconds.
pub(crate) const POSITION_HALF_WINDOW: usize = 15;
/// Half-width for the angle: ±0.05 s, short against the unstable pole's 0.26 s time constant
/// (3.9 rad/s, Table 4.1), long enough to average the 2.7 mrad ADC steps and the noise.
pub(crate) const ANGLE_HALF_WINDOW: usize = 5;
/// Measurement noise assumed by the initial-state estimate: the encoder's 7.8 mm step as a
/// uniform error (7.8 mm / √12), m; the ADC's 2.7 mrad step with the sensor's 1 mrad noise, rad.
const POSITION_NOISE_M: f64 = 2.25e-3;
const ANGLE_NOISE_RAD: f64 = 1.3e-3;
/// Prior uncertainty of the smoothed state (x, ẋ, φ, φ̇) the estimate corrects: about the
/// smoothing's own error at these windows, SI units.
const STATE_PRIOR_STD: [f64; 4] = [3e-3, 2e-2, 1.5e-3, 2e-2];
/// A predicted angle beyond this (rad) has fallen: the rest of its segment holds the last value.
const FALLEN_ANGLE_RAD: f64 = 1.5;

/// The model's outputs along a record.
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Predicted measured position (wheel encoder), m.
    pub position_m: Vec<f64>,
    /// Predicted measured angle (true angle plus the model's sensor offset), rad.
    pub angle_rad: Vec<f64>,
    /// Samples per restart (the whole record for a free run).
    pub horizon_samples: usize,
    /// Segments whose prediction fell over or could not be integrated.
    pub failed_segments: usize,
    /// The numerical sensitivities used, for models that need them (see [`predict_reusing`]).
    pub sensitivities: Option<Sensitivities>,
}

/// Fit of a prediction, percent, per output.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Fits {
    pub fit_x: f64,
    pub fit_phi: f64,
}

impl Fits {
    /// Mean of the two fits, percent.
    pub fn mean(&self) -> f64 {
        0.5 * (self.fit_x + self.fit_phi)
    }
}

/// Fit, percent: 100 (1 - ||y - ŷ|| / ||y - mean(y)||) (the normalized root-mean-square error
/// fit of `compare`). 100 is perfect, 0 is no better than the mean, negative is worse.
pub fn fit_percent(measured: &[f64], predicted: &[f64]) -> f64 {
    let n = measured.len().min(predicted.len());
    if n == 0 {
        return f64::NAN;
    }
    let mean = measured[..n].iter().sum::<f64>() / n as f64;
    let error: f64 = measured[..n]
        .iter()
        .zip(predicted)
        .map(|(y, p)| (y - p).powi(2))
        .sum();
    let spread: f64 = measured[..n].iter().map(|y| (y - mean).powi(2)).sum();
    if spread == 0.0 {
        return if error == 0.0 {
            100.0
        } else {
            f64::NEG_INFINITY
        };
    }
    100.0 * (1.0 - (error / spread).sqrt())
}

/// Value and slope at sample `k` of the least-squares parabola through `y` over
/// `k - half ..= k + half` (clipped to the record), per second.
pub fn local_value_and_slope(y: &[f64], k: usize, half: usize, ts: f64) -> (f64, f64) {
    let start = k.saturating_sub(half);
    let end = (k + half + 1).min(y.len());
    // Normal equations of y = a + b τ + c τ², τ in samples from k.
    let mut s = [0.0_f64; 5];
    let mut r = [0.0_f64; 3];
    for (i, value) in y.iter().enumerate().take(end).skip(start) {
        let tau = i as f64 - k as f64;
        let mut power = 1.0;
        for (j, sj) in s.iter_mut().enumerate() {
            *sj += power;
            if j < 3 {
                r[j] += power * value;
            }
            power *= tau;
        }
    }
    let m = nalgebra::Matrix3::new(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
    match m.lu().solve(&nalgebra::Vector3::new(r[0], r[1], r[2])) {
        Some(coefficients) => (coefficients[0], coefficients[1] / ts),
        None => (y[k], 0.0),
    }
}

/// The model's sensor offset at `time_secs`, rad (zero without `angle_offset`).
fn angle_offset_rad(params: &Params, time_secs: f64) -> f64 {
    let offset = &params.effects.angle_offset;
    if params.effects.is_enabled(EffectId::AngleOffset) {
        offset.offset_rad + offset.drift_rad_per_s * time_secs
    } else {
        0.0
    }
}

/// The plant state the data show at sample `k`, shifted by `delta` in (x, ẋ, φ, φ̇).
fn estimated_state(
    plant: &Plant,
    params: &Params,
    record: &Record,
    k: usize,
    delta: [f64; 4],
) -> PlantState {
    let ts = record.sample_time_secs;
    let (x, x_dot) = local_value_and_slope(&record.position_m, k, POSITION_HALF_WINDOW, ts);
    let (phi, phi_dot) = local_value_and_slope(&record.angle_rad, k, ANGLE_HALF_WINDOW, ts);
    let phi = phi - angle_offset_rad(params, record.time_secs[k]);
    let (x, x_dot, phi, phi_dot) = (
        x + delta[0],
        x_dot + delta[1],
        phi + delta[2],
        phi_dot + delta[3],
    );
    let mut state = plant.initial_state(x, phi);
    state.cart_velocity_m_per_s = x_dot;
    state.wheel_velocity_m_per_s = x_dot;
    state.motor_velocity_m_per_s = x_dot;
    state.angular_velocity_rad_per_s = phi_dot;
    if let Mesh::Engaged { side } = state.modes.mesh {
        if side != 0 {
            let pushing = if k > 0 { record.control_v[k - 1] } else { 0.0 };
            let side = if pushing < 0.0 { -1 } else { 1 };
            state.modes.mesh = Mesh::Engaged { side };
            state.mesh_gap_m = state.mesh_gap_m.abs() * f64::from(side);
        }
    }
    // A stick turning at the restart is not held by pivot stiction (holding would cancel the
    // estimated φ̇ in the projection onto the holding contacts).
    if params.effects.is_enabled(EffectId::PivotFriction) && phi_dot != 0.0 {
        state.modes.pivot = Contact::Sliding {
            direction: phi_dot.signum(),
        };
    }
    plant.reconcile(&mut state);
    state
}

/// Predicts the record `horizon_samples` ahead, restarting from the data every
/// `horizon_samples` (a horizon of the record's length or more is a free run from the first
/// sample). The model is `params` with the record's sample time.
pub fn predict(
    params: &Params,
    record: &Record,
    horizon_samples: usize,
) -> Result<Prediction, IdentifyError> {
    predict_reusing(params, record, horizon_samples, None)
}

/// Sensitivity rows (∂x̂/∂state, ∂φ̂/∂state) of each sample of a prediction to its segment's
/// restart state.
pub type Sensitivities = Vec<(nalgebra::RowVector4<f64>, nalgebra::RowVector4<f64>)>;

/// [`predict`], reusing the numerical sensitivities of an earlier prediction at nearby
/// parameters (a fit's Jacobian: the differences in the parameters then cost one run each,
/// and stay consistent with the base point's correction).
pub fn predict_reusing(
    params: &Params,
    record: &Record,
    horizon_samples: usize,
    reuse: Option<&Sensitivities>,
) -> Result<Prediction, IdentifyError> {
    let mut run = PredictionRun::new(params, record, horizon_samples)?;
    run.advance(record, reuse, usize::MAX);
    Ok(run.finish())
}

/// A prediction computed a few segments at a time, so that a caller with a frame budget (the
/// app's workspace) can spread one over several calls: [`predict_reusing`] is
/// [`PredictionRun::new`], [`PredictionRun::advance`] until it reports done, and
/// [`PredictionRun::finish`]. Every call must pass the record it was made for.
pub struct PredictionRun {
    params: Params,
    plant: Plant,
    split: DelaySplit,
    steps: u32,
    horizon: usize,
    /// Whether the restart-state sensitivities are taken numerically (see `numeric` below).
    numeric: bool,
    /// Linear sensitivities C A_d^j, j = 0 .. horizon, for the other models.
    linear: Sensitivities,
    /// The next segment's first sample.
    start: usize,
    position_m: Vec<f64>,
    angle_rad: Vec<f64>,
    failed_segments: usize,
    all_sensitivities: Sensitivities,
    /// Work done so far, sample-runs (see [`PredictionRun::sample_runs`]).
    sample_runs: usize,
}

impl PredictionRun {
    /// Sets up the prediction of `record` by `params` (with the record's sample time),
    /// `horizon_samples` ahead; nothing is integrated yet.
    pub fn new(
        params: &Params,
        record: &Record,
        horizon_samples: usize,
    ) -> Result<Self, IdentifyError> {
        let mut params = params.clone();
        params.interface.sample_time_secs = record.sample_time_secs;
        params.validate()?;
        let plant = Plant::new(&params);
        let ts = record.sample_time_secs;
        let n = record.len();
        let horizon = horizon_samples.clamp(1, n.max(1));
        let steps = params.integration.steps_per_sample;
        let delay_secs = if params.effects.is_enabled(EffectId::InputDelay) {
            params.effects.input_delay.delay_secs
        } else {
            0.0
        };
        let split = DelaySplit::new(delay_secs, ts, steps);
        // Effects that change which states move (the stick held by pivot stiction, the wheel
        // slipping under the cart) make the linear sensitivities wrong: there they are taken by
        // forward differences of the model itself, four more runs of each segment.
        let numeric = params.effects.is_enabled(EffectId::PivotFriction)
            || params.effects.is_enabled(EffectId::TireSlip);
        // Sensitivities of the outputs (x, φ) j samples after a restart to the restart state:
        // C A_d^j of the linearized model (eq. 4.15 with the motor, [`crate::linear`]).
        let mut linear = Vec::new();
        if !numeric {
            let discrete = crate::linear::linearize(&params)
                .map_err(|e| IdentifyError::Simulation(e.to_string()))?
                .discretize(ts);
            linear.reserve(horizon);
            let mut power = nalgebra::Matrix4::<f64>::identity();
            for _ in 0..horizon {
                linear.push((power.row(0).into_owned(), power.row(2).into_owned()));
                power = discrete.a * power;
            }
        }
        Ok(Self {
            params,
            plant,
            split,
            steps,
            horizon,
            numeric,
            linear,
            start: 0,
            position_m: Vec::with_capacity(n),
            angle_rad: Vec::with_capacity(n),
            failed_segments: 0,
            all_sensitivities: Vec::new(),
            sample_runs: 0,
        })
    }

    /// Predicts whole segments while less than `budget_sample_runs` of work (samples
    /// integrated, counting each run of the numerical sensitivities) is done; at least one
    /// segment. `reuse` as in [`predict_reusing`], the same at every call. Returns whether the
    /// prediction is done.
    pub fn advance(
        &mut self,
        record: &Record,
        reuse: Option<&Sensitivities>,
        budget_sample_runs: usize,
    ) -> bool {
        let n = record.len();
        let reuse = reuse.filter(|r| self.numeric && r.len() == n);
        let segment = Segment {
            plant: &self.plant,
            params: &self.params,
            record,
            split: self.split,
            steps: self.steps,
        };
        let mut numeric_sensitivity: Sensitivities = Vec::new();
        let (mut xs, mut phis) = (Vec::new(), Vec::new());
        let spent_before = self.sample_runs;
        while self.start < n && self.sample_runs - spent_before < budget_sample_runs {
            let (start, end) = (self.start, (self.start + self.horizon).min(n));
            if segment.run(
                start,
                end,
                [0.0; 4],
                &mut self.position_m,
                &mut self.angle_rad,
            ) {
                self.failed_segments += 1;
            }
            let rows: &[(nalgebra::RowVector4<f64>, nalgebra::RowVector4<f64>)] =
                if let Some(rows) = reuse.map(|r| &r[start..end]) {
                    rows
                } else if self.numeric {
                    numeric_sensitivity.clear();
                    numeric_sensitivity.resize(end - start, Default::default());
                    for (i, h) in SENSITIVITY_STEP.iter().enumerate() {
                        let mut delta = [0.0; 4];
                        delta[i] = *h;
                        xs.clear();
                        phis.clear();
                        segment.run(start, end, delta, &mut xs, &mut phis);
                        for (j, row) in numeric_sensitivity.iter_mut().enumerate() {
                            row.0[i] = (xs[j] - self.position_m[start + j]) / h;
                            row.1[i] = (phis[j] - self.angle_rad[start + j]) / h;
                        }
                    }
                    &numeric_sensitivity
                } else {
                    &self.linear
                };
            correct_initial_state(
                record,
                start,
                rows,
                &mut self.position_m,
                &mut self.angle_rad,
            );
            if self.numeric {
                self.all_sensitivities.extend_from_slice(rows);
            }
            // The work of the segment: its samples, five times over when its sensitivities
            // were just taken numerically.
            self.sample_runs += if self.numeric && reuse.is_none() {
                5 * (end - start)
            } else {
                end - start
            };
            self.start = end;
        }
        self.start >= n
    }

    /// Work done so far: samples integrated, each run of the numerical sensitivities counted
    /// (a plain prediction of the record is its length). A measure of the work that does not
    /// depend on the machine.
    pub fn sample_runs(&self) -> usize {
        self.sample_runs
    }

    /// The prediction (complete once [`PredictionRun::advance`] has reported done).
    pub fn finish(self) -> Prediction {
        Prediction {
            position_m: self.position_m,
            angle_rad: self.angle_rad,
            horizon_samples: self.horizon,
            failed_segments: self.failed_segments,
            sensitivities: self.numeric.then_some(self.all_sensitivities),
        }
    }
}

/// Steps of the numerical sensitivities in (x, ẋ, φ, φ̇), SI units: about the prior's spread,
/// so that the differences see the contacts' switching as the correction will.
const SENSITIVITY_STEP: [f64; 4] = [2e-3, 1e-2, 1e-3, 1e-2];

/// One segment's open-loop run of the model from the data's state.
struct Segment<'a> {
    plant: &'a Plant,
    params: &'a Params,
    record: &'a Record,
    split: DelaySplit,
    steps: u32,
}

impl Segment<'_> {
    /// Runs samples `start..end` from the estimated state shifted by `delta`, appending the
    /// predicted outputs. Returns whether the prediction fell over or could not be integrated.
    fn run(
        &self,
        start: usize,
        end: usize,
        delta: [f64; 4],
        position_m: &mut Vec<f64>,
        angle_rad: &mut Vec<f64>,
    ) -> bool {
        let (plant, params, record, split) = (self.plant, self.params, self.record, self.split);
        let ts = record.sample_time_secs;
        let sent = |k: usize, age: usize| k.checked_sub(age).map_or(0.0, |i| record.control_v[i]);
        let mut state = estimated_state(plant, params, record, start, delta);
        let mut failed = false;
        for k in start..end {
            position_m.push(state.wheel_travel_m);
            angle_rad.push(state.angle_rad + angle_offset_rad(params, record.time_secs[k]));
            if failed || k + 1 == end {
                continue;
            }
            let mut result = Ok(Default::default());
            if split.early_steps > 0 {
                result = plant.advance(
                    &mut state,
                    sent(k, split.whole + 1),
                    split.early_secs,
                    split.early_steps,
                );
            }
            if result.is_ok() {
                let late_steps = self.steps.saturating_sub(split.early_steps).max(1);
                result = plant.advance(
                    &mut state,
                    sent(k, split.whole),
                    ts - split.early_secs,
                    late_steps,
                );
            }
            if result.is_err() || state.angle_rad.abs() > FALLEN_ANGLE_RAD {
                failed = true;
                state.angle_rad = state.angle_rad.clamp(-FALLEN_ANGLE_RAD, FALLEN_ANGLE_RAD);
            }
        }
        failed
    }
}

/// Corrects the prediction of the segment from `start` to the end of the outputs by the
/// least-squares (maximum a posteriori) correction δ of its restart state: the smoothed state
/// has errors (the 8-bit angle moves over a few codes while balanced) that the unstable stick
/// amplifies, so, as `compare` does with estimated initial conditions (Ljung section 16.4), the
/// segment's own data refine it. The correction is linear, ŷ_j += C A_d^j δ; it minimizes
/// Σ_j ((y_j - ŷ_j) / σ_y)² + Σ_i (δ_i / σ_i)² with the noise and prior levels above.
fn correct_initial_state(
    record: &Record,
    start: usize,
    sensitivity: &[(nalgebra::RowVector4<f64>, nalgebra::RowVector4<f64>)],
    position_m: &mut [f64],
    angle_rad: &mut [f64],
) {
    let end = position_m.len();
    let mut normal = nalgebra::Matrix4::<f64>::zeros();
    let mut rhs = nalgebra::Vector4::<f64>::zeros();
    for (i, sigma) in STATE_PRIOR_STD.iter().enumerate() {
        normal[(i, i)] = sigma.powi(-2);
    }
    for k in start..end {
        let (sx, sphi) = &sensitivity[k - start];
        let wx = POSITION_NOISE_M.powi(-2);
        let wphi = ANGLE_NOISE_RAD.powi(-2);
        normal += sx.transpose() * sx * wx + sphi.transpose() * sphi * wphi;
        rhs += sx.transpose() * ((record.position_m[k] - position_m[k]) * wx)
            + sphi.transpose() * ((record.angle_rad[k] - angle_rad[k]) * wphi);
    }
    let Some(delta) = normal.cholesky().map(|c| c.solve(&rhs)) else {
        return;
    };
    for k in start..end {
        let (sx, sphi) = &sensitivity[k - start];
        position_m[k] += (sx * delta)[0];
        angle_rad[k] += (sphi * delta)[0];
    }
}

impl Prediction {
    /// The fits of this prediction to `record`.
    pub fn fits(&self, record: &Record) -> Fits {
        Fits {
            fit_x: fit_percent(&record.position_m, &self.position_m),
            fit_phi: fit_percent(&record.angle_rad, &self.angle_rad),
        }
    }
}

/// The horizons of a fit-by-horizon curve, s: from two samples to beyond where the free
/// stick has left the data.
pub const CURVE_HORIZONS_SECS: [f64; 6] = [0.05, 0.1, 0.2, 0.5, 1.0, 2.0];

/// Samples in `horizon_secs` at the record's sample time (at least one).
pub fn horizon_samples(record: &Record, horizon_secs: f64) -> usize {
    ((horizon_secs / record.sample_time_secs).round() as usize).max(1)
}

/// The fits at each horizon of `horizons_secs`.
pub fn fit_by_horizon(
    params: &Params,
    record: &Record,
    horizons_secs: &[f64],
) -> Result<Vec<(f64, Fits)>, IdentifyError> {
    horizons_secs
        .iter()
        .map(|&h| {
            let prediction = predict(params, record, horizon_samples(record, h))?;
            Ok((h, prediction.fits(record)))
        })
        .collect()
}
