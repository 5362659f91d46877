//! The effects' stable identifiers, in the order the thesis meets them.

use serde::{Deserialize, Serialize};

/// Stable identifiers of the effects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EffectId {
    DeadZone,
    Backlash,
    BacklashBeforeWorm,
    WormSelfLocking,
    TireSlip,
    CoulombFriction,
    PivotFriction,
    AngleOffset,
    BatterySag,
    BatterySagPwm,
    Quantization,
    SensorNoise,
    InputDelay,
    ConstantForce,
}

impl EffectId {
    /// Every effect, in the order the thesis meets them.
    pub const ALL: [EffectId; 14] = [
        EffectId::DeadZone,
        EffectId::Backlash,
        EffectId::BacklashBeforeWorm,
        EffectId::WormSelfLocking,
        EffectId::TireSlip,
        EffectId::CoulombFriction,
        EffectId::PivotFriction,
        EffectId::AngleOffset,
        EffectId::BatterySag,
        EffectId::BatterySagPwm,
        EffectId::Quantization,
        EffectId::SensorNoise,
        EffectId::InputDelay,
        EffectId::ConstantForce,
    ];
}
