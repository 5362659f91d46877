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
//! | worm mesh | v_m = v_w | free in the play gap; with the play before a self-locking worm, v_w = 0 (the worm holds the wheel) | `backlash`, `backlash_before_worm`, `worm_self_locking` |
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
//! constraint hold (the worm striking the gear after the play, Figure 3.5; before a
//! self-locking worm, also the mesh coming apart, where the worm stops the wheel). Holding contacts
//! are released only when their force exceeds the limit, so stick-slip does not chatter.
//! Impulses are inelastic and sliding forces oppose sliding, so the plant never gains energy
//! beyond the work of the motor and of the `constant_force` on the cart (a rail not level, a
//! cable's pull: a known force F on the cart's row of the equations, doing work F Δx).
//!
//! The parts, one file each: the state ([`state`]), the equations of motion in given modes
//! ([`equations`], with the cart and stick of eq. 4.1 and 4.2 in [`cart_stick`]), the drive
//! ([`drive`]: the interface a kind of drive implements; the thesis's worm and tyres in
//! [`worm_tyre`], its motor and driver in [`motor`]), the contacts' events and mode switches
//! ([`contacts`]), and the hybrid integrator ([`integrator`]), which knows nothing of carts.

pub mod cart_stick;
pub mod contacts;
pub mod drive;
pub mod equations;
pub mod gear;
pub mod integrator;
pub mod motor;
pub mod state;
pub mod worm_tyre;

use crate::params::{DriveKind, Params, GRAVITY_M_PER_S2};
use cart_stick::Pendulum;
use contacts::Evaluation;
use drive::Drive;
use equations::Equations;
use gear::GearAndRack;
use motor::Driver;
pub use state::{Contact, Continuous, Mesh, Modes, PlantError, PlantState, StepReport, Worm};
use worm_tyre::WormAndTyre;

/// The plant: its equations with the constants precomputed from [`Params`].
#[derive(Clone, Debug)]
pub struct Plant {
    equations: Equations,
}

impl Plant {
    /// Builds the plant with the drive the parameters name (`motor.drive`) from validated
    /// parameters.
    pub fn new(params: &Params) -> Self {
        match params.motor.drive {
            DriveKind::WormTyre => Self::with_drive(params, &WormAndTyre),
            DriveKind::Gear => Self::with_drive(params, &GearAndRack),
        }
    }

    /// Builds the plant with a given kind of drive from validated parameters.
    pub fn with_drive(params: &Params, drive: &dyn Drive) -> Self {
        let effects = &params.effects;
        let equations = Equations {
            cart_mass_kg: params.cart.mass_kg,
            pendulum: pendulum_of(&params.stick),
            gravity_m_per_s2: GRAVITY_M_PER_S2,
            drive: drive.model(params),
            pivot_friction: effects
                .pivot_friction
                .enabled
                .then(|| effects.pivot_friction.clone()),
            constant_force_n: if effects.constant_force.enabled {
                effects.constant_force.force_n
            } else {
                0.0
            },
        };
        Self { equations }
    }

    /// The driver, for the motor current and voltage of a state.
    pub fn driver(&self) -> &Driver {
        &self.equations.drive.driver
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
            mesh_gap_m: self
                .equations
                .drive
                .transmission
                .play_m
                .map_or(0.0, |play| 0.5 * play),
            motor_current_a: 0.0,
            modes_control_v: 0.0,
            modes: Modes {
                mesh: Mesh::Engaged {
                    side: if self.equations.drive.transmission.play_m.is_some() {
                        1
                    } else {
                        0
                    },
                },
                worm: Worm::Reversible,
                tire: Contact::Holding,
                drive: Contact::Holding,
                pivot: Contact::Holding,
            },
        };
        self.equations.update_modes(&mut state, 0.0, None);
        state
    }

    /// Makes a state from another configuration consistent with this plant (effects switched
    /// live): the mesh gap within this play, holding contacts satisfied, modes decided.
    pub fn reconcile(&self, state: &mut PlantState) {
        match self.equations.drive.transmission.play_m {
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
        if self.equations.drive.grip.is_none() {
            state.modes.tire = Contact::Holding;
        }
        if !self.equations.drive.driver.has_inductance() {
            state.motor_current_a = 0.0;
        }
        // A singular projection leaves the velocities; the contacts then resolve over a step.
        let _ = self.equations.project_velocities(state);
        self.equations.update_modes(state, 0.0, None);
    }

    /// Total mechanical energy, J: kinetic energy of all four bodies plus the stick's potential
    /// energy. Conserved with the motor disconnected and every friction off.
    pub fn energy_j(&self, state: &PlantState) -> f64 {
        let mass = self.equations.cart_stick_mass(state.angle_rad);
        mass.kinetic_energy_j([
            state.cart_velocity_m_per_s,
            state.angular_velocity_rad_per_s,
        ]) + 0.5 * self.equations.drive.motor_mass_kg * state.motor_velocity_m_per_s.powi(2)
            + 0.5 * self.equations.drive.wheel_mass_kg * state.wheel_velocity_m_per_s.powi(2)
            + cart_stick::potential_energy_j(
                &self.equations.pendulum,
                self.equations.gravity_m_per_s2,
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
        // RK4 resolves the armature current only with steps below its time constant L/R.
        let steps = steps
            .max(self.equations.drive.driver.steps_to_resolve(duration_secs))
            .max(1);
        let step_secs = duration_secs / f64::from(steps);
        let mut report = StepReport::default();
        // The modes were decided for the previous control voltage: a new one can at once ask
        // more of a holding contact than it can give (the tire slipping as the voltage jumps).
        let mut cache: Option<Evaluation> = None;
        if state.modes_control_v != control_v {
            cache = self.equations.update_modes(state, control_v, None);
        }
        for _ in 0..steps {
            self.equations.step_with_events(
                state,
                control_v,
                step_secs,
                &mut report,
                &mut cache,
            )?;
        }
        let forces = match cache {
            Some((_, forces, _)) => forces,
            None => {
                self.equations
                    .evaluate(&Continuous::of(state), &state.modes, control_v)?
                    .1
            }
        };
        report.mesh_force_n = self.equations.mesh_force_on_wheel_n(&state.modes, forces);
        report.traction_force_n = self
            .equations
            .traction_on_cart_n(&state.modes, forces, state);
        report.motor_current_a = self.equations.current_a(
            control_v,
            state.motor_velocity_m_per_s,
            state.motor_current_a,
        );
        Ok(report)
    }

    /// Applies an angular-velocity impulse to the stick (a nudge), rad/s, keeping the holding
    /// contacts satisfied by the impulse they transmit.
    pub fn nudge(&self, state: &mut PlantState, delta_angular_velocity_rad_per_s: f64) {
        state.angular_velocity_rad_per_s += delta_angular_velocity_rad_per_s;
        if self.equations.pivot_friction.is_some()
            && state.modes.pivot.is_holding()
            && delta_angular_velocity_rad_per_s != 0.0
        {
            state.modes.pivot = Contact::Sliding {
                direction: delta_angular_velocity_rad_per_s.signum(),
            };
        }
        // The holding contacts pass the impulse on to the cart. A singular projection leaves
        // the velocities as they are; the next mode update resolves the contacts.
        let _ = self.equations.project_velocities(state);
        self.equations.update_modes(state, 0.0, None);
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
        let y = Continuous {
            cart_position_m: x,
            cart_velocity_m_per_s: v,
            angle_rad: phi,
            angular_velocity_rad_per_s: omega,
            wheel_travel_m: x,
            wheel_velocity_m_per_s: v,
            motor_velocity_m_per_s: v,
            mesh_gap_m: 0.0,
            motor_current_a: 0.0,
        };
        let modes = Modes {
            mesh: Mesh::Engaged { side: 0 },
            worm: Worm::Reversible,
            tire: Contact::Holding,
            drive: Contact::Holding,
            pivot: Contact::Holding,
        };
        let (dy, _) = self.equations.evaluate(&y, &modes, control_v)?;
        Ok([
            dy.cart_position_m,
            dy.cart_velocity_m_per_s,
            dy.angle_rad,
            dy.angular_velocity_rad_per_s,
        ])
    }
}

/// The stick as the equations see it: the thesis's uniform rod exactly as eq. 4.1 and 4.2
/// print it when no centre of mass or inertia is given, else the general pendulum.
pub fn pendulum_of(stick: &crate::params::StickParams) -> Pendulum {
    if stick.is_uniform_rod() {
        Pendulum::uniform_rod(stick.mass_kg, stick.half_length_m())
    } else {
        Pendulum::general(
            stick.mass_kg,
            stick.com_from_pivot_m(),
            stick.inertia_about_com_kg_m2(),
        )
    }
}
