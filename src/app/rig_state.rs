//! The rig the simulator runs: which one was chosen (a built-in rig or a rig file), its facts
//! with where each came from, and the model built on it with the user's controller and
//! effects. No egui here: the Rig panel ([`super::panels::rig`]) draws [`rows`] and sends
//! [`super::AppCommand::UseRig`] and [`super::AppCommand::SetRigFact`]; [`super::AppState`]
//! carries them out with [`params_on`], and after every other change of the parameters (a
//! slider, a dragged pole) the rig follows the model ([`crate::rig::Rig::follow`]), so the
//! panel always describes the cart that runs.

use crate::effects::EffectId;
use crate::params::Params;
use crate::rig::model::value_in;
use crate::rig::{FactValue, KeyKind, Origin, Rig, Uncertainty, KEYS};

/// The rig in use and the name it is shown by.
#[derive(Clone, Debug, PartialEq)]
pub struct RigChoice {
    /// A built-in rig's name, or the rig file's.
    pub name: String,
    pub rig: Rig,
}

impl RigChoice {
    /// The built-in rig nearest to `params` (the one whose model differs from them in the
    /// fewest facts), with the facts that differ stated as edited: what a preset or a saved
    /// configuration runs on.
    pub fn nearest_built_in(params: &Params) -> Self {
        let mut best: Option<(usize, Self)> = None;
        for name in Rig::built_in_names() {
            let Ok(mut rig) = Rig::built_in(name) else {
                continue;
            };
            rig.follow(params, Origin::Edited);
            let edited = rig
                .facts()
                .filter(|(_, fact)| fact.origin == Origin::Edited)
                .count();
            if best.as_ref().is_none_or(|(fewest, _)| edited < *fewest) {
                let name = name.to_string();
                best = Some((edited, Self { name, rig }));
            }
        }
        best.map_or_else(
            || Self {
                name: "thesis".into(),
                rig: Rig::thesis(),
            },
            |(_, choice)| choice,
        )
    }
}

/// Where a fact shown in the Rig panel came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Mark {
    /// Stated by the rig: built in, a rig file, a measurement's header, a fit, or edited.
    Stated(Origin),
    /// Not stated: the simulator's default (the thesis's cart) is assumed.
    Assumed,
}

impl Mark {
    /// The mark as the panel writes it.
    pub fn label(&self) -> String {
        match self {
            Self::Stated(Origin::BuiltIn(name)) => format!("built in ({name})"),
            Self::Stated(Origin::RigFile) => "rig file".into(),
            Self::Stated(Origin::Header) => "file header".into(),
            Self::Stated(Origin::Fitted) => "fitted".into(),
            Self::Stated(Origin::Edited) => "edited".into(),
            Self::Assumed => "assumed (thesis cart)".into(),
        }
    }
}

/// One row of the Rig panel: a model fact of the vocabulary, its value in the running model,
/// its unit and range, how sure it is and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct RigRow {
    pub key: &'static str,
    pub meaning: &'static str,
    /// The value the model runs with (stated or assumed).
    pub value: FactValue,
    /// The unit and the range the vocabulary allows, for numbers.
    pub unit: &'static str,
    pub range: Option<(f64, f64)>,
    pub uncertainty: Option<Uncertainty>,
    pub mark: Mark,
}

/// The rows of the Rig panel: every model fact of the vocabulary, in its order, with the
/// value `params` hold for it.
pub fn rows(rig: &Rig, params: &Params) -> Vec<RigRow> {
    KEYS.iter()
        .filter_map(|spec| {
            let value = value_in(params, spec.key)?;
            let (unit, range) = match spec.kind {
                KeyKind::Number { min, max, unit, .. } => (unit, Some((min, max))),
                _ => ("", None),
            };
            let fact = rig.fact(spec.key);
            Some(RigRow {
                key: spec.key,
                meaning: spec.meaning,
                value,
                unit,
                range,
                uncertainty: fact.and_then(|fact| fact.uncertainty),
                mark: fact.map_or(Mark::Assumed, |fact| Mark::Stated(fact.origin.clone())),
            })
        })
        .collect()
}

/// The rig's free-text facts (its name, source, notes) for the panel's head.
pub fn notes(rig: &Rig) -> Vec<(&str, &str)> {
    KEYS.iter()
        .filter(|spec| matches!(spec.kind, KeyKind::Text))
        .filter_map(|spec| Some((spec.key, rig.text(spec.key)?)))
        .collect()
}

/// The model of `rig` run as `current` is run: the rig's white-box model ([`Rig::model`])
/// with `current`'s controller, excitation, start and effects, except the interface's effects
/// the rig states (its sensor noise, its input delay, a rig without quanta has no
/// quantization). The effects a drive does not have (the tyres' slip on a geared cart) stay
/// switched as they were and are ignored by its plant (`plant::gear`).
pub fn params_on(rig: &Rig, current: &Params) -> Result<Params, String> {
    let model = rig.model().map_err(|e| e.to_string())?;
    let mut params = model.clone();
    params.controller = current.controller.clone();
    params.excitation = current.excitation.clone();
    params.initial = current.initial.clone();
    params.estimation = current.estimation.clone();
    params.stick.fall_angle_rad = current.stick.fall_angle_rad.min(model.stick.fall_angle_rad);
    let mut effects = current.effects.clone();
    if rig.fact("angle_noise_std_rad").is_some() {
        effects.sensor_noise = model.effects.sensor_noise.clone();
        effects.set_enabled(
            EffectId::SensorNoise,
            model.effects.is_enabled(EffectId::SensorNoise),
        );
    }
    if rig.fact("input_delay_s").is_some() {
        effects.input_delay = model.effects.input_delay.clone();
        effects.set_enabled(
            EffectId::InputDelay,
            model.effects.is_enabled(EffectId::InputDelay),
        );
    }
    if !model.effects.is_enabled(EffectId::Quantization) {
        effects.set_enabled(EffectId::Quantization, false);
    }
    params.effects = effects;
    params.validate().map_err(|e| e.to_string())?;
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DriveKind;

    #[test]
    fn the_default_configuration_is_the_thesis_rig_with_nothing_edited() {
        let choice = RigChoice::nearest_built_in(&Params::default());
        assert_eq!(choice.name, "thesis");
        assert!(rows(&choice.rig, &Params::default())
            .iter()
            .all(|row| !matches!(row.mark, Mark::Stated(Origin::Edited))));
    }

    #[test]
    fn the_lab_cart_runs_with_the_users_controller_and_shows_its_facts() {
        let rig = Rig::built_in("enme403").expect("built in");
        let mut current = Params::default();
        current.controller.pid.kp_v_per_rad = 33.0;
        let params = params_on(&rig, &current).expect("a cart");
        assert_eq!(params.motor.drive, DriveKind::Gear);
        assert_eq!(params.controller.pid.kp_v_per_rad, 33.0);
        assert_eq!(Some(params.cart.mass_kg), rig.number("cart_mass_kg"));
        let rows = rows(&rig, &params);
        let row = |key: &str| rows.iter().find(|row| row.key == key).expect(key);
        assert_eq!(row("cart_mass_kg").unit, "kg");
        assert_eq!(
            row("cart_mass_kg").mark,
            Mark::Stated(Origin::BuiltIn("enme403".into()))
        );
        // The lab's README does not give the rotor's inertia: the thesis's is assumed.
        assert_eq!(row("motor_inertia_kg_m2").mark, Mark::Assumed);
        assert_eq!(RigChoice::nearest_built_in(&params).name, "enme403");
    }
}
