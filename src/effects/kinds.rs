//! Each effect's parameters and switch, and all of them together ([`Effects`]) with their
//! validation. What each effect is, its strength and its ranges are in [`super::spec`].

use serde::{Deserialize, Serialize};

use super::id::EffectId;
use crate::check::{check_at_least, check_finite, check_non_negative, check_positive, check_range};
use crate::error::ParamError;

/// All effects with their parameters. The field names are the stable ids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Effects {
    /// See [`DeadZone`].
    pub dead_zone: DeadZone,
    /// See [`Backlash`].
    pub backlash: Backlash,
    /// See [`WormSelfLocking`].
    pub worm_self_locking: WormSelfLocking,
    /// See [`TireSlip`].
    pub tire_slip: TireSlip,
    /// See [`CoulombFriction`].
    pub coulomb_friction: CoulombFriction,
    /// See [`PivotFriction`].
    pub pivot_friction: PivotFriction,
    /// See [`AngleOffset`].
    pub angle_offset: AngleOffset,
    /// See [`BatterySag`].
    pub battery_sag: BatterySag,
    /// See [`Quantization`].
    pub quantization: Quantization,
    /// See [`SensorNoise`].
    pub sensor_noise: SensorNoise,
    /// See [`InputDelay`].
    pub input_delay: InputDelay,
    /// See [`ConstantForce`].
    pub constant_force: ConstantForce,
}

impl Effects {
    /// Whether an effect is on.
    pub fn is_enabled(&self, effect: EffectId) -> bool {
        match effect {
            EffectId::DeadZone => self.dead_zone.enabled,
            EffectId::Backlash => {
                self.backlash.enabled && self.backlash.location == BacklashLocation::AfterWorm
            }
            EffectId::BacklashBeforeWorm => {
                self.backlash.enabled && self.backlash.location == BacklashLocation::BeforeWorm
            }
            EffectId::WormSelfLocking => self.worm_self_locking.enabled,
            EffectId::TireSlip => self.tire_slip.enabled,
            EffectId::CoulombFriction => self.coulomb_friction.enabled,
            EffectId::PivotFriction => self.pivot_friction.enabled,
            EffectId::AngleOffset => self.angle_offset.enabled,
            EffectId::BatterySag => {
                self.battery_sag.enabled && self.battery_sag.driver == BatteryDriver::Linear
            }
            EffectId::BatterySagPwm => {
                self.battery_sag.enabled && self.battery_sag.driver == BatteryDriver::Pwm
            }
            EffectId::Quantization => self.quantization.enabled,
            EffectId::SensorNoise => self.sensor_noise.enabled,
            EffectId::InputDelay => self.input_delay.enabled,
            EffectId::ConstantForce => self.constant_force.enabled,
        }
    }

    /// Switches an effect on or off, keeping its parameters. The two battery sags are one
    /// battery behind two kinds of driver, and the two backlashes one play at two places:
    /// switching one of such a pair on sets its kind (and so switches the other off);
    /// switching one off that is not on changes nothing.
    pub fn set_enabled(&mut self, effect: EffectId, enabled: bool) {
        match effect {
            EffectId::BatterySag | EffectId::BatterySagPwm => {
                let driver = if effect == EffectId::BatterySag {
                    BatteryDriver::Linear
                } else {
                    BatteryDriver::Pwm
                };
                let battery = &mut self.battery_sag;
                set_variant(&mut battery.enabled, &mut battery.driver, driver, enabled);
            }
            EffectId::Backlash | EffectId::BacklashBeforeWorm => {
                let location = if effect == EffectId::Backlash {
                    BacklashLocation::AfterWorm
                } else {
                    BacklashLocation::BeforeWorm
                };
                let play = &mut self.backlash;
                set_variant(&mut play.enabled, &mut play.location, location, enabled);
            }
            _ => *self.flag_mut(effect) = enabled,
        }
    }

    /// The switch of an effect that is one of its own (not a kind of a shared one).
    fn flag_mut(&mut self, effect: EffectId) -> &mut bool {
        match effect {
            EffectId::DeadZone => &mut self.dead_zone.enabled,
            EffectId::Backlash | EffectId::BacklashBeforeWorm => &mut self.backlash.enabled,
            EffectId::WormSelfLocking => &mut self.worm_self_locking.enabled,
            EffectId::TireSlip => &mut self.tire_slip.enabled,
            EffectId::CoulombFriction => &mut self.coulomb_friction.enabled,
            EffectId::PivotFriction => &mut self.pivot_friction.enabled,
            EffectId::AngleOffset => &mut self.angle_offset.enabled,
            EffectId::BatterySag | EffectId::BatterySagPwm => &mut self.battery_sag.enabled,
            EffectId::Quantization => &mut self.quantization.enabled,
            EffectId::SensorNoise => &mut self.sensor_noise.enabled,
            EffectId::InputDelay => &mut self.input_delay.enabled,
            EffectId::ConstantForce => &mut self.constant_force.enabled,
        }
    }

    /// Whether a self-locking worm holds the wheel while the play is open: the play is before
    /// the worm (`backlash_before_worm`, not zero) and the worm self-locks. On a drive with a
    /// worm; a drive without one has no such play.
    pub fn play_held_by_worm(&self) -> bool {
        self.is_enabled(EffectId::BacklashBeforeWorm)
            && self.backlash.play_m > 0.0
            && self.worm_self_locking.enabled
    }

    /// Every effect off: the ideal rigid model of chapter 4.
    pub fn none() -> Self {
        let mut effects = Self::default();
        for effect in EffectId::ALL {
            effects.set_enabled(effect, false);
        }
        effects
    }

    /// The ids that are on.
    pub fn enabled_ids(&self) -> Vec<EffectId> {
        EffectId::ALL
            .into_iter()
            .filter(|e| self.is_enabled(*e))
            .collect()
    }

    pub(crate) fn validate(&self) -> Result<(), ParamError> {
        check_non_negative("effects.dead_zone.threshold_v", self.dead_zone.threshold_v)?;
        check_non_negative("effects.backlash.play_m", self.backlash.play_m)?;
        let slip = &self.tire_slip;
        check_positive(
            "effects.tire_slip.static_friction_coefficient",
            slip.static_friction_coefficient,
        )?;
        check_range(
            "effects.tire_slip.sliding_friction_coefficient",
            slip.sliding_friction_coefficient,
            0.0,
            slip.static_friction_coefficient,
        )?;
        check_positive(
            "effects.tire_slip.speed_scale_m_per_s",
            slip.speed_scale_m_per_s,
        )?;
        let coulomb = &self.coulomb_friction;
        check_non_negative(
            "effects.coulomb_friction.sliding_force_n",
            coulomb.sliding_force_n,
        )?;
        check_at_least(
            "effects.coulomb_friction.static_force_n",
            coulomb.static_force_n,
            "effects.coulomb_friction.sliding_force_n",
            coulomb.sliding_force_n,
        )?;
        let pivot = &self.pivot_friction;
        check_non_negative(
            "effects.pivot_friction.coulomb_torque_nm",
            pivot.coulomb_torque_nm,
        )?;
        check_at_least(
            "effects.pivot_friction.static_torque_nm",
            pivot.static_torque_nm,
            "effects.pivot_friction.coulomb_torque_nm",
            pivot.coulomb_torque_nm,
        )?;
        check_positive(
            "effects.pivot_friction.stribeck_velocity_rad_per_s",
            pivot.stribeck_velocity_rad_per_s,
        )?;
        check_non_negative(
            "effects.pivot_friction.viscous_nm_s_per_rad",
            pivot.viscous_nm_s_per_rad,
        )?;
        check_range(
            "effects.worm_self_locking.back_drive_efficiency",
            self.worm_self_locking.back_drive_efficiency,
            -1.0,
            0.0,
        )?;
        check_range(
            "effects.worm_self_locking.forward_efficiency",
            self.worm_self_locking.forward_efficiency,
            0.01,
            1.0,
        )?;
        check_finite(
            "effects.angle_offset.offset_rad",
            self.angle_offset.offset_rad,
        )?;
        check_finite(
            "effects.angle_offset.drift_rad_per_s",
            self.angle_offset.drift_rad_per_s,
        )?;
        check_positive("effects.battery_sag.emf_v", self.battery_sag.emf_v)?;
        check_non_negative(
            "effects.battery_sag.internal_resistance_ohm",
            self.battery_sag.internal_resistance_ohm,
        )?;
        for (path, bits) in [
            (
                "effects.quantization.angle_bits",
                self.quantization.angle_bits,
            ),
            (
                "effects.quantization.position_bits",
                self.quantization.position_bits,
            ),
            ("effects.quantization.dac_bits", self.quantization.dac_bits),
        ] {
            if !(1..=24).contains(&bits) {
                return Err(ParamError::OutOfRange {
                    path: path.into(),
                    value: f64::from(bits),
                    reason: "must be between 1 and 24 bits".into(),
                });
            }
        }
        check_non_negative(
            "effects.sensor_noise.angle_std_rad",
            self.sensor_noise.angle_std_rad,
        )?;
        check_range(
            "effects.input_delay.delay_secs",
            self.input_delay.delay_secs,
            0.0,
            1.0,
        )?;
        check_finite(
            "effects.constant_force.force_n",
            self.constant_force.force_n,
        )?;
        Ok(())
    }
}

/// Switches one kind of a shared effect (a battery behind one of its drivers, the play at one
/// of its places): on sets the kind; off switches the effect off only if it is of that kind.
fn set_variant<K: PartialEq>(enabled: &mut bool, kind: &mut K, variant: K, on: bool) {
    if on {
        (*enabled, *kind) = (true, variant);
    } else if *kind == variant {
        *enabled = false;
    }
}

/// `dead_zone`: the driver passes nothing below a threshold control voltage (section 3.4):
/// V_out = sign(V_c) (|V_c| - V_dz) for |V_c| > V_dz, else 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZone {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Control voltage below which the motor does not move, V. Default 0.1 V: an estimate,
    /// about 9 DAC steps; it is what the start-up friction of the RS-385SH (roughly 0.2 A no-load
    /// current, 0.45 V across R_m, divided by K_c = 8 gives 0.06 V) plus the driver's transistor
    /// threshold make plausible. The thesis does not give the value.
    pub threshold_v: f64,
}

impl Default for DeadZone {
    fn default() -> Self {
        Self {
            enabled: false,
            threshold_v: 0.1,
        }
    }
}

/// `backlash` and `backlash_before_worm`: play in the transmission (section 3.6, Figure 3.5),
/// at one of two places ([`BacklashLocation`]), which a self-locking worm tells apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Backlash {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Total play, expressed as wheel-surface travel, m. Default 0.5e-3 m: the motor shaft moving
    /// sideways by a fraction of a millimetre lets the worm skip about a tenth of a gear tooth
    /// (one tooth is 2π r_w / 19 = 6.8 mm at the wheel), about 0.5 mm of travel.
    pub play_m: f64,
    /// Where the play is. Default after the worm, at its mesh with the gear (the thesis's).
    pub location: BacklashLocation,
}

/// Where in the drive the play is. The two places differ only when the worm self-locks
/// (`worm_self_locking`); with a reversible worm, or on a drive without one, they are the
/// same play between the motor and the wheel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BacklashLocation {
    /// Between the worm and the gear (section 3.6: "the motor shaft can move perpendicular to
    /// its rotational direction", so the worm leaves the gear's teeth). While the play is
    /// open nothing holds the gear: the wheels and the cart move freely across it, pushed by
    /// the stick, until a flank strikes the worm.
    #[default]
    AfterWorm,
    /// Between the motor and the worm (a loose coupling or key on the worm's shaft). The
    /// worm stays in the gear's teeth, so a self-locking worm holds the wheels while the
    /// motor crosses the play: a moving wheel stops when the motor lets go of the worm, and
    /// the cart cannot be pushed across the play.
    BeforeWorm,
}

impl Default for Backlash {
    fn default() -> Self {
        Self {
            enabled: false,
            play_m: 0.5e-3,
            location: BacklashLocation::AfterWorm,
        }
    }
}

/// `worm_self_locking`: the worm cannot be driven back by the gear (section 3.6). When the load
/// would drive the motor, the mesh locks: the wheel follows the motor shaft, and the load's push
/// reaches the worm only through mesh friction, which brakes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WormSelfLocking {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Back-drive efficiency η_b of the worm, dimensionless, at most 0 for a self-locking worm:
    /// the share of the load's push that reaches the moving worm (negative: it brakes the worm).
    /// Default -0.5, from the textbook worm efficiency tan(λ - ρ)/tan λ with a single-start
    /// lead angle λ = 4° and a friction angle ρ = 6° (μ ≈ 0.1, plastic gear on a steel worm).
    /// At rest the mesh simply holds.
    pub back_drive_efficiency: f64,
    /// Forward efficiency η_f of the worm, dimensionless, in (0, 1]: the share of the motor's
    /// push on the mesh that reaches the wheel while the motor drives the load; the rest is
    /// lost as mesh friction. Default 0.4, from the textbook tan λ / tan(λ + ρ) with the same
    /// λ = 4° and ρ = 6° as the back-drive efficiency (Shigley's *Mechanical Engineering
    /// Design*, section 13-17): a worm that locks has η_f below one half.
    pub forward_efficiency: f64,
}

impl Default for WormSelfLocking {
    fn default() -> Self {
        Self {
            enabled: false,
            back_drive_efficiency: -0.5,
            forward_efficiency: 0.4,
        }
    }
}

/// `tire_slip`: traction limited by friction (eq. 3.3, 3.4): |F_x| <= μ_p F_z while rolling,
/// F_x = μ_s F_z while sliding, both coefficients falling with speed as μ/(1 + |v|/v_0)
/// (section 3.5: "for higher velocity, the friction coefficients are smaller").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TireSlip {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Peak ("static") coefficient μ_p,s of eq. 3.3, dimensionless. Default 0.8: rubber slicks
    /// on wood (section 3.5), a typical dry rubber-on-wood value.
    pub static_friction_coefficient: f64,
    /// Sliding coefficient μ_s,s of eq. 3.4, dimensionless. Default 0.6.
    pub sliding_friction_coefficient: f64,
    /// Speed v_0 at which the coefficients have halved, m/s. Default 2 m/s, an estimate that
    /// makes the fall-off noticeable at the cart's top speed of about 1 m/s (eq. 3.2).
    pub speed_scale_m_per_s: f64,
}

impl Default for TireSlip {
    fn default() -> Self {
        Self {
            enabled: false,
            static_friction_coefficient: 0.8,
            sliding_friction_coefficient: 0.6,
            speed_scale_m_per_s: 2.0,
        }
    }
}

/// `coulomb_friction`: dry friction in the drive (bearings, worm mesh), reflected to the wheel
/// surface, with stiction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoulombFriction {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Sliding friction force, N. Default 0.6 N, an estimate: about a tenth of the stall force
    /// K_m K_c 1.5 V / (R_m G r_w) ≈ 32 N, less the motor's own viscous part.
    pub sliding_force_n: f64,
    /// Breakaway (static) force, N, at least the sliding force. Default 0.9 N.
    pub static_force_n: f64,
}

impl Default for CoulombFriction {
    fn default() -> Self {
        Self {
            enabled: false,
            sliding_force_n: 0.6,
            static_force_n: 0.9,
        }
    }
}

/// `pivot_friction`: stiction and Stribeck friction at the pivot (Figure 3.6):
/// τ = -sign(ω) (τ_c + (τ_s - τ_c) exp(-(ω/ω_s)²)) - b ω while sliding, |τ| <= τ_s while stuck.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PivotFriction {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Breakaway torque τ_s, N m. Default 2e-4 N m, an estimate: the pivot is a pin in a
    /// Meccano hole without bearings (section 3.2), and dry steel on steel (μ ≈ 0.3) on a 2 mm
    /// pin radius (a Meccano axle is 4.1 mm across) under the stick's weight gives μ m_p g r =
    /// 1.4e-4 N m for the 30 cm aluminium stick and 4.5e-4 N m for the 1 m stick. Section 3.2
    /// says the friction is so small that a stick placed exactly upright falls at once: this
    /// holds the 30 cm aluminium stick only within 6 mrad of upright (its gravity torque
    /// m_p g l φ at 0.03 rad is 1.0e-3 N m, five times more), the 1 m stick within 0.5 mrad.
    pub static_torque_nm: f64,
    /// Coulomb torque τ_c, N m, at most τ_s. Default 1e-4 N m, half the stiction (the hump of
    /// Figure 3.6).
    pub coulomb_torque_nm: f64,
    /// Stribeck velocity ω_s, rad/s. Default 0.05 rad/s.
    pub stribeck_velocity_rad_per_s: f64,
    /// Viscous coefficient b, N m s/rad. Default 1e-4, the rising branch of Figure 3.6: at the
    /// 0.1 rad/s of a balanced stick it adds a tenth of the Coulomb torque.
    pub viscous_nm_s_per_rad: f64,
}

impl Default for PivotFriction {
    fn default() -> Self {
        Self {
            enabled: false,
            static_torque_nm: 2e-4,
            coulomb_torque_nm: 1e-4,
            stribeck_velocity_rad_per_s: 0.05,
            viscous_nm_s_per_rad: 1e-4,
        }
    }
}

/// `angle_offset`: the angle sensor's zero error (section 3.3): φ_measured = φ + φ_0 + r t.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AngleOffset {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Zero error φ_0, rad. Default 0.01 rad (about 4 ADC steps), an estimate of a hand-set zero.
    pub offset_rad: f64,
    /// Drift r of the zero, rad/s (temperature). Default 0.
    pub drift_rad_per_s: f64,
}

impl Default for AngleOffset {
    fn default() -> Self {
        Self {
            enabled: false,
            offset_rad: 0.01,
            drift_rad_per_s: 0.0,
        }
    }
}

/// `battery_sag` and `battery_sag_pwm`: supply from batteries with internal resistance
/// (section 9.2), behind one of two kinds of motor driver ([`BatteryDriver`]), which pass the
/// battery's sag to the motor differently. Left out: the drop with the charge drawn over a
/// run (an alkaline pack of 2 Ah loses about 2.5e-4 V per coulomb, 5 mV over 20 s at 1 A),
/// the chopper's ripple and dead time, and the driver's own resistance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BatterySag {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Open-circuit voltage E, V. Default 9 V (six 1.5 V cells, the same V_dd).
    pub emf_v: f64,
    /// Internal resistance R_i, Ω. Default 1.2 Ω: six alkaline AA cells of about 0.2 Ω each.
    pub internal_resistance_ohm: f64,
    /// The motor driver between the battery and the motor. Default linear (the thesis's
    /// amplifier, section 2.3).
    pub driver: BatteryDriver,
}

/// How a motor driver passes its supply to the motor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BatteryDriver {
    /// A linear amplifier: the motor gets the commanded voltage while the battery can give it,
    /// the battery's terminal voltage E - R_i |i_m| at most. The sag shows only near the
    /// command's ceiling.
    #[default]
    Linear,
    /// A PWM chopper (an H-bridge): the command sets the duty cycle d = V/E, calibrated on the
    /// open-circuit voltage, and the motor gets d times the battery's terminal voltage, whose
    /// average current is d i_m: u_m = d E - R_i d² i_m. The sag shows at every command, in
    /// proportion to d² and the current; current driven back into the bridge charges the
    /// battery.
    Pwm,
}

impl Default for BatterySag {
    fn default() -> Self {
        Self {
            enabled: false,
            emf_v: 9.0,
            internal_resistance_ohm: 1.2,
            driver: BatteryDriver::Linear,
        }
    }
}

/// `quantization`: the 8-bit interface (section 2.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Quantization {
    /// Whether the effect is on. Default on.
    pub enabled: bool,
    /// Angle ADC bits over ±`interface.angle_range_rad`. Default 8 (step 2.73e-3 rad).
    pub angle_bits: u32,
    /// Position counter bits over ±`interface.position_range_m`. Default 8 (step 7.8 mm, the
    /// 16-stripe encoder on a 13 cm wheel, section 2.2.2).
    pub position_bits: u32,
    /// Control DAC bits over ±`interface.control_range_v`. Default 8 (step 11.7 mV).
    pub dac_bits: u32,
}

impl Default for Quantization {
    fn default() -> Self {
        Self {
            enabled: true,
            angle_bits: 8,
            position_bits: 8,
            dac_bits: 8,
        }
    }
}

/// `sensor_noise`: white Gaussian noise on the angle signal before the ADC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorNoise {
    /// Whether the effect is on. Default on.
    pub enabled: bool,
    /// Standard deviation, rad. Default 1e-3 rad, an estimate: below one ADC step, as an optical
    /// switch on a printed gradient flag (Figure 2.2) gives.
    pub angle_std_rad: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            enabled: true,
            angle_std_rad: 1e-3,
        }
    }
}

/// `input_delay`: the controller output reaches the driver this much after the sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputDelay {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// Delay, s, at most 1 s. Default 2e-3 s, an estimate: a 486DX66
    /// computing the controller and the i2c transfer to the DAC (section 2.4, 2.5).
    pub delay_secs: f64,
}

impl Default for InputDelay {
    fn default() -> Self {
        Self {
            enabled: false,
            delay_secs: 2e-3,
        }
    }
}

/// `constant_force`: a constant force on the cart along the rail, N, positive toward +x: a
/// rail that is not level (m g sin θ for a tilt θ), a cable's pull, or an offset in the
/// motor's driver (its offset voltage times the force per volt): a load disturbance in the
/// sense of Åström and Hägglund's *Advanced PID Control*. The thesis does not report one (its
/// cart runs on the floor); lab carts on a rail often show it as a command that is not zero on
/// average while the cart stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstantForce {
    /// Whether the effect is on. Default off.
    pub enabled: bool,
    /// The force, N. Default 0.1 N, an estimate: the thesis's 0.5 kg cart and stick on a
    /// floor 1.2 degrees off level (0.5 kg x 9.81 m/s² x sin 1.2°).
    pub force_n: f64,
}

impl Default for ConstantForce {
    fn default() -> Self {
        Self {
            enabled: false,
            force_n: 0.1,
        }
    }
}
