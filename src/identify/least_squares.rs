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
//! still), where the damping alone would take up to about 18 more predictions. Left out: MINPACK's trust-region radius and its
//! QR-based step, which solve badly scaled problems in fewer evaluations; the tests below run
//! the `levenberg-marquardt` crate's (MINPACK's) test problems and reach the minima it
//! reports.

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
                    self.iterations += 1;
                    self.stuck = true;
                    self.state = SearchState::Converged(
                        "converged (the next step would be shorter than the tolerance)".into(),
                    );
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
        self.iterations += 1;
        self.stuck = true;
        self.state = SearchState::Converged("converged (no lower cost nearby)".into());
        true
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
mod tests {
    //! The test problems of the `levenberg-marquardt` crate (its `src/lm/test_examples.rs`,
    //! from Moré, Garbow and Hillstrom, "Testing unconstrained optimization software", ACM
    //! TOMS 7, 1981), from their standard starts, with the minima MINPACK reaches there (the
    //! crate reports half the cost, ½||r||²).

    use super::*;

    type Problem = fn(&[f64]) -> (Vec<f64>, Vec<Vec<f64>>);

    fn solve(
        problem: Problem,
        start: &[f64],
        source: JacobianSource,
        short_retry_ends: bool,
    ) -> LeastSquares {
        let options = LeastSquaresOptions {
            max_iterations: 2000,
            tolerance: 1e-14,
            jacobian: source,
            short_retry_ends,
        };
        LeastSquares::new(DVector::from_column_slice(start), options).run(|u| {
            let (r, rows) = problem(u.as_slice());
            let jacobian = DMatrix::from_fn(r.len(), u.len(), |i, j| rows[i][j]);
            Some((DVector::from_vec(r), Some(jacobian)))
        })
    }

    /// The half cost ½||r||² at the end of the search, with either source of the Jacobian,
    /// with and without the short retry ending the search.
    fn half_costs(problem: Problem, start: &[f64]) -> Vec<f64> {
        let mut half_costs = Vec::new();
        for source in [
            JacobianSource::Supplied,
            JacobianSource::ForwardDifference { step: 1e-7 },
        ] {
            for short_retry_ends in [false, true] {
                let search = solve(problem, start, source, short_retry_ends);
                assert!(
                    !matches!(search.state(), SearchState::Stopped(_)),
                    "{:?}",
                    search.state()
                );
                half_costs.push(0.5 * search.residuals().map_or(f64::NAN, |r| r.norm_squared()));
            }
        }
        half_costs
    }

    fn assert_reaches(problem: Problem, start: &[f64], minpack_half_cost: f64, name: &str) {
        for half_cost in half_costs(problem, start) {
            let tolerance = 1e-6 * minpack_half_cost.max(1e-9);
            assert!(
                half_cost <= minpack_half_cost + tolerance,
                "{name}: ½||r||² = {half_cost:e}, MINPACK reaches {minpack_half_cost:e}"
            );
        }
    }

    fn rosenbrock(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        (
            vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]],
            vec![vec![-20.0 * x[0], 10.0], vec![-1.0, 0.0]],
        )
    }

    fn helical_valley(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let tpi = 2.0 * std::f64::consts::PI;
        // θ = arctan(x₂/x₁) / 2π, plus ½ for x₁ < 0.
        let theta = (x[1] / x[0]).atan() / tpi + if x[0] < 0.0 { 0.5 } else { 0.0 };
        let norm2 = x[0] * x[0] + x[1] * x[1];
        let norm = norm2.sqrt();
        (
            vec![10.0 * (x[2] - 10.0 * theta), 10.0 * (norm - 1.0), x[2]],
            vec![
                vec![
                    100.0 * x[1] / (tpi * norm2),
                    -100.0 * x[0] / (tpi * norm2),
                    10.0,
                ],
                vec![10.0 * x[0] / norm, 10.0 * x[1] / norm, 0.0],
                vec![0.0, 0.0, 1.0],
            ],
        )
    }

    fn powell_singular(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let s5 = 5f64.sqrt();
        let s10 = 10f64.sqrt();
        (
            vec![
                x[0] + 10.0 * x[1],
                s5 * (x[2] - x[3]),
                (x[1] - 2.0 * x[2]).powi(2),
                s10 * (x[0] - x[3]).powi(2),
            ],
            vec![
                vec![1.0, 10.0, 0.0, 0.0],
                vec![0.0, 0.0, s5, -s5],
                vec![
                    0.0,
                    2.0 * (x[1] - 2.0 * x[2]),
                    -4.0 * (x[1] - 2.0 * x[2]),
                    0.0,
                ],
                vec![
                    2.0 * s10 * (x[0] - x[3]),
                    0.0,
                    0.0,
                    -2.0 * s10 * (x[0] - x[3]),
                ],
            ],
        )
    }

    fn freudenstein_roth(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        (
            vec![
                -13.0 + x[0] + ((5.0 - x[1]) * x[1] - 2.0) * x[1],
                -29.0 + x[0] + ((1.0 + x[1]) * x[1] - 14.0) * x[1],
            ],
            vec![
                vec![1.0, x[1] * (10.0 - 3.0 * x[1]) - 2.0],
                vec![1.0, x[1] * (2.0 + 3.0 * x[1]) - 14.0],
            ],
        )
    }

    const BARD_Y: [f64; 15] = [
        0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39,
    ];

    fn bard(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut r = Vec::new();
        let mut rows = Vec::new();
        for (i, y) in BARD_Y.iter().enumerate() {
            let u = (i + 1) as f64;
            let v = 16.0 - u;
            let w = u.min(v);
            let d = x[1] * v + x[2] * w;
            r.push(y - (x[0] + u / d));
            rows.push(vec![-1.0, u * v / (d * d), u * w / (d * d)]);
        }
        (r, rows)
    }

    const KOWALIK_Y: [f64; 11] = [
        0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246,
    ];
    const KOWALIK_U: [f64; 11] = [
        4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625,
    ];

    fn kowalik_osborne(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let mut r = Vec::new();
        let mut rows = Vec::new();
        for (y, u) in KOWALIK_Y.iter().zip(KOWALIK_U) {
            let a = u * (u + x[1]);
            let b = u * (u + x[2]) + x[3];
            r.push(y - x[0] * a / b);
            rows.push(vec![
                -a / b,
                -x[0] * u / b,
                x[0] * a * u / (b * b),
                x[0] * a / (b * b),
            ]);
        }
        (r, rows)
    }

    fn linear_full_rank(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        // m = 10 residuals of n = 5: r_i = x_i - 2/m Σx - 1 (i < n), r_i = -2/m Σx - 1 after.
        let (n, m) = (x.len(), 10);
        let sum: f64 = x.iter().sum();
        let mut r = Vec::new();
        let mut rows = Vec::new();
        for i in 0..m {
            let own = x.get(i).copied().unwrap_or(0.0);
            r.push(own - 2.0 * sum / m as f64 - 1.0);
            rows.push(
                (0..n)
                    .map(|j| f64::from(u8::from(i == j)) - 2.0 / m as f64)
                    .collect(),
            );
        }
        (r, rows)
    }

    #[test]
    fn zero_residual_problems_reach_zero() {
        assert_reaches(rosenbrock, &[-1.2, 1.0], 0.0, "Rosenbrock");
        assert_reaches(rosenbrock, &[-12.0, 10.0], 0.0, "Rosenbrock ×10");
        assert_reaches(helical_valley, &[-1.0, 0.0, 0.0], 0.0, "helical valley");
        assert_reaches(
            powell_singular,
            &[3.0, -1.0, 0.0, 1.0],
            0.0,
            "Powell singular",
        );
    }

    #[test]
    fn problems_with_a_residual_reach_minpacks_minimum() {
        assert_reaches(
            linear_full_rank,
            &[1.0; 5],
            2.5000000000000004,
            "linear full rank",
        );
        assert_reaches(
            freudenstein_roth,
            &[0.5, -2.0],
            24.492126863534953,
            "Freudenstein-Roth",
        );
        assert_reaches(bard, &[1.0, 1.0, 1.0], 0.00410743865329062, "Bard");
        assert_reaches(
            kowalik_osborne,
            &[0.25, 0.39, 0.415, 0.39],
            0.00015375280229088455,
            "Kowalik-Osborne",
        );
    }

    #[test]
    fn a_search_at_its_minimum_ends_after_one_rejected_step() {
        // r = (x - 1, x + 1), least cost 2 at x = 0, where the search starts: its first step
        // cannot lower the cost, and the shorter retry would move less than the tolerance, so
        // the search ends without predicting there (damping alone up to 10⁸ would have taken
        // about 18 more evaluations).
        let options = LeastSquaresOptions {
            max_iterations: 100,
            tolerance: 1e-6,
            jacobian: JacobianSource::Supplied,
            short_retry_ends: true,
        };
        let search = LeastSquares::new(DVector::from_vec(vec![0.0]), options).run(|u| {
            Some((
                DVector::from_vec(vec![u[0] - 1.0, u[0] + 1.0]),
                Some(DMatrix::from_vec(2, 1, vec![1.0, 1.0])),
            ))
        });
        assert!(
            matches!(search.state(), SearchState::Converged(words) if words.contains("shorter")),
            "{:?}",
            search.state()
        );
        assert!(search.gave_up());
        assert_eq!(search.evaluations(), 2, "the start and one rejected step");
        assert!((search.residuals().map_or(f64::NAN, |r| r.norm_squared()) - 2.0).abs() < 1e-12);
        let retrying = LeastSquares::new(
            DVector::from_vec(vec![0.0]),
            LeastSquaresOptions {
                short_retry_ends: false,
                ..options
            },
        )
        .run(|u| {
            Some((
                DVector::from_vec(vec![u[0] - 1.0, u[0] + 1.0]),
                Some(DMatrix::from_vec(2, 1, vec![1.0, 1.0])),
            ))
        });
        assert!(retrying.evaluations() > 15, "{}", retrying.evaluations());
        assert_eq!(retrying.point(), search.point());
    }

    #[test]
    fn residuals_that_cannot_be_computed_stop_the_search_with_words() {
        let options = LeastSquaresOptions {
            max_iterations: 10,
            tolerance: 1e-8,
            jacobian: JacobianSource::ForwardDifference { step: 1e-6 },
            short_retry_ends: false,
        };
        let search = LeastSquares::new(DVector::from_vec(vec![1.0]), options).run(|_| None);
        assert!(
            matches!(search.state(), SearchState::Stopped(words) if words.contains("not finite"))
        );
        let search = LeastSquares::new(DVector::from_vec(vec![1.0]), options)
            .run(|u| Some((DVector::from_vec(vec![f64::NAN * u[0]]), None)));
        assert!(!search.is_running());
        assert!(search.residuals().is_none());
    }

    #[test]
    fn a_trial_that_fails_is_retried_shorter_and_the_search_goes_on() {
        // r = eˣ - e², which cannot be computed beyond x = 2.5. From 0 the Gauss-Newton step
        // goes to 6.4: it fails, and the damping grows until a step lands inside; from there
        // the search reaches the minimum at 2.
        let options = LeastSquaresOptions {
            max_iterations: 100,
            tolerance: 1e-12,
            jacobian: JacobianSource::Supplied,
            short_retry_ends: false,
        };
        let target = 2f64.exp();
        let mut failures = 0;
        let search = LeastSquares::new(DVector::from_vec(vec![0.0]), options).run(|u| {
            if u[0] > 2.5 {
                failures += 1;
                return None;
            }
            let slope = u[0].exp();
            Some((
                DVector::from_vec(vec![slope - target]),
                Some(DMatrix::from_vec(1, 1, vec![slope])),
            ))
        });
        assert!(
            failures > 0,
            "the first step should leave the computable region"
        );
        assert!(
            (search.point()[0] - 2.0).abs() < 1e-9,
            "{} after {failures} failures",
            search.point()[0]
        );
    }
}
