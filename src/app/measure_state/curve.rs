//! The prediction's figures at the workspace's horizon pooled over grids of restarts
//! ([`crate::identify::restarts`]), and the fit-by-horizon curve's points (one grid each),
//! predicted a grid per step after each change of the model or the stretch, from the
//! stretch's past; then, in a step of its own, the angle from the cart's measured motion at
//! the workspace's horizon ([`crate::identify::driven_pendulum`]).

use crate::identify::driven_pendulum;
use crate::identify::predict::{horizon_samples, Fits, Predictor};
use crate::identify::restarts::{PooledRun, RESTART_PHASES};
use crate::measurement::Record;

/// The work and what it found so far.
#[derive(Default)]
pub struct Curve {
    /// The fits at the curve's horizons done so far.
    pub by_horizon: Vec<(f64, Fits)>,
    /// The angle from the cart's measured motion at the workspace's horizon, percent, once
    /// computed: not a prediction; beside the prediction's angle it tells the cart's error
    /// from the pendulum's.
    pub driven_fit_phi: Option<f64>,
    /// The horizon the driven angle is still to be computed at, s.
    driven_pending: Option<f64>,
    /// Horizons still to predict, s, the next last; `true` marks the workspace's own, whose
    /// fits are the prediction's figures.
    pending: Vec<(f64, bool)>,
    /// The model's observer along the stretch with the record's past before it, and where
    /// the stretch begins in that record.
    predictor: Option<(Predictor, Record, usize)>,
    /// The horizon under way.
    run: Option<(f64, bool, PooledRun)>,
}

impl Curve {
    /// The work after a change, from `observed` (the model's observer along the record, the
    /// record, and where the stretch begins in it): the curve's `curve_secs` first (its plot
    /// takes its place in the layout at the first step), then the workspace's `horizon_secs`
    /// pooled (its figures, on one grid until then, stay where they are).
    pub fn after_change(
        observed: (Predictor, Record, usize),
        horizon_secs: f64,
        curve_secs: &[f64],
    ) -> Self {
        let mut pending = vec![(horizon_secs, true)];
        pending.extend(curve_secs.iter().rev().map(|&h| (h, false)));
        Self {
            pending,
            predictor: Some(observed),
            driven_pending: Some(horizon_secs),
            ..Self::default()
        }
    }

    /// Whether work is left.
    pub fn is_pending(&self) -> bool {
        !self.pending.is_empty() || self.run.is_some() || self.driven_pending.is_some()
    }

    /// One grid of restarts at the horizon under way (or, once every horizon is done, the
    /// driven angle). Returns the pooled fits at the workspace's horizon once they are done.
    pub fn advance(&mut self) -> Option<Fits> {
        let (predictor, record, first) = self.predictor.as_ref()?;
        if self.run.is_none() && self.pending.is_empty() {
            // The prediction's figures and the curve are done: the driven angle last.
            let horizon_secs = self.driven_pending.take()?;
            let horizon = horizon_samples(record, horizon_secs);
            self.driven_fit_phi = Some(driven_pendulum::angle_fit(
                predictor, record, *first, horizon,
            ));
            return None;
        }
        if self.run.is_none() {
            let (horizon_secs, headline) = self.pending.pop()?;
            let horizon = horizon_samples(record, horizon_secs);
            // The figures pooled as `compare` pools them; the curve's points on one grid (a
            // grid a point: ten would keep a fit or diagnosis waiting ten times as long).
            let phases = if headline { RESTART_PHASES } else { 1 };
            let run = PooledRun::with_phases(record, *first, horizon, phases);
            self.run = Some((horizon_secs, headline, run));
        }
        let (horizon_secs, headline, run) = self.run.as_mut()?;
        if !run.step(predictor, record) {
            return None;
        }
        let fits = run.fits();
        let headline_fits = if *headline {
            Some(fits)
        } else {
            self.by_horizon.push((*horizon_secs, fits));
            None
        };
        self.run = None;
        headline_fits
    }
}
