//! The test problems of the `levenberg-marquardt` crate (its `src/lm/test_examples.rs`,
//! from Moré, Garbow and Hillstrom, "Testing unconstrained optimization software", ACM
//! TOMS 7, 1981), from their standard starts, with the minima MINPACK reaches there (the
//! crate reports half the cost, ½||r||²), with either source of the Jacobian and with and
//! without a short retry ending the search; and searches that fail, retry or end at their
//! start.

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
    let residuals = |u: &DVector<f64>| {
        Some((
            DVector::from_vec(vec![u[0] - 1.0, u[0] + 1.0]),
            Some(DMatrix::from_vec(2, 1, vec![1.0, 1.0])),
        ))
    };
    let search = LeastSquares::new(DVector::from_vec(vec![0.0]), options).run(residuals);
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
    .run(residuals);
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
    assert!(matches!(search.state(), SearchState::Stopped(words) if words.contains("not finite")));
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
