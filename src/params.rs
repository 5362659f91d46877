//! Every number the simulation uses, in one serde type, SI units, units in the names.
//!
//! Where the thesis (H. van Dijk, TU Eindhoven 1997, `../shared/seed/`) gives a number we use it
//! and cite it. Its Appendix C (the measured parameter values) is missing from our copy; those
//! defaults are estimates, and the reasoning is written next to each.
//!
//! All sections use `#[serde(default)]`, so a saved configuration with missing fields still loads.

use serde::{Deserialize, Serialize};

use crate::check::{check_non_negative, check_positive, check_range};
use crate::effects::Effects;
use crate::error::ParamError;

pub mod path;

/// Standard gravity, m/s².
pub const GRAVITY_M_PER_S2: f64 = 9.81;

/// The largest `stick.fall_angle_rad`, rad: a hundred turns, beyond any swing-up a run records
/// (the angle is unwrapped: it counts the turns).
pub const MAX_FALL_ANGLE_RAD: f64 = 200.0 * std::f64::consts::PI;

/// The whole configuration of a run: plant, interface, effects, controller, excitation, start.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The cart body and its track.
    pub cart: CartParams,
    /// The stick (the inverted pendulum).
    pub stick: StickParams,
    /// DC motor, driver and transmission (section 4.2).
    pub motor: MotorParams,
    /// The 8-bit interface ranges and the sample time (section 2.4, 2.5).
    pub interface: InterfaceParams,
    /// The switchable physical effects (sections 3.4 to 3.6, chapter 9).
    pub effects: Effects,
    /// The digital controller (chapter 8, section 9.3).
    pub controller: crate::control::ControllerParams,
    /// Excitation added to the control voltage (Figure 5.2).
    pub excitation: crate::excitation::ExcitationParams,
    /// Initial condition of a run.
    pub initial: InitialParams,
    /// Numerical integration settings.
    pub integration: IntegrationParams,
    /// The noise the model's state observer assumes (`identify::observer`).
    pub estimation: EstimationParams,
}

/// The cart body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CartParams {
    /// Mass of the cart without the stick, kg. Default 0.45 kg, estimated: the plank of
    /// 20 x 15 x 0.85 cm (section 3.1, 255 cm³ of wood at about 550 kg/m³) is 0.14 kg; the
    /// RS-385SH motor about 0.07 kg; four wheels with slicks, axles, worm and gear about 0.10 kg;
    /// electronics, sensors and the pivot block about 0.14 kg.
    pub mass_kg: f64,
    /// Half the usable track, m: the interface cable allows ±1 m (chapter 1, section 2.2.2).
    /// Leaving it ends the run. Default 1.0 m.
    pub track_half_length_m: f64,
    /// Share of the total weight resting on the driven wheels, dimensionless, 0..1. Default 0.6:
    /// the electronics sit above the driven axle to load it (section 3.5). Sets the vertical tire
    /// load F_z of eq. 3.3 and 3.4.
    pub driven_axle_load_fraction: f64,
}

impl Default for CartParams {
    fn default() -> Self {
        Self {
            mass_kg: 0.45,
            track_half_length_m: 1.0,
            driven_axle_load_fraction: 0.6,
        }
    }
}

/// Stick materials the thesis used (section 3.2, chapter 9.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StickMaterial {
    /// Hollow aluminium tube, 10 mm outside, 1 mm wall: 0.0764 kg per metre.
    Aluminium,
    /// Hollow brass tube of the same size: 0.240 kg per metre.
    Brass,
}

impl StickMaterial {
    /// Mass per metre of the tube, kg/m: density times the annulus of a 10 mm tube with a 1 mm
    /// wall (28.3 mm²). Aluminium 2700 kg/m³, brass 8500 kg/m³. The tube size is an estimate
    /// (the thesis says "hollow aluminium tube" that fits over the little axis, Figure 3.3).
    pub fn mass_per_length_kg_per_m(self) -> f64 {
        let area_m2 = std::f64::consts::PI * (0.005_f64.powi(2) - 0.004_f64.powi(2));
        let density_kg_per_m3 = match self {
            StickMaterial::Aluminium => 2700.0,
            StickMaterial::Brass => 8500.0,
        };
        area_m2 * density_kg_per_m3
    }
}

/// The stick (the pendulum) on its pivot: the thesis's uniform rod of length 2l (Figure 4.1),
/// or any rigid pendulum when its centre of mass and inertia are given (a rod with a weight).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StickParams {
    /// Full length 2l of the stick, m. Default 1.0 m (chapter 8).
    pub length_m: f64,
    /// Mass m_p, kg. Default 0.0764 kg: 1 m of the aluminium tube (see [`StickMaterial`]).
    pub mass_kg: f64,
    /// Distance from the pivot to the centre of mass l_c, m; `None` for a uniform rod (half
    /// the length).
    pub com_m: Option<f64>,
    /// Inertia about the centre of mass J_c, kg m²; `None` for a uniform rod (m_p L²/12).
    pub inertia_com_kg_m2: Option<f64>,
    /// Tilt beyond which the stick counts as fallen, rad. Default 0.349 rad (±20°, chapter 1).
    /// An experiment that is not meant to stay upright (the pendulum hanging down, a
    /// swing-up) sets it beyond the angles it reaches, up to [`MAX_FALL_ANGLE_RAD`].
    pub fall_angle_rad: f64,
}

impl Default for StickParams {
    fn default() -> Self {
        Self::of(StickMaterial::Aluminium, 1.0)
    }
}

impl StickParams {
    /// A tube of the given material and full length.
    pub fn of(material: StickMaterial, length_m: f64) -> Self {
        Self {
            length_m,
            mass_kg: material.mass_per_length_kg_per_m() * length_m,
            com_m: None,
            inertia_com_kg_m2: None,
            fall_angle_rad: 0.349,
        }
    }

    /// Half-length l, m (the thesis's l, Figure 4.1).
    pub fn half_length_m(&self) -> f64 {
        0.5 * self.length_m
    }

    /// Whether the stick is the thesis's uniform rod (no centre of mass or inertia given).
    pub fn is_uniform_rod(&self) -> bool {
        self.com_m.is_none() && self.inertia_com_kg_m2.is_none()
    }

    /// Pivot to centre of mass l_c, m.
    pub fn com_from_pivot_m(&self) -> f64 {
        self.com_m.unwrap_or_else(|| self.half_length_m())
    }

    /// Inertia about the centre of mass J_c, kg m².
    pub fn inertia_about_com_kg_m2(&self) -> f64 {
        self.inertia_com_kg_m2
            .unwrap_or_else(|| self.mass_kg * self.length_m * self.length_m / 12.0)
    }

    /// The equivalent simple pendulum's length J_p / (m_p l_c), m: a point mass at this
    /// distance swings like the stick (for the uniform rod, (2/3) of its length).
    pub fn equivalent_length_m(&self) -> f64 {
        let com = self.com_from_pivot_m();
        (self.inertia_about_com_kg_m2() + self.mass_kg * com * com) / (self.mass_kg * com)
    }
}

/// How the motor moves the cart.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriveKind {
    /// The thesis's worm wheel and rubber tyres on the floor: slip, self-locking, backlash
    /// (sections 2.3, 3.5, 3.6).
    #[default]
    WormTyre,
    /// A gearbox and a pinion on a rack, or a belt: back-drivable, no slip.
    Gear,
}

impl DriveKind {
    /// The name used in rig files and the configuration.
    pub fn id(self) -> &'static str {
        match self {
            Self::WormTyre => "worm_tyre",
            Self::Gear => "gear",
        }
    }

    /// Whether the drive has the effect at all: the tyres' slip and the worm's self-locking
    /// are the worm-and-tyre drive's; a gear drive ignores them (`plant::gear`).
    pub fn has(self, effect: crate::effects::EffectId) -> bool {
        use crate::effects::EffectId;
        !(self == Self::Gear
            && matches!(
                effect,
                EffectId::TireSlip | EffectId::WormSelfLocking | EffectId::BacklashBeforeWorm
            ))
    }
}

/// DC motor, driver and worm-wheel transmission (section 2.3, 4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotorParams {
    /// Driver gain K_c, V/V: motor voltage per control voltage (eq. 4.11). Default 8.0,
    /// estimated from the thesis's K_f of about 4/3 m/(V s) (section 4.4): with f = 0 the
    /// steady-state speed gain of eq. 4.20 is K_f = K_c G r_w / K_b, so
    /// K_c = (4/3) 6.57e-3 / (0.0207/19) = 8.0.
    pub driver_gain: f64,
    /// Supply voltage V_dd at which the driver saturates, V. Default 9 V (section 2.3).
    pub supply_voltage_v: f64,
    /// Armature resistance R_m, Ω. Default 2.25 Ω (section 4.4, from the literature).
    pub armature_resistance_ohm: f64,
    /// Armature inductance L_m, H. Default 0 (neglected, as in eq. 4.12 and 4.19). When set, the
    /// current becomes a state and the step is shortened to resolve L_m/R_m.
    pub armature_inductance_h: f64,
    /// Torque constant K_m, N m/A. Default 6.57e-3 (eq. 4.23: 0.88 N cm at 1.34 A).
    pub torque_constant_nm_per_a: f64,
    /// Back-EMF constant K_b, V s/rad; `None` for K_b = K_m (eq. 4.24, and in SI units for any
    /// ideal DC motor: the power balance K_m I ω = K_b ω I). A rig's datasheet may state both.
    pub back_emf_v_s_per_rad: Option<f64>,
    /// Rotor inertia J, kg m². Default 1.3e-6, estimated: the RS-385SH armature (about 20 g of
    /// iron and copper within a 10 mm radius) gives about 1e-6; we take the value that makes the
    /// motor-based position model's time constant τ_f about 0.1 s (section 4.4, from the thesis's reference 11) with
    /// the cart and 1 m stick: τ_f = (J/(G r_w)² + m_c + m_p) / (K_m K_b/(R_m (G r_w)²) + f/(G r_w)²)
    /// ≈ 0.095 s.
    pub rotor_inertia_kg_m2: f64,
    /// Viscous friction f of the motor, N m s/rad (eq. 4.18). Default 1e-6, estimated: a
    /// no-load current of about 0.2 A at about 1300 rad/s, as usual for this motor size, means
    /// K_m 0.2 A / 1300 rad/s ≈ 1e-6.
    pub viscous_friction_nm_s_per_rad: f64,
    /// Gear ratio G, wheel turns per motor turn. Default 1/19 (section 2.1, 19-tooth gear).
    pub gear_ratio: f64,
    /// Wheel radius r_w, m. Default 0.0207 m: circumference 13 cm (section 2.2.2).
    pub wheel_radius_m: f64,
    /// Inertia of the driven wheels, axle and gear about the axle, kg m². Default 4e-6: two
    /// 20 g wheels of 2 cm radius, ½ m r² each. Only matters while the tires slip or the gear
    /// is in its backlash gap.
    pub wheel_inertia_kg_m2: f64,
    /// Whether the driver is connected. When false the motor terminals are open: no torque and
    /// no back-EMF braking (used for the energy-conservation law).
    pub connected: bool,
    /// The kind of transmission between the motor and the cart. Default the thesis's worm
    /// wheel and tyres.
    pub drive: DriveKind,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            driver_gain: 8.0,
            supply_voltage_v: 9.0,
            armature_resistance_ohm: 2.25,
            armature_inductance_h: 0.0,
            torque_constant_nm_per_a: 6.57e-3,
            rotor_inertia_kg_m2: 1.3e-6,
            viscous_friction_nm_s_per_rad: 1e-6,
            gear_ratio: 1.0 / 19.0,
            wheel_radius_m: 0.13 / (2.0 * std::f64::consts::PI),
            wheel_inertia_kg_m2: 4e-6,
            connected: true,
            back_emf_v_s_per_rad: None,
            drive: DriveKind::WormTyre,
        }
    }
}

impl MotorParams {
    /// Wheel travel per motor-shaft radian, m/rad: G r_w of eq. 4.11.
    pub fn travel_per_motor_rad_m(&self) -> f64 {
        self.gear_ratio * self.wheel_radius_m
    }

    /// K_b, V s/rad: the stated one, else K_m.
    pub fn back_emf_constant_v_s_per_rad(&self) -> f64 {
        self.back_emf_v_s_per_rad
            .unwrap_or(self.torque_constant_nm_per_a)
    }
}

/// Ranges of the 8-bit interface and the sample time. These ranges hold whether or not the
/// `quantization` effect is on; that effect adds the 8-bit resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InterfaceParams {
    /// Controller sample time T_s, s. Default 0.01 s (section 2.5).
    pub sample_time_secs: f64,
    /// Control voltage range ±V, V. Default 1.5 V (section 2.4).
    pub control_range_v: f64,
    /// Angle sensor range ±, rad. Default 0.349 rad (section 2.4).
    pub angle_range_rad: f64,
    /// Position counter range ±, m. Default 1.0 m (section 2.4).
    pub position_range_m: f64,
    /// The DAC's step, V, when the `quantization` effect is on; `None` for the thesis's
    /// converter of `effects.quantization.dac_bits` over the range (11.7 mV, section 2.4).
    pub control_step_v: Option<f64>,
    /// The position sensor's step (an encoder's count), m; `None` for the thesis's counter of
    /// `effects.quantization.position_bits` over the range (7.8 mm, section 2.2.2).
    pub position_step_m: Option<f64>,
    /// The angle sensor's step, rad; `None` for the thesis's ADC of
    /// `effects.quantization.angle_bits` over the range (2.7 mrad, section 2.4).
    pub angle_step_rad: Option<f64>,
    /// Samples between reading the sensors and writing the controller's output, the
    /// computation delay. Default 1, MACS's convention at 10 ms: the PC reads the interface at
    /// a clock tick, computes during the sample ("a slower computer can not compute the next
    /// control action within the sample time", section 2.5) and the output is written at the
    /// next tick, so every output acts one sample after the measurement it answers. The
    /// simulation, the root loci, the responses and the closed-loop analysis all use this
    /// value. 0 is a controller whose output is written at the tick it reads (computation
    /// much shorter than T_s, output written at once).
    pub computation_delay_samples: u32,
}

/// The most samples of computation delay a configuration may state.
pub const MAX_COMPUTATION_DELAY_SAMPLES: u32 = 10;

impl Default for InterfaceParams {
    fn default() -> Self {
        Self {
            sample_time_secs: 0.01,
            control_range_v: 1.5,
            angle_range_rad: 0.349,
            position_range_m: 1.0,
            control_step_v: None,
            position_step_m: None,
            angle_step_rad: None,
            computation_delay_samples: 1,
        }
    }
}

impl InterfaceParams {
    /// The steps of the DAC, the position sensor and the angle sensor (V, m, rad) with
    /// quantization on: the stated ones, else the converters' bits over the ranges (two's
    /// complement, 2 range / 2^bits). Zero means the signal passes exactly.
    pub fn steps(&self, quantization: &crate::effects::Quantization) -> [f64; 3] {
        let of_bits = |range: f64, bits: u32| 2.0 * range / f64::from(2_u32.pow(bits.min(30)));
        [
            self.control_step_v
                .unwrap_or_else(|| of_bits(self.control_range_v, quantization.dac_bits)),
            self.position_step_m
                .unwrap_or_else(|| of_bits(self.position_range_m, quantization.position_bits)),
            self.angle_step_rad
                .unwrap_or_else(|| of_bits(self.angle_range_rad, quantization.angle_bits)),
        ]
    }
}

/// Start of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialParams {
    /// Initial stick angle φ, rad, positive leaning towards +x. Default 0.01 rad: the stick is
    /// let go close to upright by hand.
    pub angle_rad: f64,
    /// Initial cart position x, m. Default 0.
    pub position_m: f64,
}

impl Default for InitialParams {
    fn default() -> Self {
        Self {
            angle_rad: 0.01,
            position_m: 0.0,
        }
    }
}

/// How the continuous plant is integrated within one sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegrationParams {
    /// RK4 steps per controller sample. Default 3 (3.3 ms steps at T_s = 10 ms). The plant has
    /// no stiff springs (contacts are constraints), so the fastest smooth modes are the motor
    /// alone, J R_m / K_m² ≈ 68 ms, the loaded drive, about 0.1 s, and the stick, about 7 rad/s
    /// for 30 cm; contact switches are events located inside the step (secant plus one
    /// regula-falsi refinement). Measured on 1 s of open-loop drive by a ±1 V random binary
    /// voltage, against 300 steps per sample: 3 steps are within 7.3e-6 m and 5.7e-5 rad with
    /// any one switching effect on (tire slip, backlash, worm, drive or pivot friction), and
    /// 1e-9 m with every effect off (`tests/physics_laws.rs` keeps this true).
    pub steps_per_sample: u32,
}

/// The disturbances a state observer of the model assumes, beyond the sensors' own noise: a
/// white force on the cart and a white torque at the pivot, each held over a sample. `None`
/// takes the stated defaults of `identify::observer`, scaled by the rig; a fit on a record
/// sets them (`identify::predict::fit_noise`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimationParams {
    /// Standard deviation of the force on the cart, N.
    pub cart_force_noise_n: Option<f64>,
    /// Standard deviation of the torque at the pivot, N m.
    pub pivot_torque_noise_nm: Option<f64>,
}

impl Default for IntegrationParams {
    fn default() -> Self {
        Self {
            steps_per_sample: 3,
        }
    }
}

impl Params {
    /// Checks that the parameters describe a physical cart; the first impossible value is
    /// reported by its path.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("cart.mass_kg", self.cart.mass_kg),
            ("cart.track_half_length_m", self.cart.track_half_length_m),
            ("stick.length_m", self.stick.length_m),
            ("stick.mass_kg", self.stick.mass_kg),
            ("stick.fall_angle_rad", self.stick.fall_angle_rad),
            ("motor.driver_gain", self.motor.driver_gain),
            ("motor.supply_voltage_v", self.motor.supply_voltage_v),
            (
                "motor.armature_resistance_ohm",
                self.motor.armature_resistance_ohm,
            ),
            (
                "motor.torque_constant_nm_per_a",
                self.motor.torque_constant_nm_per_a,
            ),
            ("motor.rotor_inertia_kg_m2", self.motor.rotor_inertia_kg_m2),
            ("motor.gear_ratio", self.motor.gear_ratio),
            ("motor.wheel_radius_m", self.motor.wheel_radius_m),
            ("motor.wheel_inertia_kg_m2", self.motor.wheel_inertia_kg_m2),
            (
                "interface.sample_time_secs",
                self.interface.sample_time_secs,
            ),
            ("interface.control_range_v", self.interface.control_range_v),
            ("interface.angle_range_rad", self.interface.angle_range_rad),
            (
                "interface.position_range_m",
                self.interface.position_range_m,
            ),
        ];
        for (path, value) in positive {
            check_positive(path, value)?;
        }
        let non_negative = [
            (
                "motor.armature_inductance_h",
                self.motor.armature_inductance_h,
            ),
            (
                "motor.viscous_friction_nm_s_per_rad",
                self.motor.viscous_friction_nm_s_per_rad,
            ),
        ];
        for (path, value) in non_negative {
            check_non_negative(path, value)?;
        }
        let stated = [
            ("stick.com_m", self.stick.com_m, false),
            (
                "stick.inertia_com_kg_m2",
                self.stick.inertia_com_kg_m2,
                true,
            ),
            (
                "motor.back_emf_v_s_per_rad",
                self.motor.back_emf_v_s_per_rad,
                false,
            ),
            (
                "interface.control_step_v",
                self.interface.control_step_v,
                true,
            ),
            (
                "interface.position_step_m",
                self.interface.position_step_m,
                true,
            ),
            (
                "interface.angle_step_rad",
                self.interface.angle_step_rad,
                true,
            ),
        ];
        for (path, value, zero_allowed) in stated {
            match value {
                Some(value) if zero_allowed => check_non_negative(path, value)?,
                Some(value) => check_positive(path, value)?,
                None => {}
            }
        }
        if let Some(com_m) = self.stick.com_m {
            check_range("stick.com_m", com_m, 0.0, self.stick.length_m)?;
        }
        check_range(
            "cart.driven_axle_load_fraction",
            self.cart.driven_axle_load_fraction,
            0.0,
            1.0,
        )?;
        check_range(
            "stick.fall_angle_rad",
            self.stick.fall_angle_rad,
            0.0,
            MAX_FALL_ANGLE_RAD,
        )?;
        check_range(
            "initial.angle_rad",
            self.initial.angle_rad,
            -self.stick.fall_angle_rad,
            self.stick.fall_angle_rad,
        )?;
        check_range(
            "initial.position_m",
            self.initial.position_m,
            -self.cart.track_half_length_m,
            self.cart.track_half_length_m,
        )?;
        if self.interface.sample_time_secs > 1.0 {
            return Err(ParamError::OutOfRange {
                path: "interface.sample_time_secs".into(),
                value: self.interface.sample_time_secs,
                reason: "must be at most 1 s".into(),
            });
        }
        for (path, value) in [
            (
                "estimation.cart_force_noise_n",
                self.estimation.cart_force_noise_n,
            ),
            (
                "estimation.pivot_torque_noise_nm",
                self.estimation.pivot_torque_noise_nm,
            ),
        ] {
            if let Some(value) = value {
                check_positive(path, value)?;
            }
        }
        if self.interface.computation_delay_samples > MAX_COMPUTATION_DELAY_SAMPLES {
            return Err(ParamError::OutOfRange {
                path: "interface.computation_delay_samples".into(),
                value: f64::from(self.interface.computation_delay_samples),
                reason: format!("must be at most {MAX_COMPUTATION_DELAY_SAMPLES} samples"),
            });
        }
        if self.integration.steps_per_sample == 0 || self.integration.steps_per_sample > 10_000 {
            return Err(ParamError::OutOfRange {
                path: "integration.steps_per_sample".into(),
                value: f64::from(self.integration.steps_per_sample),
                reason: "must be between 1 and 10000".into(),
            });
        }
        self.effects.validate()?;
        self.controller.validate()?;
        self.excitation.validate()?;
        Ok(())
    }

    /// Parses a JSON configuration (missing fields take defaults) and validates it.
    pub fn from_json(text: &str) -> Result<Self, ParamError> {
        let params: Params =
            serde_json::from_str(text).map_err(|e| ParamError::Invalid(e.to_string()))?;
        params.validate()?;
        Ok(params)
    }
}
