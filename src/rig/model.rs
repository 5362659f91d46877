//! The rig's facts as the model's parameters, and back: [`Rig::model`] puts the stated facts
//! into the simulator's defaults (the thesis's cart), [`value_in`] reads what a model holds for
//! a key (stated or not), and [`Rig::follow`] states the facts a model has changed (a slider
//! moved, a fit), so that a rig and the model run on it tell the same story.

use crate::effects::EffectId;
use crate::error::ParamError;
use crate::params::{Params, StickMaterial, StickParams};

use super::{integration_steps, FactValue, KeyKind, Origin, Rig, RigError, KEYS};

impl Rig {
    /// The model facts the rig leaves to the simulator's defaults (the thesis's cart), for the
    /// user to see what was assumed.
    pub fn assumed(&self) -> Vec<&'static str> {
        const MODEL_KEYS: [&str; 9] = [
            "cart_mass_kg",
            "stick_mass_kg",
            "motor_resistance_ohm",
            "motor_torque_constant_nm_per_a",
            "motor_inertia_kg_m2",
            "gear_ratio",
            "wheel_radius_m",
            "driver_gain",
            "control_limit_v",
        ];
        MODEL_KEYS
            .into_iter()
            .filter(|key| !self.facts.contains_key(*key))
            .collect()
    }

    /// The white-box model of the rig: the simulator's defaults with every stated fact put
    /// in, the interface's quantization and sensor noise on as stated, the input delay when
    /// it is not zero, and no other effect (section 4.4 leaves the effects of section 3.6
    /// out of the models). A stick given only by its length is the thesis's aluminium tube
    /// of that length (section 3.2); its mass, centre of mass and inertia replace the tube's
    /// where stated.
    pub fn model(&self) -> Result<Params, RigError> {
        let mut params = Params::default();
        let effects = &mut params.effects;
        *effects = crate::effects::Effects::none();
        effects.set_enabled(EffectId::Quantization, true);
        effects.set_enabled(EffectId::SensorNoise, true);
        let number = |key: &str| self.number(key);
        if let Some(length_m) = number("stick_length_m") {
            params.stick = StickParams::of(StickMaterial::Aluminium, length_m);
        }
        let stick = &mut params.stick;
        if let Some(mass_kg) = number("stick_mass_kg") {
            stick.mass_kg = mass_kg;
        }
        stick.com_m = number("stick_com_m");
        stick.inertia_com_kg_m2 = number("stick_inertia_com_kg_m2");
        if let Some(mass_kg) = number("cart_mass_kg") {
            params.cart.mass_kg = mass_kg;
        }
        let motor = &mut params.motor;
        motor.drive = self.drive();
        let motor_facts: [(&str, &mut f64); 7] = [
            ("motor_resistance_ohm", &mut motor.armature_resistance_ohm),
            ("motor_inductance_h", &mut motor.armature_inductance_h),
            (
                "motor_torque_constant_nm_per_a",
                &mut motor.torque_constant_nm_per_a,
            ),
            ("motor_inertia_kg_m2", &mut motor.rotor_inertia_kg_m2),
            ("wheel_radius_m", &mut motor.wheel_radius_m),
            ("driver_gain", &mut motor.driver_gain),
            ("supply_voltage_v", &mut motor.supply_voltage_v),
        ];
        for (key, field) in motor_facts {
            if let Some(value) = number(key) {
                *field = value;
            }
        }
        motor.back_emf_v_s_per_rad = number("motor_back_emf_v_s_per_rad");
        if let Some(ratio) = number("gear_ratio") {
            motor.gear_ratio = 1.0 / ratio;
        }
        let interface = &mut params.interface;
        if let Some(seconds) = number("sample_time_s") {
            interface.sample_time_secs = seconds;
            // RK4 steps of at most the thesis cart's 10/3 ms (3 a sample at 10 ms, see
            // `IntegrationParams`): one a sample at 1 kHz, six at 20 ms.
            params.integration.steps_per_sample = integration_steps(seconds);
        }
        if let Some(samples) = number("computation_delay_samples") {
            if samples.fract() != 0.0 {
                return Err(RigError::Model(ParamError::OutOfRange {
                    path: "interface.computation_delay_samples".into(),
                    value: samples,
                    reason: "must be a whole number of samples".into(),
                }));
            }
            interface.computation_delay_samples = samples as u32;
        }
        if let Some(limit_v) = number("control_limit_v") {
            interface.control_range_v = limit_v;
        }
        if let Some(range_m) = number("position_range_m") {
            interface.position_range_m = range_m;
            params.cart.track_half_length_m = range_m;
        }
        if let Some(range_rad) = number("angle_range_rad") {
            interface.angle_range_rad = range_rad;
            // A run meant to stay upright falls at the thesis's ±20° or at the sensor's end.
            params.stick.fall_angle_rad = params.stick.fall_angle_rad.min(range_rad);
        }
        interface.control_step_v = number("control_step_v");
        interface.position_step_m = number("position_step_m");
        interface.angle_step_rad = number("angle_step_rad");
        let steps = params.interface.steps(&params.effects.quantization);
        if steps.iter().all(|step| *step == 0.0) {
            params.effects.set_enabled(EffectId::Quantization, false);
        }
        if let Some(std_rad) = number("angle_noise_std_rad") {
            params.effects.sensor_noise.angle_std_rad = std_rad;
            params
                .effects
                .set_enabled(EffectId::SensorNoise, std_rad > 0.0);
        }
        if let Some(delay_secs) = number("input_delay_s").filter(|delay| *delay > 0.0) {
            params.effects.input_delay.delay_secs = delay_secs;
            params.effects.set_enabled(EffectId::InputDelay, true);
        }
        params.excitation = Default::default();
        params.validate()?;
        Ok(params)
    }

    /// States `value` for `key`, from `origin`, keeping the uncertainty an earlier fact of the
    /// key had (a value edited, or fitted, is as sure as the fact it replaces). The value must
    /// be one the vocabulary allows for the key.
    pub fn set(&mut self, key: &str, value: FactValue, origin: Origin) -> Result<(), RigError> {
        let text = match &value {
            FactValue::Number(number) => number.to_string(),
            FactValue::Text(text) => text.clone(),
            FactValue::Drive(drive) => drive.id().to_string(),
        };
        let uncertainty = self.fact(key).and_then(|fact| fact.uncertainty);
        self.add(key, &text, 0, origin)?;
        if let Some(fact) = self.facts.get_mut(key) {
            fact.uncertainty = uncertainty;
        }
        Ok(())
    }

    /// States, from `origin`, every fact whose value in `params` differs from the value in
    /// this rig's model: what a slider, an edit or a fit changed, so that the rig describes
    /// the model that runs. The keys go in the vocabulary's order, the stick's length before
    /// its centre of mass, so that a longer rod (whose centre of mass follows from it) is one
    /// fact changed, not two. A rig that makes no model, or a value the vocabulary refuses,
    /// leaves the rest as it is.
    pub fn follow(&mut self, params: &Params, origin: Origin) {
        // The model is built again only after a fact changed (the next keys are compared
        // with the model as it now is): once per call when nothing did, as on most of a
        // slider's frames.
        let Ok(mut model) = self.model() else {
            return;
        };
        for spec in KEYS {
            if matches!(spec.kind, KeyKind::Text) {
                continue;
            }
            let (Some(now), Some(was)) = (value_in(params, spec.key), value_in(&model, spec.key))
            else {
                continue;
            };
            // Out of the vocabulary's range (a slider pushed past any lab's cart): the fact
            // stays as stated.
            if !same_value(&now, &was) && self.set(spec.key, now, origin.clone()).is_ok() {
                let Ok(changed) = self.model() else {
                    return;
                };
                model = changed;
            }
        }
    }
}

/// Equal values, numbers to a relative 1e-9 (a value that went through a text and back).
fn same_value(a: &FactValue, b: &FactValue) -> bool {
    match (a, b) {
        (FactValue::Number(a), FactValue::Number(b)) => {
            (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
        }
        _ => a == b,
    }
}

/// What `params` hold for the fact `key`, stated or not: the inverse of [`Rig::model`]'s
/// mapping (the stick's centre of mass and inertia as the rod gives them when not set, the
/// quanta as the interface's bits give them, `gear_ratio` as motor turns per wheel turn).
/// `None` for a text key or one that is not the model's.
pub fn value_in(params: &Params, key: &str) -> Option<FactValue> {
    let number = |value: f64| Some(FactValue::Number(value));
    let (motor, interface, stick) = (&params.motor, &params.interface, &params.stick);
    let steps = interface.steps(&params.effects.quantization);
    match key {
        "sample_time_s" => number(interface.sample_time_secs),
        "stick_length_m" => number(stick.length_m),
        "stick_mass_kg" => number(stick.mass_kg),
        "stick_com_m" => number(stick.com_from_pivot_m()),
        "stick_inertia_com_kg_m2" => number(stick.inertia_about_com_kg_m2()),
        "cart_mass_kg" => number(params.cart.mass_kg),
        "drive" => Some(FactValue::Drive(motor.drive)),
        "motor_resistance_ohm" => number(motor.armature_resistance_ohm),
        "motor_torque_constant_nm_per_a" => number(motor.torque_constant_nm_per_a),
        "motor_back_emf_v_s_per_rad" => number(motor.back_emf_constant_v_s_per_rad()),
        "motor_inductance_h" => number(motor.armature_inductance_h),
        "motor_inertia_kg_m2" => number(motor.rotor_inertia_kg_m2),
        "gear_ratio" => number(1.0 / motor.gear_ratio),
        "wheel_radius_m" => number(motor.wheel_radius_m),
        "driver_gain" => number(motor.driver_gain),
        "supply_voltage_v" => number(motor.supply_voltage_v),
        "computation_delay_samples" => number(f64::from(interface.computation_delay_samples)),
        "control_limit_v" => number(interface.control_range_v),
        "control_step_v" => number(steps[0]),
        "position_step_m" => number(steps[1]),
        "angle_step_rad" => number(steps[2]),
        "angle_noise_std_rad" => number(params.effects.sensor_noise.angle_std_rad),
        "position_range_m" => number(interface.position_range_m),
        "angle_range_rad" => number(interface.angle_range_rad),
        "input_delay_s" => number(if params.effects.is_enabled(EffectId::InputDelay) {
            params.effects.input_delay.delay_secs
        } else {
            0.0
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rigs_model_reads_back_as_its_facts() {
        for name in Rig::built_in_names() {
            let rig = Rig::built_in(name).expect(name);
            let model = rig.model().expect(name);
            for (key, fact) in rig.facts() {
                let Some(read) = value_in(&model, key) else {
                    continue;
                };
                assert!(
                    same_value(&read, &fact.value),
                    "{name}: {key}: {read:?} against {:?}",
                    fact.value
                );
            }
        }
    }

    #[test]
    fn a_rig_follows_what_changed_in_its_model_and_only_that() {
        let mut rig = Rig::built_in("enme403").expect("built in");
        let mut params = rig.model().expect("a cart");
        params.stick.length_m *= 1.5;
        params.cart.mass_kg = 3.0;
        rig.follow(&params, Origin::Edited);
        let edited: Vec<&str> = rig
            .facts()
            .filter(|(_, fact)| fact.origin == Origin::Edited)
            .map(|(key, _)| key)
            .collect();
        assert_eq!(edited, ["cart_mass_kg", "stick_length_m"]);
        assert_eq!(rig.number("cart_mass_kg"), Some(3.0));
        let followed = rig.model().expect("a cart");
        assert_eq!(followed.cart.mass_kg, 3.0);
        assert_eq!(followed.stick.length_m, params.stick.length_m);
    }

    #[test]
    fn a_set_value_keeps_the_facts_uncertainty_and_is_checked() {
        let mut rig =
            Rig::parse("motor_resistance_ohm: 0.16 ±50%\n", Origin::RigFile).expect("a fact");
        rig.set(
            "motor_resistance_ohm",
            FactValue::Number(0.2),
            Origin::Fitted,
        )
        .expect("in range");
        let fact = rig.fact("motor_resistance_ohm").expect("stated");
        assert_eq!(
            (fact.value.clone(), fact.origin.clone()),
            (FactValue::Number(0.2), Origin::Fitted)
        );
        assert_eq!(
            fact.uncertainty,
            Some(super::super::Uncertainty::Relative(0.5))
        );
        assert!(rig
            .set("cart_mass_kg", FactValue::Number(-1.0), Origin::Edited)
            .is_err());
    }
}
