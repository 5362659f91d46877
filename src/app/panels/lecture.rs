//! The simulator's central panel: the cart over the traces, or in lecture mode the cart
//! beside them, each the full height (under each other, lecture mode's large type left the
//! traces a few rows each and the cart as small as the height allowed).

use crate::app::cart_view;
use crate::app::snapshot::Shots;
use crate::app::state::AppState;
use crate::app::theme;

use super::{traces, Action};

/// The cart and the traces, laid out for the mode.
pub fn simulator_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let mut actions = Vec::new();
    let frame = theme::unfilled(egui::Frame::central_panel(ui.style()));
    egui::CentralPanel::default().frame(frame).show(ui, |ui| {
        if state.lecture_mode() {
            ui.columns(2, |columns| {
                if let [cart, trace_column] = columns {
                    actions.extend(cart_ui(cart, state));
                    actions.extend(traces::traces_ui(trace_column, state, shots));
                }
            });
        } else {
            let height = ui.available_height();
            ui.allocate_ui(egui::vec2(ui.available_width(), height * 0.45), |ui| {
                actions.extend(cart_ui(ui, state));
            });
            actions.extend(traces::traces_ui(ui, state, shots));
        }
    });
    actions
}

/// The cart, with the moment recalled from a paused trace beside it.
fn cart_ui(ui: &mut egui::Ui, state: &AppState) -> Option<Action> {
    cart_view::cart_ui(ui, state, state.recalled()).map(Action::App)
}
