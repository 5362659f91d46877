//! One specification per effect, and the one list of them ([`SPECS`]): its id and name, its
//! physics in plain words with the thesis section, the parameter that sets its strength (unit,
//! the range a plausible cart has, the bounds a fit searches, how its partners follow) and the
//! parameters the app offers as sliders (range, and the rule that keeps the effect valid).
//! The fit, the mystery-cart generator, the diagnosis's candidates, the app's sliders and the
//! `pendulab effects` listing all read it; defaults are [`Effects::default`]'s.

use std::ops::RangeInclusive;

use super::id::EffectId;
use super::kinds::Effects;
use crate::check::by_name;
use crate::error::ParamError;

/// One parameter of an effect, as a slider or a fit moves it.
#[derive(Clone, Copy)]
pub struct ParamSpec {
    /// The dotted path (see [`crate::params::Params::get`]).
    pub path: &'static str,
    /// The unit, as written after a value ("" for a ratio).
    pub unit: &'static str,
    pub read: fn(&Effects) -> f64,
    /// Sets the parameter and whatever must follow it for the effect to stay valid.
    pub write: fn(&mut Effects, f64),
}

impl std::fmt::Debug for ParamSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.path, self.unit)
    }
}

/// Where an effect's strength leaves it nearest to absent, within the bounds a fit searches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Absent {
    /// At zero, or at the bound nearest zero: a play, a friction, a delay, an offset.
    NearZero,
    /// At the upper bound: a coefficient of grip, whose effect (the slip) fades as it grows
    /// and is gone once the grip exceeds what the run ever asks of it.
    AtUpperBound,
}

/// The parameter that sets an effect's strength: what a fit estimates and a mystery cart
/// draws.
#[derive(Clone, Copy, Debug)]
pub struct Strength {
    /// Its `write` moves the partners at their default ratio (the static friction 1.5 times
    /// the sliding, say), so that one number sets the effect.
    pub param: ParamSpec,
    /// Where a plausible cart of the thesis's kind has it, away from "off": a mystery cart
    /// draws its strength uniformly from here (in magnitude, with a random sign when
    /// `signed`).
    pub typical: (f64, f64),
    pub signed: bool,
    /// The bounds a fit searches, wide around the typical range.
    pub fit_bounds: (f64, f64),
    /// Search in log p (a strength spanning decades); otherwise in p.
    pub fit_log: bool,
    /// Whether a bundled mystery cart, a cart of the thesis's kind, may hide it.
    pub mystery: bool,
    /// Where in `fit_bounds` the effect is nearest to absent (a diagnosis's "off").
    pub absent: Absent,
}

/// A parameter the app offers as a slider.
#[derive(Clone, Copy, Debug)]
pub struct Slider {
    /// Its text beside the slider, with the unit.
    pub label: &'static str,
    pub param: ParamSpec,
    pub range: (f64, f64),
}

impl Slider {
    pub fn range(&self) -> RangeInclusive<f64> {
        self.range.0..=self.range.1
    }
}

/// Everything that is said once about an effect.
#[derive(Clone, Copy, Debug)]
pub struct EffectSpec {
    pub effect: EffectId,
    /// The stable id of the CLI and the file formats.
    pub id: &'static str,
    /// The name in words, as the app and prose write it.
    pub label: &'static str,
    /// One line of physics, with the thesis section that describes it.
    pub physics: &'static str,
    /// `None` for the interface's known properties (quantization, sensor noise), which are
    /// always in a model and never a diagnosis's candidate.
    pub strength: Option<Strength>,
    /// For one of two kinds of an effect: the effect without which it behaves as the other
    /// kind (the play before the worm is the play after it unless the worm self-locks). A
    /// diagnosis tries it only on a model that has that effect.
    pub distinct_only_with: Option<EffectId>,
    pub sliders: &'static [Slider],
}

/// A plain parameter: read and written as it is.
macro_rules! param {
    ($path:literal, $unit:literal, |$e:ident| $field:expr) => {
        ParamSpec {
            path: $path,
            unit: $unit,
            read: |$e: &Effects| $field,
            write: |$e: &mut Effects, value: f64| $field = value,
        }
    };
}

/// effects.dead_zone.threshold_v, a strength and a slider alike.
const DEAD_ZONE_THRESHOLD: ParamSpec = param!("effects.dead_zone.threshold_v", "V", |e| e
    .dead_zone
    .threshold_v);

/// effects.backlash.play_m, a strength and a slider alike.
const BACKLASH_PLAY: ParamSpec = param!("effects.backlash.play_m", "m", |e| e.backlash.play_m);

/// The play's strength, the same at either of its places; a bundled mystery cart, of the
/// thesis's kind, may hide the play at the worm's mesh.
const BACKLASH_STRENGTH: Strength = Strength {
    param: BACKLASH_PLAY,
    typical: (0.8e-3, 2.5e-3),
    signed: false,
    fit_bounds: (5e-5, 5e-3),
    fit_log: true,
    mystery: true,
    absent: Absent::NearZero,
};

/// effects.angle_offset.offset_rad, a strength and a slider alike.
const ANGLE_OFFSET: ParamSpec = param!("effects.angle_offset.offset_rad", "rad", |e| e
    .angle_offset
    .offset_rad);

/// effects.battery_sag.internal_resistance_ohm: the strength of the battery's sag behind
/// either kind of driver (one battery, `battery_sag` and `battery_sag_pwm`).
const BATTERY_RESISTANCE: ParamSpec =
    param!("effects.battery_sag.internal_resistance_ohm", "Ω", |e| e
        .battery_sag
        .internal_resistance_ohm);

/// effects.input_delay.delay_secs, a strength and a slider alike.
const INPUT_DELAY: ParamSpec = param!("effects.input_delay.delay_secs", "s", |e| e
    .input_delay
    .delay_secs);

/// effects.constant_force.force_n, a strength and a slider alike.
const CONSTANT_FORCE: ParamSpec = param!("effects.constant_force.force_n", "N", |e| e
    .constant_force
    .force_n);

/// Every effect, in the order of [`EffectId::ALL`].
pub const SPECS: [EffectSpec; 14] = [
    EffectSpec {
        effect: EffectId::DeadZone,
        id: "dead_zone",
        label: "dead zone",
        physics: "the motor does not move the cart below a control voltage (section 3.4)",
        strength: Some(Strength {
            param: DEAD_ZONE_THRESHOLD,
            typical: (0.06, 0.2),
            signed: false,
            fit_bounds: (0.005, 0.5),
            fit_log: true,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "dead zone (V)",
            param: DEAD_ZONE_THRESHOLD,
            range: (0.0, 0.5),
        }],
    },
    EffectSpec {
        effect: EffectId::Backlash,
        id: "backlash",
        label: "backlash",
        physics: "play between the worm and the gear: the motor runs free on each reversal, \
                  then the worm strikes the gear with a torque peak (section 3.6, Figure 3.5)",
        strength: Some(BACKLASH_STRENGTH),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "backlash play (m)",
            param: BACKLASH_PLAY,
            range: (0.0, 3e-3),
        }],
    },
    EffectSpec {
        effect: EffectId::BacklashBeforeWorm,
        id: "backlash_before_worm",
        label: "backlash before the worm",
        physics: "play between the motor and a self-locking worm: the worm holds the wheels \
                  while the motor crosses the play, so the cart stops each time the motor lets \
                  go and cannot be pushed across the play (section 3.6)",
        strength: Some(Strength {
            mystery: false,
            ..BACKLASH_STRENGTH
        }),
        distinct_only_with: Some(EffectId::WormSelfLocking),
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::WormSelfLocking,
        id: "worm_self_locking",
        label: "worm self-locking",
        physics: "the load cannot drive the worm back: when the motor stops driving, the wheels \
                  are blocked and stop abruptly (section 3.6)",
        strength: Some(Strength {
            param: param!("effects.worm_self_locking.back_drive_efficiency", "", |e| e
                .worm_self_locking
                .back_drive_efficiency),
            typical: (-0.8, -0.3),
            signed: false,
            fit_bounds: (-0.95, -0.02),
            fit_log: false,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::TireSlip,
        id: "tire_slip",
        label: "tire slip",
        physics: "traction limited by static and sliding friction times the tire load, lower at \
                  higher speed; the wheel encoder leaves the true position (eq. 3.3, 3.4, Fig. \
                  3.4)",
        strength: Some(Strength {
            // The sliding coefficient follows at 0.75 of the static one, the defaults' ratio.
            param: ParamSpec {
                path: "effects.tire_slip.static_friction_coefficient",
                unit: "",
                read: |e| e.tire_slip.static_friction_coefficient,
                write: |e, value| {
                    e.tire_slip.static_friction_coefficient = value;
                    e.tire_slip.sliding_friction_coefficient = 0.75 * value;
                },
            },
            typical: (0.6, 0.8),
            signed: false,
            fit_bounds: (0.05, 1.5),
            fit_log: true,
            mystery: true,
            // The slip fades as the grip grows: off is the most grip searched.
            absent: Absent::AtUpperBound,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "tire μ static",
            // The sliding coefficient stays at most the static one.
            param: ParamSpec {
                path: "effects.tire_slip.static_friction_coefficient",
                unit: "",
                read: |e| e.tire_slip.static_friction_coefficient,
                write: |e, value| {
                    let slip = &mut e.tire_slip;
                    slip.static_friction_coefficient = value;
                    slip.sliding_friction_coefficient =
                        slip.sliding_friction_coefficient.min(value);
                },
            },
            range: (0.1, 1.5),
        }],
    },
    EffectSpec {
        effect: EffectId::CoulombFriction,
        id: "coulomb_friction",
        label: "Coulomb friction",
        physics: "constant friction with stiction opposing the drive's motion (section 3.6)",
        strength: Some(Strength {
            // The breakaway force follows at 1.5 times the sliding one, the defaults' ratio.
            param: ParamSpec {
                path: "effects.coulomb_friction.sliding_force_n",
                unit: "N",
                read: |e| e.coulomb_friction.sliding_force_n,
                write: |e, value| {
                    e.coulomb_friction.sliding_force_n = value;
                    e.coulomb_friction.static_force_n = 1.5 * value;
                },
            },
            typical: (0.3, 0.9),
            signed: false,
            fit_bounds: (0.01, 4.0),
            fit_log: true,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::PivotFriction,
        id: "pivot_friction",
        label: "pivot friction",
        physics: "stiction and Stribeck friction at the stick's pivot, a source of limit cycles \
                  (section 3.6, Figure 3.6)",
        strength: Some(Strength {
            // The stiction follows at twice the Coulomb torque, the defaults' ratio.
            param: ParamSpec {
                path: "effects.pivot_friction.coulomb_torque_nm",
                unit: "N m",
                read: |e| e.pivot_friction.coulomb_torque_nm,
                write: |e, value| {
                    e.pivot_friction.coulomb_torque_nm = value;
                    e.pivot_friction.static_torque_nm = 2.0 * value;
                },
            },
            // Ten to fifty times the thesis's own pivot (its 1e-4 N m hardly shows through an
            // 8-bit angle sensor): the mystery carts' pivots are stiff enough to find.
            typical: (2e-3, 5e-3),
            signed: false,
            fit_bounds: (1e-5, 3e-2),
            fit_log: true,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "pivot stiction (N m)",
            // The Coulomb torque stays at most the stiction.
            param: ParamSpec {
                path: "effects.pivot_friction.static_torque_nm",
                unit: "N m",
                read: |e| e.pivot_friction.static_torque_nm,
                write: |e, value| {
                    let pivot = &mut e.pivot_friction;
                    pivot.static_torque_nm = value;
                    pivot.coulomb_torque_nm = pivot.coulomb_torque_nm.min(value);
                },
            },
            range: (0.0, 0.03),
        }],
    },
    EffectSpec {
        effect: EffectId::AngleOffset,
        id: "angle_offset",
        label: "angle zero error",
        physics: "the angle sensor's zero error, with optional slow drift, makes the cart wander \
                  (chapter 3, section 3.3)",
        strength: Some(Strength {
            param: ANGLE_OFFSET,
            typical: (0.006, 0.02),
            signed: true,
            fit_bounds: (-0.06, 0.06),
            fit_log: false,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "angle zero error (rad)",
            param: ANGLE_OFFSET,
            range: (-0.03, 0.03),
        }],
    },
    EffectSpec {
        effect: EffectId::BatterySag,
        id: "battery_sag",
        label: "battery sag (linear)",
        physics: "batteries with internal resistance behind a linear driver: the motor gets \
                  the command while the battery's terminal voltage E - R_i |i| allows, so the \
                  drop shows near the command's ceiling (section 9.2)",
        strength: Some(Strength {
            param: BATTERY_RESISTANCE,
            typical: (1.5, 4.0),
            signed: false,
            fit_bounds: (0.05, 10.0),
            fit_log: true,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::BatterySagPwm,
        id: "battery_sag_pwm",
        label: "battery sag (PWM)",
        physics: "batteries with internal resistance behind a PWM chopper: the motor gets the \
                  duty cycle times the sagging battery voltage, u = d E - R_i d² i, so the \
                  drop shows at every command, not only at the ceiling (section 9.2)",
        strength: Some(Strength {
            param: BATTERY_RESISTANCE,
            typical: (1.5, 4.0),
            signed: false,
            fit_bounds: (0.05, 10.0),
            fit_log: true,
            mystery: false,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::Quantization,
        id: "quantization",
        label: "quantization",
        physics: "8-bit interface: angle ADC over ±0.349 rad, position counter over ±1 m, control \
                  DAC over ±1.5 V (section 2.4)",
        strength: None,
        distinct_only_with: None,
        sliders: &[],
    },
    EffectSpec {
        effect: EffectId::SensorNoise,
        id: "sensor_noise",
        label: "sensor noise",
        physics: "white Gaussian noise on the angle signal (section 2.2.1)",
        strength: None,
        distinct_only_with: None,
        sliders: &[Slider {
            label: "angle noise (rad)",
            param: param!("effects.sensor_noise.angle_std_rad", "rad", |e| e
                .sensor_noise
                .angle_std_rad),
            range: (0.0, 0.01),
        }],
    },
    EffectSpec {
        effect: EffectId::InputDelay,
        id: "input_delay",
        label: "input delay",
        physics: "computation and transport delay of the controller output (section 2.5)",
        strength: Some(Strength {
            param: INPUT_DELAY,
            typical: (4e-3, 12e-3),
            signed: false,
            fit_bounds: (2e-4, 3e-2),
            fit_log: true,
            mystery: true,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "output delay (s)",
            param: INPUT_DELAY,
            range: (0.0, 0.05),
        }],
    },
    EffectSpec {
        effect: EffectId::ConstantForce,
        id: "constant_force",
        label: "constant force",
        physics: "a constant push on the cart along the rail: a rail not level, a cable's pull or \
                  the driver's offset voltage (a rig's effect; the thesis's cart has none)",
        strength: Some(Strength {
            param: CONSTANT_FORCE,
            // The thesis's cart a degree or two off level: 0.5 kg g sin(0.6° to 2.3°).
            typical: (0.05, 0.2),
            signed: true,
            fit_bounds: (-1.0, 1.0),
            fit_log: false,
            mystery: false,
            absent: Absent::NearZero,
        }),
        distinct_only_with: None,
        sliders: &[Slider {
            label: "constant force (N)",
            param: CONSTANT_FORCE,
            range: (-1.0, 1.0),
        }],
    },
];

/// Whether `spec` is a diagnosis candidate (it has a strength) and, with `mystery_only`,
/// one a bundled mystery cart may hide.
const fn selected(spec: &EffectSpec, mystery_only: bool) -> bool {
    match &spec.strength {
        Some(strength) => !mystery_only || strength.mystery,
        None => false,
    }
}

/// How many effects of [`SPECS`] are [`selected`].
const fn count_selected(mystery_only: bool) -> usize {
    let mut count = 0;
    let mut k = 0;
    while k < SPECS.len() {
        if selected(&SPECS[k], mystery_only) {
            count += 1;
        }
        k += 1;
    }
    count
}

/// The effects of [`SPECS`] that are [`selected`], in its order; `N` is their count.
const fn select<const N: usize>(mystery_only: bool) -> [EffectId; N] {
    let mut out = [EffectId::DeadZone; N];
    let (mut k, mut n) = (0, 0);
    while k < SPECS.len() {
        if selected(&SPECS[k], mystery_only) {
            out[n] = SPECS[k].effect;
            n += 1;
        }
        k += 1;
    }
    out
}

/// The effects a bundled mystery cart may hide: the candidates of a cart of the thesis's kind,
/// in the order of [`SPECS`].
pub const MYSTERY_SECRETS: [EffectId; count_selected(true)] = select(true);

/// The effects a diagnosis tries: those with a strength, in the order of [`SPECS`].
/// Quantization and sensor noise are known properties of the interface, always in the model.
pub const CANDIDATES: [EffectId; count_selected(false)] = select(false);

impl EffectId {
    /// The effect's specification.
    pub fn spec(self) -> &'static EffectSpec {
        &SPECS[self as usize]
    }

    /// The stable id used by the CLI and the file formats.
    pub fn id(self) -> &'static str {
        self.spec().id
    }

    /// The effect's name in words, as the app and prose write it (`id` is for files and the
    /// command line).
    pub fn label(self) -> &'static str {
        self.spec().label
    }

    /// One line of physics, with the thesis section that describes it.
    pub fn physics(self) -> &'static str {
        self.spec().physics
    }

    /// The effect's physics and its id, as the app's switch shows it on hovering: the id is
    /// what configuration files and the command line call it.
    pub fn physics_with_id(self) -> String {
        format!(
            "{}\n\nIn files and on the command line: {}",
            self.physics(),
            self.id()
        )
    }

    /// Parses a stable id.
    pub fn from_id(id: &str) -> Result<Self, ParamError> {
        by_name(&Self::ALL, Self::id, id).map_err(|valid| ParamError::UnknownEffect {
            id: id.into(),
            valid,
        })
    }
}

impl std::fmt::Display for EffectId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_specifications_are_in_the_order_of_the_ids() {
        for (k, effect) in EffectId::ALL.into_iter().enumerate() {
            assert_eq!(SPECS[k].effect, effect, "row {k}");
            assert_eq!(effect.spec().effect, effect);
        }
    }

    #[test]
    fn ranges_hold_the_defaults_and_fits_hold_the_typical_range() {
        let defaults = Effects::default();
        for spec in SPECS {
            for slider in spec.sliders {
                let value = (slider.param.read)(&defaults);
                assert!(slider.range().contains(&value), "{}: {value}", slider.label);
            }
            if let Some(strength) = spec.strength {
                let (lo, hi) = strength.fit_bounds;
                let (a, b) = strength.typical;
                assert!(lo < hi && a < b, "{}", spec.id);
                assert!(
                    lo <= a && b <= hi,
                    "{}: typical within the fit's bounds",
                    spec.id
                );
                if strength.signed {
                    assert!(lo <= -b, "{}: the negative side too", spec.id);
                }
                if strength.fit_log {
                    assert!(lo > 0.0, "{}: a log search needs positive bounds", spec.id);
                }
            }
        }
    }

    #[test]
    fn a_strength_and_its_partners_give_a_valid_effect_over_the_fit_bounds() {
        for spec in SPECS {
            let Some(strength) = spec.strength else {
                continue;
            };
            for value in [strength.fit_bounds.0, strength.fit_bounds.1] {
                let mut effects = Effects::default();
                (strength.param.write)(&mut effects, value);
                assert_eq!(effects.validate(), Ok(()), "{} at {value}", spec.id);
            }
        }
    }

    #[test]
    fn a_kind_that_differs_only_with_another_effect_names_a_candidate() {
        for spec in SPECS {
            if let Some(other) = spec.distinct_only_with {
                assert!(spec.strength.is_some(), "{}", spec.id);
                assert!(CANDIDATES.contains(&other), "{}", spec.id);
            }
        }
    }

    #[test]
    fn the_candidates_are_the_effects_with_a_strength() {
        assert_eq!(CANDIDATES.len(), 12);
        assert!(!CANDIDATES.contains(&EffectId::Quantization));
        assert!(!CANDIDATES.contains(&EffectId::SensorNoise));
    }

    #[test]
    fn a_mystery_cart_hides_a_candidate_of_the_thesis_cart() {
        // Every candidate but the constant force, a rig's effect, the battery behind a PWM
        // chopper (the thesis's driver is linear) and the play before the worm (the thesis's
        // is at the worm's mesh): the bundled carts keep the secrets they had before those
        // were added.
        assert_eq!(MYSTERY_SECRETS.len(), CANDIDATES.len() - 3);
        assert!(MYSTERY_SECRETS.iter().all(|e| CANDIDATES.contains(e)));
        assert!(!MYSTERY_SECRETS.contains(&EffectId::ConstantForce));
        assert!(!MYSTERY_SECRETS.contains(&EffectId::BatterySagPwm));
        assert!(!MYSTERY_SECRETS.contains(&EffectId::BacklashBeforeWorm));
    }
}
