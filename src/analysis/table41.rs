//! Table 4.1 as a what-if: how the gear ratio G, the half-length l, the cart mass m_c, the
//! stick mass m_p and the wheel radius r_w move the angle model's poles and gain (eq. 4.16).

use serde::Serialize;

use super::model::{LinearModel, ModelKind, ANGLE};
use super::poly::C64;
use super::AnalysisError;
use crate::params::Params;

/// A row of Table 4.1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignParam {
    GearRatio,
    HalfLength,
    CartMass,
    StickMass,
    WheelRadius,
}

impl DesignParam {
    pub const ALL: [DesignParam; 5] = [
        DesignParam::GearRatio,
        DesignParam::HalfLength,
        DesignParam::CartMass,
        DesignParam::StickMass,
        DesignParam::WheelRadius,
    ];

    /// The thesis's sentence for the row.
    pub fn thesis_says(self) -> &'static str {
        match self {
            DesignParam::GearRatio => {
                "decreasing the gear ratio increases the gain: a smaller control voltage \
                 corrects the same angle"
            }
            DesignParam::HalfLength => {
                "a longer stick pulls the unstable pole towards the origin (easier to balance) \
                 and lowers the gain"
            }
            DesignParam::CartMass => {
                "a heavier cart lowers the gain and moves the far stable pole towards the origin"
            }
            DesignParam::StickMass => {
                "a heavier stick moves the unstable pole away from the origin and lowers the gain"
            }
            DesignParam::WheelRadius => "decreasing the wheel radius acts as decreasing G",
        }
    }

    /// The parameters with this one multiplied by `factor`.
    pub fn scaled(self, params: &Params, factor: f64) -> Params {
        let mut p = params.clone();
        match self {
            DesignParam::GearRatio => p.motor.gear_ratio *= factor,
            DesignParam::HalfLength => p.stick.length_m *= factor,
            DesignParam::CartMass => p.cart.mass_kg *= factor,
            DesignParam::StickMass => p.stick.mass_kg *= factor,
            DesignParam::WheelRadius => p.motor.wheel_radius_m *= factor,
        }
        p
    }
}

/// The angle model's poles and zero-pole-gain gain before and after a change.
#[derive(Clone, Debug, Serialize)]
pub struct WhatIf {
    pub param: DesignParam,
    pub factor: f64,
    pub poles_before: Vec<[f64; 2]>,
    pub poles_after: Vec<[f64; 2]>,
    pub gain_before: f64,
    pub gain_after: f64,
}

fn poles_and_gain(kind: ModelKind, params: &Params) -> Result<(Vec<C64>, f64), AnalysisError> {
    let tf = LinearModel::new(kind, params)?.transfer_function(ANGLE);
    Ok((tf.poles(), tf.zpk_gain()))
}

/// Table 4.1's row for `param` with the change `factor` (e.g. 1.2), on the model `kind`
/// (eq. 4.16 is [`ModelKind::Voltage`]).
pub fn what_if(
    kind: ModelKind,
    params: &Params,
    param: DesignParam,
    factor: f64,
) -> Result<WhatIf, AnalysisError> {
    let (before, gain_before) = poles_and_gain(kind, params)?;
    let (after, gain_after) = poles_and_gain(kind, &param.scaled(params, factor))?;
    let pairs = |v: Vec<C64>| v.into_iter().map(|z| [z.re, z.im]).collect();
    Ok(WhatIf {
        param,
        factor,
        poles_before: pairs(before),
        poles_after: pairs(after),
        gain_before,
        gain_after,
    })
}
