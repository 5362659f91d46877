//! What a gray-box fit may move ([`super::fit`]): a free parameter with its bounds and scale
//! ([`FreeParam`]), the white-box parameters a rig leaves to estimate ([`white_box_free`]: its
//! uncertain facts within their ranges, the motor's unknowns within a factor of their
//! estimates), and each effect's strength with the bounds of its specification, widened for a
//! rig bigger than the thesis's cart ([`effect_free_on`]).

use crate::effects::{Absent, EffectId, ParamSpec, Strength};
use crate::params::Params;
use crate::rig::Rig;

use super::IdentifyError;

/// One parameter a fit may move: where it lives, its bounds, and its scale.
#[derive(Clone, Copy)]
pub struct FreeParam {
    /// Dotted path of the parameter (see [`Params::get`]); a tied partner follows it.
    pub path: &'static str,
    pub unit: &'static str,
    pub lo: f64,
    pub hi: f64,
    /// Search in log p (parameters spanning decades); otherwise in p.
    pub log: bool,
    access: Access,
}

/// Where a free parameter is read and written: in the parameters, or an effect's strength
/// (with its partners, and where it leaves the effect absent) as its specification says.
#[derive(Clone, Copy)]
enum Access {
    Params(fn(&Params) -> f64, fn(&mut Params, f64)),
    Effect(ParamSpec, Absent),
}

impl std::fmt::Debug for FreeParam {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} [{}, {}] {}", self.path, self.lo, self.hi, self.unit)
    }
}

impl FreeParam {
    /// An effect's strength as its specification states it: the parameter, its unit and
    /// the bounds a fit searches.
    pub fn of_strength(strength: &Strength) -> Self {
        let (lo, hi) = strength.fit_bounds;
        FreeParam {
            path: strength.param.path,
            unit: strength.param.unit,
            lo,
            hi,
            log: strength.fit_log,
            access: Access::Effect(strength.param, strength.absent),
        }
    }

    /// Whether this is an effect's strength (not a white-box parameter of the rig).
    pub fn is_effect_strength(&self) -> bool {
        matches!(self.access, Access::Effect(..))
    }

    /// The value at which the effect this strength sets is nearest to absent within the
    /// bounds: the upper bound for a grip ([`Absent::AtUpperBound`]), else zero where the
    /// bounds hold it (an offset, a push), else the bound nearest zero. Meant for a strength;
    /// a white-box parameter, which has no "off", gets the same zero-or-nearest rule.
    pub fn off_value(&self) -> f64 {
        match self.access {
            Access::Effect(_, Absent::AtUpperBound) => self.hi,
            _ if self.lo <= 0.0 && self.hi >= 0.0 => 0.0,
            _ if self.lo.abs() < self.hi.abs() => self.lo,
            _ => self.hi,
        }
    }

    /// Whether a search can start from [`FreeParam::off_value`]: not where the effect is
    /// absent over a whole range ([`Absent::AtUpperBound`]: a grip the run never exceeds,
    /// where the cost is flat in the strength and the search could not leave it).
    pub fn off_is_a_start(&self) -> bool {
        !matches!(self.access, Access::Effect(_, Absent::AtUpperBound))
    }

    pub fn value(&self, params: &Params) -> f64 {
        match self.access {
            Access::Params(read, _) => read(params),
            Access::Effect(param, _) => (param.read)(&params.effects),
        }
    }

    pub fn set(&self, params: &mut Params, value: f64) {
        let value = value.clamp(self.lo, self.hi);
        match self.access {
            Access::Params(_, write) => write(params, value),
            Access::Effect(param, _) => (param.write)(&mut params.effects, value),
        }
    }

    pub(super) fn search_of(&self, value: f64) -> f64 {
        let fraction = if self.log {
            (value.max(self.lo).ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (value - self.lo) / (self.hi - self.lo)
        };
        let fraction = fraction.clamp(1e-3, 1.0 - 1e-3);
        (fraction / (1.0 - fraction)).ln()
    }

    pub(super) fn value_of(&self, u: f64) -> f64 {
        self.at_fraction(1.0 / (1.0 + (-u).exp()))
    }

    /// The value `fraction` (0 to 1) of the way from `lo` to `hi`, in log p or in p.
    pub fn at_fraction(&self, fraction: f64) -> f64 {
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * fraction).exp()
        } else {
            self.lo + (self.hi - self.lo) * fraction
        }
    }

    /// dp/du at u.
    pub(super) fn slope(&self, u: f64) -> f64 {
        let fraction = 1.0 / (1.0 + (-u).exp());
        let dfraction = fraction * (1.0 - fraction);
        if self.log {
            self.value_of(u) * (self.hi.ln() - self.lo.ln()) * dfraction
        } else {
            (self.hi - self.lo) * dfraction
        }
    }
}

macro_rules! free {
    // A parameter read and written through a getter and a setter (a derived or optional
    // value, or one stored inverted).
    ($path:literal, $unit:literal, $lo:expr, $hi:expr, $log:expr, $get:expr, $set:expr) => {
        FreeParam {
            path: $path,
            unit: $unit,
            lo: $lo,
            hi: $hi,
            log: $log,
            access: Access::Params($get, $set),
        }
    };
    // A parameter that is a field of the parameters, read and written in place.
    ($path:literal, $unit:literal, $lo:expr, $hi:expr, $log:expr, |$p:ident| $field:expr) => {
        free!(
            $path,
            $unit,
            $lo,
            $hi,
            $log,
            |$p: &Params| $field,
            |$p: &mut Params, value: f64| $field = value
        )
    };
}

/// A rig fact the gray-box fit may estimate: its key, where it lives in the parameters, its
/// unit, and whether it is searched in log p.
struct FittableFact {
    key: &'static str,
    param: FreeParam,
}

/// The rig facts a fit may estimate, with their places in the parameters: the facts that set
/// the dynamics, [`crate::rig::ESTIMABLE_KEYS`] (sample time, quanta, ranges and limits are
/// the interface's and known).
fn fittable_facts() -> Vec<FittableFact> {
    let fact = |key: &'static str, param: FreeParam| FittableFact { key, param };
    vec![
        fact(
            "cart_mass_kg",
            free!("cart.mass_kg", "kg", 0.0, 0.0, false, |p| p.cart.mass_kg),
        ),
        fact(
            "stick_mass_kg",
            free!("stick.mass_kg", "kg", 0.0, 0.0, false, |p| p.stick.mass_kg),
        ),
        fact(
            "stick_length_m",
            free!("stick.length_m", "m", 0.0, 0.0, false, |p| p.stick.length_m),
        ),
        fact(
            "stick_com_m",
            free!(
                "stick.com_m",
                "m",
                0.0,
                0.0,
                false,
                |p| p.stick.com_from_pivot_m(),
                |p, value| p.stick.com_m = Some(value)
            ),
        ),
        fact(
            "stick_inertia_com_kg_m2",
            free!(
                "stick.inertia_com_kg_m2",
                "kg m²",
                0.0,
                0.0,
                false,
                |p| p.stick.inertia_about_com_kg_m2(),
                |p, value| p.stick.inertia_com_kg_m2 = Some(value)
            ),
        ),
        fact(
            "motor_resistance_ohm",
            free!(
                "motor.armature_resistance_ohm",
                "Ω",
                0.0,
                0.0,
                false,
                |p| p.motor.armature_resistance_ohm
            ),
        ),
        fact(
            "motor_torque_constant_nm_per_a",
            free!(
                "motor.torque_constant_nm_per_a",
                "N m/A",
                0.0,
                0.0,
                false,
                |p| p.motor.torque_constant_nm_per_a
            ),
        ),
        fact(
            "motor_back_emf_v_s_per_rad",
            free!(
                "motor.back_emf_v_s_per_rad",
                "V s/rad",
                0.0,
                0.0,
                false,
                |p| p.motor.back_emf_constant_v_s_per_rad(),
                |p, value| p.motor.back_emf_v_s_per_rad = Some(value)
            ),
        ),
        fact(
            "motor_inertia_kg_m2",
            free!("motor.rotor_inertia_kg_m2", "kg m²", 0.0, 0.0, true, |p| p
                .motor
                .rotor_inertia_kg_m2),
        ),
        fact(
            "motor_inductance_h",
            free!("motor.armature_inductance_h", "H", 0.0, 0.0, true, |p| p
                .motor
                .armature_inductance_h),
        ),
        fact(
            "gear_ratio",
            free!(
                "motor.gear_ratio",
                "motor turns per wheel turn",
                0.0,
                0.0,
                false,
                |p| 1.0 / p.motor.gear_ratio,
                |p, value| p.motor.gear_ratio = 1.0 / value
            ),
        ),
        fact(
            "wheel_radius_m",
            free!("motor.wheel_radius_m", "m", 0.0, 0.0, false, |p| p
                .motor
                .wheel_radius_m),
        ),
        fact(
            "driver_gain",
            free!("motor.driver_gain", "V/V", 0.0, 0.0, true, |p| p
                .motor
                .driver_gain),
        ),
    ]
}

/// Factors within which the white-box parameters no rig states are searched, around the
/// simulator's estimates (section 4.4 took them from the literature or estimated them):
/// the driver gain K_c within a factor of 4 (the thesis's K_f of about 4/3 m/(V s) is itself
/// a rough figure), the motor's viscous friction f within 100 (bearings and brushes vary by
/// decades).
const UNSTATED_DRIVER_GAIN_FACTOR: f64 = 4.0;
const VISCOUS_FRICTION_FACTOR: f64 = 100.0;

/// The range of a rotor inertia no rig states, as the mass it puts at the wheel or pinion,
/// J (G / r)², over the rig's moving mass (cart and pendulum): from a thousandth to a hundred
/// times. Small motors' armatures are 1e-7 to 1e-5 kg m² and a 100 W motor's 1e-4 (makers'
/// catalogues), and a gearbox multiplies them by G² at the motor side (its own gears add more):
/// the thesis's worm puts its 1.3e-6 kg m² rotor at about 1.1 kg, twice its cart, and a
/// 3.7:1 gearbox on an 18 mm pinion puts 1e-4 kg m² at 4 kg. A range set by the rig's own
/// masses, not by the thesis's motor.
const UNSTATED_REFLECTED_MASS_RATIO: (f64, f64) = (1e-3, 100.0);

/// The white-box parameters a fit estimates for a record of `rig`: every fact the rig states
/// with an uncertainty, within it; the driver gain and the rotor inertia when the rig does not
/// state them, within the ranges above; and always the motor's viscous friction f (no rig
/// states it). Together they set the position model's K_f and τ_f (eq. 4.20, 4.22). A fact
/// stated without an uncertainty is known and stays. The bounds are around the rig's own
/// values ([`Rig::model`]), not the thesis cart's.
pub fn white_box_free(rig: &Rig) -> Vec<FreeParam> {
    let model = rig.model().unwrap_or_default();
    let mut free = Vec::new();
    for FittableFact { key, mut param } in fittable_facts() {
        let value = param.value(&model);
        let bounds = match rig.fact(key) {
            Some(fact) => fact
                .uncertainty
                .map(|uncertainty| uncertainty.bounds(value)),
            None => match key {
                "driver_gain" => Some((
                    value / UNSTATED_DRIVER_GAIN_FACTOR,
                    value * UNSTATED_DRIVER_GAIN_FACTOR,
                )),
                "motor_inertia_kg_m2" => {
                    let moving_kg = model.cart.mass_kg + model.stick.mass_kg;
                    let per_reflected_kg = model.motor.travel_per_motor_rad_m().powi(2);
                    let (lo, hi) = UNSTATED_REFLECTED_MASS_RATIO;
                    Some((
                        (lo * moving_kg * per_reflected_kg).min(value),
                        (hi * moving_kg * per_reflected_kg).max(value),
                    ))
                }
                _ => None,
            },
        };
        let Some((lo, hi)) = bounds else {
            continue;
        };
        // A physical parameter stays positive: at least a thousandth of its value.
        param.lo = lo.max(1e-3 * value);
        param.hi = hi.max(param.lo * (1.0 + 1e-9));
        param.log = param.log || param.hi > 10.0 * param.lo;
        free.push(param);
    }
    let viscous = model.motor.viscous_friction_nm_s_per_rad.max(1e-9);
    free.push(free!(
        "motor.viscous_friction_nm_s_per_rad",
        "N m s/rad",
        viscous / VISCOUS_FRICTION_FACTOR,
        viscous * VISCOUS_FRICTION_FACTOR,
        true,
        |p| p.motor.viscous_friction_nm_s_per_rad
    ));
    free
}

/// The parameter that sets an effect's strength, with the bounds its specification gives
/// (wide around what the thesis reports; [`crate::effects::spec`]). Partners move with it at
/// the default ratio (static 1.5 times sliding Coulomb friction, pivot stiction twice its
/// Coulomb torque, sliding tire friction 0.75 of static).
pub fn effect_free(effect: EffectId) -> Result<Vec<FreeParam>, IdentifyError> {
    match &effect.spec().strength {
        Some(strength) => Ok(vec![FreeParam::of_strength(strength)]),
        None => Err(IdentifyError::NotACandidate(effect.id().into())),
    }
}

/// `model` with `effects` switched on, and what a fit of it to a record of `rig` moves: each
/// effect's strength ([`effect_free_on`], in the order given), then the rig's white-box
/// parameters ([`white_box_free`]).
pub fn with_effects(
    model: &Params,
    effects: &[EffectId],
    rig: &Rig,
) -> Result<(Params, Vec<FreeParam>), IdentifyError> {
    let mut model = model.clone();
    let mut free = Vec::new();
    for &effect in effects {
        model.effects.set_enabled(effect, true);
        free.extend(effect_free_on(effect, &model)?);
    }
    free.extend(white_box_free(rig));
    Ok((model, free))
}

/// The largest friction coefficient a drive's friction force is searched up to on a rig
/// heavier than the thesis's cart: a dry contact of steel or plastic parts is 0.1 to 0.5 (any
/// engineering handbook's table of friction coefficients); the bound is twice the top of that,
/// so that a search does not end on it for a cart whose guides bind.
pub const FRICTION_COEFFICIENT_BOUND: f64 = 1.0;

/// The largest offset voltage of a driver a constant force is searched up to, as a share of the
/// command's limit: 10 % (an amplifier's offset, uncalibrated, is a few per cent of its range;
/// the bound has room above that, since a search near its bound slows as the logistic flattens).
pub const OFFSET_SHARE_OF_LIMIT: f64 = 0.1;

/// [`effect_free`] for a model of a given rig: the specification's bounds, which suit the
/// thesis's cart, widened where the rig is bigger: a friction force (N) up to a friction
/// coefficient of [`FRICTION_COEFFICIENT_BOUND`] times the rig's weight (m_c + m_p) g, a signed
/// force (an offset) up to that or the force of [`OFFSET_SHARE_OF_LIMIT`] of the command's limit
/// through the model's drive at standstill, whichever is larger, a voltage (V) in proportion to
/// the command's limit over the thesis's 1.5 V, and a delay (s) up to three samples. A rig
/// the size of the thesis's keeps the specification's bounds; the pivot's torques and the
/// ratios stay.
pub fn effect_free_on(effect: EffectId, model: &Params) -> Result<Vec<FreeParam>, IdentifyError> {
    let mut free = effect_free(effect)?;
    let weight_n = (model.cart.mass_kg + model.stick.mass_kg) * crate::params::GRAVITY_M_PER_S2;
    let thesis_limit_v = crate::params::InterfaceParams::default().control_range_v;
    // The drive's force per volt of command at standstill, N/V: c₁ = g_d K_m / (R_a G r_w)
    // (eq. 4.11 with the motor at rest).
    let motor = &model.motor;
    let stall_n_per_v = motor.driver_gain * motor.torque_constant_nm_per_a
        / (motor.armature_resistance_ohm * motor.travel_per_motor_rad_m());
    for param in &mut free {
        let widened_hi = match param.unit {
            // A signed force is an offset (a rail not level, a cable, the driver's offset
            // voltage), not a friction: up to the larger of the two.
            "N" if param.lo < 0.0 => (FRICTION_COEFFICIENT_BOUND * weight_n)
                .max(OFFSET_SHARE_OF_LIMIT * model.interface.control_range_v * stall_n_per_v),
            "N" => FRICTION_COEFFICIENT_BOUND * weight_n,
            "V" => param.hi * model.interface.control_range_v / thesis_limit_v,
            "s" => 3.0 * model.interface.sample_time_secs,
            _ => param.hi,
        };
        param.hi = param.hi.max(widened_hi);
        // A signed strength (a constant force, a zero error) is searched both ways alike.
        if param.lo < 0.0 {
            param.lo = param.lo.min(-param.hi);
        }
    }
    Ok(free)
}

/// How far the observer's noise levels are searched either side of their stated defaults (see
/// [`super::observer`]): three decades, as [`super::predict::fit_noise`]'s grid.
const OBSERVER_NOISE_FACTOR: f64 = 1e3;

/// The observer's two process noise levels (the force on the cart, N, and the torque at the
/// pivot, N m) as free parameters, searched in log within a factor of 1000 of the
/// defaults the model's masses give: what a prediction-error fit moves besides the physics,
/// since they set the observer's gain.
pub fn observer_noise_free(model: &Params) -> [FreeParam; 2] {
    let mut stated = model.clone();
    stated.estimation = Default::default();
    let (force_n, torque_nm) = super::observer::process_noise_levels(&stated);
    let level = |path, unit, default: f64, access| FreeParam {
        path,
        unit,
        lo: default / OBSERVER_NOISE_FACTOR,
        hi: default * OBSERVER_NOISE_FACTOR,
        log: true,
        access,
    };
    [
        level(
            "estimation.cart_force_noise_n",
            "N",
            force_n,
            Access::Params(
                |p| super::observer::process_noise_levels(p).0,
                |p, value| p.estimation.cart_force_noise_n = Some(value),
            ),
        ),
        level(
            "estimation.pivot_torque_noise_nm",
            "N m",
            torque_nm,
            Access::Params(
                |p| super::observer::process_noise_levels(p).1,
                |p, value| p.estimation.pivot_torque_noise_nm = Some(value),
            ),
        ),
    ]
}
