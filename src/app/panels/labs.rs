//! The labs in the tuning panel: the exercises of [`crate::app::labs`], their instructions,
//! and their goals checked live against the run.

use crate::app::labs;
use crate::app::state::{AppCommand, AppState};
use crate::app::theme;

use super::Action;

/// The labs: pick one (its set-up is loaded), read what to do, see the goal checked live.
pub fn labs_ui(ui: &mut egui::Ui, state: &AppState) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::CollapsingHeader::new("Labs")
        .default_open(state.lab().is_some())
        .show(ui, |ui| {
            for lab in labs::Lab::ALL {
                if ui
                    .selectable_label(state.lab() == Some(lab), lab.title())
                    .clicked()
                {
                    actions.push(AppCommand::StartLab(lab).into());
                }
            }
            if let Some(lab) = state.lab() {
                ui.label(lab.instructions());
                let progress = labs::check(lab, state.simulation(), state.trace());
                if progress.done {
                    ui.colored_label(theme::CONTROL, format!("Goal reached: {}", progress.status));
                } else {
                    ui.label(format!("goal: {}", progress.status));
                }
                if ui.button("Leave the lab").clicked() {
                    actions.push(AppCommand::LeaveLab.into());
                }
            }
        });
    actions
}
