//! The drive's interface to the plant: what the plant's equations need to know of the way
//! the control voltage moves the cart.
//!
//! The plant has four bodies (cart, stick, motor shaft, driven wheel) and couples the motor
//! to the wheel by a transmission mesh and the wheel to the cart by its grip ([`super`]'s
//! table of contacts). A drive fills in that structure: the driver and motor
//! ([`Driver`], eq. 4.8 to 4.12), the rotor's and the wheel's inertia and the motor's viscous
//! friction at the wheel surface, the transmission (rigid, with play, or self-locking like the
//! thesis's worm), the grip (rigid, or a tyre that can slip) and the friction in the drive.
//! Each kind of drive is a type in a file of its own that implements [`Drive`]; the thesis's
//! worm and tyres are [`super::worm_tyre::WormAndTyre`]. A rack and pinion, say, is a rigid
//! grip (the pinion cannot slip on the rack) and a back-drivable spur-gear mesh.

use super::motor::Driver;
use crate::effects::{CoulombFriction, Effects, TireSlip};
use crate::params::Params;

/// A kind of drive: it turns the configuration into the plant's view of the drive.
pub trait Drive {
    /// The drive's name in words.
    fn name(&self) -> &'static str;
    /// The drive's constants for validated parameters.
    fn model(&self, params: &Params) -> DriveModel;
}

/// How the transmission couples the motor shaft to the driven wheel.
#[derive(Clone, Debug, PartialEq)]
pub struct Transmission {
    /// The play between the motor side and the wheel side, m at the wheel surface; `None`
    /// for a mesh without backlash.
    pub play_m: Option<f64>,
    /// For a self-locking mesh, the share of the load's push that reaches the motor when the
    /// load drives (<= 0: the mesh brakes, section 3.6); `None` for a back-drivable one.
    pub back_drive_efficiency: Option<f64>,
    /// The share of the motor's push that reaches the wheel while the motor drives the load
    /// (1: lossless; a worm's mesh friction takes the rest).
    pub forward_efficiency: f64,
    /// Whether the play is on the motor's side of a self-locking mesh (`backlash_before_worm`):
    /// while it is open, the mesh holds the wheel at rest.
    pub play_before_lock: bool,
}

impl Transmission {
    /// The play of the `backlash` effect, when it is on and not zero, with the drive's own
    /// back-drive efficiency (`None` for a back-drivable mesh), the play on the load's side of
    /// any lock (a drive with a self-locking worm says otherwise).
    pub fn with_backlash(effects: &Effects, back_drive_efficiency: Option<f64>) -> Self {
        let backlash = &effects.backlash;
        Self {
            play_m: (backlash.enabled && backlash.play_m > 0.0).then_some(backlash.play_m),
            back_drive_efficiency,
            forward_efficiency: 1.0,
            play_before_lock: false,
        }
    }
}

/// The `coulomb_friction` effect's friction in the drive, when it is on.
pub fn drive_friction(effects: &Effects) -> Option<CoulombFriction> {
    effects
        .coulomb_friction
        .enabled
        .then(|| effects.coulomb_friction.clone())
}

/// The driven wheel's grip on what it drives: a tyre that can slip on the floor
/// (eq. 3.2 to 3.4).
#[derive(Clone, Debug, PartialEq)]
pub struct Grip {
    pub slip: TireSlip,
    /// The load on the driven wheels, N.
    pub normal_force_n: f64,
}

impl Grip {
    /// The largest traction force the tyre holds, and the force it transmits while sliding,
    /// N, at the cart's velocity: the coefficients of eq. 3.3 and 3.4 fall with speed as
    /// 1 / (1 + |ẋ| / v_0) (eq. 3.2), times the load.
    pub fn limits_n(&self, cart_velocity_m_per_s: f64) -> (f64, f64) {
        let fall = 1.0 / (1.0 + cart_velocity_m_per_s.abs() / self.slip.speed_scale_m_per_s);
        (
            self.slip.static_friction_coefficient * fall * self.normal_force_n,
            self.slip.sliding_friction_coefficient * fall * self.normal_force_n,
        )
    }
}

/// The plant's view of a drive: everything at the wheel surface (m, m/s, N, kg).
#[derive(Clone, Debug)]
pub struct DriveModel {
    pub driver: Driver,
    /// The rotor's inertia at the wheel surface, J / (G r_w)², kg.
    pub motor_mass_kg: f64,
    /// Its inverse, 1/kg, as the drive computes it (the plant multiplies by it in every
    /// evaluation).
    pub inverse_motor_mass_per_kg: f64,
    /// The motor's viscous friction at the wheel surface, f / (G r_w)², N s/m (eq. 4.18).
    pub motor_damping_n_s_per_m: f64,
    /// The driven wheels' inertia at their surface, I_w / r_w², kg.
    pub wheel_mass_kg: f64,
    /// Its inverse, 1/kg.
    pub inverse_wheel_mass_per_kg: f64,
    pub transmission: Transmission,
    /// `None` for a wheel that cannot slip.
    pub grip: Option<Grip>,
    /// Coulomb friction with stiction in the drive, on the motor body.
    pub friction: Option<CoulombFriction>,
}

impl DriveModel {
    /// What every drive of a DC motor has: the driver and motor (eq. 4.8 to 4.12), the rotor's
    /// and the driven wheel's (or pinion's) inertia and the motor's viscous friction (eq. 4.18),
    /// all at the wheel surface, from validated parameters; the drive gives its transmission,
    /// grip and friction.
    pub fn of_motor(
        params: &Params,
        transmission: Transmission,
        grip: Option<Grip>,
        friction: Option<CoulombFriction>,
    ) -> Self {
        let motor = &params.motor;
        let travel_m = motor.travel_per_motor_rad_m();
        Self {
            driver: Driver::new(motor, &params.effects),
            motor_mass_kg: motor.rotor_inertia_kg_m2 / (travel_m * travel_m),
            inverse_motor_mass_per_kg: (travel_m * travel_m) / motor.rotor_inertia_kg_m2,
            motor_damping_n_s_per_m: motor.viscous_friction_nm_s_per_rad / (travel_m * travel_m),
            wheel_mass_kg: motor.wheel_inertia_kg_m2 / motor.wheel_radius_m.powi(2),
            inverse_wheel_mass_per_kg: motor.wheel_radius_m.powi(2) / motor.wheel_inertia_kg_m2,
            transmission,
            grip,
            friction,
        }
    }
}
