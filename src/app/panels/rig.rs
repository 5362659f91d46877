//! The Rig panel: which cart the simulator runs (the thesis's, the ENME403 lab's, or a rig
//! file opened or dropped), and a window with every fact of the rig, with its unit, how sure
//! it is and where it came from (built in, rig file, file header, fitted, edited, or assumed
//! from the thesis's cart), each number editable within the range a lab's cart may have.
//! The rows are [`crate::app::rig_state::rows`]; an edit is an [`AppCommand::SetRigFact`].

use crate::app::rig_state::{notes, rows, Mark, RigChoice, RigRow};
use crate::app::state::{AppCommand, AppState};
use crate::app::theme;
use crate::params::DriveKind;
use crate::rig::{FactValue, Rig};

use super::{Action, FileAction};

/// The facts that are whole numbers (a count of samples), dragged and typed as such.
const WHOLE_NUMBER_KEYS: [&str; 1] = ["computation_delay_samples"];

/// The rig's row of the tuning panel: its name, the built-in rigs, a rig file, the facts.
pub fn rig_choice_ui(ui: &mut egui::Ui, state: &AppState) -> Vec<Action> {
    let mut actions: Vec<Action> = Vec::new();
    let choice = state.rig();
    ui.heading("Rig");
    let title = choice.rig.text("rig").unwrap_or(&choice.name).to_string();
    ui.label(title);
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::from_label("rig in use")
            .selected_text(choice.name.clone())
            .show_ui(ui, |ui| {
                for name in Rig::built_in_names() {
                    let picked = ui.selectable_label(choice.name == name, name).clicked();
                    if picked {
                        if let Ok(rig) = Rig::built_in(name) {
                            let name = name.to_string();
                            actions
                                .push(AppCommand::UseRig(Box::new(RigChoice { name, rig })).into());
                        }
                    }
                }
            })
            .response
            .on_hover_text("the cart the simulator runs: its facts, drive and interface");
        if ui
            .button("Open rig file…")
            .on_hover_text("a rig file: `key: value` lines, as assets/rigs/*.rig (or drop one)")
            .clicked()
        {
            actions.push(Action::File(FileAction::Open));
        }
        let label = if state.show_rig() {
            "Hide facts"
        } else {
            "Facts…"
        };
        if ui.button(label).clicked() {
            actions.push(AppCommand::ToggleRigPanel.into());
        }
    });
    actions
}

/// The window of the rig's facts, while it is open.
pub fn rig_window(ui: &mut egui::Ui, state: &AppState) -> Vec<Action> {
    let mut actions: Vec<Action> = Vec::new();
    if !state.show_rig() {
        return actions;
    }
    let mut open = true;
    let choice = state.rig();
    egui::Window::new(format!("Rig: {}", choice.name))
        .id(egui::Id::unique("rig_window"))
        .open(&mut open)
        .default_width(640.0)
        .default_height(520.0)
        .show(ui.ctx(), |ui| {
            for (key, text) in notes(&choice.rig) {
                ui.horizontal_wrapped(|ui| {
                    ui.weak(format!("{key}:"));
                    ui.label(text);
                });
            }
            for warning in choice.rig.warnings() {
                ui.colored_label(theme::WARNING, warning.to_string());
            }
            ui.horizontal(|ui| {
                if ui
                    .button("Save rig file")
                    .on_hover_text("the facts as a rig file, for the lab's next session")
                    .clicked()
                {
                    actions.push(Action::File(FileAction::SaveRig));
                }
                ui.weak("drag a number or type it; the model follows live");
            });
            ui.separator();
            egui::ScrollArea::vertical().show(ui, |ui| {
                let rows = rows(&choice.rig, state.params());
                for (key, value) in facts_grid(ui, "rig_facts", &rows, true) {
                    actions.push(
                        AppCommand::SetRigFact {
                            key: key.into(),
                            value,
                        }
                        .into(),
                    );
                }
            });
        });
    if !open {
        actions.push(AppCommand::ToggleRigPanel.into());
    }
    actions
}

/// The facts as a grid: key, value (editable when `editable`), unit, uncertainty, origin.
/// Returns the edits, key and new value.
pub fn facts_grid(
    ui: &mut egui::Ui,
    id: &str,
    rows: &[RigRow],
    editable: bool,
) -> Vec<(&'static str, FactValue)> {
    let mut edits = Vec::new();
    egui::Grid::new(id)
        .num_columns(5)
        .striped(true)
        .spacing([12.0, 4.0])
        .show(ui, |ui| {
            for heading in ["fact", "value", "unit", "±", "from"] {
                ui.strong(heading);
            }
            ui.end_row();
            for row in rows {
                ui.monospace(row.key).on_hover_text(row.meaning);
                if editable {
                    if let Some(value) = value_ui(ui, row) {
                        edits.push((row.key, value));
                    }
                } else {
                    ui.label(value_text(&row.value));
                }
                ui.label(row.unit);
                match row.uncertainty {
                    Some(uncertainty) => ui.label(uncertainty.to_string()),
                    None => ui.weak("known"),
                };
                mark_ui(ui, &row.mark);
                ui.end_row();
            }
        });
    edits
}

/// A value as the grid shows it when it is not editable.
fn value_text(value: &FactValue) -> String {
    match value {
        FactValue::Number(number) => significant(*number),
        FactValue::Text(text) => text.clone(),
        FactValue::Drive(drive) => drive.id().to_string(),
    }
}

/// A fact's value, editable: a number within the vocabulary's range, the drive from a list.
fn value_ui(ui: &mut egui::Ui, row: &RigRow) -> Option<FactValue> {
    match &row.value {
        FactValue::Number(number) => {
            let mut value = *number;
            let (lo, hi) = row.range.unwrap_or((f64::MIN, f64::MAX));
            let drag = if WHOLE_NUMBER_KEYS.contains(&row.key) {
                egui::DragValue::new(&mut value)
                    .speed(0.05)
                    .fixed_decimals(0)
            } else {
                let speed = (value.abs() * 0.005).max(1e-9);
                egui::DragValue::new(&mut value)
                    .speed(speed)
                    .custom_formatter(|v, _| significant(v))
                    .custom_parser(|text| text.trim().parse().ok())
            };
            let changed = ui.add(drag.range(lo..=hi)).changed();
            if WHOLE_NUMBER_KEYS.contains(&row.key) {
                value = value.round();
            }
            (changed && value != *number).then_some(FactValue::Number(value))
        }
        FactValue::Drive(drive) => {
            let mut chosen = *drive;
            egui::ComboBox::from_id_salt(row.key)
                .selected_text(chosen.id())
                .show_ui(ui, |ui| {
                    for drive in [DriveKind::WormTyre, DriveKind::Gear] {
                        ui.selectable_value(&mut chosen, drive, drive.id());
                    }
                });
            (chosen != *drive).then_some(FactValue::Drive(chosen))
        }
        FactValue::Text(text) => {
            ui.label(text);
            None
        }
    }
}

/// Where a fact came from, coloured: assumed facts weak, edited and fitted ones marked.
fn mark_ui(ui: &mut egui::Ui, mark: &Mark) {
    let text = mark.label();
    match mark {
        Mark::Assumed => ui.weak(text),
        Mark::Stated(crate::rig::Origin::Edited) | Mark::Stated(crate::rig::Origin::Fitted) => {
            ui.colored_label(theme::WARNING, text)
        }
        Mark::Stated(_) => ui.label(text),
    };
}

/// A number to five significant digits, without trailing zeros (1.608, 0.0168, 1.3e-6).
pub fn significant(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return value.to_string();
    }
    let magnitude = value.abs().log10().floor();
    let trimmed = |text: &str| {
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text.to_string()
        }
    };
    if !(-3.0..6.0).contains(&magnitude) {
        let text = format!("{value:.4e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        return format!("{}e{exponent}", trimmed(mantissa));
    }
    let decimals = (4.0 - magnitude).max(0.0) as usize;
    trimmed(&format!("{value:.decimals$}"))
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn numbers_show_five_significant_digits() {
        assert_eq!(significant(1.608), "1.608");
        assert_eq!(significant(0.0168), "0.0168");
        assert_eq!(significant(0.020690142601946394), "0.02069");
        assert_eq!(significant(0.0000013), "1.3e-6");
        assert_eq!(significant(12.0), "12");
        assert_eq!(significant(0.0), "0");
    }
}
