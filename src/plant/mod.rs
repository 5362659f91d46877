//! The nonlinear plant: cart, stick, motor, worm-wheel transmission and tires, as a hybrid
//! system whose contacts switch between sticking and sliding by events.
//!
//! Four bodies carry velocities, all translational ones at the wheel surface:
//! `u = (ẋ, φ̇, v_m, v_w)`: the cart, the stick, the motor shaft (ω_m G r_w) and the driven
//! wheels (ω_w r_w). Their inertias are the cart-stick mass matrix of eq. 4.1 and 4.2
//! ([`cart_stick`]), the rotor J/(G r_w)² and the wheels I_w/r_w².
//!
//! Four contacts couple them. Each is either *holding*, a velocity constraint `g·u = 0` whose
//! force λ is solved for, or *sliding*, a known force:
//!
//! | contact | holds | slides | effect |
//! |---|---|---|---|
//! | worm mesh | v_m = v_w | free in the play gap | `backlash`, `worm_self_locking` |
//! | tire | v_w = ẋ, \|F\| ≤ μ_p F_z | F = μ_s F_z (eq. 3.3, 3.4) | `tire_slip` |
//! | drive friction | v_m = 0, \|F\| ≤ F_s | F = F_c | `coulomb_friction` |
//! | pivot | φ̇ = 0, \|τ\| ≤ τ_s | Stribeck τ (Figure 3.6) | `pivot_friction` |
//!
//! A contact whose effect is off always holds (mesh, tire) or is absent (frictions): with all
//! effects off the plant is the rigid model of chapter 4 with the motor of section 4.2 and its
//! inertia J and friction f (eq. 4.18) added.
//!
//! Integration is RK4 with the modes frozen over a step. After each step the event functions
//! (a sliding velocity changing sign, the play gap closing) are checked; the earliest event is
//! located by the secant, the step is redone up to it, the mode switched, and the rest of the
//! step integrated. Entering a holding mode applies the inelastic impulse that makes the
//! constraint hold (the worm striking the gear after the play, Figure 3.5). Holding contacts
//! are released only when their force exceeds the limit, so stick-slip does not chatter.
//! Impulses are inelastic and sliding forces oppose sliding, so the plant never gains energy.

pub mod cart_stick;
pub mod motor;

use serde::{Deserialize, Serialize};

use crate::params::{Params, GRAVITY_M_PER_S2};
use cart_stick::CartStickMass;
use motor::Driver;

/// Indices into the velocity vector u.
const CART: usize = 0;
const STICK: usize = 1;
const MOTOR: usize = 2;
const WHEEL: usize = 3;

/// Velocities at or below this are "at rest" for the self-locking decision, m/s.
const REST_VELOCITY_M_PER_S: f64 = 1e-9;

/// How far (N, N m or m/s) a mode must be violated before [`Plant::update_modes`] switches it
/// outside an event: it keeps a switch located at an event from flipping straight back.
const SWITCH_TOLERANCE: f64 = 1e-9;

/// The event functions of [`Plant::margins`].
const EVENT_TIRE_GRIPS: usize = 0;
const EVENT_DRIVE_STICKS: usize = 1;
const EVENT_PIVOT_STICKS: usize = 2;
const EVENT_GAP_CLOSES_FORWARD: usize = 3;
const EVENT_GAP_CLOSES_BACKWARD: usize = 4;
const EVENT_TIRE_SLIPS: usize = 5;
const EVENT_DRIVE_BREAKS: usize = 6;
const EVENT_PIVOT_BREAKS: usize = 7;
const EVENT_MESH_SEPARATES: usize = 8;
const EVENT_WORM_FLIPS: usize = 9;
const EVENT_LOCKED_WORM_STOPS: usize = 10;
const EVENT_MOTOR_REVERSES: usize = 11;
const EVENTS: usize = 12;
/// The events that end a holding mode because its force is out of bounds.
const RELEASES: [usize; 5] = [
    EVENT_TIRE_SLIPS,
    EVENT_DRIVE_BREAKS,
    EVENT_PIVOT_BREAKS,
    EVENT_MESH_SEPARATES,
    EVENT_WORM_FLIPS,
];

/// A contact that either holds or slides in a direction (+1 or -1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Contact {
    Holding,
    Sliding { direction: f64 },
}

impl Contact {
    pub fn is_holding(self) -> bool {
        matches!(self, Contact::Holding)
    }
}

/// The worm mesh: engaged against one flank of the play (`side` +1: the motor pushes the wheel
/// towards +x; 0 without backlash, where the mesh is bilateral), or free inside the gap.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Mesh {
    Engaged { side: i8 },
    Free,
}

/// The worm's direction of power flow, decided before each step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Worm {
    /// The motor drives the load, or the worm can be back-driven.
    Reversible,
    /// Self-locked against back-driving: of the load's push, the share `motor_share` (<= 0,
    /// mesh friction braking the worm moving in `direction`; both 0 at rest, where the mesh
    /// simply holds) reaches the worm.
    Locked { motor_share: f64, direction: f64 },
}

impl Worm {
    pub fn is_locked(self) -> bool {
        matches!(self, Worm::Locked { .. })
    }
}

/// The direction a worm is driven in, and whether it comes from its motion (else from the
/// motor's force at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
struct WormReference {
    direction: f64,
    from_motion: bool,
}

/// The discrete part of the hybrid state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Modes {
    pub mesh: Mesh,
    /// Whether the self-locking worm is locked against back-driving in this step.
    pub worm: Worm,
    pub tire: Contact,
    pub drive: Contact,
    pub pivot: Contact,
}

/// The plant's state: continuous (SI) and discrete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantState {
    /// Cart position x, m.
    pub cart_position_m: f64,
    /// Cart velocity ẋ, m/s.
    pub cart_velocity_m_per_s: f64,
    /// Stick angle φ, rad, positive leaning towards +x.
    pub angle_rad: f64,
    /// Stick angular velocity φ̇, rad/s.
    pub angular_velocity_rad_per_s: f64,
    /// Travel of the driven wheels' surface, m: what the wheel encoder counts.
    pub wheel_travel_m: f64,
    /// Wheel surface velocity, m/s.
    pub wheel_velocity_m_per_s: f64,
    /// Motor shaft velocity at the wheel surface, ω_m G r_w, m/s.
    pub motor_velocity_m_per_s: f64,
    /// Position of the motor side within the play, m, in ±play/2.
    pub mesh_gap_m: f64,
    /// Armature current I_m, A (a state only with inductance).
    pub motor_current_a: f64,
    pub modes: Modes,
    /// The control voltage the modes were last decided for, V (a new voltage re-decides them).
    pub modes_control_v: f64,
}

/// What one step of the plant reports besides its new state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Largest mesh force on the wheel during the step, N, impulses counted as impulse/step.
    pub peak_mesh_force_n: f64,
    /// Mesh force on the wheel at the end of the step, N.
    pub mesh_force_n: f64,
    /// Tire traction on the cart at the end of the step, N.
    pub traction_force_n: f64,
    /// Motor current at the end of the step, A.
    pub motor_current_a: f64,
    /// Events handled in the step.
    pub events: u32,
}

/// Why the plant could not be stepped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error(
        "the state became non-finite (the integration step may be too long for these \
         parameters: raise integration.steps_per_sample)"
    )]
    NonFinite,
    #[error(
        "the contact equations are singular (parameters too extreme for the integration step: \
         raise integration.steps_per_sample)"
    )]
    Singular,
}

/// The constants of the plant, precomputed from [`Params`].
#[derive(Clone, Debug)]
pub struct Plant {
    cart_mass_kg: f64,
    stick_mass_kg: f64,
    half_length_m: f64,
    gravity_m_per_s2: f64,
    motor_mass_kg: f64,
    /// 1 / motor_mass_kg: `inverse_mass` runs in every evaluation, and a multiply is much
    /// cheaper than a divide.
    inverse_motor_mass_per_kg: f64,
    motor_damping_n_s_per_m: f64,
    wheel_mass_kg: f64,
    inverse_wheel_mass_per_kg: f64,
    driver: Driver,
    tire_normal_force_n: f64,
    slip: Option<crate::effects::TireSlip>,
    play_m: Option<f64>,
    back_drive_efficiency: Option<f64>,
    drive_friction: Option<crate::effects::CoulombFriction>,
    pivot_friction: Option<crate::effects::PivotFriction>,
}

/// Continuous state as a flat vector for RK4:
/// (x, ẋ, φ, φ̇, wheel travel, v_w, v_m, gap, I_m).
type Y = [f64; 9];

/// The event functions of a state, see [`Plant::margins`].
type Margins = [f64; EVENTS];

/// A state's derivative, contact forces and event functions in given modes.
type Evaluation = (Y, Lambdas, Margins);

/// The holding contacts of a mode: for each, its index (`MESH`, `TIRE`, ...), its constraint
/// row g (g·u = 0) and the column w along which its force λ acts.
#[derive(Clone, Copy, Debug, Default)]
struct Rows {
    count: usize,
    contact: [usize; 4],
    g: [[f64; 4]; 4],
    w: [[f64; 4]; 4],
}

impl Rows {
    fn push(&mut self, contact: usize, g: [f64; 4], w: [f64; 4]) {
        self.contact[self.count] = contact;
        self.g[self.count] = g;
        self.w[self.count] = w;
        self.count += 1;
    }
}

/// Contact forces of one evaluation: mesh (on the motor, reversible sign), tire, drive, pivot.
#[derive(Clone, Copy, Debug, Default)]
struct Lambdas([f64; 4]);

const MESH: usize = 0;
const TIRE: usize = 1;
const DRIVE: usize = 2;
const PIVOT: usize = 3;

impl Plant {
    /// Builds the plant from validated parameters.
    pub fn new(params: &Params) -> Self {
        let motor = &params.motor;
        let travel_m = motor.travel_per_motor_rad_m();
        let effects = &params.effects;
        Self {
            cart_mass_kg: params.cart.mass_kg,
            stick_mass_kg: params.stick.mass_kg,
            half_length_m: params.stick.half_length_m(),
            gravity_m_per_s2: GRAVITY_M_PER_S2,
            motor_mass_kg: motor.rotor_inertia_kg_m2 / (travel_m * travel_m),
            inverse_motor_mass_per_kg: (travel_m * travel_m) / motor.rotor_inertia_kg_m2,
            motor_damping_n_s_per_m: motor.viscous_friction_nm_s_per_rad / (travel_m * travel_m),
            wheel_mass_kg: motor.wheel_inertia_kg_m2 / motor.wheel_radius_m.powi(2),
            inverse_wheel_mass_per_kg: motor.wheel_radius_m.powi(2) / motor.wheel_inertia_kg_m2,
            driver: Driver::new(motor, effects),
            tire_normal_force_n: params.cart.driven_axle_load_fraction
                * (params.cart.mass_kg + params.stick.mass_kg)
                * GRAVITY_M_PER_S2,
            slip: effects.tire_slip.enabled.then(|| effects.tire_slip.clone()),
            play_m: (effects.backlash.enabled && effects.backlash.play_m > 0.0)
                .then_some(effects.backlash.play_m),
            back_drive_efficiency: effects
                .worm_self_locking
                .enabled
                .then_some(effects.worm_self_locking.back_drive_efficiency),
            drive_friction: effects
                .coulomb_friction
                .enabled
                .then(|| effects.coulomb_friction.clone()),
            pivot_friction: effects
                .pivot_friction
                .enabled
                .then(|| effects.pivot_friction.clone()),
        }
    }

    /// The driver, for the motor current and voltage of a state.
    pub fn driver(&self) -> &Driver {
        &self.driver
    }

    /// The state at rest at `position_m` with the stick at `angle_rad`, all contacts holding.
    pub fn initial_state(&self, position_m: f64, angle_rad: f64) -> PlantState {
        let mut state = PlantState {
            cart_position_m: position_m,
            cart_velocity_m_per_s: 0.0,
            angle_rad,
            angular_velocity_rad_per_s: 0.0,
            wheel_travel_m: position_m,
            wheel_velocity_m_per_s: 0.0,
            motor_velocity_m_per_s: 0.0,
            mesh_gap_m: self.play_m.map_or(0.0, |play| 0.5 * play),
            motor_current_a: 0.0,
            modes_control_v: 0.0,
            modes: Modes {
                mesh: Mesh::Engaged {
                    side: if self.play_m.is_some() { 1 } else { 0 },
                },
                worm: Worm::Reversible,
                tire: Contact::Holding,
                drive: Contact::Holding,
                pivot: Contact::Holding,
            },
        };
        self.update_modes(&mut state, 0.0, None);
        state
    }

    /// Makes a state from another configuration consistent with this plant (effects switched
    /// live): the mesh gap within this play, holding contacts satisfied, modes decided.
    pub fn reconcile(&self, state: &mut PlantState) {
        match self.play_m {
            None => {
                state.mesh_gap_m = 0.0;
                state.modes.mesh = Mesh::Engaged { side: 0 };
            }
            Some(play) => {
                let half = 0.5 * play;
                if let Mesh::Engaged { side: 0 } = state.modes.mesh {
                    state.modes.mesh = Mesh::Engaged { side: 1 };
                }
                state.mesh_gap_m = match state.modes.mesh {
                    Mesh::Engaged { side } => half * f64::from(side),
                    Mesh::Free => state.mesh_gap_m.clamp(-half, half),
                };
            }
        }
        if self.slip.is_none() {
            state.modes.tire = Contact::Holding;
        }
        if !self.driver.has_inductance() {
            state.motor_current_a = 0.0;
        }
        // A singular projection leaves the velocities; the contacts then resolve over a step.
        let _ = self.project_velocities(state);
        self.update_modes(state, 0.0, None);
    }

    /// Total mechanical energy, J: kinetic energy of all four bodies plus the stick's potential
    /// energy. Conserved with the motor disconnected and every friction off.
    pub fn energy_j(&self, state: &PlantState) -> f64 {
        let mass = self.cart_stick_mass(state.angle_rad);
        mass.kinetic_energy_j([
            state.cart_velocity_m_per_s,
            state.angular_velocity_rad_per_s,
        ]) + 0.5 * self.motor_mass_kg * state.motor_velocity_m_per_s.powi(2)
            + 0.5 * self.wheel_mass_kg * state.wheel_velocity_m_per_s.powi(2)
            + cart_stick::potential_energy_j(
                self.stick_mass_kg,
                self.half_length_m,
                self.gravity_m_per_s2,
                state.angle_rad,
            )
    }

    /// Advances the plant by `duration_secs` in `steps` RK4 steps with the control voltage held
    /// (zero-order hold), handling contact events inside each step.
    pub fn advance(
        &self,
        state: &mut PlantState,
        control_v: f64,
        duration_secs: f64,
        steps: u32,
    ) -> Result<StepReport, PlantError> {
        let steps = steps.max(1);
        let step_secs = duration_secs / f64::from(steps);
        let mut report = StepReport::default();
        // The modes were decided for the previous control voltage: a new one can at once ask
        // more of a holding contact than it can give (the tire slipping as the voltage jumps).
        let mut cache = None;
        if state.modes_control_v != control_v {
            cache = self.update_modes(state, control_v, None);
        }
        for _ in 0..steps {
            self.step_with_events(state, control_v, step_secs, &mut report, &mut cache)?;
        }
        let lambdas = match cache {
            Some((_, lambdas, _)) => lambdas,
            None => self.evaluate(&to_y(state), &state.modes, control_v)?.1,
        };
        report.mesh_force_n = self.mesh_force_on_wheel_n(&state.modes, lambdas);
        report.traction_force_n = self.traction_on_cart_n(&state.modes, lambdas, state);
        report.motor_current_a = self.current_a(state, control_v);
        Ok(report)
    }

    /// Applies an angular-velocity impulse to the stick (a nudge), rad/s, keeping the holding
    /// contacts satisfied by the impulse they transmit.
    pub fn nudge(&self, state: &mut PlantState, delta_angular_velocity_rad_per_s: f64) {
        state.angular_velocity_rad_per_s += delta_angular_velocity_rad_per_s;
        if self.pivot_friction.is_some()
            && state.modes.pivot.is_holding()
            && delta_angular_velocity_rad_per_s != 0.0
        {
            state.modes.pivot = Contact::Sliding {
                direction: delta_angular_velocity_rad_per_s.signum(),
            };
        }
        // The holding contacts pass the impulse on to the cart. A singular projection leaves
        // the velocities as they are; the next mode update resolves the contacts.
        let _ = self.project_velocities(state);
        self.update_modes(state, 0.0, None);
    }

    /// The derivative of the reduced state (x, ẋ, φ, φ̇) with every contact holding and the
    /// drive moving with the cart, and the current algebraic: the smooth plant of chapter 4
    /// with the motor of section 4.2, from the same equations the simulation integrates.
    /// Meaningful for a plant built without effects (see [`crate::linear`]).
    pub fn rigid_derivative(
        &self,
        reduced: [f64; 4],
        control_v: f64,
    ) -> Result<[f64; 4], PlantError> {
        let [x, v, phi, omega] = reduced;
        let y = [x, v, phi, omega, x, v, v, 0.0, 0.0];
        let modes = Modes {
            mesh: Mesh::Engaged { side: 0 },
            worm: Worm::Reversible,
            tire: Contact::Holding,
            drive: Contact::Holding,
            pivot: Contact::Holding,
        };
        let (dy, _) = self.evaluate(&y, &modes, control_v)?;
        Ok([dy[0], dy[1], dy[2], dy[3]])
    }

    fn cart_stick_mass(&self, angle_rad: f64) -> CartStickMass {
        CartStickMass::new(
            self.cart_mass_kg,
            self.stick_mass_kg,
            self.half_length_m,
            angle_rad,
        )
    }

    fn current_a(&self, state: &PlantState, control_v: f64) -> f64 {
        if self.driver.has_inductance() {
            state.motor_current_a
        } else {
            self.driver
                .quasi_static_current_a(control_v, state.motor_velocity_m_per_s)
        }
    }

    fn tire_coefficients(&self, cart_velocity_m_per_s: f64) -> (f64, f64) {
        match &self.slip {
            Some(slip) => {
                let fall = 1.0 / (1.0 + cart_velocity_m_per_s.abs() / slip.speed_scale_m_per_s);
                (
                    slip.static_friction_coefficient * fall,
                    slip.sliding_friction_coefficient * fall,
                )
            }
            None => (f64::INFINITY, f64::INFINITY),
        }
    }

    /// Stribeck torque magnitude at the pivot while sliding, N m (Figure 3.6).
    fn pivot_sliding_torque_nm(friction: &crate::effects::PivotFriction, omega: f64) -> f64 {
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
    fn constraints(&self, modes: &Modes) -> Rows {
        let mut rows = Rows::default();
        if let Mesh::Engaged { .. } = modes.mesh {
            let g = [0.0, 0.0, 1.0, -1.0];
            // Locked against back-driving: the load's push reaches the worm only as mesh
            // friction, a fraction `motor_share` (<= 0: braking) of it, and none at rest.
            let w = match modes.worm {
                Worm::Locked { motor_share, .. } => [0.0, 0.0, motor_share, -1.0],
                Worm::Reversible => g,
            };
            rows.push(MESH, g, w);
        }
        if modes.tire.is_holding() {
            let g = [-1.0, 0.0, 0.0, 1.0];
            rows.push(TIRE, g, g);
        }
        if self.drive_friction.is_some() && modes.drive.is_holding() {
            let g = [0.0, 0.0, 1.0, 0.0];
            rows.push(DRIVE, g, g);
        }
        if self.pivot_friction.is_some() && modes.pivot.is_holding() {
            let g = [0.0, 1.0, 0.0, 0.0];
            rows.push(PIVOT, g, g);
        }
        rows
    }

    /// Applies M⁻¹ to a generalized force, with the cart-stick block at the current angle.
    fn inverse_mass(&self, mass: &CartStickMass, force: [f64; 4]) -> [f64; 4] {
        let cart_stick = mass.solve([force[CART], force[STICK]]);
        [
            cart_stick[0],
            cart_stick[1],
            force[MOTOR] * self.inverse_motor_mass_per_kg,
            force[WHEEL] * self.inverse_wheel_mass_per_kg,
        ]
    }

    /// Solves for the contact forces λ that keep the holding contacts' `g·a = -rate`, given
    /// the free accelerations `free` = M⁻¹ f; returns them with the accelerations
    /// `free + Σ M⁻¹ w λ`. Contacts that do not hold get λ = 0.
    fn solve_contacts(
        &self,
        mass: &CartStickMass,
        rows: &Rows,
        free: [f64; 4],
        rate: [f64; 4],
    ) -> Result<(Lambdas, [f64; 4]), PlantError> {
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
        let mut lambdas = Lambdas::default();
        let mut accel = free;
        for k in 0..n {
            lambdas.0[rows.contact[k]] = solution[k];
            for (a, r) in accel.iter_mut().zip(&responses[k]) {
                *a += r * solution[k];
            }
        }
        Ok((lambdas, accel))
    }

    /// Generalized forces other than the contacts' holding forces.
    fn applied_forces(&self, y: &Y, sin: f64, modes: &Modes, control_v: f64) -> [f64; 4] {
        let bias = cart_stick::bias_forces(
            self.stick_mass_kg,
            self.half_length_m,
            self.gravity_m_per_s2,
            sin,
            y[3],
        );
        let current_a = if self.driver.has_inductance() {
            y[8]
        } else {
            self.driver.quasi_static_current_a(control_v, y[6])
        };
        let mut force = [
            bias[0],
            bias[1],
            self.driver.force_per_current_n_per_a() * current_a
                - self.motor_damping_n_s_per_m * y[6],
            0.0,
        ];
        if let Contact::Sliding { direction } = modes.tire {
            let (_, sliding) = self.tire_coefficients(y[1]);
            let traction_n = sliding * self.tire_normal_force_n * direction;
            force[CART] += traction_n;
            force[WHEEL] -= traction_n;
        }
        if let (Some(friction), Contact::Sliding { direction }) =
            (&self.drive_friction, modes.drive)
        {
            force[MOTOR] -= friction.sliding_force_n * direction;
        }
        if let Some(friction) = &self.pivot_friction {
            force[STICK] -= friction.viscous_nm_s_per_rad * y[3];
            if let Contact::Sliding { direction } = modes.pivot {
                force[STICK] -= Self::pivot_sliding_torque_nm(friction, y[3]) * direction;
            }
        }
        force
    }

    /// The derivative of the continuous state in the given modes, and the contact forces.
    fn evaluate(&self, y: &Y, modes: &Modes, control_v: f64) -> Result<(Y, Lambdas), PlantError> {
        self.evaluate_with(y, modes, &self.constraints(modes), control_v)
    }

    /// [`Self::evaluate`] with the modes' constraint rows already built.
    fn evaluate_with(
        &self,
        y: &Y,
        modes: &Modes,
        rows: &Rows,
        control_v: f64,
    ) -> Result<(Y, Lambdas), PlantError> {
        let (sin, cos) = y[2].sin_cos();
        let force = self.applied_forces(y, sin, modes, control_v);
        let mass = CartStickMass::with_cos(
            self.cart_mass_kg,
            self.stick_mass_kg,
            self.half_length_m,
            cos,
        );
        let free = self.inverse_mass(&mass, force);
        let (lambdas, accel) = self.solve_contacts(&mass, rows, free, [0.0; 4])?;
        let dy = [
            y[1],
            accel[CART],
            y[3],
            accel[STICK],
            y[5],
            accel[WHEEL],
            accel[MOTOR],
            y[6] - y[5],
            self.driver.current_rate_a_per_s(control_v, y[6], y[8]),
        ];
        Ok((dy, lambdas))
    }

    fn mesh_force_on_wheel_n(&self, modes: &Modes, lambdas: Lambdas) -> f64 {
        match modes.mesh {
            Mesh::Engaged { .. } => -lambdas.0[MESH],
            Mesh::Free => 0.0,
        }
    }

    fn traction_on_cart_n(&self, modes: &Modes, lambdas: Lambdas, state: &PlantState) -> f64 {
        match modes.tire {
            Contact::Holding => -lambdas.0[TIRE],
            Contact::Sliding { direction } => {
                let (_, sliding) = self.tire_coefficients(state.cart_velocity_m_per_s);
                sliding * self.tire_normal_force_n * direction
            }
        }
    }

    /// Makes the modes consistent at the current state: releases holding contacts whose force
    /// exceeds its limit (one at a time, the worst first), separates the mesh under tension, and
    /// flips the worm between reversible and locked, each only when violated by more than
    /// [`SWITCH_TOLERANCE`], so that a switch located by an event does not flip back.
    ///
    /// `known` is the evaluation (derivative, contact forces, margins) at this state in the
    /// current modes, when already computed. Returns the evaluation in the final modes, when
    /// one was made, for the next step to start from.
    fn update_modes(
        &self,
        state: &mut PlantState,
        control_v: f64,
        known: Option<Evaluation>,
    ) -> Option<Evaluation> {
        state.modes_control_v = control_v;
        if !self.has_switching_contacts() {
            return known;
        }
        let mut known = known;
        for _ in 0..8 {
            let y = to_y(state);
            let evaluation = match known.take() {
                Some(evaluation) => evaluation,
                None => {
                    let (dy, lambdas) = self.evaluate(&y, &state.modes, control_v).ok()?;
                    let reference = self.worm_reference(&y, control_v);
                    (
                        dy,
                        lambdas,
                        self.margins(&y, &state.modes, lambdas, reference),
                    )
                }
            };
            let (_, lambdas, margins) = evaluation;
            let mut worst: Option<(f64, usize)> = None;
            for k in RELEASES {
                if margins[k] < -SWITCH_TOLERANCE && worst.is_none_or(|(m, _)| margins[k] < m) {
                    worst = Some((margins[k], k));
                }
            }
            if let Some((_, which)) = worst {
                self.switch(state, which, lambdas);
                continue;
            }
            // A locked worm that has started moving by its own force brakes from now on.
            if let Worm::Locked { direction: 0.0, .. } = state.modes.worm {
                if state.motor_velocity_m_per_s.abs() > REST_VELOCITY_M_PER_S {
                    state.modes.worm = self.locked_worm(state.motor_velocity_m_per_s);
                    continue;
                }
            }
            return Some(evaluation);
        }
        None
    }

    /// Whether any contact can change mode (otherwise every contact always holds).
    fn has_switching_contacts(&self) -> bool {
        self.slip.is_some()
            || self.play_m.is_some()
            || self.back_drive_efficiency.is_some()
            || self.drive_friction.is_some()
            || self.pivot_friction.is_some()
    }

    /// The locked worm for a motor velocity: braking in the direction of motion, or holding at
    /// rest.
    fn locked_worm(&self, motor_velocity_m_per_s: f64) -> Worm {
        let efficiency = self.back_drive_efficiency.unwrap_or(0.0);
        if motor_velocity_m_per_s.abs() > REST_VELOCITY_M_PER_S {
            Worm::Locked {
                motor_share: efficiency,
                direction: motor_velocity_m_per_s.signum(),
            }
        } else {
            Worm::Locked {
                motor_share: 0.0,
                direction: 0.0,
            }
        }
    }

    /// The direction the worm is being driven in: its motion, or at rest its motor's own force
    /// (0 when there is neither).
    fn worm_reference(&self, y: &Y, control_v: f64) -> WormReference {
        if self.back_drive_efficiency.is_none() {
            return WormReference {
                direction: 0.0,
                from_motion: false,
            };
        }
        if y[6].abs() > REST_VELOCITY_M_PER_S {
            return WormReference {
                direction: y[6].signum(),
                from_motion: true,
            };
        }
        let current_a = if self.driver.has_inductance() {
            y[8]
        } else {
            self.driver.quasi_static_current_a(control_v, y[6])
        };
        let own_force_n = self.driver.force_per_current_n_per_a() * current_a;
        WormReference {
            direction: if own_force_n == 0.0 {
                0.0
            } else {
                own_force_n.signum()
            },
            from_motion: false,
        }
    }

    /// Event functions of the state in the given modes, with the contact forces there:
    /// positive while the mode is valid, crossing zero at the event, infinite when the event
    /// cannot happen. Indexed by the `EVENT_*` constants.
    ///
    /// `reference` is the worm's driven direction at the start of the step
    /// ([`Self::worm_reference`]), held over the step: the worm's mode is decided relative to
    /// it, and its motion reversing is an event of its own.
    fn margins(
        &self,
        y: &Y,
        modes: &Modes,
        lambdas: Lambdas,
        reference: WormReference,
    ) -> [f64; EVENTS] {
        let mut m = [f64::INFINITY; EVENTS];
        let l = lambdas.0;
        match modes.tire {
            Contact::Sliding { direction } => m[EVENT_TIRE_GRIPS] = (y[5] - y[1]) * direction,
            Contact::Holding => {
                if self.slip.is_some() {
                    let (static_mu, _) = self.tire_coefficients(y[1]);
                    m[EVENT_TIRE_SLIPS] = static_mu * self.tire_normal_force_n - l[TIRE].abs();
                }
            }
        }
        if let Some(friction) = &self.drive_friction {
            match modes.drive {
                Contact::Sliding { direction } => m[EVENT_DRIVE_STICKS] = y[6] * direction,
                Contact::Holding => {
                    m[EVENT_DRIVE_BREAKS] = friction.static_force_n - l[DRIVE].abs()
                }
            }
        }
        if let Some(friction) = &self.pivot_friction {
            match modes.pivot {
                Contact::Sliding { direction } => m[EVENT_PIVOT_STICKS] = y[3] * direction,
                Contact::Holding => {
                    m[EVENT_PIVOT_BREAKS] = friction.static_torque_nm - l[PIVOT].abs()
                }
            }
        }
        match (modes.mesh, self.play_m) {
            (Mesh::Free, Some(play)) => {
                m[EVENT_GAP_CLOSES_FORWARD] = 0.5 * play - y[7];
                m[EVENT_GAP_CLOSES_BACKWARD] = y[7] + 0.5 * play;
            }
            (Mesh::Engaged { side }, _) => {
                let on_wheel_n = -l[MESH];
                if side != 0 {
                    // Compressive while the mesh pushes the wheel towards the flank's side.
                    m[EVENT_MESH_SEPARATES] = on_wheel_n * f64::from(side);
                }
                if self.back_drive_efficiency.is_some() {
                    if reference.from_motion {
                        m[EVENT_MOTOR_REVERSES] = y[6] * reference.direction;
                    }
                    let reference = reference.direction;
                    m[EVENT_WORM_FLIPS] = match modes.worm {
                        // Valid while the mesh does not push the worm along: not back-driven.
                        Worm::Reversible if reference == 0.0 => -l[MESH].abs(),
                        Worm::Reversible => -l[MESH] * reference,
                        // Valid while the mesh brakes the wheel (or simply holds at rest).
                        Worm::Locked { .. } if reference == 0.0 => f64::INFINITY,
                        Worm::Locked { .. } => -on_wheel_n * reference,
                    };
                    if let Worm::Locked { direction, .. } = modes.worm {
                        if direction != 0.0 {
                            m[EVENT_LOCKED_WORM_STOPS] = y[6] * direction;
                        }
                    }
                }
            }
            (Mesh::Free, None) => {}
        }
        m
    }

    /// Applies the mode switch of one event at the current state.
    fn switch(&self, state: &mut PlantState, event: usize, lambdas: Lambdas) {
        let l = lambdas.0;
        let direction_of = |force: f64| if force < 0.0 { -1.0 } else { 1.0 };
        match event {
            EVENT_TIRE_GRIPS => state.modes.tire = Contact::Holding,
            EVENT_DRIVE_STICKS => state.modes.drive = Contact::Holding,
            EVENT_PIVOT_STICKS => state.modes.pivot = Contact::Holding,
            EVENT_GAP_CLOSES_FORWARD | EVENT_GAP_CLOSES_BACKWARD => {
                let play = self.play_m.unwrap_or(0.0);
                let side: i8 = if event == EVENT_GAP_CLOSES_FORWARD {
                    1
                } else {
                    -1
                };
                state.mesh_gap_m = 0.5 * play * f64::from(side);
                state.modes.mesh = Mesh::Engaged { side };
            }
            // The wheel slips the way the tire was pushing the cart (traction -λ).
            EVENT_TIRE_SLIPS => {
                state.modes.tire = Contact::Sliding {
                    direction: direction_of(-l[TIRE]),
                }
            }
            // The drive or stick moves against the holding force that could not hold it.
            EVENT_DRIVE_BREAKS => {
                state.modes.drive = Contact::Sliding {
                    direction: -direction_of(l[DRIVE]),
                }
            }
            EVENT_PIVOT_BREAKS => {
                state.modes.pivot = Contact::Sliding {
                    direction: -direction_of(l[PIVOT]),
                }
            }
            EVENT_MESH_SEPARATES => {
                state.modes.mesh = Mesh::Free;
                state.modes.worm = Worm::Reversible;
            }
            EVENT_WORM_FLIPS => {
                state.modes.worm = match state.modes.worm {
                    Worm::Reversible => self.locked_worm(state.motor_velocity_m_per_s),
                    Worm::Locked { .. } => Worm::Reversible,
                };
            }
            EVENT_LOCKED_WORM_STOPS => {
                state.modes.worm = Worm::Locked {
                    motor_share: 0.0,
                    direction: 0.0,
                };
            }
            _ => {}
        }
    }

    /// Applies the inelastic impulse that makes every holding contact's velocity constraint
    /// hold exactly. Returns the mesh impulse on the wheel, N s.
    fn project_velocities(&self, state: &mut PlantState) -> Result<f64, PlantError> {
        let u = [
            state.cart_velocity_m_per_s,
            state.angular_velocity_rad_per_s,
            state.motor_velocity_m_per_s,
            state.wheel_velocity_m_per_s,
        ];
        // Impacts use the reversible mesh: the strike passes both ways.
        let mut modes = state.modes;
        modes.worm = Worm::Reversible;
        let rows = self.constraints(&modes);
        let mut violation = [0.0; 4];
        for k in 0..rows.count {
            violation[rows.contact[k]] = dot(&rows.g[k], &u);
        }
        let mass = self.cart_stick_mass(state.angle_rad);
        // The impulses Λ that zero g·(u + M⁻¹ w Λ): the same system with "accelerations" du.
        let (impulses, du) = self.solve_contacts(&mass, &rows, [0.0; 4], violation)?;
        state.cart_velocity_m_per_s += du[CART];
        state.angular_velocity_rad_per_s += du[STICK];
        state.motor_velocity_m_per_s += du[MOTOR];
        state.wheel_velocity_m_per_s += du[WHEEL];
        Ok(match state.modes.mesh {
            Mesh::Engaged { .. } => -impulses.0[MESH],
            Mesh::Free => 0.0,
        })
    }

    /// One RK4 step of `h` in frozen modes from `y` whose derivative `k1` is known.
    fn rk4(
        &self,
        y: &Y,
        k1: &Y,
        modes: &Modes,
        rows: &Rows,
        control_v: f64,
        h: f64,
    ) -> Result<Y, PlantError> {
        let (k2, _) = self.evaluate_with(&axpy(y, 0.5 * h, k1), modes, rows, control_v)?;
        let (k3, _) = self.evaluate_with(&axpy(y, 0.5 * h, &k2), modes, rows, control_v)?;
        let (k4, _) = self.evaluate_with(&axpy(y, h, &k3), modes, rows, control_v)?;
        let mut out = *y;
        for i in 0..9 {
            out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(out)
    }

    /// One integration step with its events. `cache` carries the derivative and contact forces
    /// at the current state between steps while the modes do not change.
    fn step_with_events(
        &self,
        state: &mut PlantState,
        control_v: f64,
        step_secs: f64,
        report: &mut StepReport,
        cache: &mut Option<Evaluation>,
    ) -> Result<(), PlantError> {
        const MAX_EVENTS_PER_STEP: u32 = 8;
        let mut remaining_secs = step_secs;
        let mut events = 0;
        while remaining_secs > 0.0 {
            let y0 = to_y(state);
            let modes = state.modes;
            let rows = self.constraints(&modes);
            let reference = self.worm_reference(&y0, control_v);
            let (k0, l0, g0) = match cache.take() {
                Some(known) => known,
                None => {
                    let (k0, l0) = self.evaluate_with(&y0, &modes, &rows, control_v)?;
                    (k0, l0, self.margins(&y0, &modes, l0, reference))
                }
            };
            report.peak_mesh_force_n = report
                .peak_mesh_force_n
                .max(self.mesh_force_on_wheel_n(&modes, l0).abs());
            let y1 = self.rk4(&y0, &k0, &modes, &rows, control_v, remaining_secs)?;
            let (k1, l1) = self.evaluate_with(&y1, &modes, &rows, control_v)?;
            let g1 = self.margins(&y1, &modes, l1, reference);
            // The earliest crossing from valid (> 0) to invalid (<= 0), or a mode that starts on
            // its boundary and leaves the valid side (entered with the wrong sign): at once.
            let mut earliest: Option<(f64, usize)> = None;
            for k in 0..EVENTS {
                if !g0[k].is_finite() || !g1[k].is_finite() || g1[k] > 0.0 {
                    continue;
                }
                let fraction = if g0[k] > 0.0 {
                    (g0[k] / (g0[k] - g1[k])).clamp(0.0, 1.0)
                } else if g1[k] < g0[k] && g1[k] < -SWITCH_TOLERANCE {
                    0.0
                } else {
                    continue;
                };
                if earliest.is_none_or(|(f, _)| fraction < f) {
                    earliest = Some((fraction, k));
                }
            }
            let Some((fraction, which)) = earliest.filter(|_| events < MAX_EVENTS_PER_STEP) else {
                from_y(state, &y1);
                check_finite(state)?;
                // The margins at y1 hold for the next step if the worm's reference is the same.
                let next_reference = self.worm_reference(&y1, control_v);
                let g1 = if next_reference == reference {
                    g1
                } else {
                    self.margins(&y1, &modes, l1, next_reference)
                };
                *cache = self.update_modes(state, control_v, Some((k1, l1, g1)));
                return Ok(());
            };
            events += 1;
            report.events += 1;
            // One regula-falsi refinement of the secant's event time: integrate to it, look at
            // the event function there, and interpolate again within the bracket that holds
            // the crossing.
            let mut fraction = fraction;
            if fraction > 0.0 && fraction < 1.0 {
                let y_guess = self.rk4(
                    &y0,
                    &k0,
                    &modes,
                    &rows,
                    control_v,
                    fraction * remaining_secs,
                )?;
                let (_, l_guess) = self.evaluate_with(&y_guess, &modes, &rows, control_v)?;
                let g_guess = self.margins(&y_guess, &modes, l_guess, reference)[which];
                if g_guess.is_finite() {
                    fraction = if g_guess > 0.0 {
                        fraction + (1.0 - fraction) * g_guess / (g_guess - g1[which])
                    } else {
                        fraction * g0[which] / (g0[which] - g_guess)
                    }
                    .clamp(0.0, 1.0);
                }
            }
            let event_secs = fraction * remaining_secs;
            if event_secs > 0.0 {
                let y_event = self.rk4(&y0, &k0, &modes, &rows, control_v, event_secs)?;
                from_y(state, &y_event);
                check_finite(state)?;
            }
            let (_, at_event) = self.evaluate_with(&to_y(state), &modes, &rows, control_v)?;
            self.switch(state, which, at_event);
            if which <= EVENT_GAP_CLOSES_BACKWARD {
                let impulse_n_s = self.project_velocities(state)?;
                report.peak_mesh_force_n =
                    report.peak_mesh_force_n.max(impulse_n_s.abs() / step_secs);
            }
            *cache = self.update_modes(state, control_v, None);
            remaining_secs -= event_secs;
        }
        Ok(())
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

fn axpy(y: &Y, h: f64, k: &Y) -> Y {
    let mut out = *y;
    for i in 0..9 {
        out[i] += h * k[i];
    }
    out
}

fn to_y(state: &PlantState) -> Y {
    [
        state.cart_position_m,
        state.cart_velocity_m_per_s,
        state.angle_rad,
        state.angular_velocity_rad_per_s,
        state.wheel_travel_m,
        state.wheel_velocity_m_per_s,
        state.motor_velocity_m_per_s,
        state.mesh_gap_m,
        state.motor_current_a,
    ]
}

fn from_y(state: &mut PlantState, y: &Y) {
    state.cart_position_m = y[0];
    state.cart_velocity_m_per_s = y[1];
    state.angle_rad = y[2];
    state.angular_velocity_rad_per_s = y[3];
    state.wheel_travel_m = y[4];
    state.wheel_velocity_m_per_s = y[5];
    state.motor_velocity_m_per_s = y[6];
    state.mesh_gap_m = y[7];
    state.motor_current_a = y[8];
}

fn check_finite(state: &PlantState) -> Result<(), PlantError> {
    if to_y(state).iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(PlantError::NonFinite)
    }
}
