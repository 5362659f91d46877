//! A gray-box fit natively on threads: [`FitSession::run_on_threads`] predicts the points of
//! each Jacobian (the search's columns, the covariance's) at once, each in one go, and tells
//! them in order, so that the fit is the one [`FitSession::step`] makes.

use nalgebra::DVector;

use super::{apply, Criterion, Evaluated, Evaluation, FitSession, Phase};
use crate::identify::map_on_threads;
use crate::identify::predict::PredictionRun;
use crate::identify::segment::SegmentRun;

impl FitSession {
    /// The prediction at `u` in one go, as [`FitSession::evaluate`] would make it over its
    /// steps (reusing the current point's sensitivities if `reuse`), and its work in
    /// sample-runs; `None` where the model cannot predict. Changes nothing, so that several
    /// points can be predicted at once.
    fn predicted_whole(&self, u: &DVector<f64>, reuse: bool) -> (Option<Evaluated>, usize) {
        let params = apply(&self.base, &self.free, u);
        let (prediction, sample_runs) = match self.criterion {
            Criterion::SegmentFit => {
                let Ok(mut run) = SegmentRun::new(&params, &self.record, self.horizon) else {
                    return (None, 0);
                };
                let reused = self
                    .current
                    .as_ref()
                    .and_then(|c| c.sensitivities.as_ref())
                    .filter(|_| reuse);
                run.advance(&self.record, reused, usize::MAX);
                let sample_runs = run.sample_runs();
                (run.finish(), sample_runs)
            }
            Criterion::Prediction => {
                let Ok(mut run) = PredictionRun::new(&params, &self.record, self.horizon) else {
                    return (None, 0);
                };
                while !run.advance(&self.record, usize::MAX) {}
                let sample_runs = run.sample_runs();
                (run.finish(), sample_runs)
            }
            Criterion::Replay => match self.replayed(u) {
                Some(prediction) => (prediction, self.record.len()),
                None => return (None, 0),
            },
        };
        match self.evaluated(prediction) {
            Evaluation::Done(evaluated) => (Some(evaluated), sample_runs),
            Evaluation::Running | Evaluation::Failed => (None, sample_runs),
        }
    }

    /// Runs the session to its end as [`FitSession::step`] does, with the predictions of each
    /// Jacobian's columns (the search's and the covariance's) made on `threads` threads at
    /// once: the same fit in less time, natively.
    pub fn run_on_threads(&mut self, threads: usize) {
        loop {
            let points = match &self.phase {
                _ if self.in_flight.is_some() => Vec::new(),
                Phase::Search => self.search.pending_columns(),
                Phase::Covariance { inside, columns } => inside[columns.len()..]
                    .iter()
                    .map(|&i| self.covariance_point(i))
                    .collect(),
                Phase::Done => return,
            };
            if points.is_empty() {
                self.step();
                continue;
            }
            let searching = matches!(self.phase, Phase::Search);
            let predicted = map_on_threads(points, threads, |u| self.predicted_whole(&u, true));
            for (evaluated, sample_runs) in predicted {
                self.sample_runs += sample_runs;
                let phase = std::mem::replace(&mut self.phase, Phase::Done);
                self.phase = match (phase, evaluated) {
                    (Phase::Search, evaluated) => self.tell_search(evaluated),
                    (Phase::Covariance { inside, columns }, Some(column)) => {
                        self.tell_covariance(inside, columns, column)
                    }
                    (Phase::Covariance { .. } | Phase::Done, _) => Phase::Done,
                };
                // A column the search could not use ends it: the rest are not told.
                if matches!(self.phase, Phase::Search) != searching
                    || matches!(self.phase, Phase::Done)
                {
                    break;
                }
            }
        }
    }
}
