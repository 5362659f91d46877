//! The rigid cart and pendulum: the nonlinear equations 4.1 and 4.2 of the thesis, written as
//! a mass matrix and the remaining generalized forces, with no small-angle approximation, for
//! any rigid pendulum (a uniform rod, or a rod with a weight on it).
//!
//! With x the cart position (m), φ the pendulum angle (rad, positive leaning towards +x), F the
//! horizontal force on the cart (N), τ a torque on the pendulum at the pivot (N m), m_p its
//! mass (kg), l_c the distance from the pivot to its centre of mass (m) and J_c its inertia
//! about the centre of mass (kg m²):
//!
//! ```text
//! (m_c + m_p) ẍ + m_p l_c (φ̈ cos φ - φ̇² sin φ)                   = F      (eq. 4.1)
//! (J_c + m_p l_c²) φ̈ + m_p l_c ẍ cos φ - m_p g l_c sin φ          = τ      (eq. 4.2)
//! ```
//!
//! The thesis's stick is a uniform rod of length 2l: l_c = l and J_c = m_p (2l)²/12 =
//! m_p l²/3, so that J_c + m_p l_c² = (4/3) m_p l² and the equations are eq. 4.1 and 4.2 as
//! printed. The general form is Lagrange's equations of a cart carrying a physical pendulum
//! (Åström and Murray, *Feedback Systems*, 2nd ed., example 2.1, with the pendulum's inertia
//! taken about its centre of mass). Left out, as in the thesis: the pendulum's sideways motion
//! (section 3.1), its bending (section 3.2), the cart's pitch, and air drag.

/// The pendulum's mass distribution, as the equations use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendulum {
    /// m_p, kg.
    pub mass_kg: f64,
    /// l_c, pivot to centre of mass, m.
    pub com_m: f64,
    /// J_c + m_p l_c², the inertia about the pivot, kg m².
    pub pivot_inertia_kg_m2: f64,
}

impl Pendulum {
    /// A uniform rod of half-length `half_length_m`: l_c = l, J_c + m_p l² = (4/3) m_p l².
    pub fn uniform_rod(mass_kg: f64, half_length_m: f64) -> Self {
        Self {
            mass_kg,
            com_m: half_length_m,
            pivot_inertia_kg_m2: 4.0 / 3.0 * mass_kg * half_length_m * half_length_m,
        }
    }

    /// A pendulum of mass `mass_kg` whose centre of mass is `com_m` from the pivot, with the
    /// inertia `inertia_com_kg_m2` about that centre (parallel-axis theorem for the pivot's).
    pub fn general(mass_kg: f64, com_m: f64, inertia_com_kg_m2: f64) -> Self {
        Self {
            mass_kg,
            com_m,
            pivot_inertia_kg_m2: inertia_com_kg_m2 + mass_kg * com_m * com_m,
        }
    }

    /// m_p l_c, kg m: the coupling of eq. 4.1 and 4.2 and the gravity torque's scale.
    pub fn first_moment_kg_m(&self) -> f64 {
        self.mass_kg * self.com_m
    }

    /// The period of small swings hanging from a fixed pivot, s: 2π √(J_p / (m_p g l_c)), the
    /// physical pendulum (any mechanics text, e.g. Halliday and Resnick, section 15.6).
    pub fn small_swing_period_secs(&self, gravity_m_per_s2: f64) -> f64 {
        2.0 * std::f64::consts::PI
            * (self.pivot_inertia_kg_m2 / (self.first_moment_kg_m() * gravity_m_per_s2)).sqrt()
    }
}

/// The mass matrix of eq. 4.1 and 4.2 for the velocities (ẋ, φ̇), kg and kg m, and its inverse.
#[derive(Clone, Copy, Debug)]
pub struct CartStickMass {
    /// m_c + m_p, kg.
    pub m11: f64,
    /// m_p l_c cos φ, kg m.
    pub m12: f64,
    /// J_c + m_p l_c², kg m².
    pub m22: f64,
    /// 1 / (m11 m22 - m12²), 1/(kg² m²).
    inverse_det: f64,
}

impl CartStickMass {
    /// The mass matrix at angle `angle_rad`.
    pub fn new(cart_mass_kg: f64, pendulum: &Pendulum, angle_rad: f64) -> Self {
        Self::with_cos(cart_mass_kg, pendulum, angle_rad.cos())
    }

    /// The mass matrix from cos φ. The determinant m11 m22 - m12² is at least
    /// m_c J_p + m_p J_c > 0 for a physical cart, so the inverse always exists.
    pub fn with_cos(cart_mass_kg: f64, pendulum: &Pendulum, cos: f64) -> Self {
        let m11 = cart_mass_kg + pendulum.mass_kg;
        let m12 = pendulum.mass_kg * pendulum.com_m * cos;
        let m22 = pendulum.pivot_inertia_kg_m2;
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
/// (m_p l_c φ̇² sin φ, m_p g l_c sin φ), N and N m, from sin φ.
pub fn bias_forces(
    pendulum: &Pendulum,
    gravity_m_per_s2: f64,
    sin: f64,
    angular_velocity_rad_per_s: f64,
) -> [f64; 2] {
    let (mass_kg, com_m) = (pendulum.mass_kg, pendulum.com_m);
    [
        mass_kg * com_m * angular_velocity_rad_per_s.powi(2) * sin,
        mass_kg * gravity_m_per_s2 * com_m * sin,
    ]
}

/// Potential energy of the pendulum's centre of mass above the pivot, J.
pub fn potential_energy_j(pendulum: &Pendulum, gravity_m_per_s2: f64, angle_rad: f64) -> f64 {
    pendulum.mass_kg * gravity_m_per_s2 * pendulum.com_m * angle_rad.cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_rod_is_the_general_pendulum_with_its_own_inertia() {
        let (mass, half) = (0.2, 0.35);
        let rod = Pendulum::uniform_rod(mass, half);
        let general = Pendulum::general(mass, half, mass * (2.0 * half).powi(2) / 12.0);
        assert!((rod.pivot_inertia_kg_m2 - general.pivot_inertia_kg_m2).abs() < 1e-15);
        // A uniform rod of length L swings with 2π √(2L / 3g).
        let expected = 2.0 * std::f64::consts::PI * (2.0 * 0.7 / (3.0 * 9.81_f64)).sqrt();
        assert!((rod.small_swing_period_secs(9.81) - expected).abs() < 1e-12);
    }
}
