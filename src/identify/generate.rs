//! Mystery carts: measurement files as the real cart would write them, with one hidden effect.
//!
//! A cart is the full model with plausible parameters drawn around the defaults (masses ±15 %,
//! driver gain ±15 %, rotor inertia ±25 %, viscous friction within a factor 2), the 8-bit
//! interface and sensor noise, balanced in closed loop (PD on the angle and on the
//! position) with a random binary excitation added to the control voltage (Figure 5.2), and one
//! hidden effect at a strength drawn from the range the thesis's cart makes plausible, away
//! from the default. The file states the stick length, the sample time and the masses, as an
//! experimenter would know them.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::control::StatedGains;
use crate::effects::{EffectId, Effects};
use crate::excitation::{ExcitationKind, ExcitationParams};
use crate::measurement::Record;
use crate::params::Params;
use crate::sim::Simulation;

use super::IdentifyError;
use crate::effects::MYSTERY_SECRETS;

/// What a mystery cart really is, for checking an answer.
#[derive(Clone, Debug, Serialize)]
pub struct MysteryCart {
    /// The hidden effect, or `None`.
    pub hidden: Option<EffectId>,
    /// The hidden effect's strength parameter (dotted path) and its value.
    pub strength: Option<(String, f64)>,
    /// The full parameters the run was simulated with.
    pub params: Params,
    /// Further effects hidden at once ([`mystery_params_hiding`]), with their strength
    /// parameters and values.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub also_hidden: Vec<(EffectId, String, f64)>,
}

/// Seeds of the mystery carts bundled with the app; the hidden effect follows from the seed
/// ([`mystery_hidden`]). They are seeds whose secret the diagnosis, ranked as the app ranks
/// by default (by the true prediction), names in the lab's 20 s record
/// (`tests/app_ui/measurement.rs` checks each): tire slip, pivot friction and the battery's
/// sag are weak in 20 s and missed on some seeds, and a lab cart the method cannot solve
/// would mark a right method wrong. Pivot friction is left out; longer carts come from
/// `pendulab generate --seconds 60`. The battery's cart is seed 36: the sag of seed 20, the
/// segment fit's, is named tire slip by the prediction (scores 25 against the sag's 15), and
/// of the sag's seeds 4 to 53 the prediction names the sag alone on 36, 37 and 52.
pub const MYSTERY_SEEDS: [u64; 8] = [11, 12, 13, 15, 17, 18, 36, 22];

/// The hidden effect of bundled mystery cart `seed`: one of [`MYSTERY_SECRETS`] or none.
pub fn mystery_hidden(seed: u64) -> Option<EffectId> {
    let choices = MYSTERY_SECRETS.len() as u64 + 1;
    let pick = (seed.wrapping_mul(2654435761) >> 7) % choices;
    MYSTERY_SECRETS.get(pick as usize).copied()
}

/// Draws the cart for `hidden` and `seed`.
pub fn mystery_params(hidden: Option<EffectId>, seed: u64) -> Result<MysteryCart, IdentifyError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(7);
    let mut around = |value: f64, spread: f64| value * rng.random_range(1.0 - spread..1.0 + spread);
    let mut params = Params::default();
    params.effects = Effects::none();
    params.effects.set_enabled(EffectId::Quantization, true);
    params.effects.set_enabled(EffectId::SensorNoise, true);
    params.cart.mass_kg = around(params.cart.mass_kg, 0.15);
    params.stick.mass_kg = around(params.stick.mass_kg, 0.15);
    params.motor.driver_gain = around(params.motor.driver_gain, 0.15);
    params.motor.rotor_inertia_kg_m2 = around(params.motor.rotor_inertia_kg_m2, 0.25);
    params.motor.viscous_friction_nm_s_per_rad *= 2f64.powf(around(1.0, 1.0) - 1.0);
    params.effects.sensor_noise.angle_std_rad = around(1e-3, 0.3);
    params.excitation = ExcitationParams {
        kind: ExcitationKind::RandomBinary,
        amplitude_v: around(0.3, 0.2),
        start_secs: 0.5,
        duration_secs: 1e9,
        hold_secs: 0.1,
    };
    params.initial.angle_rad = 0.0;
    // PD on the angle and on the position (no integral): with the integral, a sensor zero
    // error has a line of equilibria and the cart wanders off the track within the record.
    params.controller.pid.ki_v_per_rad_secs = 0.0;
    // The mystery carts' controller writes its output at the tick it reads (a lab PC that
    // computes the law in microseconds), not a sample later as MACS on the thesis's 486 did
    // (`interface.computation_delay_samples`, section 2.5). Their records carry the written
    // `vc`, so the diagnosis does not depend on it; their balancing does: with the delay the
    // default gains leave the angle loop's fast pair at a damping ratio of 0.2, carts whose
    // tires slip fall under the excitation, and the quieter loop of gains retuned for the
    // delay hides the pivot's stiction in 20 s records (measured on seeds 1 to 3).
    params.interface.computation_delay_samples = 0;
    let strength = match hidden {
        None => None,
        Some(effect) => Some(hide(&mut params, effect, &mut rng)?),
    };
    Ok(MysteryCart {
        hidden,
        strength,
        params,
        also_hidden: Vec::new(),
    })
}

/// Turns `effect` on in `params` at a strength drawn from its specification's typical range
/// (a signed one with a random sign first), its partners following at the default ratio;
/// returns the strength parameter's path and value.
fn hide(
    params: &mut Params,
    effect: EffectId,
    rng: &mut ChaCha8Rng,
) -> Result<(String, f64), IdentifyError> {
    params.effects.set_enabled(effect, true);
    let Some(strength) = effect.spec().strength else {
        return Err(IdentifyError::NotACandidate(effect.id().into()));
    };
    let (lo, hi) = strength.typical;
    let sign = if strength.signed && rng.random_range(0.0..1.0) < 0.5 {
        -1.0
    } else {
        1.0
    };
    let magnitude = rng.random_range(lo..hi);
    let param = strength.param;
    (param.write)(
        &mut params.effects,
        if strength.signed {
            sign * magnitude
        } else {
            magnitude
        },
    );
    Ok((param.path.to_string(), (param.read)(&params.effects)))
}

/// A cart hiding every effect of `hidden` at once: the first as [`mystery_params`] hides it,
/// each further one at a strength drawn from its typical range (from a stream of its own, so
/// that the first's cart is the same as alone), listed in [`MysteryCart::also_hidden`].
pub fn mystery_params_hiding(hidden: &[EffectId], seed: u64) -> Result<MysteryCart, IdentifyError> {
    let mut cart = mystery_params(hidden.first().copied(), seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(8);
    for &effect in hidden.iter().skip(1) {
        let (path, value) = hide(&mut cart.params, effect, &mut rng)?;
        cart.also_hidden.push((effect, path, value));
    }
    Ok(cart)
}

/// `cart` in the experiment labs identify their rig with: the pendulum hanging at rest
/// (φ = π), no controller, a random binary command of ±0.3 V redrawn every 0.2 s from the
/// start (the cart runs to and fro, the pendulum swings), and an angle sensor that turns
/// (±20 rad, the thesis ADC's 2.7 mrad step) with a fall angle beyond it.
pub fn hanging_experiment(cart: &MysteryCart) -> MysteryCart {
    let mut hanging = cart.clone();
    let params = &mut hanging.params;
    params.controller.mode = crate::control::ControllerMode::Off;
    params.initial.angle_rad = std::f64::consts::PI;
    params.stick.fall_angle_rad = 20.0;
    params.interface.angle_range_rad = 20.0;
    params.interface.angle_step_rad = Some(2.7e-3);
    params.excitation.kind = crate::excitation::ExcitationKind::RandomBinary;
    params.excitation.amplitude_v = 0.3;
    params.excitation.start_secs = 0.0;
    params.excitation.hold_secs = 0.2;
    hanging
}

/// Simulates `cart` for `duration_secs` and writes what its interface recorded.
pub fn record_run(
    cart: &MysteryCart,
    seed: u64,
    duration_secs: f64,
) -> Result<Record, IdentifyError> {
    let mut simulation = Simulation::new(cart.params.clone(), seed)
        .map_err(|e| IdentifyError::Simulation(e.to_string()))?;
    let samples = simulation.run(duration_secs);
    if simulation.status().ended_at_secs().is_some() {
        return Err(IdentifyError::Simulation(format!(
            "the cart did not stay balanced: {}",
            simulation.status()
        )));
    }
    let params = &cart.params;
    let mut facts = std::collections::BTreeMap::new();
    let mut fact = |key: &str, value: String| {
        facts.insert(key.to_string(), value);
    };
    fact("stick_length_m", format!("{}", params.stick.length_m));
    fact(
        "sample_time_s",
        format!("{}", params.interface.sample_time_secs),
    );
    fact("cart_mass_kg", format!("{:.4}", params.cart.mass_kg));
    fact("stick_mass_kg", format!("{:.4}", params.stick.mass_kg));
    fact("source", "pendulab generate (a mystery cart)".into());
    // The interface where it is not the thesis's (a run with the pendulum hanging needs an
    // angle sensor that turns): a rig reading the file must know its ranges and steps.
    let thesis = crate::params::InterfaceParams::default();
    let interface = &params.interface;
    for (key, value, thesis_value) in [
        (
            "angle_range_rad",
            interface.angle_range_rad,
            thesis.angle_range_rad,
        ),
        (
            "position_range_m",
            interface.position_range_m,
            thesis.position_range_m,
        ),
        (
            "control_limit_v",
            interface.control_range_v,
            thesis.control_range_v,
        ),
    ] {
        if value != thesis_value {
            fact(key, format!("{value}"));
        }
    }
    for (key, step) in [
        ("control_step_v", interface.control_step_v),
        ("position_step_m", interface.position_step_m),
        ("angle_step_rad", interface.angle_step_rad),
    ] {
        if let Some(step) = step {
            fact(key, format!("{step}"));
        }
    }
    let rig = Record::rig_with_facts(&crate::rig::Rig::thesis(), &facts)
        .map_err(|e| IdentifyError::Simulation(e.to_string()))?;
    Ok(Record {
        rig,
        stick_length_m: params.stick.length_m,
        sample_time_secs: params.interface.sample_time_secs,
        cart_mass_kg: Some((params.cart.mass_kg * 1e4).round() / 1e4),
        stick_mass_kg: Some((params.stick.mass_kg * 1e4).round() / 1e4),
        facts,
        time_secs: samples.iter().map(|s| s.time_secs).collect(),
        control_v: samples.iter().map(|s| s.control_v).collect(),
        position_m: samples.iter().map(|s| s.measured_position_m).collect(),
        angle_rad: samples.iter().map(|s| s.measured_angle_rad).collect(),
        reference_m: (!params.controller.reference.is_zero()).then(|| {
            samples
                .iter()
                .map(|s| params.controller.reference.at(s.time_secs))
                .collect()
        }),
        state_feedback: stated_controller(params),
    })
}

/// The gains line a record states when its run was under state feedback, so that it can be
/// replayed (`crate::replay`); no line for the other laws, which the file format cannot state.
fn stated_controller(params: &Params) -> Vec<StatedGains> {
    let controller = &params.controller;
    if controller.mode != crate::control::ControllerMode::StateFeedback {
        return Vec::new();
    }
    let gains = &controller.state_feedback;
    vec![StatedGains {
        from_secs: 0.0,
        kx_v_per_m: gains.kx_v_per_m,
        kphi_v_per_rad: gains.kphi_v_per_rad,
        kxd_v_secs_per_m: gains.kxd_v_secs_per_m,
        kphid_v_secs_per_rad: gains.kphid_v_secs_per_rad,
        velocity_filter_secs: Some(gains.velocity_filter_secs),
        line: 0,
    }]
}

/// A mystery cart and its record of `duration_secs`. As an experimenter would, it turns the
/// excitation down (by a fifth, up to eight times, so that it stays as strong as the cart allows) while the cart does not stay
/// balanced: a cart whose tires slip falls under the full excitation.
pub fn generate(
    hidden: Option<EffectId>,
    seed: u64,
    duration_secs: f64,
) -> Result<(MysteryCart, Record), IdentifyError> {
    record_turning_down(mystery_params(hidden, seed)?, seed, duration_secs)
}

/// [`generate`] with the hidden effect's strength `factor` times the one drawn from its
/// typical range (its partners following at the default ratio): carts far from the typical,
/// for the strength-recovery tests.
pub fn generate_scaled(
    hidden: EffectId,
    seed: u64,
    duration_secs: f64,
    factor: f64,
) -> Result<(MysteryCart, Record), IdentifyError> {
    let mut cart = mystery_params(Some(hidden), seed)?;
    scale_strength(&mut cart, hidden, factor)?;
    record_turning_down(cart, seed, duration_secs)
}

/// Multiplies the strength parameter of `effect`, one that `cart` hides, by `factor` (its
/// partners following at the default ratio, as the strength's `write` moves them), and the
/// cart's answer ([`MysteryCart::strength`] or
/// [`MysteryCart::also_hidden`]) with it.
pub fn scale_strength(
    cart: &mut MysteryCart,
    effect: EffectId,
    factor: f64,
) -> Result<(), IdentifyError> {
    let Some(strength) = effect.spec().strength else {
        return Err(IdentifyError::NotACandidate(effect.id().into()));
    };
    let param = strength.param;
    let value = (param.read)(&cart.params.effects) * factor;
    (param.write)(&mut cart.params.effects, value);
    let value = (param.read)(&cart.params.effects);
    if cart.hidden == Some(effect) {
        cart.strength = Some((param.path.to_string(), value));
    }
    for (_, _, also) in cart.also_hidden.iter_mut().filter(|(e, _, _)| *e == effect) {
        *also = value;
    }
    Ok(())
}

/// [`generate`] of a cart hiding every effect of `hidden` ([`mystery_params_hiding`]).
pub fn generate_hiding(
    hidden: &[EffectId],
    seed: u64,
    duration_secs: f64,
) -> Result<(MysteryCart, Record), IdentifyError> {
    record_turning_down(mystery_params_hiding(hidden, seed)?, seed, duration_secs)
}

/// Records `cart` for `duration_secs`, turning its excitation down by a fifth (up to eight
/// times) while it does not stay balanced; the cart as recorded, or the last attempt's error.
pub fn record_turning_down(
    mut cart: MysteryCart,
    seed: u64,
    duration_secs: f64,
) -> Result<(MysteryCart, Record), IdentifyError> {
    let mut attempt = 0;
    loop {
        match record_run(&cart, seed, duration_secs) {
            Ok(record) => return Ok((cart, record)),
            Err(error) if attempt >= 8 => return Err(error),
            Err(_) => {
                attempt += 1;
                cart.params.excitation.amplitude_v *= 0.8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bundled_carts_secret_is_a_candidate_or_none_and_each_is_another() {
        let secrets: Vec<Option<EffectId>> =
            MYSTERY_SEEDS.iter().map(|&s| mystery_hidden(s)).collect();
        for secret in secrets.iter().flatten() {
            assert!(MYSTERY_SECRETS.contains(secret), "{secret}");
        }
        let mut distinct = secrets.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), secrets.len(), "{secrets:?}");
        // The secret follows from the seed alone: the same seed, the same secret.
        assert_eq!(mystery_hidden(11), mystery_hidden(11));
        let spread: std::collections::BTreeSet<_> = (0..200).map(mystery_hidden).collect();
        assert_eq!(
            spread.len(),
            MYSTERY_SECRETS.len() + 1,
            "every secret and none occur"
        );
    }
}
