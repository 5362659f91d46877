//! The segment fit: the model over a record in segments of a horizon, each restarted from a
//! state fitted to that segment's own data. Not a prediction (each segment's start state
//! uses the samples it is compared with): the measure of how well the model's dynamics can
//! follow a stretch of data from the best start, used to rank nested candidates and, as
//! multiple shooting, by the gray-box fit (Bock and Plitt's multiple shooting; Ljung,
//! *System Identification*, 2nd ed., section 16.4, `compare` with estimated initial
//! conditions). The true prediction, which uses no data after the moment it predicts from, is
//! [`super::predict`].
//!
//! The plant is unstable, so a free run driven by the measured V_c leaves the data within a
//! second. The segment fit therefore restarts every `horizon` samples, and runs the nonlinear
//! plant open loop with the measured V_c (zero-order hold, the model's input delay) over the
//! horizon. The restart state is the local quadratic least-squares fit of the measured x and φ
//! around the restart (value and slope; windows in seconds), corrected by least squares on the
//! segment (`correct_initial_state`); the drive is taken as rolling with the cart (no slip at
//! the restart), the backlash engaged on the side the last V_c pushed.

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;
use crate::plant::{Contact, Mesh, Plant, PlantState};

use super::observer::{angle_offset_rad, sensor_noise, Stepper};
use super::predict::{
    model_at_rate_of, stays_upright, Prediction, Sensitivities, FALLEN_ANGLE_RAD,
};
use super::IdentifyError;

/// Half-width of the local fit for the position's value and slope, s: ±0.15 s (15 samples
/// at 10 ms), long enough to average the thesis's 7.8 mm encoder steps, short against the
/// position loop's seconds.
pub(crate) const POSITION_HALF_WINDOW_SECS: f64 = 0.15;
/// Half-width for the angle, s: ±0.05 s, short against the unstable pole's 0.26 s time
/// constant (3.9 rad/s, Table 4.1), long enough to average the 2.7 mrad ADC steps and the noise.
pub(crate) const ANGLE_HALF_WINDOW_SECS: f64 = 0.05;

/// A half-window of `secs` in samples at the record's sample time, at least one.
pub(crate) fn half_window(record: &Record, secs: f64) -> usize {
    super::predict::samples_in(secs, record.sample_time_secs)
}
/// Prior uncertainty of the smoothed state (x, ẋ, φ, φ̇) the estimate corrects: about the
/// smoothing's own error at these windows, SI units.
const STATE_PRIOR_STD: [f64; 4] = [3e-3, 2e-2, 1.5e-3, 2e-2];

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

/// The plant state the data show at sample `k`, shifted by `delta` in (x, ẋ, φ, φ̇).
pub(crate) fn estimated_state(
    plant: &Plant,
    params: &Params,
    record: &Record,
    k: usize,
    delta: [f64; 4],
) -> PlantState {
    let ts = record.sample_time_secs;
    let position_half = half_window(record, POSITION_HALF_WINDOW_SECS);
    let angle_half = half_window(record, ANGLE_HALF_WINDOW_SECS);
    let (x, x_dot) = local_value_and_slope(&record.position_m, k, position_half, ts);
    let (phi, phi_dot) = local_value_and_slope(&record.angle_rad, k, angle_half, ts);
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

/// The segment fit of the record in segments of `horizon_samples`, each restarted from the
/// state fitted to its own data (a horizon of the record's length or more is one segment from
/// the first sample). The model is `params` with the record's sample time.
pub fn segment_predict(
    params: &Params,
    record: &Record,
    horizon_samples: usize,
) -> Result<Prediction, IdentifyError> {
    segment_predict_reusing(params, record, horizon_samples, None)
}

/// [`segment_predict`], reusing the numerical sensitivities of an earlier prediction at nearby
/// parameters (a fit's Jacobian: the differences in the parameters then cost one run each,
/// and stay consistent with the base point's correction).
pub fn segment_predict_reusing(
    params: &Params,
    record: &Record,
    horizon_samples: usize,
    reuse: Option<&Sensitivities>,
) -> Result<Prediction, IdentifyError> {
    let mut run = SegmentRun::new(params, record, horizon_samples)?;
    run.advance(record, reuse, usize::MAX);
    Ok(run.finish())
}

/// A segment fit computed a few segments at a time, so that a caller with a frame budget (the
/// app's workspace) can spread one over several calls: [`segment_predict_reusing`] is
/// [`SegmentRun::new`], [`SegmentRun::advance`] until it reports done, and
/// [`SegmentRun::finish`]. Every call must pass the record it was made for.
pub struct SegmentRun {
    params: Params,
    plant: Plant,
    horizon: usize,
    /// Whether the restart-state sensitivities are taken numerically (see `numeric` below).
    numeric: bool,
    /// Linear sensitivities C A_d^j, j = 0 .. horizon, for the other models.
    linear: Sensitivities,
    /// The next segment's first sample.
    start: usize,
    /// The sensors' noise (m, rad) the restart's correction weighs the data by.
    noise: (f64, f64),
    /// Whether the record is meant to stay upright: only then does a segment that falls stop.
    upright_run: bool,
    position_m: Vec<f64>,
    angle_rad: Vec<f64>,
    failed_segments: usize,
    all_sensitivities: Sensitivities,
    /// Work done so far, sample-runs (see [`SegmentRun::sample_runs`]).
    sample_runs: usize,
}

impl SegmentRun {
    /// Sets up the prediction of `record` by `params` (with the record's sample time),
    /// `horizon_samples` ahead; nothing is integrated yet.
    pub fn new(
        params: &Params,
        record: &Record,
        horizon_samples: usize,
    ) -> Result<Self, IdentifyError> {
        let (params, plant) = model_at_rate_of(params, record)?;
        let noise = sensor_noise(&params);
        let ts = record.sample_time_secs;
        let n = record.len();
        let horizon = horizon_samples.clamp(1, n.max(1));
        // Effects that change which states move (the stick held by pivot stiction, the wheel
        // slipping under the cart) make the linear sensitivities wrong: there they are taken by
        // forward differences of the model itself, three more runs of each segment.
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
            horizon,
            numeric,
            linear,
            start: 0,
            noise,
            upright_run: stays_upright(record),
            position_m: Vec::with_capacity(n),
            angle_rad: Vec::with_capacity(n),
            failed_segments: 0,
            all_sensitivities: Vec::new(),
            sample_runs: 0,
        })
    }

    /// Predicts whole segments while less than `budget_sample_runs` of work (samples
    /// integrated, counting each run of the numerical sensitivities) is done; at least one
    /// segment. `reuse` as in [`segment_predict_reusing`], the same at every call. Returns whether the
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
            params: &self.params,
            stepper: Stepper::new(&self.plant, &self.params, record),
            upright_run: self.upright_run,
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
                    // A shift of the start position shifts the whole run: no force of the
                    // model depends on where the cart stands on the rail (eq. 4.1 and 4.2,
                    // the drive's eq. 4.8 to 4.12 and the effects read velocities, the play's
                    // gap and the current, never x), so x follows it one to one and φ not at
                    // all, without a run.
                    for row in numeric_sensitivity.iter_mut() {
                        row.0[0] = 1.0;
                    }
                    for &(i, h) in &SENSITIVITY_STEP {
                        let mut delta = [0.0; 4];
                        delta[i] = h;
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
                self.noise,
                record,
                start,
                rows,
                &mut self.position_m,
                &mut self.angle_rad,
            );
            if self.numeric {
                self.all_sensitivities.extend_from_slice(rows);
            }
            // The work of the segment: its samples, four times over when its sensitivities
            // were just taken numerically (the run and three differences).
            self.sample_runs += if self.numeric && reuse.is_none() {
                4 * (end - start)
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

    /// The prediction (complete once [`SegmentRun::advance`] has reported done).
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

/// Steps of the numerical sensitivities to ẋ, φ and φ̇ (the state's components 1 to 3, SI
/// units): about the prior's spread, so that the differences see the contacts' switching as the
/// correction will. x needs none: a shift of x shifts the run.
const SENSITIVITY_STEP: [(usize, f64); 3] = [(1, 1e-2), (2, 1e-3), (3, 1e-2)];

/// One segment's open-loop run of the model from the data's state.
struct Segment<'a> {
    params: &'a Params,
    /// The plant and the record it runs on.
    stepper: Stepper<'a>,
    /// Whether the record is meant to stay upright: only then does a segment that falls stop.
    upright_run: bool,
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
        let (plant, params, record) = (self.stepper.plant, self.params, self.stepper.record);
        let mut state = estimated_state(plant, params, record, start, delta);
        let mut failed = false;
        for k in start..end {
            position_m.push(state.wheel_travel_m);
            angle_rad.push(state.angle_rad + angle_offset_rad(params, record.time_secs[k]));
            if failed || k + 1 == end {
                continue;
            }
            let result = self.stepper.advance(&mut state, k);
            let fell = self.upright_run && state.angle_rad.abs() > FALLEN_ANGLE_RAD;
            if result.is_err() || fell || !state.angle_rad.is_finite() {
                failed = true;
                state.angle_rad = state.angle_rad.clamp(-FALLEN_ANGLE_RAD, FALLEN_ANGLE_RAD);
                if !state.angle_rad.is_finite() {
                    state.angle_rad = record.angle_rad[start];
                }
            }
        }
        failed
    }
}

/// Corrects the prediction of the segment from `start` to the end of the outputs by the
/// least-squares (maximum a posteriori) correction δ of its restart state, the data weighed by
/// the sensors' noise (`noise`, m and rad: the quanta and noise the rig states): the smoothed
/// state has errors (the 8-bit angle moves over a few codes while balanced) that the unstable stick
/// amplifies, so, as `compare` does with estimated initial conditions (Ljung section 16.4), the
/// segment's own data refine it. The correction is linear, ŷ_j += C A_d^j δ; it minimizes
/// Σ_j ((y_j - ŷ_j) / σ_y)² + Σ_i (δ_i / σ_i)² with the noise and prior levels above.
fn correct_initial_state(
    noise: (f64, f64),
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
        let wx = noise.0.powi(-2);
        let wphi = noise.1.powi(-2);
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
