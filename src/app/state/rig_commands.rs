//! The app state's rig commands: another rig for the simulator ([`AppCommand::UseRig`]), a
//! model handed over from the workspace ([`AppCommand::UseModel`]), one fact edited
//! ([`AppCommand::SetRigFact`]), and the rig following every other change of the parameters
//! (a slider, a dragged pole), so that the Rig panel describes the cart that runs.
//!
//! [`AppCommand::UseRig`]: super::AppCommand::UseRig
//! [`AppCommand::UseModel`]: super::AppCommand::UseModel
//! [`AppCommand::SetRigFact`]: super::AppCommand::SetRigFact

use crate::app::rig_state::{params_on, RigChoice};
use crate::params::Params;
use crate::rig::{FactValue, Origin};
use crate::sim::{Command, Simulation};

use super::AppState;

impl AppState {
    /// Runs the simulator on `choice`'s rig with the controller and effects as they are; the
    /// run starts over. A rig that makes no cart changes nothing.
    pub(super) fn use_rig(&mut self, choice: RigChoice) -> Result<(), String> {
        let sim = params_on(&choice.rig, self.params())
            .and_then(|params| Simulation::new(params, self.seed).map_err(|e| e.to_string()))
            .map_err(|e| format!("rig not used: {e}"))?;
        self.start_over(sim, choice, None);
        Ok(())
    }

    /// Runs the simulator on `params`, a model of `choice`'s rig, from its start; with the
    /// simulator's own controller when `keep_controller`.
    pub(super) fn use_model(
        &mut self,
        choice: RigChoice,
        mut params: Params,
        keep_controller: bool,
    ) -> Result<(), String> {
        if keep_controller {
            params.controller = self.params().controller.clone();
        }
        let sim = Simulation::new(params, self.seed).map_err(|e| format!("model not run: {e}"))?;
        self.start_over(sim, choice, None);
        self.playing = true;
        Ok(())
    }

    /// The rig states what the parameters now hold where they differ from its model (a slider
    /// moved the stick's length, a dragged pole the computation delay).
    pub(super) fn follow_params(&mut self) {
        let params = self.simulation.params().clone();
        self.rig.rig.follow(&params, Origin::Edited);
    }

    /// One fact of the rig edited: the model is rebuilt on the changed rig and applied live
    /// (a new sample time or drive starts the run over). A value the vocabulary refuses, or a
    /// rig that no longer makes a cart, changes nothing.
    pub(super) fn set_rig_fact(&mut self, key: &str, value: FactValue) -> Result<(), String> {
        let mut rig = self.rig.rig.clone();
        rig.set(key, value, Origin::Edited)
            .map_err(|e| e.to_string())?;
        let params = params_on(&rig, self.params())?;
        let live = params.interface.sample_time_secs == self.params().interface.sample_time_secs
            && params.motor.drive == self.params().motor.drive;
        if live {
            self.simulation
                .apply(Command::SetParams(Box::new(params)))
                .map_err(|e| e.to_string())?;
            self.rig.rig = rig;
            self.preset = None;
        } else {
            let sim = Simulation::new(params, self.seed).map_err(|e| e.to_string())?;
            let name = self.rig.name.clone();
            self.start_over(sim, RigChoice { name, rig }, None);
        }
        Ok(())
    }
}
