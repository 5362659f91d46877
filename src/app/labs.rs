//! Guided lab exercises with goals checked live against the running simulation (no egui).
//! Each lab starts from a preset and states its goal; [`check`] says how far the student is.

use crate::control::ControllerMode;
use crate::effects::EffectId;
use crate::metrics;
use crate::params::{Params, StickMaterial, StickParams};
use crate::presets;

use std::collections::VecDeque;

use crate::sim::{Sample, Simulation};

/// A lab exercise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lab {
    /// Balance the 30 cm stick for 30 s with the cart within the track.
    ShortStick,
    /// Show that PID on the angle alone lets the cart drift off (chapter 8, section 9.3).
    PidDrift,
    /// Remove the worm's limit cycle without removing the worm (section 3.6), for 60 s.
    LimitCycle,
}

impl Lab {
    pub const ALL: [Lab; 3] = [Lab::ShortStick, Lab::PidDrift, Lab::LimitCycle];

    pub fn title(self) -> &'static str {
        match self {
            Lab::ShortStick => "Balance the 30 cm stick",
            Lab::PidDrift => "PID alone lets the cart drift",
            Lab::LimitCycle => "Remove the limit cycle",
        }
    }

    /// What the student is asked to do.
    pub fn instructions(self) -> &'static str {
        match self {
            Lab::ShortStick => {
                "The 30 cm aluminium stick falls faster than the 1 m one (its unstable pole is \
                 near 7 rad/s, Table 4.1). Tune the PID gains and the position gain so that it \
                 stays up for 30 s with the cart within ±1 m."
            }
            Lab::PidDrift => {
                "With PID on the angle only, the angle sensor's zero error is balanced by a \
                 steady acceleration: the cart drifts. Set the controller to PID (no position \
                 feedback) with an angle offset, and watch the cart leave the middle by 0.5 m."
            }
            Lab::LimitCycle => {
                "The self-locking worm with backlash makes the stick rock in a limit cycle. \
                 Keep the worm (worm_self_locking on) and make the oscillation go away for \
                 60 s (its period is about 8 s): try the gains, the dead-zone compensation, \
                 zero shifting."
            }
        }
    }

    /// The configuration the lab starts from: the thesis cart, with the 30 cm stick on the
    /// 1 m stick's gains for the first lab.
    pub fn setup(self) -> Params {
        let preset = |name| presets::find(name).unwrap_or_default();
        match self {
            Lab::ShortStick => {
                let mut params = preset("thesis-1m");
                params.stick = StickParams::of(StickMaterial::Aluminium, 0.3);
                params
            }
            Lab::PidDrift => preset("thesis-1m"),
            Lab::LimitCycle => preset("worm-limit-cycle"),
        }
    }
}

/// How far the student is.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    pub done: bool,
    /// The goal's state in a sentence.
    pub status: String,
}

/// Checks `lab`'s goal against the app's run since its last reset: its simulation and the
/// trace kept of it.
pub fn check(lab: Lab, sim: &Simulation, trace: &VecDeque<Sample>) -> Progress {
    let params = sim.params();
    let t = sim.time_secs();
    let trace: Vec<_> = trace.iter().cloned().collect();
    let summary = metrics::summarize(&trace, sim.status(), params.interface.sample_time_secs);
    let running = sim.status().is_running();
    match lab {
        Lab::ShortStick => {
            if params.stick.length_m > 0.31 {
                return not_yet(format!(
                    "the stick is {:.2} m: load the 30 cm stick",
                    params.stick.length_m
                ));
            }
            if !running {
                return not_yet(format!("{}: reset and try other gains", sim.status()));
            }
            if t >= 30.0 {
                done(format!("balanced for {t:.0} s, cart within ±1 m"))
            } else {
                not_yet(format!("balanced for {t:.1} s of 30 s"))
            }
        }
        Lab::PidDrift => {
            if params.controller.mode != ControllerMode::Pid {
                return not_yet("set the controller to PID (angle only)".into());
            }
            if !params.effects.is_enabled(EffectId::AngleOffset) {
                return not_yet("switch the angle zero error effect on".into());
            }
            let drift = summary.max_abs_position_m;
            if drift >= 0.5 || matches!(sim.status(), crate::sim::Status::LeftTrack { .. }) {
                done(format!(
                    "the cart drifted {drift:.2} m: PID holds the angle, not the place"
                ))
            } else {
                not_yet(format!("the cart has moved {drift:.2} m of 0.5 m"))
            }
        }
        Lab::LimitCycle => {
            if !params.effects.is_enabled(EffectId::WormSelfLocking) {
                return not_yet("keep the worm: switch worm self-locking back on".into());
            }
            if !running {
                return not_yet(format!("{}: reset", sim.status()));
            }
            if t < 60.0 {
                return not_yet(format!("watching: {t:.1} s of 60 s"));
            }
            match summary.limit_cycle {
                Some(cycle) => not_yet(format!(
                    "still a limit cycle of {:.1} mrad every {:.1} s",
                    cycle.amplitude_rad * 1e3,
                    cycle.period_secs
                )),
                None => done(format!("no limit cycle over the last {t:.0} s")),
            }
        }
    }
}

fn done(status: String) -> Progress {
    Progress { done: true, status }
}

fn not_yet(status: String) -> Progress {
    Progress {
        done: false,
        status,
    }
}
