//! The run bar along the top: the workspaces, play, step, reset and nudge, the speed, the
//! presets, the file menu, lecture mode and help, and the run's clock, status and message.

use crate::app::state::{AppCommand, AppState, Workspace};
use crate::app::theme;
use crate::presets;

use super::{Action, FileAction};

/// The run bar: the workspaces, run control, speed, presets, the file menu, lecture mode,
/// help, the clock and the run's status, and the last message.
pub fn run_bar_ui(ui: &mut egui::Ui, state: &AppState) -> Vec<Action> {
    let mut actions: Vec<Action> = Vec::new();
    ui.horizontal_wrapped(|ui| {
        let mut workspace = state.workspace();
        ui.selectable_value(&mut workspace, Workspace::Simulator, "Simulator");
        ui.selectable_value(
            &mut workspace,
            Workspace::Measurement,
            "Model vs measurement",
        );
        if workspace != state.workspace() {
            actions.push(AppCommand::SetWorkspace(workspace).into());
        }
        ui.separator();
        let play_label = if state.is_playing() { "Pause" } else { "Play" };
        if ui.button(play_label).clicked() {
            actions.push(AppCommand::TogglePlay.into());
        }
        if ui.button("Step").clicked() {
            actions.push(AppCommand::Step.into());
        }
        if ui.button("Reset").clicked() {
            actions.push(AppCommand::Reset.into());
        }
        if ui.button("Nudge").clicked() {
            actions.push(AppCommand::Nudge(0.15).into());
        }
        let mut speed = state.speed();
        // The slider, its value and its label are one widget, which the wrapping row does
        // not break: where it would not fit (lecture mode's large type on a 1024-point
        // wide window), it starts the next row instead of losing its label at the edge.
        let label_pt = ui
            .painter()
            .layout_no_wrap(
                "speed".to_owned(),
                egui::TextStyle::Body.resolve(ui.style()),
                egui::Color32::PLACEHOLDER,
            )
            .size()
            .x;
        let spacing = ui.spacing();
        let speed_pt = spacing.slider_width
            + spacing.interact_size.x
            + label_pt
            + 3.0 * spacing.item_spacing.x;
        if ui.available_size_before_wrap().x < speed_pt {
            ui.end_row();
        }
        if ui
            .add(
                egui::Slider::new(&mut speed, 0.1..=10.0)
                    .logarithmic(true)
                    .text("speed"),
            )
            .changed()
        {
            actions.push(AppCommand::SetSpeed(speed).into());
        }
        let current = state.preset().unwrap_or("custom").to_string();
        egui::ComboBox::from_label("preset")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for preset in presets::all() {
                    if ui
                        .selectable_label(state.preset() == Some(preset.name), preset.name)
                        .on_hover_text(preset.reproduces)
                        .clicked()
                    {
                        actions.push(AppCommand::LoadPreset(preset.name.into()).into());
                    }
                }
            });
        actions.extend(files_ui(ui));
        let mut lecture_mode = state.lecture_mode();
        if ui.checkbox(&mut lecture_mode, "Lecture mode").changed() {
            actions.push(AppCommand::SetLectureMode(lecture_mode).into());
        }
        if ui.button("?").clicked() {
            actions.push(AppCommand::ToggleHelp.into());
        }
        ui.separator();
        let status = state.simulation().status();
        let t = state.simulation().time_secs();
        // Whole, never broken over two rows ("left the track at 3.78" and "s").
        ui.add(egui::Label::new(format!("t = {t:.2} s")).extend());
        let status_text = egui::RichText::new(status.to_string());
        let status_text = if status.is_running() {
            status_text
        } else {
            status_text.strong().color(theme::WARNING)
        };
        ui.add(egui::Label::new(status_text).extend());
        if let Some(message) = state.message() {
            ui.colored_label(theme::WARNING, message);
        }
    });
    actions
}

/// Keeping and sharing work: the configuration as JSON, a link, the trace as CSV.
fn files_ui(ui: &mut egui::Ui) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.menu_button("File", |ui| {
        if ui.button("Open…").clicked() {
            actions.push(Action::File(FileAction::Open));
        }
        ui.separator();
        if ui.button("Save configuration (JSON)").clicked() {
            actions.push(Action::File(FileAction::SaveConfiguration));
        }
        if ui.button("Save trace (CSV)").clicked() {
            actions.push(Action::File(FileAction::SaveTrace));
        }
        if ui
            .button("Save window (PNG)")
            .on_hover_text("right-click a plot to save only that plot")
            .clicked()
        {
            ui.close();
            actions.push(Action::File(FileAction::SaveWindow));
        }
        if ui.button("Copy link to this configuration").clicked() {
            actions.push(Action::File(FileAction::CopyLink));
        }
    })
    .response
    .on_hover_text(
        "drop a measurement (.csv), a saved configuration (.json) or a rig file (.rig) on the window to load it",
    );
    actions
}
