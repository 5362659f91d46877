//! Gray-box fit (chapter 6): chosen physical parameters of the nonlinear model estimated from a
//! record by Levenberg-Marquardt (the `levenberg-marquardt` crate, a port of MINPACK's `lmder`;
//! Moré, "The Levenberg-Marquardt algorithm: implementation and theory", 1978).
//!
//! The residual is the k-step prediction error of both outputs, each divided by the spread of
//! its measured signal, so that the cost is ||r_x||² + ||r_φ||² with ||r_y|| = 1 - fit_y / 100.
//! Bounds hold by a change of variable: p = lo + (hi - lo) σ(u) (or the same in log p for
//! parameters spanning decades), σ the logistic function, so the search over u is unbounded.
//! The Jacobian is by forward differences in u: the hybrid plant's events make the prediction
//! only piecewise smooth in the parameters, so the step (0.02 in u, about 0.5 % of the range)
//! is wider than round-off would ask.
//!
//! Standard deviations: the Gauss-Newton covariance s² (JᵀJ)⁻¹ at the optimum (s² the residual
//! variance), inflated by the residuals' correlation time τ = n / n_eff (Bartlett's effective
//! sample size), since k-step prediction errors are not white. Left out: the bias of the
//! covariance near a bound, and correlation between the two outputs' errors.

use std::cell::RefCell;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use serde::{Deserialize, Serialize};

use crate::effects::EffectId;
use crate::measurement::Record;
use crate::params::Params;

use super::predict::{horizon_samples, predict, Fits};
use super::residuals::correlation_time_samples;
use super::IdentifyError;

/// One parameter a fit may move: where it lives, its bounds, and its scale.
#[derive(Clone, Copy)]
pub struct FreeParam {
    /// Dotted path of the parameter (see [`Params::get`]); a tied partner follows it.
    pub path: &'static str,
    pub unit: &'static str,
    pub lo: f64,
    pub hi: f64,
    /// Search in log p (parameters spanning decades); otherwise in p.
    pub log: bool,
    read: fn(&Params) -> f64,
    write: fn(&mut Params, f64),
}

impl std::fmt::Debug for FreeParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}, {}] {}", self.path, self.lo, self.hi, self.unit)
    }
}

impl FreeParam {
    pub fn value(&self, params: &Params) -> f64 {
        (self.read)(params)
    }

    pub fn set(&self, params: &mut Params, value: f64) {
        (self.write)(params, value.clamp(self.lo, self.hi));
    }

    fn search_of(&self, value: f64) -> f64 {
        let fraction = if self.log {
            (value.max(self.lo).ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (value - self.lo) / (self.hi - self.lo)
        };
        let fraction = fraction.clamp(1e-3, 1.0 - 1e-3);
        (fraction / (1.0 - fraction)).ln()
    }

    fn value_of(&self, u: f64) -> f64 {
        let fraction = 1.0 / (1.0 + (-u).exp());
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * fraction).exp()
        } else {
            self.lo + (self.hi - self.lo) * fraction
        }
    }

    /// dp/du at u.
    fn slope(&self, u: f64) -> f64 {
        let fraction = 1.0 / (1.0 + (-u).exp());
        let dfraction = fraction * (1.0 - fraction);
        if self.log {
            self.value_of(u) * (self.hi.ln() - self.lo.ln()) * dfraction
        } else {
            (self.hi - self.lo) * dfraction
        }
    }
}

macro_rules! free {
    ($path:literal, $unit:literal, $lo:expr, $hi:expr, $log:expr, |$p:ident| $field:expr) => {
        FreeParam {
            path: $path,
            unit: $unit,
            lo: $lo,
            hi: $hi,
            log: $log,
            read: |$p: &Params| $field,
            write: |$p: &mut Params, value: f64| $field = value,
        }
    };
}

/// The white-box parameters a record leaves unknown (section 4.4 took them from the
/// literature or estimated them): the driver gain K_c, the rotor inertia J and the motor's
/// viscous friction f. Together they set the position model's K_f and τ_f (eq. 4.20, 4.22).
/// Bounds: a factor of four or more around the defaults' estimates.
pub fn white_box_free() -> Vec<FreeParam> {
    vec![
        free!("motor.driver_gain", "V/V", 2.0, 30.0, true, |p| p
            .motor
            .driver_gain),
        free!(
            "motor.rotor_inertia_kg_m2",
            "kg m²",
            2e-7,
            1e-5,
            true,
            |p| p.motor.rotor_inertia_kg_m2
        ),
        free!(
            "motor.viscous_friction_nm_s_per_rad",
            "N m s/rad",
            1e-8,
            1e-4,
            true,
            |p| p.motor.viscous_friction_nm_s_per_rad
        ),
    ]
}

/// The parameter that sets an effect's strength, with bounds wide around what the thesis
/// reports. Partners move with it at the default ratio (static 1.5 times sliding Coulomb
/// friction, pivot stiction twice its Coulomb torque, sliding tire friction 0.75 of static).
pub fn effect_free(effect: EffectId) -> Result<Vec<FreeParam>, IdentifyError> {
    let free = match effect {
        EffectId::DeadZone => vec![free!(
            "effects.dead_zone.threshold_v",
            "V",
            0.005,
            0.5,
            true,
            |p| p.effects.dead_zone.threshold_v
        )],
        EffectId::Backlash => vec![free!(
            "effects.backlash.play_m",
            "m",
            5e-5,
            5e-3,
            true,
            |p| p.effects.backlash.play_m
        )],
        EffectId::WormSelfLocking => vec![free!(
            "effects.worm_self_locking.back_drive_efficiency",
            "",
            -0.95,
            -0.02,
            false,
            |p| p.effects.worm_self_locking.back_drive_efficiency
        )],
        EffectId::TireSlip => vec![FreeParam {
            path: "effects.tire_slip.static_friction_coefficient",
            unit: "",
            lo: 0.05,
            hi: 1.5,
            log: true,
            read: |p| p.effects.tire_slip.static_friction_coefficient,
            write: |p, value| {
                p.effects.tire_slip.static_friction_coefficient = value;
                p.effects.tire_slip.sliding_friction_coefficient = 0.75 * value;
            },
        }],
        EffectId::CoulombFriction => vec![FreeParam {
            path: "effects.coulomb_friction.sliding_force_n",
            unit: "N",
            lo: 0.01,
            hi: 4.0,
            log: true,
            read: |p| p.effects.coulomb_friction.sliding_force_n,
            write: |p, value| {
                p.effects.coulomb_friction.sliding_force_n = value;
                p.effects.coulomb_friction.static_force_n = 1.5 * value;
            },
        }],
        EffectId::PivotFriction => vec![FreeParam {
            path: "effects.pivot_friction.coulomb_torque_nm",
            unit: "N m",
            lo: 1e-5,
            hi: 3e-2,
            log: true,
            read: |p| p.effects.pivot_friction.coulomb_torque_nm,
            write: |p, value| {
                p.effects.pivot_friction.coulomb_torque_nm = value;
                p.effects.pivot_friction.static_torque_nm = 2.0 * value;
            },
        }],
        EffectId::AngleOffset => vec![free!(
            "effects.angle_offset.offset_rad",
            "rad",
            -0.06,
            0.06,
            false,
            |p| p.effects.angle_offset.offset_rad
        )],
        EffectId::BatterySag => vec![free!(
            "effects.battery_sag.internal_resistance_ohm",
            "Ω",
            0.05,
            10.0,
            true,
            |p| p.effects.battery_sag.internal_resistance_ohm
        )],
        EffectId::InputDelay => vec![free!(
            "effects.input_delay.delay_secs",
            "s",
            2e-4,
            3e-2,
            true,
            |p| p.effects.input_delay.delay_secs
        )],
        EffectId::Quantization | EffectId::SensorNoise => {
            return Err(IdentifyError::NotACandidate(effect.id().into()))
        }
    };
    Ok(free)
}

/// How a fit runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitOptions {
    /// Prediction horizon, s. Default 0.5 s: twice the unstable pole's time constant, so the
    /// dynamics show in the error while the prediction has not yet left the data.
    pub horizon_secs: f64,
    /// Patience of the Levenberg-Marquardt search: at most patience (p + 1) cost evaluations
    /// besides the Jacobians. Default 8.
    pub patience: usize,
    /// Relative tolerance on the cost and the step. Default 1e-4 (the fits to 0.01 %).
    pub tolerance: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            horizon_secs: 0.5,
            patience: 8,
            tolerance: 1e-4,
        }
    }
}

/// A fitted parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedParam {
    pub path: String,
    pub value: f64,
    /// Standard deviation, same unit; `None` when the data do not determine it.
    pub std: Option<f64>,
    pub unit: String,
    pub lo: f64,
    pub hi: f64,
    /// The value sits at a bound (within 1 % of the range).
    pub at_bound: bool,
}

/// The outcome of a fit.
#[derive(Clone, Debug)]
pub struct FitResult {
    /// The model with the fitted values.
    pub params: Params,
    pub fitted: Vec<FittedParam>,
    pub fits: Fits,
    /// ||r||², the fitted cost.
    pub cost: f64,
    /// Number of residuals (both outputs).
    pub residual_count: usize,
    /// Correlation time of the residuals, samples (1 for white residuals).
    pub correlation_time_samples: f64,
    /// Best mean fit so far after each cost evaluation, percent: the error falling.
    pub history: Vec<f64>,
    /// How the search ended, in words.
    pub termination: String,
    /// Whether it ended by a convergence test (not by running out of patience).
    pub converged: bool,
}

/// The weighted residual vector of a prediction: [(x̂ - x) / ||x - x̄||, (φ̂ - φ) / ||φ - φ̄||].
pub(crate) struct Weighting {
    weight_x: f64,
    weight_phi: f64,
}

impl Weighting {
    pub(crate) fn new(record: &Record) -> Self {
        let spread = |y: &[f64]| {
            let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
            let s = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>().sqrt();
            if s > 0.0 {
                1.0 / s
            } else {
                1.0
            }
        };
        Self {
            weight_x: spread(&record.position_m),
            weight_phi: spread(&record.angle_rad),
        }
    }

    pub(crate) fn residuals(
        &self,
        params: &Params,
        record: &Record,
        horizon: usize,
    ) -> Result<DVector<f64>, IdentifyError> {
        let prediction = predict(params, record, horizon)?;
        let n = record.len();
        let mut r = DVector::zeros(2 * n);
        for k in 0..n {
            r[k] = (prediction.position_m[k] - record.position_m[k]) * self.weight_x;
            r[n + k] = (prediction.angle_rad[k] - record.angle_rad[k]) * self.weight_phi;
        }
        Ok(r)
    }
}

fn fits_of(r: &DVector<f64>) -> Fits {
    let n = r.len() / 2;
    Fits {
        fit_x: 100.0 * (1.0 - r.rows(0, n).norm()),
        fit_phi: 100.0 * (1.0 - r.rows(n, n).norm()),
    }
}

const JACOBIAN_STEP_U: f64 = 0.02;

struct Problem<'a> {
    base: Params,
    free: &'a [FreeParam],
    record: &'a Record,
    weighting: Weighting,
    horizon: usize,
    u: DVector<f64>,
    history: RefCell<Vec<f64>>,
    failure: RefCell<Option<IdentifyError>>,
}

impl Problem<'_> {
    fn params_at(&self, u: &DVector<f64>) -> Params {
        let mut params = self.base.clone();
        for (free, &ui) in self.free.iter().zip(u.iter()) {
            free.set(&mut params, free.value_of(ui));
        }
        params
    }

    fn residuals_at(&self, u: &DVector<f64>) -> Option<DVector<f64>> {
        match self
            .weighting
            .residuals(&self.params_at(u), self.record, self.horizon)
        {
            Ok(r) if r.iter().all(|v| v.is_finite()) => Some(r),
            Ok(_) => {
                *self.failure.borrow_mut() = Some(IdentifyError::NotConverged(
                    "the prediction is not finite".into(),
                ));
                None
            }
            Err(error) => {
                *self.failure.borrow_mut() = Some(error);
                None
            }
        }
    }

    fn jacobian_at(&self, u: &DVector<f64>, r0: &DVector<f64>) -> Option<DMatrix<f64>> {
        let mut jacobian = DMatrix::zeros(r0.len(), u.len());
        for j in 0..u.len() {
            let mut shifted = u.clone();
            shifted[j] += JACOBIAN_STEP_U;
            let r = self.residuals_at(&shifted)?;
            jacobian.set_column(j, &((r - r0) / JACOBIAN_STEP_U));
        }
        Some(jacobian)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(&self.u)?;
        let fit = fits_of(&r).mean();
        let mut history = self.history.borrow_mut();
        let best = history.last().map_or(fit, |b: &f64| b.max(fit));
        history.push(best);
        Some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = self.residuals_at(&self.u)?;
        self.jacobian_at(&self.u, &r0)
    }
}

/// Whether `value` lies within 1 % of the search range from one of `free`'s bounds.
fn near_bound(free: &FreeParam, value: f64) -> bool {
    let (a, b, v) = if free.log {
        (free.lo.ln(), free.hi.ln(), value.max(free.lo).ln())
    } else {
        (free.lo, free.hi, value)
    };
    (v - a).abs() < 0.01 * (b - a) || (b - v).abs() < 0.01 * (b - a)
}

/// Fits `free` of `params` to `record`, starting from the values in `params`.
pub fn fit(
    params: &Params,
    free: &[FreeParam],
    record: &Record,
    options: &FitOptions,
) -> Result<FitResult, IdentifyError> {
    let horizon = horizon_samples(record, options.horizon_secs);
    if horizon >= record.len() {
        return Err(IdentifyError::HorizonTooLong {
            horizon_samples: horizon,
        });
    }
    let u0 = DVector::from_iterator(
        free.len(),
        free.iter().map(|f| f.search_of(f.value(params))),
    );
    let problem = Problem {
        base: params.clone(),
        free,
        record,
        weighting: Weighting::new(record),
        horizon,
        u: u0.clone(),
        history: RefCell::new(Vec::new()),
        failure: RefCell::new(None),
    };
    let (problem, termination, converged) = if free.is_empty() {
        (problem, "nothing to fit".to_string(), true)
    } else {
        let (problem, report) = LevenbergMarquardt::new()
            .with_patience(options.patience.max(1))
            .with_ftol(options.tolerance)
            .with_xtol(options.tolerance)
            .with_gtol(1e-8)
            .minimize(problem);
        if let Some(error) = problem.failure.borrow_mut().take() {
            if matches!(report.termination, TerminationReason::User(_)) {
                return Err(error);
            }
        }
        let converged = matches!(
            report.termination,
            TerminationReason::Converged { .. }
                | TerminationReason::Orthogonal
                | TerminationReason::ResidualsZero
                | TerminationReason::NoImprovementPossible(_)
        );
        let words = match report.termination {
            TerminationReason::Converged { .. } => "converged".to_string(),
            TerminationReason::Orthogonal => "converged (gradient zero)".to_string(),
            TerminationReason::LostPatience => {
                "stopped: evaluation budget used before convergence".to_string()
            }
            TerminationReason::NoImprovementPossible(what) => {
                format!("converged ({what} at machine precision)")
            }
            other => format!("stopped: {other:?}"),
        };
        (problem, words, converged)
    };
    let params_fit = problem.params_at(&problem.u);
    let r = problem
        .residuals_at(&problem.u)
        .ok_or_else(|| IdentifyError::NotConverged("the fitted model cannot predict".into()))?;
    let n = record.len();
    let tau = 0.5
        * (correlation_time_samples(&r.as_slice()[..n])
            + correlation_time_samples(&r.as_slice()[n..]));
    let cost = r.norm_squared();
    // Covariance over the parameters inside their bounds (one at a bound has a flat
    // logistic and no meaningful spread).
    let inside: Vec<usize> = (0..free.len())
        .filter(|&i| !near_bound(&free[i], free[i].value_of(problem.u[i])))
        .collect();
    let mut std_u = vec![f64::NAN; free.len()];
    if !inside.is_empty() {
        if let Some(jacobian) = problem.jacobian_at(&problem.u, &r) {
            let columns = jacobian.select_columns(inside.iter());
            if let Some(inverse) = (columns.transpose() * &columns).try_inverse() {
                let dof = (r.len().saturating_sub(free.len())).max(1) as f64;
                let variance = cost / dof * tau;
                for (row, &i) in inside.iter().enumerate() {
                    std_u[i] = (inverse[(row, row)] * variance).sqrt();
                }
            }
        }
    }
    let fitted = free
        .iter()
        .zip(problem.u.iter())
        .zip(std_u.iter())
        .map(|((f, &u), &su)| {
            let value = f.value_of(u);
            let std = su * f.slope(u).abs();
            FittedParam {
                path: f.path.into(),
                value,
                std: std.is_finite().then_some(std),
                unit: f.unit.into(),
                lo: f.lo,
                hi: f.hi,
                at_bound: near_bound(f, value),
            }
        })
        .collect();
    let mut history = problem.history.into_inner();
    let fits = fits_of(&r);
    history.push(history.last().map_or(fits.mean(), |b| b.max(fits.mean())));
    Ok(FitResult {
        params: params_fit,
        fitted,
        fits,
        cost,
        residual_count: r.len(),
        correlation_time_samples: tau,
        history,
        termination,
        converged,
    })
}
