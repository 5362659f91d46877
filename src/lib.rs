//! Pendulab: the inverted pendulum on a cart of H. van Dijk's 1997 TU Eindhoven thesis,
//! simulated with the effects that decide how well it balances, for lectures and labs.
//!
//! The model modules never import a GUI: [`plant`] (the nonlinear hybrid plant),
//! [`interface`] (sensors and the 8-bit interface), [`control`] (the MACS controllers),
//! [`sim`] (the closed loop at T_s), [`linear`] (linear models), [`metrics`], [`presets`].

pub mod analysis;
#[cfg(feature = "app")]
pub mod app;
pub mod check;
pub mod cli;
pub mod control;
pub mod effects;
pub mod error;
pub mod excitation;
pub mod identify;
pub mod interface;
pub mod linear;
pub mod measurement;
pub mod metrics;
pub mod params;
pub mod plant;
pub mod presets;
pub mod rig;
pub mod sim;
pub mod state_space;

pub use effects::EffectId;
pub use error::ParamError;
pub use params::Params;
pub use sim::{Command, Sample, Simulation, Status};
