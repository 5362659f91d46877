//! A back-drivable drive: a DC motor through a gearbox to a pinion on a rack (or a pulley
//! and a belt), the drive of most lab carts (a Quanser-style rack-and-pinion cart, the
//! ENME403 lab cart). Unlike the thesis's worm ([`super::worm_tyre`]) the gears pass the
//! load's push back to the motor (no self-locking), and the pinion's teeth cannot slip on the
//! rack (no tyre): the cart, the pinion and the motor move as one body of mass
//! m_c + J/(G r)² + I_p/r² at the rack, the motor's back-EMF and viscous friction braking it
//! (eq. 4.8 to 4.12 and 4.18 with r the pinion's pitch radius).
//!
//! Its effects: `backlash` (play between gearbox and pinion), `coulomb_friction` (friction
//! with stiction in the drive and the cart's rail, lumped on the motor: while the mesh holds
//! the cart and the motor move together, so the force is the same at either), the motor's
//! dead zone and battery sag, and the interface's. `tire_slip` and `worm_self_locking` do
//! not exist on this drive and are ignored. Left out: the gears' own losses beyond the
//! viscous and Coulomb terms, the belt's stretch, and the rack's tooth ripple.

use super::drive::{drive_friction, Drive, DriveModel, Transmission};
use crate::params::Params;

/// A gearbox and pinion on a rack (or a belt): back-drivable, no slip.
#[derive(Clone, Copy, Debug, Default)]
pub struct GearAndRack;

impl Drive for GearAndRack {
    fn name(&self) -> &'static str {
        "gearbox, pinion and rack"
    }

    fn model(&self, params: &Params) -> DriveModel {
        let effects = &params.effects;
        DriveModel::of_motor(
            params,
            Transmission::with_backlash(effects, None),
            None,
            drive_friction(effects),
        )
    }
}
