//! Linear analysis (issue "Linear analysis"): the linear models of chapter 4 as state space
//! and transfer functions, their poles, zeros and responses, Table 4.1 as a what-if, root loci
//! in any parameter, and the open loop's Bode data and margins. Data only; the app draws it.

pub mod damping;
pub mod freq;
pub mod loops;
pub mod lqr_locus;
pub mod model;
pub mod poly;
pub mod response;
pub mod rlocus;
pub mod table41;

use crate::control::ControllerMode;
use crate::error::ParamError;
use crate::plant::PlantError;

/// What can go wrong in an analysis, for the user.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("the plant could not be linearized: {0}")]
    Plant(#[from] PlantError),
    #[error("unknown locus parameter `{name}`; valid parameters are: {}", valid.join(", "))]
    UnknownParam { name: String, valid: Vec<String> },
    #[error("the range must run from a smaller to a larger finite value (and from above 0 for the stick length), got {from} to {to}")]
    BadRange { from: f64, to: f64 },
    #[error("the number of steps must be between 2 and 100000, got {0}")]
    BadSteps(usize),
    #[error(
        "a root locus needs a PID controller mode (pid, pid_position or zero_shift), not `{0:?}`"
    )]
    NeedsPid(ControllerMode),
    #[error("the continuous closed loop needs derivative and velocity filters with positive time constants")]
    NeedsFilter,
    #[error("`{0}` does not enter the closed loop of this controller mode")]
    NoEffect(String),
    #[error("placing a pole needs a parameter the closed loop is affine in (kp, ki, kd, kx, gain), not `{0}`")]
    NotAffine(String),
    #[error(
        "this pole does not move with the parameter (it is a root of every member of the family)"
    )]
    FixedPole,
    #[error("the closed loop's degree changes at parameter value {0}")]
    DegreeChanges(f64),
    #[error("the model is not finite (impossible parameters for a linearization)")]
    NotFinite,
    #[error("the LQR design failed: {0}")]
    Lqr(String),
    #[error(
        "LQR and state feedback run in discrete time (filtered differences): their closed \
         loop is in the z-plane"
    )]
    LqrIsDiscrete,
    #[error("with the controller off there is no closed loop")]
    NoController,
}
