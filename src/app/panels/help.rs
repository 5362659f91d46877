//! The keyboard: Space plays and pauses, S steps a sample, R resets, the arrows nudge the
//! stick, L toggles lecture mode, ? shows the keys in a window.

use crate::app::state::{AppCommand, AppState};

use super::Action;

/// The keyboard shortcuts, in a window while help is on.
pub fn help_window(ui: &mut egui::Ui, state: &AppState) {
    if state.show_help() {
        egui::Window::new("Keyboard shortcuts")
            .collapsible(false)
            .show(ui.ctx(), |ui| {
                // A grid, not padded text: the proportional font does not line up spaces.
                egui::Grid::new("shortcuts")
                    .num_columns(2)
                    .spacing([24.0, 6.0])
                    .show(ui, |ui| {
                        for (key, what) in [
                            ("Space", "play / pause"),
                            ("S", "one sample"),
                            ("R", "reset"),
                            ("← →", "nudge the stick"),
                            ("L", "lecture mode"),
                            ("?", "this help"),
                        ] {
                            ui.label(egui::RichText::new(key).strong());
                            ui.label(what);
                            ui.end_row();
                        }
                    });
            });
    }
}

/// The keys pressed this frame, as actions (none while a text field has the keyboard).
pub fn keys(ui: &egui::Ui) -> Vec<Action> {
    let mut actions: Vec<Action> = Vec::new();
    let pressed = |key| ui.input(|i| i.key_pressed(key));
    if ui.ctx().egui_wants_keyboard_input() {
        return actions;
    }
    if pressed(egui::Key::Space) {
        actions.push(AppCommand::TogglePlay.into());
    }
    if pressed(egui::Key::S) {
        actions.push(AppCommand::Step.into());
    }
    if pressed(egui::Key::R) {
        actions.push(AppCommand::Reset.into());
    }
    if pressed(egui::Key::ArrowRight) {
        actions.push(AppCommand::Nudge(0.15).into());
    }
    if pressed(egui::Key::ArrowLeft) {
        actions.push(AppCommand::Nudge(-0.15).into());
    }
    if pressed(egui::Key::L) {
        actions.push(AppCommand::ToggleLectureMode.into());
    }
    if ui.input(|i| {
        i.events
            .iter()
            .any(|e| matches!(e, egui::Event::Text(t) if t == "?"))
    }) {
        actions.push(AppCommand::ToggleHelp.into());
    }
    actions
}
