//! The switchable physical effects of sections 3.4 to 3.6 and chapter 9, each with a stable id.
//!
//! The ids (`dead_zone`, `backlash`, ...) are part of the CLI and the file formats. Each effect
//! owns its parameters and an `enabled` switch ([`Effects`]); the plant, the sensors and the
//! driver read them. What is said once about each effect (its name, physics, strength, ranges)
//! is its [`spec::EffectSpec`] in [`spec::SPECS`], the one list of effects.

mod id;
mod kinds;
pub mod spec;

pub use id::EffectId;
pub use kinds::{
    AngleOffset, Backlash, BacklashLocation, BatteryDriver, BatterySag, ConstantForce,
    CoulombFriction, DeadZone, Effects, InputDelay, PivotFriction, Quantization, SensorNoise,
    TireSlip, WormSelfLocking,
};
pub use spec::{
    Absent, EffectSpec, ParamSpec, Slider, Strength, CANDIDATES, MYSTERY_SECRETS, SPECS,
};
