//! Where the discrete LQR design puts the closed-loop poles as its voltage weight varies: the
//! LQR counterpart of the root locus (the "symmetric root locus", Franklin, Powell and
//! Workman, "Digital Control of Dynamic Systems", 3rd ed., section 9.3.4).
//!
//! The poles are the eigenvalues of A - B K for the zero-order-hold model of the rigid plant
//! at T_s ([`crate::linear`], every effect off) and the gain K of
//! [`crate::control::lqr::discrete_lqr_gain`] at each voltage weight R, the state weights as
//! configured. Full state feedback: these are the design's poles. The running loop's, with
//! the velocities estimated by filtered differences, come beside them at the configured
//! weight; the quantization and any output delay are left out of both. Expensive control
//! (large R) leaves the stable open-loop poles where they are and mirrors the unstable one
//! into the unit circle (z to 1/z); cheap control (small R) pulls the poles towards the
//! origin.

use super::damping::s_of_z;
use super::loops::closed_loop_matrix;
use super::model::{LinearModel, ModelKind};
use super::poly::C64;
use super::rlocus::match_to;
use super::AnalysisError;
use crate::control::lqr::discrete_lqr_solution;
use crate::control::ControllerMode;
use crate::params::Params;

/// The LQR design's closed-loop poles over a range of voltage weights.
#[derive(Clone, Debug)]
pub struct LqrLocus {
    /// Voltage weights R, 1/V², from a thousandth to a hundred times the configured one,
    /// evenly spaced in log R.
    pub voltage_weights_per_v2: Vec<f64>,
    /// `branches[b][k]`: pole b (z-plane) at `voltage_weights_per_v2[k]`.
    pub branches: Vec<Vec<C64>>,
    /// The poles at the configured weight.
    pub current_poles: Vec<C64>,
    /// The running loop's poles at the configured weight: the same gain with the velocities
    /// estimated by filtered differences, as the simulation runs it
    /// ([`super::loops::closed_loop_matrix`]); four more than the design's, for the filters'
    /// and the previous samples' states.
    pub running_poles: Vec<C64>,
}

/// The LQR design's poles as one plane shows them ([`LqrLocus::in_z_plane`],
/// [`LqrLocus::in_s_plane`]): z, dimensionless, or s, 1/s.
#[derive(Clone, Debug)]
pub struct LqrPlane {
    /// `branches[b]`: the points of z-plane branch b that are shown, each with its voltage
    /// weight R, 1/V².
    pub branches: Vec<Vec<(f64, C64)>>,
    pub current_poles: Vec<C64>,
    pub running_poles: Vec<C64>,
    /// How many poles of the design and of the running loop, at the configured weight, are
    /// left out as faster than the plane shows.
    pub left_out: usize,
}

impl LqrLocus {
    /// The poles where they are computed, in the z-plane, each branch point with its weight.
    pub fn in_z_plane(&self) -> LqrPlane {
        self.shown_as(Some)
    }

    /// The same poles in the s-plane: each z mapped to s = ln(z) / T at the sample time
    /// `sample_time_secs` ([`s_of_z`]), the continuous poles whose response the samples
    /// follow. Poles faster than the samples can show are left out: those with
    /// Re s < -π / T, that is |z| < e^(-π) (a transient that falls to 4 % within one sample;
    /// z = 0, a sample of delay, is at s → -∞). They would stretch the plane to thousands of
    /// 1/s and crowd the rest into a corner. The running loop has some (its velocity filters'
    /// and previous samples' states). Nothing is shown for a sample time that is not positive.
    pub fn in_s_plane(&self, sample_time_secs: f64) -> LqrPlane {
        self.shown_as(|z| in_s(z, sample_time_secs))
    }

    /// Each pole through `shown`: where it is drawn, or `None` to leave it out.
    fn shown_as(&self, shown: impl Fn(C64) -> Option<C64>) -> LqrPlane {
        plane_of(
            &self.voltage_weights_per_v2,
            &self.branches,
            &self.current_poles,
            &self.running_poles,
            shown,
        )
    }
}

/// The plane a sweep's poles are drawn in: each branch point with its swept value, through
/// `shown` (where a pole is drawn, or `None` to leave it out).
fn plane_of(
    values: &[f64],
    branches: &[Vec<C64>],
    current: &[C64],
    running: &[C64],
    shown: impl Fn(C64) -> Option<C64>,
) -> LqrPlane {
    let poles = |poles: &[C64]| -> Vec<C64> { poles.iter().filter_map(|&z| shown(z)).collect() };
    let current_poles = poles(current);
    let running_poles = poles(running);
    LqrPlane {
        branches: branches
            .iter()
            .map(|branch| {
                (values.iter().zip(branch))
                    .filter_map(|(&r, &z)| Some((r, shown(z)?)))
                    .collect()
            })
            .collect(),
        left_out: current.len() + running.len() - current_poles.len() - running_poles.len(),
        current_poles,
        running_poles,
    }
}

/// The s-plane's view of z-plane poles at sample time `ts`: s = ln(z) / T, the poles faster
/// than π / T left out (see [`LqrLocus::in_s_plane`]).
fn in_s(z: C64, ts: f64) -> Option<C64> {
    let fastest_re = -std::f64::consts::PI / ts;
    s_of_z(z, ts).filter(|s| s.re >= fastest_re && s.re.is_finite() && s.im.is_finite())
}

/// The rigid plant sampled at T_s with the computation delay, for a sweep of `steps` values
/// (2 to 10 000) of valid parameters.
fn sampled_plant(params: &Params, steps: usize) -> Result<LinearModel, AnalysisError> {
    if !(2..=10_000).contains(&steps) {
        return Err(AnalysisError::BadSteps(steps));
    }
    params.validate()?;
    Ok(LinearModel::new(ModelKind::Plant, params)?.sampled(
        params.interface.sample_time_secs,
        params.interface.computation_delay_samples,
    ))
}

/// The poles at each of `values`, as branches: `branches[b][k]` is pole b at `values[k]`, each
/// column's poles matched to the column before.
fn branches_over(
    values: &[f64],
    mut poles_at: impl FnMut(f64) -> Result<Vec<C64>, AnalysisError>,
) -> Result<Vec<Vec<C64>>, AnalysisError> {
    let mut columns: Vec<Vec<C64>> = Vec::with_capacity(values.len());
    for &value in values {
        let poles = poles_at(value)?;
        columns.push(match columns.last() {
            Some(previous) => match_to(previous, poles),
            None => poles,
        });
    }
    let order = columns.first().map_or(0, Vec::len);
    Ok((0..order)
        .map(|b| columns.iter().map(|c| c[b]).collect())
        .collect())
}

/// The LQR design's poles at `steps` voltage weights (at least 2).
pub fn lqr_locus(params: &Params, steps: usize) -> Result<LqrLocus, AnalysisError> {
    // The sampled plant, once: its state space for the design, the model for the running loop.
    // The design ignores the computation delay (the textbook LQR of the sampled plant); the
    // running loop's poles include it, as the simulation runs it.
    let sampled = sampled_plant(params, steps)?;
    let model = &sampled.state_space;
    let weights = params.controller.lqr.clone();
    // Each weight's Riccati iteration starts from its neighbour's solution.
    let mut riccati = None;
    let mut poles_at = |voltage_weight_per_v2: f64| -> Result<Vec<C64>, AnalysisError> {
        let mut w = weights.clone();
        w.voltage_weight_per_v2 = voltage_weight_per_v2;
        let (gain, p) = discrete_lqr_solution(model, &w, riccati.as_ref())
            .map_err(|e| AnalysisError::Lqr(e.to_string()))?;
        riccati = Some(p);
        let closed = model.a - model.b * gain;
        let poles: Vec<C64> = closed.complex_eigenvalues().iter().copied().collect();
        if poles.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
            return Err(AnalysisError::NotFinite);
        }
        Ok(poles)
    };
    let current = weights.voltage_weight_per_v2;
    let voltage_weights_per_v2: Vec<f64> = (0..steps)
        .map(|k| current * 10f64.powf(-3.0 + 5.0 * k as f64 / (steps - 1) as f64))
        .collect();
    let branches = branches_over(&voltage_weights_per_v2, &mut poles_at)?;
    let current_poles = poles_at(current)?;
    let mut controller = params.controller.clone();
    controller.mode = ControllerMode::Lqr;
    let running_poles = closed_loop_matrix(&sampled, &controller)?
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    Ok(LqrLocus {
        voltage_weights_per_v2,
        branches,
        current_poles,
        running_poles,
    })
}

/// The running loop's poles of the state-feedback law as its four gains are scaled together,
/// k → g k: the root locus of a stated state feedback in its loop gain g (Franklin, Powell and
/// Workman, "Digital Control of Dynamic Systems", 3rd ed., section 8.3 on root loci in the
/// z-plane). The loop is the one the simulation runs: the sampled rigid plant with the
/// computation delay, the velocities by filtered differences ([`closed_loop_matrix`]);
/// quantization and every effect left out.
#[derive(Clone, Debug)]
pub struct GainLocus {
    /// The gains' scale g, from 1/10 to 3, evenly spaced in log g (1 among them).
    pub scales: Vec<f64>,
    /// `branches[b][k]`: pole b (z-plane) at `scales[k]`.
    pub branches: Vec<Vec<C64>>,
    /// The poles at the stated gains (g = 1).
    pub current_poles: Vec<C64>,
}

impl GainLocus {
    /// The poles in the z-plane, or mapped to the s-plane at `sample_time_secs` (poles faster
    /// than the samples show left out, as [`LqrLocus::in_s_plane`]).
    pub fn in_plane(&self, z_plane: bool, sample_time_secs: f64) -> LqrPlane {
        let shown = |z: C64| {
            if z_plane {
                Some(z)
            } else {
                in_s(z, sample_time_secs)
            }
        };
        plane_of(
            &self.scales,
            &self.branches,
            &self.current_poles,
            &[],
            shown,
        )
    }
}

/// The state-feedback law's running-loop poles at `steps` scales of its gains (at least 2).
pub fn gain_locus(params: &Params, steps: usize) -> Result<GainLocus, AnalysisError> {
    let sampled = sampled_plant(params, steps)?;
    let poles_at = |scale: f64| -> Result<Vec<C64>, AnalysisError> {
        let mut controller = params.controller.clone();
        controller.mode = ControllerMode::StateFeedback;
        let gains = &mut controller.state_feedback;
        gains.kx_v_per_m *= scale;
        gains.kphi_v_per_rad *= scale;
        gains.kxd_v_secs_per_m *= scale;
        gains.kphid_v_secs_per_rad *= scale;
        let poles: Vec<C64> = closed_loop_matrix(&sampled, &controller)?
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        if poles.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
            return Err(AnalysisError::NotFinite);
        }
        Ok(poles)
    };
    let scales: Vec<f64> = (0..steps)
        .map(|k| 0.1 * 30f64.powf(k as f64 / (steps - 1) as f64))
        .collect();
    let branches = branches_over(&scales, poles_at)?;
    Ok(GainLocus {
        scales,
        branches,
        current_poles: poles_at(1.0)?,
    })
}
