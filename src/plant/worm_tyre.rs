//! The thesis's drive (sections 2.3 and 3.5, 3.6): a DC motor through a worm and worm wheel
//! to rubber-tyred wheels on the floor. The worm can have play (backlash, Figure 3.5) and be
//! self-locking; the tyres can slip (eq. 3.3, 3.4); the drive can have Coulomb friction. Each
//! of those is an effect of [`crate::effects`]: with all of them off the drive is rigid.

use super::drive::{drive_friction, Drive, DriveModel, Grip, Transmission};
use crate::effects::Effects;
use crate::params::{Params, GRAVITY_M_PER_S2};

/// The worm-and-tyre drive of the thesis's cart.
#[derive(Clone, Copy, Debug, Default)]
pub struct WormAndTyre;

/// The worm's mesh: with its play (after the worm, or before it, where a self-locking worm
/// holds the wheel while the play is open), and when it self-locks, its back-drive and
/// forward efficiencies.
fn worm_transmission(effects: &Effects) -> Transmission {
    let worm = &effects.worm_self_locking;
    let mut transmission =
        Transmission::with_backlash(effects, worm.enabled.then_some(worm.back_drive_efficiency));
    if worm.enabled {
        transmission.forward_efficiency = worm.forward_efficiency;
    }
    transmission.play_before_lock = effects.play_held_by_worm();
    transmission
}

impl Drive for WormAndTyre {
    fn name(&self) -> &'static str {
        "worm wheel and tyres"
    }

    fn model(&self, params: &Params) -> DriveModel {
        let effects = &params.effects;
        DriveModel::of_motor(
            params,
            worm_transmission(effects),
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
