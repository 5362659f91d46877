//! The driver and the DC motor's electrical side (section 2.3, eq. 4.8 to 4.12).
//!
//! ```text
//! V_m = sat(K_c dz(V_c))                      driver, eq. 4.11, saturating at the supply
//! V_m = sat(K_c dz(V_c), E - R_i |I_m|)       a battery behind a linear driver (section 9.2)
//! V_m = d E - R_i d² I_m, d = sat(K_c dz(V_c) / E, 1)   the same behind a PWM chopper
//! L_m dI_m/dt = V_m - R_m I_m - K_b ω_m       eq. 4.9, 4.10 (L_m = 0: I_m algebraic)
//! T_m = K_m I_m                               eq. 4.8
//! ```
//!
//! Everything mechanical is expressed at the wheel surface (m, m/s, N), so the motor force is
//! F_m = T_m / (G r_w) and ω_m = v_m / (G r_w) (eq. 4.11). Left out: brush drop, armature
//! reaction, the cogging of the five poles, and a driver dead time.

use crate::effects::{BatteryDriver, Effects};
use crate::params::MotorParams;

/// The driver's dead zone (section 3.4): nothing passes below `threshold_v`, above it the excess.
pub fn dead_zone_v(control_v: f64, threshold_v: f64) -> f64 {
    if control_v.abs() <= threshold_v {
        0.0
    } else {
        control_v - threshold_v.copysign(control_v)
    }
}

/// The electrical constants of one motor and driver, with the supply effects resolved.
#[derive(Clone, Debug)]
pub struct Driver {
    gain: f64,
    supply_v: f64,
    resistance_ohm: f64,
    /// 1 / R_m: the current is computed in every evaluation.
    conductance_s: f64,
    inductance_h: f64,
    back_emf_v_per_m_per_s: f64,
    force_per_current_n_per_a: f64,
    dead_zone_v: Option<f64>,
    battery: Option<Battery>,
    connected: bool,
}

/// A battery behind the driver (`battery_sag`).
#[derive(Clone, Copy, Debug)]
struct Battery {
    emf_v: f64,
    internal_ohm: f64,
    driver: BatteryDriver,
}

impl Battery {
    /// A PWM chopper's duty cycle for a commanded voltage, calibrated on the open-circuit
    /// voltage: V/E within ±1.
    fn duty(&self, commanded_v: f64) -> f64 {
        (commanded_v / self.emf_v).clamp(-1.0, 1.0)
    }
}

impl Driver {
    pub fn new(motor: &MotorParams, effects: &Effects) -> Self {
        let travel_m = motor.travel_per_motor_rad_m();
        Self {
            gain: motor.driver_gain,
            supply_v: motor.supply_voltage_v,
            resistance_ohm: motor.armature_resistance_ohm,
            conductance_s: 1.0 / motor.armature_resistance_ohm,
            inductance_h: motor.armature_inductance_h,
            back_emf_v_per_m_per_s: motor.back_emf_constant_v_s_per_rad() / travel_m,
            force_per_current_n_per_a: motor.torque_constant_nm_per_a / travel_m,
            dead_zone_v: effects
                .dead_zone
                .enabled
                .then_some(effects.dead_zone.threshold_v),
            battery: effects.battery_sag.enabled.then_some(Battery {
                emf_v: effects.battery_sag.emf_v,
                internal_ohm: effects.battery_sag.internal_resistance_ohm,
                driver: effects.battery_sag.driver,
            }),
            connected: motor.connected,
        }
    }

    /// Whether the current is a state (L_m > 0).
    pub fn has_inductance(&self) -> bool {
        self.inductance_h > 0.0 && self.connected
    }

    /// Electrical time constant L_m / R_m, s.
    pub fn electrical_time_constant_secs(&self) -> f64 {
        self.inductance_h / self.resistance_ohm
    }

    /// RK4 steps needed over `duration_secs` for steps no longer than the electrical time
    /// constant (RK4 is stable up to 2.8 time constants a step, and accurate to a few percent
    /// of the current's response at one); 1 without inductance. At most 10 000.
    pub fn steps_to_resolve(&self, duration_secs: f64) -> u32 {
        if !self.has_inductance() {
            return 1;
        }
        let tau = self.electrical_time_constant_secs();
        if tau > 0.0 && tau.is_finite() {
            (duration_secs / tau).ceil().clamp(1.0, 10_000.0) as u32
        } else {
            1
        }
    }

    /// Force at the wheel surface per ampere, N/A: K_m / (G r_w).
    pub fn force_per_current_n_per_a(&self) -> f64 {
        self.force_per_current_n_per_a
    }

    /// The voltage the driver asks for before the supply limit, V.
    fn commanded_v(&self, control_v: f64) -> f64 {
        let passed = match self.dead_zone_v {
            Some(threshold) => dead_zone_v(control_v, threshold),
            None => control_v,
        };
        self.gain * passed
    }

    /// Motor voltage for a given current, V: the commanded voltage clamped to the supply;
    /// with a battery (section 9.2) behind a linear driver the supply is the battery's
    /// terminal voltage E - R_i |I|, behind a PWM chopper the motor gets the duty cycle
    /// d = V/E (at most 1) of it, d E - R_i d² I ([`BatteryDriver`]).
    fn motor_v(&self, commanded_v: f64, current_a: f64) -> f64 {
        match self.battery {
            None => commanded_v.clamp(-self.supply_v, self.supply_v),
            Some(battery) => match battery.driver {
                BatteryDriver::Linear => {
                    let ceiling_v =
                        (battery.emf_v - battery.internal_ohm * current_a.abs()).max(0.0);
                    commanded_v.clamp(-ceiling_v, ceiling_v)
                }
                BatteryDriver::Pwm => {
                    let duty = battery.duty(commanded_v);
                    duty * battery.emf_v - battery.internal_ohm * duty * duty * current_a
                }
            },
        }
    }

    /// Motor current with L_m = 0 (eq. 4.9 algebraic), A. With battery sag and a saturated
    /// driver, the battery and the armature are in series: I = (±E - K_b ω)/(R_m + R_i).
    pub fn quasi_static_current_a(&self, control_v: f64, motor_velocity_m_per_s: f64) -> f64 {
        if !self.connected {
            return 0.0;
        }
        let back_emf_v = self.back_emf_v_per_m_per_s * motor_velocity_m_per_s;
        let commanded_v = self.commanded_v(control_v);
        match self.battery {
            None => (self.motor_v(commanded_v, 0.0) - back_emf_v) * self.conductance_s,
            Some(battery) if battery.driver == BatteryDriver::Linear => {
                let (emf_v, internal_ohm) = (battery.emf_v, battery.internal_ohm);
                let unsaturated_a = (commanded_v - back_emf_v) * self.conductance_s;
                if commanded_v.abs() <= emf_v - internal_ohm * unsaturated_a.abs() {
                    unsaturated_a
                } else {
                    (emf_v.copysign(commanded_v) - back_emf_v)
                        / (self.resistance_ohm + internal_ohm)
                }
            }
            // R_m I = d E - R_i d² I - K_b ω, linear in I.
            Some(battery) => {
                let duty = battery.duty(commanded_v);
                (duty * battery.emf_v - back_emf_v)
                    / (self.resistance_ohm + battery.internal_ohm * duty * duty)
            }
        }
    }

    /// dI/dt with inductance (eq. 4.9), A/s.
    pub fn current_rate_a_per_s(
        &self,
        control_v: f64,
        motor_velocity_m_per_s: f64,
        current_a: f64,
    ) -> f64 {
        if !self.has_inductance() {
            return 0.0;
        }
        let motor_v = self.motor_v(self.commanded_v(control_v), current_a);
        (motor_v
            - self.resistance_ohm * current_a
            - self.back_emf_v_per_m_per_s * motor_velocity_m_per_s)
            / self.inductance_h
    }

    /// The voltage across the motor terminals for a current, V (for traces).
    pub fn terminal_voltage_v(&self, control_v: f64, current_a: f64) -> f64 {
        if !self.connected {
            return 0.0;
        }
        self.motor_v(self.commanded_v(control_v), current_a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_passes_only_the_excess() {
        assert_eq!(dead_zone_v(0.05, 0.1), 0.0);
        assert!((dead_zone_v(0.3, 0.1) - 0.2).abs() < 1e-12);
        assert!((dead_zone_v(-0.3, 0.1) + 0.2).abs() < 1e-12);
    }

    #[test]
    fn battery_current_is_continuous_at_saturation() {
        let mut effects = Effects::none();
        effects.battery_sag.enabled = true;
        let driver = Driver::new(&MotorParams::default(), &effects);
        // Sweep the control voltage through the saturation point at stall.
        let mut last = driver.quasi_static_current_a(0.0, 0.0);
        for k in 1..=300 {
            let current = driver.quasi_static_current_a(k as f64 * 0.005, 0.0);
            assert!(
                (current - last).abs() < 0.1,
                "jump from {last} A to {current} A at step {k}"
            );
            last = current;
        }
    }

    /// A driver behind a battery of `driver`'s kind, and the motor's parameters.
    fn battery_driver(driver: BatteryDriver) -> (Driver, MotorParams) {
        let mut effects = Effects::none();
        effects.set_enabled(
            match driver {
                BatteryDriver::Linear => crate::effects::EffectId::BatterySag,
                BatteryDriver::Pwm => crate::effects::EffectId::BatterySagPwm,
            },
            true,
        );
        effects.battery_sag.internal_resistance_ohm = 3.0;
        let motor = MotorParams::default();
        (Driver::new(&motor, &effects), motor)
    }

    #[test]
    fn a_pwm_chopper_passes_the_sag_at_every_command_a_linear_driver_only_at_its_ceiling() {
        let (linear, motor) = battery_driver(BatteryDriver::Linear);
        let (pwm, _) = battery_driver(BatteryDriver::Pwm);
        let (emf_v, internal_ohm) = (9.0, 3.0);
        for control_v in [-1.2, -0.4, 0.1, 0.5, 1.4] {
            for velocity_m_per_s in [-0.3, 0.0, 0.2] {
                let commanded_v = motor.driver_gain * control_v;
                for (driver, kind) in [(&linear, "linear"), (&pwm, "pwm")] {
                    // The quasi-static current is the one eq. 4.9 holds with L_m = 0 at the
                    // driver's own output for that current.
                    let current_a = driver.quasi_static_current_a(control_v, velocity_m_per_s);
                    let motor_v = driver.terminal_voltage_v(control_v, current_a);
                    let back_emf_v = driver.back_emf_v_per_m_per_s * velocity_m_per_s;
                    assert!(
                        (motor_v - motor.armature_resistance_ohm * current_a - back_emf_v).abs()
                            < 1e-9,
                        "{kind} at {control_v} V, {velocity_m_per_s} m/s"
                    );
                    if kind == "linear"
                        && commanded_v.abs() < emf_v - internal_ohm * current_a.abs()
                    {
                        // Below the ceiling the linear driver gives the command.
                        assert!((motor_v - commanded_v).abs() < 1e-12);
                    }
                    if kind == "pwm" {
                        // The duty cycle of the open-circuit voltage, less R_i d² I.
                        let duty = (commanded_v / emf_v).clamp(-1.0, 1.0);
                        let expected_v = duty * emf_v - internal_ohm * duty * duty * current_a;
                        assert!((motor_v - expected_v).abs() < 1e-9);
                        // Drawing current (I along d) the motor gets less than commanded;
                        // driving it back, more.
                        if duty.abs() < 1.0 && duty * current_a > 1e-9 {
                            assert!(motor_v.abs() < commanded_v.abs());
                        }
                        if duty * current_a < -1e-9 {
                            assert!(motor_v.abs() > commanded_v.abs());
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_two_battery_sags_are_one_battery_behind_two_drivers() {
        use crate::effects::EffectId::{BatterySag, BatterySagPwm};
        let mut effects = Effects::none();
        effects.set_enabled(BatterySag, true);
        assert!(effects.is_enabled(BatterySag) && !effects.is_enabled(BatterySagPwm));
        // Switching the PWM one off while the linear one is on changes nothing.
        effects.set_enabled(BatterySagPwm, false);
        assert!(effects.is_enabled(BatterySag));
        // Switching it on replaces the linear one.
        effects.set_enabled(BatterySagPwm, true);
        assert!(!effects.is_enabled(BatterySag) && effects.is_enabled(BatterySagPwm));
        assert_eq!(effects.battery_sag.driver, BatteryDriver::Pwm);
        effects.set_enabled(BatterySagPwm, false);
        assert!(effects.enabled_ids().is_empty());
    }
}
