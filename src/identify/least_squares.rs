//! The one nonlinear least-squares engine: Levenberg-Marquardt as a resumable search that
//! asks for residuals and is told them ([`LeastSquares::request`], [`LeastSquares::tell`]),
//! so that a caller whose residuals take many frames to compute (the gray-box fit's
//! predictions, in the browser's one thread) can spread the search over them, and a caller
//! with cheap residuals and an exact Jacobian (the output-error models) can run it in a loop.
//!
//! Each iteration: the Jacobian J (forward differences, one residual evaluation a column, or
//! supplied with the residuals), then the damped Gauss-Newton step
//! (JᵀJ + λ diag(JᵀJ)) δ = -Jᵀr (Marquardt 1963, with Moré's diagonal scaling: Moré, "The
//! Levenberg-Marquardt algorithm: implementation and theory", 1978). A step that lowers the
//! cost ||r||² is taken and λ divided by 3; one that does not (or whose residuals cannot be
//! computed) multiplies λ by 4 and is tried again within the same iteration. Converged when an
//! iteration lowers the cost by less than `tolerance` relative, or moves the point by less
//! than `tolerance` relative to |u| + 1, or the cost is zero to rounding (ε² of the
//! start's). It gives up (converged at the resolution it can see) when λ passes 10⁸ without a
//! lower cost. Where asked (`short_retry_ends`), a shorter step tried after a rejected one is
//! first measured: one shorter than `tolerance` relative to |u| + 1 (MINPACK's `xtol` test;
//! Moré, Garbow and Hillstrom, *User guide for MINPACK-1*, 1980) ends the search converged at
//! the current point without predicting there, for the retries it skips could only end it
//! within that distance (taken, such a step meets the step test; rejected, the next is shorter
//! still), where the damping alone would take up to about 18 more predictions. Left out:
//! MINPACK's trust-region radius and its QR-based step, which solve badly scaled problems in
//! fewer evaluations; the unit tests (`least_squares/tests.rs`) run the `levenberg-marquardt`
//! crate's (MINPACK's) test problems and reach the minima it reports.

use nalgebra::{DMatrix, DVector};

/// Largest damping before a step counts as impossible (the cost has no descent direction the
/// Jacobian shows).
const MAX_DAMPING: f64 = 1e8;

/// Where the Jacobian comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JacobianSource {
    /// Forward differences with this step in the search coordinates: one residual
    /// evaluation a column.
    ForwardDifference { step: f64 },
    /// Told with the residuals at every point.
    Supplied,
}

/// How a search runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeastSquaresOptions {
    /// Most iterations (accepted steps).
    pub max_iterations: usize,
    /// Relative tolerance on the cost and on the step.
    pub tolerance: f64,
    pub jacobian: JacobianSource,
    /// Whether a retry shorter than the step tolerance ends the search (see the module's
    /// text): the same result to within the tolerance, in fewer evaluations.
    pub short_retry_ends: bool,
}

/// Why a point's residuals are asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// The starting point.
    Start,
    /// A forward difference for the Jacobian's column `j`, near the current point.
    Column(usize),
    /// A damped step's point.
    Trial,
}

/// What the search needs next.
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    /// The residuals at `at` (and the Jacobian there, when it is supplied).
    Residuals { at: DVector<f64>, purpose: Purpose },
    /// The search has ended.
    Done,
}

/// What a told evaluation did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// The start's residuals are the current ones.
    Started,
    /// A column of the Jacobian.
    Column,
    /// The step was taken: its point is the current one.
    Accepted,
    /// The step was not taken; a shorter one follows.
    Rejected,
    /// The search ended here without moving (the start or a column could not be computed).
    Failed,
}

/// How a search stands.
#[derive(Clone, Debug, PartialEq)]
pub enum SearchState {
    Running,
    /// Ended by a convergence test, in words.
    Converged(String),
    /// Ended otherwise (out of iterations, residuals that cannot be computed), in words.
    Stopped(String),
}

/// The residuals at a point and, when supplied, the Jacobian there.
pub type Evaluated = (DVector<f64>, Option<DMatrix<f64>>);

enum Phase {
    Start,
    Columns {
        columns: Vec<DVector<f64>>,
    },
    Trial {
        jtj: DMatrix<f64>,
        gradient: DVector<f64>,
        trial: Option<DVector<f64>>,
    },
    Done,
}

/// A Levenberg-Marquardt search in progress.
pub struct LeastSquares {
    options: LeastSquaresOptions,
    u: DVector<f64>,
    /// The residuals at `u`, once the start is told.
    r: Option<DVector<f64>>,
    damping: f64,
    iterations: usize,
    evaluations: usize,
    /// Whether the search ended in an iteration without a step: no damping found a lower cost,
    /// or the next step would have been shorter than the tolerance.
    stuck: bool,
    /// Whether a step of this iteration has been rejected (the next is a shorter retry).
    retrying: bool,
    /// ||r||² at the start.
    start_cost: f64,
    state: SearchState,
    phase: Phase,
}

impl LeastSquares {
    /// A search from `start`; nothing is evaluated yet.
    pub fn new(start: DVector<f64>, options: LeastSquaresOptions) -> Self {
        Self {
            options: LeastSquaresOptions {
                max_iterations: options.max_iterations.max(1),
                ..options
            },
            u: start,
            r: None,
            damping: 1e-3,
            iterations: 0,
            evaluations: 0,
            stuck: false,
            retrying: false,
            start_cost: f64::INFINITY,
            state: SearchState::Running,
            phase: Phase::Start,
        }
    }

    /// The current point.
    pub fn point(&self) -> &DVector<f64> {
        &self.u
    }

    /// The residuals at the current point, once the start is told.
    pub fn residuals(&self) -> Option<&DVector<f64>> {
        self.r.as_ref()
    }

    pub fn state(&self) -> &SearchState {
        &self.state
    }

    pub fn is_running(&self) -> bool {
        self.state == SearchState::Running
    }

    /// Accepted steps so far (and the last, unsuccessful, one when it gave up).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Residual evaluations told so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Whether the search ended in an iteration without a step: no damping found a lower cost,
    /// or the next step would have been shorter than the tolerance.
    pub fn gave_up(&self) -> bool {
        self.stuck
    }

    /// What the search needs next: the same point until it is told.
    pub fn request(&mut self) -> Request {
        let phase = std::mem::replace(&mut self.phase, Phase::Done);
        let (phase, request) = match phase {
            Phase::Start => (
                Phase::Start,
                Request::Residuals {
                    at: self.u.clone(),
                    purpose: Purpose::Start,
                },
            ),
            Phase::Columns { columns } => {
                let j = columns.len();
                (
                    Phase::Columns { columns },
                    Request::Residuals {
                        at: self.column_point(j),
                        purpose: Purpose::Column(j),
                    },
                )
            }
            Phase::Trial {
                jtj,
                gradient,
                trial,
            } => match trial.or_else(|| self.damped_step(&jtj, &gradient)) {
                Some(point) => (
                    Phase::Trial {
                        jtj,
                        gradient,
                        trial: Some(point.clone()),
                    },
                    Request::Residuals {
                        at: point,
                        purpose: Purpose::Trial,
                    },
                ),
                None => (Phase::Done, Request::Done),
            },
            Phase::Done => (Phase::Done, Request::Done),
        };
        self.phase = phase;
        request
    }

    /// The point of the Jacobian's column `j`: the current point shifted by the difference
    /// step in coordinate `j`.
    fn column_point(&self, j: usize) -> DVector<f64> {
        let mut shifted = self.u.clone();
        if let JacobianSource::ForwardDifference { step } = self.options.jacobian {
            shifted[j] += step;
        }
        shifted
    }

    /// While the search differences its Jacobian: the points of the columns not yet told, in
    /// the order it asks for them (a caller that can predict several points at once may
    /// predict them together, then tell them in this order); otherwise none.
    pub fn pending_columns(&self) -> Vec<DVector<f64>> {
        match &self.phase {
            Phase::Columns { columns } => (columns.len()..self.u.len())
                .map(|j| self.column_point(j))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The damped step's point, damping more until the damped system can be solved; `None`
    /// when it gives up, or when a retry would be shorter than the step tolerance.
    fn damped_step(&mut self, jtj: &DMatrix<f64>, gradient: &DVector<f64>) -> Option<DVector<f64>> {
        loop {
            let mut damped = jtj.clone();
            for i in 0..damped.nrows() {
                damped[(i, i)] += self.damping * jtj[(i, i)].max(1e-12);
            }
            if let Some(step) = damped.cholesky().map(|c| c.solve(&(-gradient))) {
                if self.options.short_retry_ends
                    && self.retrying
                    && step.norm() <= self.options.tolerance * (self.u.norm() + 1.0)
                {
                    self.end_stuck("converged (the next step would be shorter than the tolerance)");
                    return None;
                }
                return Some(&self.u + step);
            }
            self.damping *= 4.0;
            if self.give_up_if_stuck() {
                return None;
            }
        }
    }

    /// Tells the residuals (and the Jacobian, when supplied) at the requested point, or
    /// `None` when they cannot be computed there.
    pub fn tell(&mut self, evaluated: Option<Evaluated>) -> Progress {
        self.evaluations += 1;
        let evaluated = evaluated.filter(|(r, _)| r.iter().all(|v| v.is_finite()));
        let phase = std::mem::replace(&mut self.phase, Phase::Done);
        match phase {
            Phase::Start => self.tell_start(evaluated),
            Phase::Columns { columns } => self.tell_column(columns, evaluated),
            Phase::Trial {
                jtj,
                gradient,
                trial,
            } => match trial {
                Some(point) => self.tell_trial(jtj, gradient, point, evaluated),
                None => {
                    self.phase = Phase::Trial {
                        jtj,
                        gradient,
                        trial,
                    };
                    Progress::Rejected
                }
            },
            Phase::Done => Progress::Failed,
        }
    }

    fn tell_start(&mut self, evaluated: Option<Evaluated>) -> Progress {
        let Some((r, jacobian)) = evaluated else {
            self.state =
                SearchState::Stopped("the starting model's prediction is not finite".into());
            return Progress::Failed;
        };
        self.start_cost = r.norm_squared();
        self.r = Some(r);
        if self.u.is_empty() {
            self.state = SearchState::Converged("nothing to fit".into());
        } else {
            self.phase = self.next_iteration(jacobian);
        }
        Progress::Started
    }

    fn tell_column(
        &mut self,
        mut columns: Vec<DVector<f64>>,
        evaluated: Option<Evaluated>,
    ) -> Progress {
        let (Some((shifted, _)), Some(r), JacobianSource::ForwardDifference { step }) =
            (evaluated, &self.r, self.options.jacobian)
        else {
            self.state = SearchState::Stopped("the model cannot predict near here".into());
            return Progress::Failed;
        };
        columns.push((shifted - r) / step);
        self.phase = if columns.len() < self.u.len() {
            Phase::Columns { columns }
        } else {
            let jacobian = DMatrix::from_columns(&columns);
            Self::trial_of(&jacobian, r)
        };
        Progress::Column
    }

    fn tell_trial(
        &mut self,
        jtj: DMatrix<f64>,
        gradient: DVector<f64>,
        point: DVector<f64>,
        evaluated: Option<Evaluated>,
    ) -> Progress {
        let Some(cost) = self.r.as_ref().map(|r| r.norm_squared()) else {
            return Progress::Failed;
        };
        match evaluated {
            Some((r, jacobian)) if r.norm_squared() < cost => {
                let small_cost = cost - r.norm_squared() <= self.options.tolerance * cost;
                let small_step =
                    (&point - &self.u).norm() <= self.options.tolerance * (self.u.norm() + 1.0);
                // Zero to rounding: a zero-residual problem whose cost falls by a constant
                // factor each iteration (a singular Jacobian at the solution) never meets the
                // relative tests.
                let zero = r.norm_squared() <= f64::EPSILON * f64::EPSILON * self.start_cost;
                self.u = point;
                self.retrying = false;
                self.damping = (self.damping / 3.0).max(1e-12);
                self.iterations += 1;
                self.r = Some(r);
                if small_cost || small_step {
                    self.state = SearchState::Converged("converged".into());
                } else if zero {
                    self.state = SearchState::Converged("converged (residuals zero)".into());
                } else if self.iterations >= self.options.max_iterations {
                    self.state = SearchState::Stopped(format!(
                        "stopped after {} iterations before convergence",
                        self.iterations
                    ));
                } else {
                    self.phase = self.next_iteration(jacobian);
                }
                Progress::Accepted
            }
            // A step that does not lower the cost (or cannot be computed) is tried again,
            // shorter.
            _ => {
                self.damping *= 4.0;
                self.retrying = true;
                if !self.give_up_if_stuck() {
                    self.phase = Phase::Trial {
                        jtj,
                        gradient,
                        trial: None,
                    };
                }
                Progress::Rejected
            }
        }
    }

    /// The phase that starts an iteration at the current point: the Jacobian's columns by
    /// forward differences, or the trial step from the supplied Jacobian.
    fn next_iteration(&mut self, jacobian: Option<DMatrix<f64>>) -> Phase {
        match (self.options.jacobian, jacobian, &self.r) {
            (JacobianSource::ForwardDifference { .. }, _, _) => Phase::Columns {
                columns: Vec::new(),
            },
            (JacobianSource::Supplied, Some(jacobian), Some(r))
                if jacobian.nrows() == r.len() && jacobian.ncols() == self.u.len() =>
            {
                Self::trial_of(&jacobian, r)
            }
            (JacobianSource::Supplied, _, _) => {
                self.state = SearchState::Stopped("no Jacobian was supplied".into());
                Phase::Done
            }
        }
    }

    fn trial_of(jacobian: &DMatrix<f64>, r: &DVector<f64>) -> Phase {
        Phase::Trial {
            gradient: jacobian.transpose() * r,
            jtj: jacobian.transpose() * jacobian,
            trial: None,
        }
    }

    /// Ends the search when no damping finds a lower cost: a (local) minimum at the
    /// resolution of the Jacobian.
    fn give_up_if_stuck(&mut self) -> bool {
        if self.damping <= MAX_DAMPING {
            return false;
        }
        self.end_stuck("converged (no lower cost nearby)");
        true
    }

    /// Ends the search at the current point in an iteration without a step, converged in
    /// `words`; the iteration counts.
    fn end_stuck(&mut self, words: &str) {
        self.iterations += 1;
        self.stuck = true;
        self.state = SearchState::Converged(words.into());
    }

    /// Runs the search to its end with residuals (and a Jacobian, when supplied) from
    /// `evaluate`.
    pub fn run(mut self, mut evaluate: impl FnMut(&DVector<f64>) -> Option<Evaluated>) -> Self {
        while let Request::Residuals { at, .. } = self.request() {
            self.tell(evaluate(&at));
        }
        self
    }
}

#[cfg(test)]
mod tests;
