//! The rigid cart and stick: the nonlinear equations 4.1 and 4.2 of the thesis, written as a
//! mass matrix and the remaining generalized forces, with no small-angle approximation.
//!
//! With x the cart position (m), φ the stick angle (rad, positive leaning towards +x), F the
//! horizontal force on the cart (N) and τ a torque on the stick at the pivot (N m):
//!
//! ```text
//! (m_c + m_p) ẍ + m_p l (φ̈ cos φ - φ̇² sin φ)            = F      (eq. 4.1)
//! (1/3) m_p l² φ̈ + m_p l (ẍ cos φ + l φ̈) - m_p g l sin φ = τ      (eq. 4.2)
//! ```
//!
//! The stick is a uniform rod of length 2l (inertia m_p l²/3 about its centre). Left out, as in
//! the thesis: the stick's sideways motion (section 3.1), its bending (section 3.2), the
//! cart's pitch, and air drag.

/// The mass matrix of eq. 4.1 and 4.2 for the velocities (ẋ, φ̇), kg and kg m, and its inverse.
#[derive(Clone, Copy, Debug)]
pub struct CartStickMass {
    /// m_c + m_p, kg.
    pub m11: f64,
    /// m_p l cos φ, kg m.
    pub m12: f64,
    /// (4/3) m_p l², kg m².
    pub m22: f64,
    /// 1 / (m11 m22 - m12²), 1/(kg² m²).
    inverse_det: f64,
}

impl CartStickMass {
    /// The mass matrix at angle `angle_rad`.
    pub fn new(cart_mass_kg: f64, stick_mass_kg: f64, half_length_m: f64, angle_rad: f64) -> Self {
        Self::with_cos(cart_mass_kg, stick_mass_kg, half_length_m, angle_rad.cos())
    }

    /// The mass matrix from cos φ. The determinant m11 m22 - m12² is at least
    /// m_c (4/3) m_p l² > 0 for a physical cart, so the inverse always exists.
    pub fn with_cos(cart_mass_kg: f64, stick_mass_kg: f64, half_length_m: f64, cos: f64) -> Self {
        let m11 = cart_mass_kg + stick_mass_kg;
        let m12 = stick_mass_kg * half_length_m * cos;
        let m22 = 4.0 / 3.0 * stick_mass_kg * half_length_m * half_length_m;
        Self {
            m11,
            m12,
            m22,
            inverse_det: 1.0 / (m11 * m22 - m12 * m12),
        }
    }

    /// Solves M a = f for a = (ẍ, φ̈).
    pub fn solve(&self, force: [f64; 2]) -> [f64; 2] {
        [
            (self.m22 * force[0] - self.m12 * force[1]) * self.inverse_det,
            (self.m11 * force[1] - self.m12 * force[0]) * self.inverse_det,
        ]
    }

    /// Kinetic energy ½ uᵀ M u, J, for u = (ẋ, φ̇).
    pub fn kinetic_energy_j(&self, velocity: [f64; 2]) -> f64 {
        0.5 * (self.m11 * velocity[0] * velocity[0]
            + 2.0 * self.m12 * velocity[0] * velocity[1]
            + self.m22 * velocity[1] * velocity[1])
    }
}

/// The velocity- and gravity-dependent terms of eq. 4.1 and 4.2 moved to the right-hand side:
/// (m_p l φ̇² sin φ, m_p g l sin φ), N and N m, from sin φ.
pub fn bias_forces(
    stick_mass_kg: f64,
    half_length_m: f64,
    gravity_m_per_s2: f64,
    sin: f64,
    angular_velocity_rad_per_s: f64,
) -> [f64; 2] {
    [
        stick_mass_kg * half_length_m * angular_velocity_rad_per_s.powi(2) * sin,
        stick_mass_kg * gravity_m_per_s2 * half_length_m * sin,
    ]
}

/// Potential energy of the stick's centre of mass above the pivot, J.
pub fn potential_energy_j(
    stick_mass_kg: f64,
    half_length_m: f64,
    gravity_m_per_s2: f64,
    angle_rad: f64,
) -> f64 {
    stick_mass_kg * gravity_m_per_s2 * half_length_m * angle_rad.cos()
}
