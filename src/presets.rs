//! Presets that reproduce what the thesis reports. Each says which result, and
//! `tests/presets.rs` checks that it does.

use crate::control::{ControllerMode, ReferenceStep, StateFeedbackParams};
use crate::effects::EffectId;
use crate::error::ParamError;
use crate::params::{Params, StickMaterial, StickParams};

/// A named configuration and the thesis result it reproduces.
pub struct Preset {
    pub name: &'static str,
    /// The thesis result, in a sentence.
    pub reproduces: &'static str,
    pub build: fn() -> Params,
}

/// Mass of six AA cells, kg (about 23 g each), carried on the cart in the `batteries` preset.
const BATTERY_PACK_MASS_KG: f64 = 0.14;

/// The real cart of chapter 3 as the experiments met it: tires that slip, the self-locking worm,
/// the motor's dead zone with the MACS compensation, a small zero error of the angle sensor, the
/// 8-bit interface and sensor noise; PID on the angle plus PD on the position (the default
/// gains: `kxd` 1.2 V s/m gives the slow position mode its damping; `thesis-1m` shows the
/// thesis's P-only variant and what it takes).
pub fn thesis_cart() -> Params {
    let mut params = Params::default();
    for effect in [
        EffectId::TireSlip,
        EffectId::WormSelfLocking,
        EffectId::DeadZone,
        EffectId::AngleOffset,
        EffectId::Quantization,
        EffectId::SensorNoise,
    ] {
        params.effects.set_enabled(effect, true);
    }
    params.effects.angle_offset.offset_rad = 0.003;
    params.controller.dead_zone_compensation.enabled = true;
    params.controller.mode = ControllerMode::PidPosition;
    params.controller.pid.ki_v_per_rad_secs = 0.5;
    params
}

/// Integral gain of the P-only position experiment, V/(rad s). The slow position mode of PID on
/// the angle plus position feedback has, on the slow manifold where the fast angle loop holds
/// φ ≈ ẍ/g, the damping c₁ (k_i/g + k_xd) - b: the angle's integral ∫φ ≈ ẋ/g is a velocity
/// feedback, while the motor's back-EMF (b = K_m K_b/(R_m (G r_w)²) = 16 N s/m at the wheel,
/// eq. 4.12, against c₁ = K_c K_m/(R_m G r_w) = 21 N/V) works against it, as any
/// velocity-proportional loss in the drive does. With k_xd = 0 it needs k_i above
/// g b/c₁ = 7.4 V/(rad s) (9.4 in the sampled linear model with its delay); 20 puts the slow
/// poles at a damping ratio of 0.24 (`pendulab rlocus --preset thesis-1m --discrete`).
const P_ONLY_KI_V_PER_RAD_SECS: f64 = 20.0;

/// Position gain of the P-only experiment, V/m: the slow mode's period is about
/// 2π √((c₁ k_p/g - m) / (c₁ k_x)), 6.8 s here.
const P_ONLY_KX_V_PER_M: f64 = 2.0;

/// The angle sensor's zero error of the P-only experiment, rad. The same integral turns a zero
/// error φ₀ into a steady drift of the cart at k_i φ₀ / k_x (the integral must ramp to hold the
/// measured angle's mean at zero, and only the position term can answer it): 3 mm/s here, and
/// within ±0.5 m over 120 s needs |φ₀| below 0.4 mrad, a seventh of an ADC step. The zero is
/// set by averaging the noisy sensor over the stick held upright; `thesis-1m-angle-only` keeps
/// the coarser 3 mrad of a zero set by eye.
const P_ONLY_ZERO_ERROR_RAD: f64 = 3e-4;

/// Figure 8.6: PID on the angle plus P (no D) on the position.
fn thesis_1m() -> Params {
    let mut params = thesis_cart();
    params.controller.position.kxd_v_secs_per_m = 0.0;
    params.controller.position.kx_v_per_m = P_ONLY_KX_V_PER_M;
    params.controller.pid.ki_v_per_rad_secs = P_ONLY_KI_V_PER_RAD_SECS;
    params.effects.angle_offset.offset_rad = P_ONLY_ZERO_ERROR_RAD;
    params
}

fn thesis_1m_angle_only() -> Params {
    let mut params = thesis_cart();
    params.controller.mode = ControllerMode::Pid;
    params.effects.angle_offset.offset_rad = 0.01;
    params
}

fn short_stick(material: StickMaterial) -> Params {
    let mut params = thesis_cart();
    params.stick = StickParams::of(material, 0.3);
    // The shorter stick's unstable pole is at about 7 rad/s instead of 3.9 rad/s (Table 4.1):
    // a faster angle loop, and less of the slow position loop. With the one-sample computation
    // delay, 14 V/rad and 0.6 V s/rad fell in one of four 60 s runs, 17 V/rad in all four;
    // 12 V/rad and 0.45 V s/rad balanced every one (measured, seeds 1 to 4).
    params.controller.pid.kp_v_per_rad = 12.0;
    params.controller.pid.kd_v_secs_per_rad = 0.45;
    params.controller.position.kx_v_per_m = 0.8;
    params
}

fn aluminium_30cm() -> Params {
    short_stick(StickMaterial::Aluminium)
}

fn brass_30cm() -> Params {
    short_stick(StickMaterial::Brass)
}

fn batteries() -> Params {
    let mut params = thesis_cart();
    params.effects.battery_sag.enabled = true;
    params.cart.mass_kg += BATTERY_PACK_MASS_KG;
    params
}

fn zero_adjust() -> Params {
    let mut params = thesis_1m_angle_only();
    params.controller.mode = ControllerMode::ZeroShift;
    params
}

fn worm_limit_cycle() -> Params {
    let mut params = thesis_cart();
    params.effects.angle_offset.enabled = false;
    params.effects.worm_self_locking.back_drive_efficiency = -1.0;
    params
}

fn no_worm() -> Params {
    let mut params = worm_limit_cycle();
    params.effects.worm_self_locking.enabled = false;
    params
}

fn all_effects() -> Params {
    let mut params = thesis_cart();
    for effect in EffectId::ALL {
        params.effects.set_enabled(effect, true);
    }
    // Every effect the thesis meets: a constant force on the cart is a rig's (a rail not
    // level), not the thesis cart's, its battery is behind its linear driver, not a PWM
    // chopper, and its play is at the worm's mesh, not before the worm (switching the
    // thesis's kind on sets it back).
    params.effects.set_enabled(EffectId::ConstantForce, false);
    params.effects.set_enabled(EffectId::BatterySag, true);
    params.effects.set_enabled(EffectId::Backlash, true);
    // With backlash, drive friction and the delay on top, the position loop needs more damping:
    // 1.2 V s/m leaves the track at 29 s, 2.0 V s/m balances (measured, seeds 1 and 2).
    params.controller.position.kxd_v_secs_per_m = 2.0;
    params
}

fn lqr() -> Params {
    let mut params = thesis_cart();
    params.controller.mode = ControllerMode::Lqr;
    params
}

/// The ENME403 lab run's experiment (`tests/data/README.md`: the University of Canterbury
/// lab cart, recorded 2019-05-08, from the public repository
/// mcdiarmid/enme403-control-systems-lab) on the rig's stated facts (`assets/rigs/enme403.rig`):
/// state feedback with the gains that ran after 1.112 s, [15.8, 57.1, 17.3, 10.7] in V/m,
/// V/rad, V s/m, V s/rad; the reference steps of the run, +0.1 m at 5.289 s, 0 at 11.010 s,
/// -0.1 m at 15.619 s, 0 at 20.108 s; the velocity filter 0.0657 s, the one that reproduces
/// the run's logged command from its logged signals (`pendulab replay` finds it, to 1.3 µV
/// rms); the run's first position and angle.
fn enme403_replay() -> Params {
    // The built-in rig is part of the program and tested to make a model.
    let mut params = crate::rig::Rig::built_in("enme403")
        .and_then(|rig| rig.model())
        .unwrap_or_default();
    params.controller.mode = ControllerMode::StateFeedback;
    params.controller.state_feedback = StateFeedbackParams {
        kx_v_per_m: 15.8,
        kphi_v_per_rad: 57.1,
        kxd_v_secs_per_m: 17.3,
        kphid_v_secs_per_rad: 10.7,
        velocity_filter_secs: 0.0657,
    };
    params.controller.reference.steps =
        [(5.289, 0.1), (11.010, 0.0), (15.619, -0.1), (20.108, 0.0)]
            .map(|(from_secs, position_m)| ReferenceStep {
                from_secs,
                position_m,
            })
            .to_vec();
    params.initial.position_m = 0.0277;
    params.initial.angle_rad = -0.0062;
    params
}

/// Every preset, in the order of the thesis, then a lab's run.
pub fn all() -> Vec<Preset> {
    vec![
        Preset {
            name: "thesis-1m",
            reproduces: "Figure 8.6: the 1 m aluminium stick balanced by PID on the angle plus P \
                         (no D) on the position, the cart kept within 1 m of its start. What makes \
                         P alone work is the angle's integral action: ∫φ ≈ ẋ/g is the velocity \
                         feedback the slow position mode needs against the motor's back-EMF \
                         damping (k_i above g b/c₁ ≈ 7.4 V/(rad s)); the same integral drives the \
                         cart at k_i φ₀/k_x from a zero error φ₀, so the zero is set to 0.3 mrad",
            build: thesis_1m,
        },
        Preset {
            name: "thesis-1m-angle-only",
            reproduces: "chapters 1 and 3: PID on the angle alone balances, but with a small zero \
                         error of the angle sensor the cart wanders off the end of its cable",
            build: thesis_1m_angle_only,
        },
        Preset {
            name: "aluminium-30cm",
            reproduces: "Figure 9.1: a 30 cm aluminium stick balanced with the cart within 1 m",
            build: aluminium_30cm,
        },
        Preset {
            name: "brass-30cm",
            reproduces: "Figure 9.2: a 30 cm brass stick balanced with the cart within 1 m",
            build: brass_30cm,
        },
        Preset {
            name: "batteries",
            reproduces: "Figure 9.3: powered from batteries on the cart (heavier cart, supply \
                         sagging with current) the 1 m stick is still balanced within 1 m",
            build: batteries,
        },
        Preset {
            name: "zero-adjust",
            reproduces: "Figure 9.4: with the same zero error that makes PID alone wander off, \
                         shifting the angle's zero by the position keeps the cart within 1 m",
            build: zero_adjust,
        },
        Preset {
            name: "worm-limit-cycle",
            reproduces: "section 3.6: the self-locking worm blocks the wheels whenever the motor \
                         stops driving, and the stick settles into a limit cycle about upright \
                         (23 mrad, 7.9 s; with backlash added the same). In the model the \
                         lock brakes the cart whenever its push would drive the motor back, and \
                         braking against the motion is what the slow position mode cannot \
                         afford (its damping is c₁(k_i/g + k_xd) - b, every drive loss \
                         proportional to speed adding to b), so the position loop swings until \
                         the lock's share of the cycle stops growing. The fast stick-slip cycle \
                         the thesis describes is a known gap (tests/thesis_experiments.rs)",
            build: worm_limit_cycle,
        },
        Preset {
            name: "no-worm",
            reproduces: "section 3.6 and 3.8: with a transmission the wheels can back-drive, the \
                         limit cycle of `worm-limit-cycle` goes: no lock brakes the cart, and \
                         the position loop stays damped",
            build: no_worm,
        },
        Preset {
            name: "all-effects",
            reproduces: "chapter 3's conclusion that the cart works with all its flaws at once: \
                         every effect on, the 1 m stick balanced within 1 m by PID + PD position",
            build: all_effects,
        },
        Preset {
            name: "lqr",
            reproduces: "the modern comparison: discrete LQR on filtered differences balances the \
                         1 m stick on the same cart, the cart within 1 m",
            build: lqr,
        },
        Preset {
            name: "enme403-replay",
            reproduces: "a real lab's experiment: the University of Canterbury ENME403 lab cart \
                         (rack and pinion, 1 kHz; its run of 2019-05-08 from the public repository \
                         mcdiarmid/enme403-control-systems-lab) on its stated facts, under the \
                         state feedback and the ±0.1 m reference steps that ran; \
                         `pendulab replay tests/data/ucant_pend_set1.csv --rig enme403` sets it \
                         beside the measured run (x 65 %, phi 23 % on the stated facts, x 87 %, \
                         phi 38 % fitted with `fit --criterion replay`)",
            build: enme403_replay,
        },
    ]
}

/// The parameters of a preset by name.
pub fn find(name: &str) -> Result<Params, ParamError> {
    all()
        .into_iter()
        .find(|p| p.name == name)
        .map(|p| (p.build)())
        .ok_or_else(|| ParamError::UnknownPreset {
            name: name.into(),
            valid: all().iter().map(|p| p.name.to_string()).collect(),
        })
}
