//! Real polynomials, highest power first (as python-control and the JSON output write them),
//! with the few operations the linear analysis needs: products, sums, evaluation at a complex
//! point, characteristic polynomials and roots.
//!
//! Hand-written: the maintained polynomial crates either lack complex roots of real
//! polynomials or bring a heavy dependency, and the root locus needs warm-started root
//! finding (Aberth-Ehrlich) so that 1000 parameter values cost about a millisecond and roots
//! keep their identity between neighbouring values.

use nalgebra::{Complex, DMatrix};

/// A complex number, as nalgebra re-exports it.
pub type C64 = Complex<f64>;

/// A real polynomial; `coefficients[0]` multiplies the highest power.
#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    pub coefficients: Vec<f64>,
}

impl Poly {
    pub fn new(coefficients: Vec<f64>) -> Self {
        Self { coefficients }.trimmed()
    }

    pub fn constant(value: f64) -> Self {
        Self::new(vec![value])
    }

    /// a s + b.
    pub fn linear(a: f64, b: f64) -> Self {
        Self::new(vec![a, b])
    }

    pub fn degree(&self) -> usize {
        self.coefficients.len().saturating_sub(1)
    }

    pub fn is_zero(&self) -> bool {
        self.coefficients.iter().all(|c| *c == 0.0)
    }

    /// Drops leading coefficients that are exactly zero or negligible (below 1e-14 of the
    /// largest coefficient), keeping at least one.
    fn trimmed(mut self) -> Self {
        let scale = self
            .coefficients
            .iter()
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let first = self
            .coefficients
            .iter()
            .position(|c| c.abs() > 1e-14 * scale)
            .unwrap_or(self.coefficients.len().saturating_sub(1));
        self.coefficients.drain(..first);
        if self.coefficients.is_empty() {
            self.coefficients.push(0.0);
        }
        self
    }

    /// The quotient of `self` by (s - `root`), the remainder dropped: exact when `root` is a
    /// root. Synthetic division runs from the end where it is stable (Wilkinson, "Rounding
    /// Errors in Algebraic Processes", 1963, ch. 2): from the highest power for a root smaller
    /// than 1 in magnitude, from the constant term otherwise (z = 1 among the z-plane's roots,
    /// which lie inside the unit circle).
    pub fn deflate(&self, root: f64) -> Poly {
        let c = &self.coefficients;
        let n = c.len();
        if n < 2 {
            return Poly::constant(0.0);
        }
        let mut quotient = vec![0.0; n - 1];
        if root.abs() < 1.0 {
            let mut acc = 0.0;
            for (q, &ck) in quotient.iter_mut().zip(&c[..n - 1]) {
                acc = acc * root + ck;
                *q = acc;
            }
        } else {
            // (s - r) q(s) = p(s) term by term from s^0 up: -r q0 = p0, q(i-1) - r qi = pi.
            let mut acc = 0.0;
            for (q, &ck) in quotient.iter_mut().rev().zip(c.iter().rev()) {
                acc = (acc - ck) / root;
                *q = acc;
            }
        }
        Poly::new(quotient)
    }

    /// A bound on how far the true root is from `root`, a computed root: Horner's rounding
    /// error of the value, 2 n eps times the sum of |c_i| |root|^i (Higham, "Accuracy and
    /// Stability of Numerical Algorithms", 2002, section 5.1), over |p'(root)|, plus the
    /// Newton step |p/p'|. First order, so for a simple root; near a multiple root or among
    /// close ones |p'| is small and the bound large, as the root's accuracy is.
    pub fn root_error_bound(&self, root: C64) -> f64 {
        let (value, slope) = self.eval_with_derivative(root);
        let radius = root.norm();
        let size = self
            .coefficients
            .iter()
            .fold(0.0, |acc, c| acc * radius + c.abs());
        let rounding = 2.0 * self.coefficients.len() as f64 * f64::EPSILON * size;
        let bound = (rounding + value.norm()) / slope.norm();
        if bound.is_nan() {
            f64::INFINITY
        } else {
            bound
        }
    }

    pub fn leading(&self) -> f64 {
        self.coefficients.first().copied().unwrap_or(0.0)
    }

    pub fn mul(&self, other: &Poly) -> Poly {
        let mut out = vec![0.0; self.coefficients.len() + other.coefficients.len() - 1];
        for (i, a) in self.coefficients.iter().enumerate() {
            for (j, b) in other.coefficients.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        Poly::new(out)
    }

    pub fn add(&self, other: &Poly) -> Poly {
        let n = self.coefficients.len().max(other.coefficients.len());
        let mut out = vec![0.0; n];
        for (k, c) in self.coefficients.iter().rev().enumerate() {
            out[n - 1 - k] += c;
        }
        for (k, c) in other.coefficients.iter().rev().enumerate() {
            out[n - 1 - k] += c;
        }
        Poly::new(out)
    }

    pub fn scale(&self, factor: f64) -> Poly {
        Poly::new(self.coefficients.iter().map(|c| c * factor).collect())
    }

    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.scale(-1.0))
    }

    /// Horner evaluation at a complex point.
    pub fn eval(&self, s: C64) -> C64 {
        self.coefficients
            .iter()
            .fold(C64::new(0.0, 0.0), |acc, c| acc * s + c)
    }

    /// p(s) and p'(s) in one Horner pass.
    pub fn eval_with_derivative(&self, s: C64) -> (C64, C64) {
        let mut value = C64::new(0.0, 0.0);
        let mut slope = C64::new(0.0, 0.0);
        for c in &self.coefficients {
            slope = slope * s + value;
            value = value * s + c;
        }
        (value, slope)
    }

    /// Horner evaluation at a real point.
    pub fn eval_real(&self, x: f64) -> f64 {
        self.coefficients.iter().fold(0.0, |acc, c| acc * x + c)
    }

    pub fn derivative(&self) -> Poly {
        let n = self.degree();
        if n == 0 {
            return Poly::constant(0.0);
        }
        Poly::new(
            self.coefficients[..n]
                .iter()
                .enumerate()
                .map(|(i, c)| c * (n - i) as f64)
                .collect(),
        )
    }

    /// The characteristic polynomial det(sI - A) by the Faddeev-LeVerrier recursion
    /// (Gantmacher, The Theory of Matrices, vol. 1, IV.4); exact in exact arithmetic and well
    /// conditioned for the small, well-scaled matrices here (n <= 8).
    pub fn characteristic(a: &DMatrix<f64>) -> Poly {
        let n = a.nrows();
        let mut coefficients = vec![0.0; n + 1];
        coefficients[0] = 1.0;
        let identity = DMatrix::<f64>::identity(n, n);
        let mut m = DMatrix::<f64>::zeros(n, n);
        for k in 1..=n {
            m = a * &m + &identity * coefficients[k - 1];
            let am = a * &m;
            coefficients[k] = -am.trace() / k as f64;
        }
        Poly::new(coefficients)
    }

    /// All complex roots by the Aberth-Ehrlich iteration, started from `guess` when it has the
    /// right number of points (the previous roots of a root locus), else from a circle. The
    /// roots come back in the order of the guesses they grew from.
    pub fn roots_from(&self, guess: Option<&[C64]>) -> Vec<C64> {
        let n = self.degree();
        if n == 0 || self.is_zero() {
            return Vec::new();
        }
        // Roots at exactly zero (negligible trailing coefficients, 1e-13 of the largest: what
        // rounding leaves of a factor s) are split off first: the iteration would only crawl
        // towards a multiple root there.
        let scale = self
            .coefficients
            .iter()
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let zeros_at_origin = self
            .coefficients
            .iter()
            .rev()
            .take_while(|c| c.abs() <= 1e-13 * scale)
            .count()
            .min(n);
        if zeros_at_origin > 0 {
            let rest = Poly {
                coefficients: self.coefficients[..=n - zeros_at_origin].to_vec(),
            };
            // Keep the guesses that are not the ones nearest the origin, in their order.
            let mut keep: Vec<usize> = (0..n).collect();
            if let Some(g) = guess.filter(|g| g.len() == n) {
                keep.sort_by(|&a, &b| g[a].norm().total_cmp(&g[b].norm()));
                let mut others = keep[zeros_at_origin..].to_vec();
                others.sort_unstable();
                let rest_guess: Vec<C64> = others.iter().map(|&i| g[i]).collect();
                let rest_roots = rest.roots_from(Some(&rest_guess));
                let mut out = vec![C64::new(0.0, 0.0); n];
                for (k, &i) in others.iter().enumerate() {
                    out[i] = rest_roots.get(k).copied().unwrap_or_default();
                }
                return out;
            }
            let mut out = rest.roots_from(None);
            out.extend(std::iter::repeat_n(C64::new(0.0, 0.0), zeros_at_origin));
            return out;
        }
        let monic: Vec<f64> = self
            .coefficients
            .iter()
            .map(|c| c / self.coefficients[0])
            .collect();
        let p = Poly {
            coefficients: monic,
        };
        let mut z: Vec<C64> = match guess {
            // Real guesses would keep the iteration on the real axis, where it cannot find a
            // complex pair: start each a little off the axis, alternately up and down.
            Some(g) if g.len() == n => g
                .iter()
                .enumerate()
                .map(|(k, z)| {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    z + C64::new(0.0, sign * 1e-6 * (1.0 + z.norm()))
                })
                .collect(),
            _ => {
                // Cauchy's bound for the root radius, points spread off the real axis.
                let radius = 1.0
                    + p.coefficients[1..]
                        .iter()
                        .fold(0.0_f64, |m, c| m.max(c.abs()));
                (0..n)
                    .map(|k| {
                        let angle = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + 0.4;
                        C64::from_polar(0.5 * radius, angle)
                    })
                    .collect()
            }
        };
        // Nudge coincident guesses apart: the iteration divides by their differences.
        for i in 0..n {
            for j in 0..i {
                if (z[i] - z[j]).norm() < 1e-12 {
                    let nudge = C64::new(1e-7 * (1.0 + z[i].norm()), 1e-7);
                    z[i] += nudge;
                }
            }
        }
        // A root is done when |p(z)| is down to the rounding error of evaluating p there,
        // 16 ε Σ |c_k| |z|^k (a backward-error test): further steps only chase noise, which
        // near the clustered roots of a sampled loop (all close to z = 1) never settles.
        let absolute = Poly {
            coefficients: p.coefficients.iter().map(|c| c.abs()).collect(),
        };
        let mut done = vec![false; n];
        let mut converged = false;
        for _ in 0..200 {
            let mut largest_step: f64 = 0.0;
            for i in 0..n {
                if done[i] {
                    continue;
                }
                let (value, slope) = p.eval_with_derivative(z[i]);
                let bound = 16.0 * f64::EPSILON * absolute.eval_real(z[i].norm());
                if value.norm() <= bound {
                    done[i] = true;
                    continue;
                }
                let ratio = value / slope;
                let mut repulsion = C64::new(0.0, 0.0);
                for (j, other) in z.iter().enumerate() {
                    if j != i {
                        repulsion += (z[i] - other).inv();
                    }
                }
                let step = ratio / (C64::new(1.0, 0.0) - ratio * repulsion);
                if step.re.is_finite() && step.im.is_finite() {
                    z[i] -= step;
                    largest_step = largest_step.max(step.norm() / (1.0 + z[i].norm()));
                }
            }
            if done.iter().all(|d| *d) || largest_step < 1e-14 {
                converged = true;
                break;
            }
        }
        if !converged && guess.is_some() {
            // A warm start that does not settle (roots meeting at a breakaway point) starts
            // over from the circle.
            return self.roots_from(None);
        }
        // Real polynomials: snap numerically real roots onto the axis.
        for root in &mut z {
            if root.im.abs() < 1e-9 * (1.0 + root.re.abs()) {
                root.im = 0.0;
            }
        }
        z
    }

    /// All roots, sorted by real then imaginary part.
    pub fn roots(&self) -> Vec<C64> {
        let mut roots = self.roots_from(None);
        roots.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        roots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deflating_by_a_root_leaves_the_other_factor() {
        // (s - 0.5)(s - 1)(s + 3), deflated by each root from either end.
        let factors = [0.5, 1.0, -3.0];
        let p = factors
            .iter()
            .fold(Poly::constant(1.0), |p, r| p.mul(&Poly::linear(1.0, -r)));
        for (k, &root) in factors.iter().enumerate() {
            let expected = factors
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .fold(Poly::constant(1.0), |p, (_, r)| {
                    p.mul(&Poly::linear(1.0, -r))
                });
            let quotient = p.deflate(root);
            assert_eq!(quotient.degree(), 2);
            for (q, e) in quotient.coefficients.iter().zip(&expected.coefficients) {
                assert!(
                    (q - e).abs() < 1e-12,
                    "{root}: {quotient:?} against {expected:?}"
                );
            }
        }
    }

    #[test]
    fn roots_of_a_known_polynomial() {
        // (s + 1)(s - 2)(s² + 2 s + 5): roots -1, 2, -1 ± 2j.
        let p = Poly::linear(1.0, 1.0)
            .mul(&Poly::linear(1.0, -2.0))
            .mul(&Poly::new(vec![1.0, 2.0, 5.0]));
        let roots = p.roots();
        let expected = [
            C64::new(-1.0, -2.0),
            C64::new(-1.0, 0.0),
            C64::new(-1.0, 2.0),
            C64::new(2.0, 0.0),
        ];
        assert_eq!(roots.len(), expected.len());
        for want in expected {
            assert!(
                roots.iter().any(|root| (root - want).norm() < 1e-10),
                "{want} missing from {roots:?}"
            );
        }
    }

    #[test]
    fn characteristic_polynomial_matches_the_eigenvalues() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -6.0, -11.0, -6.0]);
        let p = Poly::characteristic(&a);
        assert_eq!(p.coefficients, vec![1.0, 6.0, 11.0, 6.0]);
    }
}
