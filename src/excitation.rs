//! Excitation added to the controller's output before the DAC, as in the closed-loop
//! identification experiments (Figure 5.2): a pulse, or a random binary signal.

use serde::{Deserialize, Serialize};

use crate::check::{check_finite, check_non_negative, check_positive};
use crate::error::ParamError;

/// Shape of the excitation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExcitationKind {
    None,
    /// `amplitude_v` from `start_secs` for `duration_secs`.
    Pulse,
    /// ±`amplitude_v`, the sign redrawn (seeded) every `hold_secs`, from `start_secs` for
    /// `duration_secs`: a random binary signal.
    RandomBinary,
}

/// The excitation's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExcitationParams {
    /// Shape. Default `none`.
    pub kind: ExcitationKind,
    /// Amplitude, V. Default 0.1 V.
    pub amplitude_v: f64,
    /// Start, s. Default 1 s.
    pub start_secs: f64,
    /// Duration, s. Default 1e9 s (to the end of the run).
    pub duration_secs: f64,
    /// Hold time of each random level, s. Default 0.05 s (five samples).
    pub hold_secs: f64,
}

impl Default for ExcitationParams {
    fn default() -> Self {
        Self {
            kind: ExcitationKind::None,
            amplitude_v: 0.1,
            start_secs: 1.0,
            duration_secs: 1e9,
            hold_secs: 0.05,
        }
    }
}

impl ExcitationParams {
    pub(crate) fn validate(&self) -> Result<(), ParamError> {
        check_finite("excitation.amplitude_v", self.amplitude_v)?;
        check_non_negative("excitation.start_secs", self.start_secs)?;
        check_non_negative("excitation.duration_secs", self.duration_secs)?;
        check_positive("excitation.hold_secs", self.hold_secs)?;
        Ok(())
    }

    /// Whether the excitation is active at `time_secs`.
    pub fn is_active(&self, time_secs: f64) -> bool {
        self.kind != ExcitationKind::None
            && time_secs >= self.start_secs
            && time_secs < self.start_secs + self.duration_secs
    }
}
