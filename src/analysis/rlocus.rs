//! Root loci of the controlled cart in any parameter (Figures 8.1 and 8.2): the closed-loop
//! poles as a gain, the position gain or the stick length moves, in the s-plane or in the
//! z-plane at T_s with the zero-order hold and the computation delay; with branches matched
//! between values, asymptotes, breakaway points, stability crossings and the current poles.
//!
//! Compute first, draw later (python-control's `root_locus_map` and `_RLSortRoots`): this
//! module returns data only.

use crate::check::by_name;
use serde::Serialize;

use super::loops::{self, LoopControllers};
use super::model::{LinearModel, ModelKind};
use super::poly::{Poly, C64};
use super::AnalysisError;
use crate::control::ControllerMode;
use crate::params::Params;

/// The parameter a locus runs over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LocusParam {
    /// Proportional angle gain k_p, V/rad.
    Kp,
    /// Integral angle gain k_i, V/(rad s).
    Ki,
    /// Derivative angle gain k_d, V s/rad.
    Kd,
    /// Position gain: k_x (V/m) with `pid_position`, the zero shift k_z (rad/m) with
    /// `zero_shift`.
    Kx,
    /// Full stick length 2l, m, the mass scaling with it (the same tube).
    StickLength,
    /// A factor on the whole controller (the classic root locus of Figure 8.2), 1 = as set.
    Gain,
}

impl LocusParam {
    pub const ALL: [LocusParam; 6] = [
        LocusParam::Kp,
        LocusParam::Ki,
        LocusParam::Kd,
        LocusParam::Kx,
        LocusParam::StickLength,
        LocusParam::Gain,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LocusParam::Kp => "kp",
            LocusParam::Ki => "ki",
            LocusParam::Kd => "kd",
            LocusParam::Kx => "kx",
            LocusParam::StickLength => "stick_length",
            LocusParam::Gain => "gain",
        }
    }

    pub fn from_name(name: &str) -> Result<Self, AnalysisError> {
        by_name(&Self::ALL, Self::name, name).map_err(|valid| AnalysisError::UnknownParam {
            name: name.into(),
            valid,
        })
    }

    /// The closed-loop characteristic polynomial is affine in this parameter.
    pub fn is_affine(self) -> bool {
        self != LocusParam::StickLength
    }

    /// The parameter's value in a configuration (1 for the gain factor).
    pub fn current(self, params: &Params) -> f64 {
        let c = &params.controller;
        match self {
            LocusParam::Kp => c.pid.kp_v_per_rad,
            LocusParam::Ki => c.pid.ki_v_per_rad_secs,
            LocusParam::Kd => c.pid.kd_v_secs_per_rad,
            LocusParam::Kx => match c.mode {
                ControllerMode::ZeroShift => c.zero_shift.gain_rad_per_m,
                _ => c.position.kx_v_per_m,
            },
            LocusParam::StickLength => params.stick.length_m,
            LocusParam::Gain => 1.0,
        }
    }

    /// The configuration with this parameter set (the gain factor is applied elsewhere).
    pub fn with_value(self, params: &Params, value: f64) -> Params {
        let mut p = params.clone();
        let c = &mut p.controller;
        match self {
            LocusParam::Kp => c.pid.kp_v_per_rad = value,
            LocusParam::Ki => c.pid.ki_v_per_rad_secs = value,
            LocusParam::Kd => c.pid.kd_v_secs_per_rad = value,
            LocusParam::Kx => match c.mode {
                ControllerMode::ZeroShift => c.zero_shift.gain_rad_per_m = value,
                _ => c.position.kx_v_per_m = value,
            },
            LocusParam::StickLength => {
                let per_m = params.stick.mass_kg / params.stick.length_m;
                p.stick.length_m = value;
                p.stick.mass_kg = per_m * value;
            }
            LocusParam::Gain => {}
        }
        p
    }
}

/// What to compute.
#[derive(Clone, Debug)]
pub struct LocusRequest {
    pub param: LocusParam,
    pub from: f64,
    pub to: f64,
    pub steps: usize,
    /// In the z-plane at the sample time, with `delay_samples` of computation delay (by
    /// default the configuration's, as the simulation runs it).
    pub discrete: bool,
    pub delay_samples: u32,
}

/// The computation delay of a locus: the configuration's in the z-plane, as the simulation
/// runs it; none in the s-plane.
pub fn delay_samples_for(params: &Params, discrete: bool) -> u32 {
    if discrete {
        params.interface.computation_delay_samples
    } else {
        0
    }
}

impl LocusRequest {
    /// The default range of a parameter: 0 to 3 times its current value (0.3 m to 1.5 m for
    /// the stick), 200 values.
    pub fn default_for(param: LocusParam, params: &Params, discrete: bool) -> Self {
        let current = param.current(params);
        let (from, to) = match param {
            LocusParam::StickLength => (0.3, 1.5),
            _ if current > 0.0 => (0.0, 3.0 * current),
            _ => (0.0, 1.0),
        };
        Self {
            param,
            from,
            to,
            steps: 200,
            discrete,
            delay_samples: delay_samples_for(params, discrete),
        }
    }
}

/// A branch crossing the stability boundary (imaginary axis, unit circle).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Crossing {
    /// Parameter value at the crossing (interpolated).
    pub value: f64,
    /// [re, im] of the crossing point.
    pub point: [f64; 2],
    pub branch: usize,
    /// Whether the pole leaves the stable region as the parameter grows.
    pub destabilizing: bool,
}

/// Where the branches go for a large parameter: the centroid and the angles (degrees).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Asymptotes {
    pub centroid: f64,
    pub angles_deg: Vec<f64>,
}

/// A real point where branches meet and leave the real axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Breakaway {
    pub value: f64,
    pub point: [f64; 2],
}

/// A computed root locus.
#[derive(Clone, Debug)]
pub struct RootLocus {
    pub param: LocusParam,
    pub plane_is_z: bool,
    pub values: Vec<f64>,
    /// `branches[b][k]`: branch b at `values[k]`.
    pub branches: Vec<Vec<C64>>,
    /// Where the branches start (parameter 0) and end (parameter to infinity) for an affine
    /// parameter; the open-loop poles and zeros of the gain locus otherwise.
    pub open_loop_poles: Vec<C64>,
    pub open_loop_zeros: Vec<C64>,
    /// The closed-loop poles at the configuration's own value.
    pub current_poles: Vec<C64>,
    pub current_value: f64,
    pub crossings: Vec<Crossing>,
    pub asymptotes: Option<Asymptotes>,
    pub breakaway: Vec<Breakaway>,
}

impl RootLocus {
    /// The crossings of the stability boundary with a complex pair's said once: the two
    /// poles of a pair cross at one value, but their crossing values are interpolated
    /// separately and differ in the sixth digit or so. Two crossings the same way within
    /// 1e-4 relative (of the value, or absolute below 1) are one.
    pub fn distinct_crossings(&self) -> Vec<&Crossing> {
        let mut said: Vec<&Crossing> = Vec::new();
        for crossing in &self.crossings {
            let repeated = said.iter().any(|kept| {
                kept.destabilizing == crossing.destabilizing
                    && (kept.value - crossing.value).abs() <= 1e-4 * kept.value.abs().max(1.0)
            });
            if !repeated {
                said.push(crossing);
            }
        }
        said
    }
}

/// The characteristic polynomial of the closed loop as a function of the parameter.
pub struct LocusFamily {
    param: LocusParam,
    params: Params,
    discrete: bool,
    delay_samples: u32,
    /// char(k) = a + k b, for an affine parameter.
    affine: Option<(Poly, Poly)>,
}

impl LocusFamily {
    pub fn new(
        params: &Params,
        param: LocusParam,
        discrete: bool,
        delay_samples: u32,
    ) -> Result<Self, AnalysisError> {
        let mut family = Self {
            param,
            params: params.clone(),
            discrete,
            delay_samples,
            affine: None,
        };
        if param.is_affine() {
            let a = family.characteristic_direct(0.0)?;
            let b = family.characteristic_direct(1.0)?.sub(&a);
            if b.is_zero() {
                return Err(AnalysisError::NoEffect(param.name().into()));
            }
            family.affine = Some((a, b));
        }
        Ok(family)
    }

    fn model(&self, params: &Params) -> Result<LinearModel, AnalysisError> {
        let model = LinearModel::new(ModelKind::Plant, params)?;
        Ok(if self.discrete {
            model.sampled(params.interface.sample_time_secs, self.delay_samples)
        } else {
            model
        })
    }

    fn controllers(&self, params: &Params, gain: f64) -> Result<LoopControllers, AnalysisError> {
        let ts = self.discrete.then_some(params.interface.sample_time_secs);
        Ok(loops::controllers(&params.controller, ts)?.scaled(gain))
    }

    fn characteristic_direct(&self, value: f64) -> Result<Poly, AnalysisError> {
        let (params, gain) = match self.param {
            LocusParam::Gain => (self.params.clone(), value),
            other => (other.with_value(&self.params, value), 1.0),
        };
        if self.param == LocusParam::StickLength {
            params.validate()?;
        }
        let model = self.model(&params)?;
        Ok(loops::characteristic(
            &model,
            &self.controllers(&params, gain)?,
        ))
    }

    /// The characteristic polynomial at a parameter value.
    pub fn characteristic(&self, value: f64) -> Result<Poly, AnalysisError> {
        match &self.affine {
            Some((a, b)) => Ok(a.add(&b.scale(value))),
            None => self.characteristic_direct(value),
        }
    }

    /// The roots that every member of the family has at the stability boundary's real point
    /// (s = 0, or z = 1 in the z-plane), checked at the ends and the middle of `values`.
    ///
    /// PID + position control leaves one there: the integral of the angle and the position
    /// feedback together let the cart settle anywhere, a marginal pole whatever the gains.
    /// Root finding places a root among others close by (the z-plane's roots crowd near 1 at
    /// a 10 ms sample time) only to about 1e-6, so it would wander across the boundary and
    /// count as dozens of stability crossings; it is divided out before the roots are found
    /// and put back exactly.
    fn fixed_boundary_roots(&self, values: &[f64]) -> Result<FixedRoots, AnalysisError> {
        let point = if self.discrete { 1.0 } else { 0.0 };
        let picks = [0, values.len() / 2, values.len().saturating_sub(1)];
        let mut members = Vec::with_capacity(picks.len());
        for k in picks {
            if let Some(&value) = values.get(k) {
                members.push(self.characteristic(value)?);
            }
        }
        let mut count = 0;
        // A root to rounding: the value is at the level of Horner's rounding error, about
        // n eps times the sum of |coefficients| (Higham, "Accuracy and Stability of Numerical
        // Algorithms", 2002, section 5.1), here 1e-13 of it. Measured: the default loop's
        // fixed root gives at most 2e-15, the second of the double root with k_x = 0 at most
        // 5e-15; a cluster of roots near the point without one there (the angle-zero shifting
        // loop has four within 0.02 of z = 1) 3e-12, and the root after a double one 4e-6.
        let is_root = |p: &Poly| {
            let scale: f64 = p.coefficients.iter().map(|c| c.abs()).sum();
            p.degree() > 0 && p.eval_real(point).abs() <= 1e-13 * scale
        };
        while !members.is_empty() && members.iter().all(is_root) {
            members = members.iter().map(|p| p.deflate(point)).collect();
            count += 1;
        }
        Ok(FixedRoots { point, count })
    }

    /// The parameter value that puts a closed-loop pole at `target` (the app drags a pole
    /// along the locus): k = -a(s)/b(s). Returns the value and how far from real it was
    /// (|Im k| / |k|; near 0 when the target is on the locus).
    pub fn value_for_pole(&self, target: C64) -> Result<(f64, f64), AnalysisError> {
        let (a, b) = self
            .affine
            .as_ref()
            .ok_or_else(|| AnalysisError::NotAffine(self.param.name().into()))?;
        let (a_value, b_value) = (a.eval(target), b.eval(target));
        let scale = 1e-9 * (a.coefficients.iter().fold(0.0_f64, |m, c| m.max(c.abs())));
        if b_value.norm() <= scale * (1.0 + target.norm()).powi(b.degree() as i32) {
            return Err(AnalysisError::FixedPole);
        }
        let k = -a_value / b_value;
        if !k.re.is_finite() || !k.im.is_finite() {
            return Err(AnalysisError::NotFinite);
        }
        Ok((k.re, k.im.abs() / k.norm().max(f64::MIN_POSITIVE)))
    }
}

/// Roots every member of a locus family has at one real point (`LocusFamily::fixed_boundary_roots`).
struct FixedRoots {
    point: f64,
    count: usize,
}

impl FixedRoots {
    /// The polynomial without these roots.
    fn divided_out_of(&self, poly: Poly) -> Poly {
        (0..self.count).fold(poly, |p, _| p.deflate(self.point))
    }

    /// `roots` with these roots appended, exact, last.
    fn put_back(&self, mut roots: Vec<C64>) -> Vec<C64> {
        roots.extend(std::iter::repeat_n(C64::new(self.point, 0.0), self.count));
        roots
    }
}

/// Computes a root locus.
pub fn root_locus(params: &Params, request: &LocusRequest) -> Result<RootLocus, AnalysisError> {
    let param = request.param;
    if !(request.from.is_finite() && request.to.is_finite()) || request.from >= request.to {
        return Err(AnalysisError::BadRange {
            from: request.from,
            to: request.to,
        });
    }
    if request.steps < 2 || request.steps > 100_000 {
        return Err(AnalysisError::BadSteps(request.steps));
    }
    if param == LocusParam::StickLength && request.from <= 0.0 {
        return Err(AnalysisError::BadRange {
            from: request.from,
            to: request.to,
        });
    }
    let family = LocusFamily::new(params, param, request.discrete, request.delay_samples)?;
    let values: Vec<f64> = (0..request.steps)
        .map(|k| request.from + (request.to - request.from) * k as f64 / (request.steps - 1) as f64)
        .collect();
    let fixed = family.fixed_boundary_roots(&values)?;
    let mut columns: Vec<Vec<C64>> = Vec::with_capacity(values.len());
    // How far each root may be from where it was found (`Poly::root_error_bound`); the fixed
    // roots are exact.
    let mut column_errors: Vec<Vec<f64>> = Vec::with_capacity(values.len());
    for &value in &values {
        let poly = fixed.divided_out_of(family.characteristic(value)?);
        // The roots that move: a column without the fixed ones, which come last.
        let moving = |c: &[C64]| c.len() - fixed.count;
        let before = columns
            .len()
            .checked_sub(2)
            .map(|i| &columns[i][..moving(&columns[i])]);
        let roots = match columns.last().map(|c| &c[..moving(c)]) {
            Some(previous) if previous.len() == poly.degree() => {
                // Predictor: continue each branch along its last step, then correct.
                let guess: Vec<C64> = match before {
                    Some(before) if before.len() == previous.len() => previous
                        .iter()
                        .zip(before)
                        .map(|(p, b)| p * 2.0 - b)
                        .collect(),
                    _ => previous.to_vec(),
                };
                let roots = poly.roots_from(Some(&guess));
                match_to(previous, roots)
            }
            _ => poly.roots(),
        };
        let mut errors: Vec<f64> = roots.iter().map(|r| poly.root_error_bound(*r)).collect();
        errors.resize(roots.len() + fixed.count, 0.0);
        column_errors.push(errors);
        let roots = fixed.put_back(roots);
        if roots.iter().any(|r| !r.re.is_finite() || !r.im.is_finite()) {
            return Err(AnalysisError::NotFinite);
        }
        if let Some(previous) = columns.last() {
            if previous.len() != roots.len() {
                return Err(AnalysisError::DegreeChanges(value));
            }
        }
        columns.push(roots);
    }
    let count = columns.first().map_or(0, Vec::len);
    let branches: Vec<Vec<C64>> = (0..count)
        .map(|b| columns.iter().map(|c| c[b]).collect())
        .collect();
    let branch_errors: Vec<Vec<f64>> = (0..count)
        .map(|b| column_errors.iter().map(|c| c[b]).collect())
        .collect();

    let boundary = |z: C64| {
        if request.discrete {
            z.norm() - 1.0
        } else {
            z.re
        }
    };
    // A pole that touches the boundary, or lies closer to it than rounding lets root finding
    // place it (a root among others close by, as near z = 1), jitters across it: points
    // within their error bound, or 1e-7, of the boundary count as neither side, and
    // crossings are taken between the last points clearly on each side.
    let mut crossings = Vec::new();
    for (b, branch) in branches.iter().enumerate() {
        let mut last_clear: Option<usize> = None;
        for k in 0..branch.len() {
            let m1 = boundary(branch[k]);
            if m1.abs() <= (1e-7 * (1.0 + branch[k].norm())).max(branch_errors[b][k]) {
                continue;
            }
            if let Some(j) = last_clear {
                let m0 = boundary(branch[j]);
                if (m0 < 0.0) != (m1 < 0.0) {
                    let f = m0 / (m0 - m1);
                    let point = branch[j] + (branch[k] - branch[j]) * f;
                    crossings.push(Crossing {
                        value: values[j] + f * (values[k] - values[j]),
                        point: [point.re, point.im],
                        branch: b,
                        destabilizing: m0 < 0.0,
                    });
                }
            }
            last_clear = Some(k);
        }
    }

    let current_value = param.current(params);
    let current_poles = fixed.put_back(
        fixed
            .divided_out_of(family.characteristic(current_value)?)
            .roots(),
    );
    let (open_loop_poles, open_loop_zeros, asymptotes, breakaway) = match &family.affine {
        Some((a, b)) => {
            let poles = a.roots();
            let zeros = b.roots();
            let excess = a.degree().saturating_sub(b.degree());
            let asymptotes = (excess > 0).then(|| {
                let sum = |r: &[C64]| r.iter().map(|z| z.re).sum::<f64>();
                // a + k b = 0 for large k: s^excess ≈ -k b0/a0, so the angles are
                // (2q + 1) 180°/excess when b0/a0 > 0 and 2q 180°/excess otherwise.
                let offset = if b.leading() / a.leading() > 0.0 {
                    1.0
                } else {
                    0.0
                };
                Asymptotes {
                    centroid: (sum(&poles) - sum(&zeros)) / excess as f64,
                    angles_deg: (0..excess)
                        .map(|q| (2.0 * q as f64 + offset) * 180.0 / excess as f64)
                        .collect(),
                }
            });
            // Breakaway: d/ds (a/b) = 0 on the real axis, a' b - a b' = 0, with k real.
            let condition = a.derivative().mul(b).sub(&a.mul(&b.derivative()));
            let low = request.from.min(request.to);
            let high = request.from.max(request.to);
            let breakaway = condition
                .roots()
                .into_iter()
                .filter(|s| s.im == 0.0)
                .filter_map(|s| {
                    let k = -a.eval(s) / b.eval(s);
                    (k.im.abs() < 1e-9 * (1.0 + k.re.abs()) && k.re >= low && k.re <= high)
                        .then_some(Breakaway {
                            value: k.re,
                            point: [s.re, 0.0],
                        })
                })
                .collect();
            (poles, zeros, asymptotes, breakaway)
        }
        None => {
            let gain = LocusFamily::new(
                params,
                LocusParam::Gain,
                request.discrete,
                request.delay_samples,
            )?;
            let (a, b) = gain.affine.as_ref().ok_or(AnalysisError::NotFinite)?;
            (a.roots(), b.roots(), None, Vec::new())
        }
    };
    Ok(RootLocus {
        param,
        plane_is_z: request.discrete,
        values,
        branches,
        open_loop_poles,
        open_loop_zeros,
        current_poles,
        current_value,
        crossings,
        asymptotes,
        breakaway,
    })
}

/// Reorders `roots` so that each follows the nearest of `previous` (greedy, nearest pairs
/// first), so that branches do not jump between values.
pub(crate) fn match_to(previous: &[C64], roots: Vec<C64>) -> Vec<C64> {
    let n = previous.len();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for (i, p) in previous.iter().enumerate() {
        for (j, r) in roots.iter().enumerate() {
            pairs.push(((p - r).norm_sqr(), i, j));
        }
    }
    // Aberth started from the previous roots keeps their order almost always: check that first.
    let identity_is_nearest = (0..n).all(|i| {
        let own = (previous[i] - roots[i]).norm_sqr();
        roots.iter().all(|r| (previous[i] - r).norm_sqr() >= own)
    });
    if identity_is_nearest {
        return roots;
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![C64::new(f64::NAN, f64::NAN); n];
    let mut used_previous = vec![false; n];
    let mut used_root = vec![false; n];
    for (_, i, j) in pairs {
        if !used_previous[i] && !used_root[j] {
            out[i] = roots[j];
            used_previous[i] = true;
            used_root[j] = true;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pairs_two_crossings_are_said_once_and_opposite_ones_both() {
        let crossing = |value: f64, destabilizing| Crossing {
            value,
            point: [0.0, 1.0],
            branch: 0,
            destabilizing,
        };
        let locus = RootLocus {
            param: LocusParam::Kp,
            plane_is_z: false,
            values: Vec::new(),
            branches: Vec::new(),
            open_loop_poles: Vec::new(),
            open_loop_zeros: Vec::new(),
            current_poles: Vec::new(),
            current_value: 0.0,
            crossings: vec![
                crossing(12.000_001, true),
                crossing(12.000_002, true),
                crossing(12.000_001, false),
                crossing(30.0, true),
                crossing(0.2, false),
                crossing(0.200_01, false),
            ],
            asymptotes: None,
            breakaway: Vec::new(),
        };
        let said: Vec<(f64, bool)> = locus
            .distinct_crossings()
            .iter()
            .map(|c| (c.value, c.destabilizing))
            .collect();
        assert_eq!(
            said,
            vec![
                (12.000_001, true),
                (12.000_001, false),
                (30.0, true),
                (0.2, false)
            ]
        );
    }
}
