//! The plant's state: the continuous part by name, the contact modes, and the continuous part
//! as the integrator adds and scales it ([`Continuous`]); what a step reports, and why it
//! can fail.

use serde::{Deserialize, Serialize};

use super::integrator::Vector;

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

/// The continuous state by name, as the equations read it and the integrator steps it: the
/// first nine fields of [`PlantState`], with the same names, meanings and SI units (each is
/// described there).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[allow(missing_docs)]
pub struct Continuous {
    pub cart_position_m: f64,
    pub cart_velocity_m_per_s: f64,
    pub angle_rad: f64,
    pub angular_velocity_rad_per_s: f64,
    pub wheel_travel_m: f64,
    pub wheel_velocity_m_per_s: f64,
    pub motor_velocity_m_per_s: f64,
    pub mesh_gap_m: f64,
    pub motor_current_a: f64,
}

/// The nine continuous fields, named once: `$then!` gets them in the order of
/// [`Continuous`] (the order the integrator's arrays keep).
macro_rules! continuous_fields {
    ($then:ident) => {
        $then! {
            cart_position_m,
            cart_velocity_m_per_s,
            angle_rad,
            angular_velocity_rad_per_s,
            wheel_travel_m,
            wheel_velocity_m_per_s,
            motor_velocity_m_per_s,
            mesh_gap_m,
            motor_current_a
        }
    };
}

/// The conversions between [`Continuous`], [`PlantState`] and the integrator's array.
macro_rules! continuous_conversions {
    ($($field:ident),*) => {
        impl Continuous {
            /// The continuous part of a state.
            #[inline]
            pub fn of(state: &PlantState) -> Self {
                Self { $($field: state.$field),* }
            }

            /// Writes this continuous part into `state`, refusing a non-finite one.
            pub fn store(&self, state: &mut PlantState) -> Result<(), PlantError> {
                $(state.$field = self.$field;)*
                if self.to_array().iter().all(|v| v.is_finite()) {
                    Ok(())
                } else {
                    Err(PlantError::NonFinite)
                }
            }

            fn to_array(self) -> [f64; 9] {
                [$(self.$field),*]
            }

        }
    };
}

continuous_fields!(continuous_conversions);

/// The integrator's arithmetic on the named state, field by field as on an array.
macro_rules! continuous_arithmetic {
    ($($field:ident),*) => {
        impl Vector for Continuous {
            #[inline]
            fn axpy(&self, h: f64, k: &Self) -> Self {
                Self { $($field: self.$field + h * k.$field),* }
            }

            #[inline]
            fn rk4_combination(&self, h: f64, k: [&Self; 4]) -> Self {
                let [k1, k2, k3, k4] = k;
                Self {
                    $($field: self.$field
                        + h / 6.0 * (k1.$field + 2.0 * k2.$field + 2.0 * k3.$field + k4.$field)),*
                }
            }
        }
    };
}

continuous_fields!(continuous_arithmetic);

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
