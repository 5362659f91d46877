//! The plant's equations of motion in given contact modes: the generalized forces, the mass
//! matrix, and the contact forces that keep the holding contacts' constraints.
//!
//! With u = (ẋ, φ̇, v_m, v_w) and M = diag(cart-stick block of eq. 4.1 and 4.2, m_m, m_w),
//! the accelerations are M u̇ = f(y) + Σ w_k λ_k, where f holds gravity and the centripetal
//! terms ([`super::cart_stick`]), the motor force (eq. 4.8 to 4.12) less its viscous friction
//! (eq. 4.18), and the sliding contacts' known forces; each holding contact k adds a force λ_k
//! along its column w_k such that its constraint g_k·u̇ = 0 holds (Gauss's principle; Acary
//! and Brogliato, *Numerical Methods for Nonsmooth Dynamical Systems*, section 1.3). For the
//! worm locked against back-driving, w differs from g: only a share of the load's push
//! reaches the motor.

use super::cart_stick::{self, CartStickMass, Pendulum};
use super::drive::DriveModel;
use super::state::{Contact, Continuous, Mesh, Modes, PlantError, PlantState, Worm};
use crate::effects::PivotFriction;

/// Below this motor speed, m/s, a struck self-locking worm counts as at rest.
const LOCKED_IMPACT_REST_M_PER_S: f64 = 1e-9;

/// The body each velocity belongs to, as the index into u = (ẋ, φ̇, v_m, v_w).
const CART: usize = 0;
const STICK: usize = 1;
const MOTOR: usize = 2;
const WHEEL: usize = 3;

/// The four contacts, as the index of their force in [`ContactForces`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactId {
    /// The transmission mesh, between motor and wheel.
    Mesh = 0,
    /// The wheel's grip on the floor, between wheel and cart.
    Tire = 1,
    /// The friction in the drive, on the motor.
    Drive = 2,
    /// The friction at the pivot, on the stick.
    Pivot = 3,
}

/// The holding contacts of a mode: for each, which it is, its constraint row g (g·u = 0) and
/// the column w along which its force λ acts. At most four.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Rows {
    count: usize,
    contact: [usize; 4],
    g: [[f64; 4]; 4],
    w: [[f64; 4]; 4],
}

impl Rows {
    fn push(&mut self, contact: ContactId, g: [f64; 4], w: [f64; 4]) {
        self.contact[self.count] = contact as usize;
        self.g[self.count] = g;
        self.w[self.count] = w;
        self.count += 1;
    }
}

/// The contact forces of one evaluation, N (N m at the pivot), indexed by [`ContactId`]: on
/// the motor along the mesh (reversible sign), the tire's, the drive's, the pivot's. Zero for
/// a contact that does not hold.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactForces([f64; 4]);

impl ContactForces {
    pub fn of(&self, contact: ContactId) -> f64 {
        self.0[contact as usize]
    }
}

/// The plant's equations with their constants, precomputed from the parameters.
#[derive(Clone, Debug)]
pub struct Equations {
    pub(super) cart_mass_kg: f64,
    pub(super) pendulum: Pendulum,
    pub(super) gravity_m_per_s2: f64,
    pub(super) drive: DriveModel,
    pub(super) pivot_friction: Option<PivotFriction>,
    /// The `constant_force` on the cart, N (0 without it).
    pub(super) constant_force_n: f64,
}

impl Equations {
    pub(super) fn cart_stick_mass(&self, angle_rad: f64) -> CartStickMass {
        CartStickMass::new(self.cart_mass_kg, &self.pendulum, angle_rad)
    }

    /// The armature current, A: the state's with inductance, else the quasi-static one.
    pub(super) fn current_a(
        &self,
        control_v: f64,
        motor_velocity_m_per_s: f64,
        state_a: f64,
    ) -> f64 {
        let driver = &self.drive.driver;
        if driver.has_inductance() {
            state_a
        } else {
            driver.quasi_static_current_a(control_v, motor_velocity_m_per_s)
        }
    }

    /// Stribeck torque magnitude at the pivot while sliding, N m (Figure 3.6).
    fn pivot_sliding_torque_nm(friction: &PivotFriction, omega: f64) -> f64 {
        let ratio = omega / friction.stribeck_velocity_rad_per_s;
        // Beyond six Stribeck velocities exp(-36) < 3e-16: the hump is gone to double precision.
        let stribeck = if ratio.abs() < 6.0 {
            (-ratio * ratio).exp()
        } else {
            0.0
        };
        friction.coulomb_torque_nm
            + (friction.static_torque_nm - friction.coulomb_torque_nm) * stribeck
    }

    /// The active constraint rows g and force columns w, at most four.
    pub(super) fn constraints(&self, modes: &Modes) -> Rows {
        self.constraints_with(modes, self.drive.transmission.forward_efficiency)
    }

    /// [`Self::constraints`] with the driving worm passing `forward_efficiency` of the motor's
    /// push to the wheel.
    fn constraints_with(&self, modes: &Modes, forward_efficiency: f64) -> Rows {
        let mut rows = Rows::default();
        if let Mesh::Engaged { .. } = modes.mesh {
            let g = [0.0, 0.0, 1.0, -1.0];
            // Locked against back-driving: the load's push reaches the worm only as mesh
            // friction, a fraction `motor_share` (<= 0: braking) of it, and none at rest.
            // Driving the load, a worm loses a share of the motor's push as mesh friction: the
            // wheel gets `forward_efficiency` of it (1 for a lossless mesh).
            let w = match modes.worm {
                Worm::Locked { motor_share, .. } => [0.0, 0.0, motor_share, -1.0],
                Worm::Reversible => [0.0, 0.0, 1.0, -forward_efficiency],
            };
            rows.push(ContactId::Mesh, g, w);
        } else if self.drive.transmission.play_before_lock {
            // The play is open on the motor's side of a self-locking worm: the gear cannot
            // turn the worm, so the mesh holds the wheel at rest (its force on the wheel -λ,
            // as when engaged).
            let g = [0.0, 0.0, 0.0, -1.0];
            rows.push(ContactId::Mesh, g, g);
        }
        if modes.tire.is_holding() {
            let g = [-1.0, 0.0, 0.0, 1.0];
            rows.push(ContactId::Tire, g, g);
        }
        if self.drive.friction.is_some() && modes.drive.is_holding() {
            let g = [0.0, 0.0, 1.0, 0.0];
            rows.push(ContactId::Drive, g, g);
        }
        if self.pivot_friction.is_some() && modes.pivot.is_holding() {
            let g = [0.0, 1.0, 0.0, 0.0];
            rows.push(ContactId::Pivot, g, g);
        }
        rows
    }

    /// Applies M⁻¹ to a generalized force, with the cart-stick block at the current angle.
    fn inverse_mass(&self, mass: &CartStickMass, force: [f64; 4]) -> [f64; 4] {
        let cart_stick = mass.solve([force[CART], force[STICK]]);
        [
            cart_stick[0],
            cart_stick[1],
            force[MOTOR] * self.drive.inverse_motor_mass_per_kg,
            force[WHEEL] * self.drive.inverse_wheel_mass_per_kg,
        ]
    }

    /// Solves for the contact forces λ that keep the holding contacts' `g·a = -rate`, given
    /// the free accelerations `free` = M⁻¹ f; returns them with the accelerations
    /// `free + Σ M⁻¹ w λ`. Contacts that do not hold get λ = 0.
    pub(super) fn solve_contacts(
        &self,
        mass: &CartStickMass,
        rows: &Rows,
        free: [f64; 4],
        rate: [f64; 4],
    ) -> Result<(ContactForces, [f64; 4]), PlantError> {
        let n = rows.count;
        let mut responses = [[0.0; 4]; 4];
        for (response, w) in responses.iter_mut().zip(&rows.w).take(n) {
            *response = self.inverse_mass(mass, *w);
        }
        let mut matrix = [[0.0; 4]; 4];
        let mut rhs = [0.0; 4];
        for r in 0..n {
            for c in 0..n {
                matrix[r][c] = dot(&rows.g[r], &responses[c]);
            }
            rhs[r] = -dot(&rows.g[r], &free) - rate[rows.contact[r]];
        }
        let solution = solve_small(&mut matrix, &mut rhs, n).ok_or(PlantError::Singular)?;
        let mut forces = ContactForces::default();
        let mut accel = free;
        for k in 0..n {
            forces.0[rows.contact[k]] = solution[k];
            for (a, r) in accel.iter_mut().zip(&responses[k]) {
                *a += r * solution[k];
            }
        }
        Ok((forces, accel))
    }

    /// Generalized forces other than the contacts' holding forces.
    fn applied_forces(&self, y: &Continuous, sin: f64, modes: &Modes, control_v: f64) -> [f64; 4] {
        let bias = cart_stick::bias_forces(
            &self.pendulum,
            self.gravity_m_per_s2,
            sin,
            y.angular_velocity_rad_per_s,
        );
        let motor_velocity = y.motor_velocity_m_per_s;
        let current_a = self.current_a(control_v, motor_velocity, y.motor_current_a);
        let mut force = [
            bias[0],
            bias[1],
            self.drive.driver.force_per_current_n_per_a() * current_a
                - self.drive.motor_damping_n_s_per_m * motor_velocity,
            0.0,
        ];
        if let (Some(grip), Contact::Sliding { direction }) = (&self.drive.grip, modes.tire) {
            let (_, sliding_n) = grip.limits_n(y.cart_velocity_m_per_s);
            let traction_n = sliding_n * direction;
            force[CART] += traction_n;
            force[WHEEL] -= traction_n;
        }
        if let (Some(friction), Contact::Sliding { direction }) =
            (&self.drive.friction, modes.drive)
        {
            force[MOTOR] -= friction.sliding_force_n * direction;
        }
        force[CART] += self.constant_force_n;
        if let Some(friction) = &self.pivot_friction {
            let omega = y.angular_velocity_rad_per_s;
            force[STICK] -= friction.viscous_nm_s_per_rad * omega;
            if let Contact::Sliding { direction } = modes.pivot {
                force[STICK] -= Self::pivot_sliding_torque_nm(friction, omega) * direction;
            }
        }
        force
    }

    /// The derivative of the continuous state in the given modes, and the contact forces.
    pub(super) fn evaluate(
        &self,
        y: &Continuous,
        modes: &Modes,
        control_v: f64,
    ) -> Result<(Continuous, ContactForces), PlantError> {
        self.evaluate_with(y, modes, &self.constraints(modes), control_v)
    }

    /// [`Self::evaluate`] with the modes' constraint rows already built.
    pub(super) fn evaluate_with(
        &self,
        y: &Continuous,
        modes: &Modes,
        rows: &Rows,
        control_v: f64,
    ) -> Result<(Continuous, ContactForces), PlantError> {
        let (sin, cos) = y.angle_rad.sin_cos();
        let force = self.applied_forces(y, sin, modes, control_v);
        let mass = CartStickMass::with_cos(self.cart_mass_kg, &self.pendulum, cos);
        let free = self.inverse_mass(&mass, force);
        let (forces, accel) = self.solve_contacts(&mass, rows, free, [0.0; 4])?;
        let derivative = Continuous {
            cart_position_m: y.cart_velocity_m_per_s,
            cart_velocity_m_per_s: accel[CART],
            angle_rad: y.angular_velocity_rad_per_s,
            angular_velocity_rad_per_s: accel[STICK],
            wheel_travel_m: y.wheel_velocity_m_per_s,
            wheel_velocity_m_per_s: accel[WHEEL],
            motor_velocity_m_per_s: accel[MOTOR],
            mesh_gap_m: y.motor_velocity_m_per_s - y.wheel_velocity_m_per_s,
            motor_current_a: self.drive.driver.current_rate_a_per_s(
                control_v,
                y.motor_velocity_m_per_s,
                y.motor_current_a,
            ),
        };
        Ok((derivative, forces))
    }

    /// The mesh's force on the wheel, N: the worm's push, or the self-locking worm's hold
    /// while the play before it is open.
    pub(super) fn mesh_force_on_wheel_n(&self, modes: &Modes, forces: ContactForces) -> f64 {
        match modes.mesh {
            Mesh::Engaged { .. } => -forces.of(ContactId::Mesh),
            Mesh::Free if self.drive.transmission.play_before_lock => -forces.of(ContactId::Mesh),
            Mesh::Free => 0.0,
        }
    }

    /// The tire's traction on the cart, N.
    pub(super) fn traction_on_cart_n(
        &self,
        modes: &Modes,
        forces: ContactForces,
        state: &PlantState,
    ) -> f64 {
        match (modes.tire, &self.drive.grip) {
            (Contact::Sliding { direction }, Some(grip)) => {
                grip.limits_n(state.cart_velocity_m_per_s).1 * direction
            }
            _ => -forces.of(ContactId::Tire),
        }
    }

    /// Applies the inelastic impulse that makes every holding contact's velocity constraint
    /// hold exactly. Returns the mesh impulse on the wheel, N s.
    pub(super) fn project_velocities(&self, state: &mut PlantState) -> Result<f64, PlantError> {
        let u = [
            state.cart_velocity_m_per_s,
            state.angular_velocity_rad_per_s,
            state.motor_velocity_m_per_s,
            state.wheel_velocity_m_per_s,
        ];
        // The motor's strike passes through the lossless mesh: a plastic impact along the
        // constraint's own direction only dissipates (a lossy column would not be the
        // constraint's, and could add energy).
        let mut modes = state.modes;
        modes.worm = Worm::Reversible;
        let mass = self.cart_stick_mass(state.angle_rad);
        // The impulses Λ that zero g·(u + M⁻¹ w Λ): the same system with "accelerations" du.
        let solve = |modes: &Modes| {
            let rows = self.constraints_with(modes, 1.0);
            let mut violation = [0.0; 4];
            for k in 0..rows.count {
                violation[rows.contact[k]] = dot(&rows.g[k], &u);
            }
            self.solve_contacts(&mass, &rows, [0.0; 4], violation)
        };
        let (mut impulses, mut du) = solve(&modes)?;
        // A self-locking worm struck by the load (the impulse pushes the worm along its motion,
        // or moves it from rest) is not driven back: as in the locked mode, the load's impulse
        // reaches the moving worm only as the braking share η_b of it, and a worm at rest, or
        // one that share would turn backwards (a jam), does not move (section 3.6: the worm
        // "blocks the other gear wheel, and thus the cart wheels").
        if let (Some(efficiency), Mesh::Engaged { .. }) =
            (self.drive.transmission.back_drive_efficiency, modes.mesh)
        {
            let motor_v = u[MOTOR];
            let push_n_s = impulses.of(ContactId::Mesh);
            let moving = motor_v.abs() > LOCKED_IMPACT_REST_M_PER_S;
            let back_driven = if moving {
                push_n_s * motor_v > 0.0
            } else {
                push_n_s != 0.0
            };
            if back_driven {
                modes.worm = Worm::Locked {
                    motor_share: if moving { efficiency } else { 0.0 },
                    direction: if moving { motor_v.signum() } else { 0.0 },
                };
                (impulses, du) = solve(&modes)?;
                if (motor_v + du[MOTOR]) * motor_v < 0.0 {
                    modes.worm = Worm::Locked {
                        motor_share: 0.0,
                        direction: 0.0,
                    };
                    (impulses, du) = solve(&modes)?;
                }
            }
        }
        state.cart_velocity_m_per_s += du[CART];
        state.angular_velocity_rad_per_s += du[STICK];
        state.motor_velocity_m_per_s += du[MOTOR];
        state.wheel_velocity_m_per_s += du[WHEEL];
        Ok(self.mesh_force_on_wheel_n(&state.modes, impulses))
    }
}

/// Solves the n x n system (n <= 4) by Gaussian elimination with partial pivoting, in place.
/// Hand-written rather than nalgebra's `LU`: this runs several times per integration step, and
/// on the compacted fixed-size arrays it took a third of the time nalgebra's generic LU did
/// (callgrind, 2026-12-14). `None` when the system is singular.
fn solve_small(matrix: &mut [[f64; 4]; 4], rhs: &mut [f64; 4], n: usize) -> Option<[f64; 4]> {
    let usable = |x: f64| x.is_finite() && x.abs() >= 1e-300;
    match n {
        0 => return Some([0.0; 4]),
        1 => {
            let a = matrix[0][0];
            return usable(a).then(|| [rhs[0] / a, 0.0, 0.0, 0.0]);
        }
        2 => {
            // Cramer's rule; fine for the well-scaled 2 x 2 contact systems.
            let det = matrix[0][0] * matrix[1][1] - matrix[0][1] * matrix[1][0];
            if !usable(det) {
                return None;
            }
            let inverse_det = 1.0 / det;
            return Some([
                (rhs[0] * matrix[1][1] - matrix[0][1] * rhs[1]) * inverse_det,
                (matrix[0][0] * rhs[1] - matrix[1][0] * rhs[0]) * inverse_det,
                0.0,
                0.0,
            ]);
        }
        3 => {
            // Cramer's rule again: the mesh, tire and one friction contact holding.
            let m = &*matrix;
            let det3 = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
                a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0])
            };
            let row = |r: usize| [m[r][0], m[r][1], m[r][2]];
            let det = det3(row(0), row(1), row(2));
            if !usable(det) {
                return None;
            }
            let with_rhs = |col: usize| {
                let mut rows = [row(0), row(1), row(2)];
                for (r, values) in rows.iter_mut().enumerate() {
                    values[col] = rhs[r];
                }
                det3(rows[0], rows[1], rows[2]) / det
            };
            return Some([with_rhs(0), with_rhs(1), with_rhs(2), 0.0]);
        }
        _ => {}
    }
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&a, &b| matrix[a][col].abs().total_cmp(&matrix[b][col].abs()))?;
        if matrix[pivot][col].abs() < 1e-300 || !matrix[pivot][col].is_finite() {
            return None;
        }
        matrix.swap(col, pivot);
        rhs.swap(col, pivot);
        let pivot_row = matrix[col];
        let pivot_rhs = rhs[col];
        for row in col + 1..n {
            let factor = matrix[row][col] / pivot_row[col];
            for (entry, pivot_entry) in matrix[row][col..n].iter_mut().zip(&pivot_row[col..n]) {
                *entry -= factor * pivot_entry;
            }
            rhs[row] -= factor * pivot_rhs;
        }
    }
    let mut x = [0.0; 4];
    for row in (0..n).rev() {
        let mut sum = rhs[row];
        for k in row + 1..n {
            sum -= matrix[row][k] * x[k];
        }
        x[row] = sum / matrix[row][row];
    }
    Some(x)
}

fn dot(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}
