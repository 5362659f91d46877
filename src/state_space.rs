//! A single-input linear state-space model of the cart and stick, continuous or sampled,
//! with its zero-order-hold discretization and poles. The type the linearization
//! ([`crate::linear`]) makes and the LQR design ([`crate::control::lqr`]) and the analysis
//! read; it imports nothing of the model, so the controllers need not import the plant.
//!
//! State (x, ẋ, φ, φ̇) in m, m/s, rad, rad/s; input V_c in V (or F in N for eq. 4.5).

use nalgebra::{Matrix4, SMatrix, Vector4};

/// Names of the states, in order.
pub const STATES: [&str; 4] = ["x", "x_dot", "phi", "phi_dot"];

/// A single-input state-space model ẋ = A x + B u (or x⁺ = A x + B u when discrete).
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    pub a: Matrix4<f64>,
    pub b: Vector4<f64>,
    /// Sample time, s, for a discrete model.
    pub sample_time_secs: Option<f64>,
}

impl StateSpace {
    /// Zero-order-hold discretization at `sample_time_secs`: the exponential of the augmented
    /// matrix [[A, B], [0, 0]] T_s gives A_d and B_d (Franklin, Powell and Workman, Digital
    /// Control of Dynamic Systems, section 4.3).
    pub fn discretize(&self, sample_time_secs: f64) -> StateSpace {
        let mut augmented = SMatrix::<f64, 5, 5>::zeros();
        augmented.fixed_view_mut::<4, 4>(0, 0).copy_from(&self.a);
        augmented.fixed_view_mut::<4, 1>(0, 4).copy_from(&self.b);
        let exp = (augmented * sample_time_secs).exp();
        StateSpace {
            a: exp.fixed_view::<4, 4>(0, 0).into_owned(),
            b: exp.fixed_view::<4, 1>(0, 4).into_owned(),
            sample_time_secs: Some(sample_time_secs),
        }
    }

    /// The eigenvalues of A as (re, im) pairs.
    pub fn poles(&self) -> Vec<(f64, f64)> {
        self.a
            .complex_eigenvalues()
            .iter()
            .map(|c| (c.re, c.im))
            .collect()
    }
}
