//! The thesis's drive (sections 2.3 and 3.5, 3.6): a DC motor through a worm and worm wheel
//! to rubber-tyred wheels on the floor. The worm can have play (backlash, Figure 3.5) and be
//! self-locking; the tyres can slip (eq. 3.3, 3.4); the drive can have Coulomb friction. Each
//! of those is an effect of [`crate::effects`]: with all of them off the drive is rigid.

use super::drive::{drive_friction, Drive, DriveModel, Grip, Transmission};
use crate::params::{Params, GRAVITY_M_PER_S2};

/// The worm-and-tyre drive of the thesis's cart.
#[derive(Clone, Copy, Debug, Default)]
pub struct WormAndTyre;

impl Drive for WormAndTyre {
    fn name(&self) -> &'static str {
        "worm wheel and tyres"
    }

    fn model(&self, params: &Params) -> DriveModel {
        let effects = &params.effects;
        DriveModel::of_motor(
            params,
            Transmission::with_backlash(
                effects,
                effects
                    .worm_self_locking
                    .enabled
                    .then_some(effects.worm_self_locking.back_drive_efficiency),
            ),
            // The driven axle carries its share of the cart's and the stick's weight.
            effects.tire_slip.enabled.then(|| Grip {
                slip: effects.tire_slip.clone(),
                normal_force_n: params.cart.driven_axle_load_fraction
                    * (params.cart.mass_kg + params.stick.mass_kg)
                    * GRAVITY_M_PER_S2,
            }),
            drive_friction(effects),
        )
    }
}
