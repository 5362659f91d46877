//! The root-locus panel: the closed-loop poles as a chosen parameter sweeps, in the s- or the
//! z-plane, the configuration's own poles marked, a pole dragged along the locus to place it,
//! and the stability crossings; under LQR the design's poles instead, under state feedback the
//! running loop's as its gains scale ([`super::lqr`]), and
//! below either the closed-loop response ([`super::response`]).

use crate::analysis::rlocus::LocusParam;
use crate::app::snapshot::{self, Shots};
use crate::app::state::{AppCommand, AppState};
use crate::app::theme;
use crate::control::ControllerMode;

use super::plane::{
    branch_line, complex_plane, pole_marks, pole_tip, unit_circle, Swept, SweptPoints,
};
use super::{lqr, response, Action, LOCUS_PLOT};

/// The analysis panel. Reads the caches [`AppState::prepare_analysis`] filled.
pub fn analysis_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let mut actions = match state.params().controller.mode {
        ControllerMode::Lqr => lqr::lqr_locus_ui(ui, state, shots),
        ControllerMode::StateFeedback => lqr::gain_locus_ui(ui, state, shots),
        _ => locus_ui(ui, state, shots),
    };
    actions.extend(response::response_ui(ui, state, shots));
    actions
}

fn locus_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.heading("Root locus");
    let mut param = state.locus_param();
    let mut discrete = state.locus_discrete();
    let sample_time_secs = state.params().interface.sample_time_secs;
    ui.horizontal(|ui| {
        egui::ComboBox::from_label("in")
            .selected_text(param.name())
            .show_ui(ui, |ui| {
                for p in LocusParam::ALL {
                    ui.selectable_value(&mut param, p, p.name());
                }
            });
        ui.checkbox(&mut discrete, {
            let delay = state.params().interface.computation_delay_samples;
            format!(
                "z-plane ({}, {delay} sample{} delay)",
                theme::milliseconds(sample_time_secs),
                if delay == 1 { "" } else { "s" }
            )
        });
    });
    if param != state.locus_param() || discrete != state.locus_discrete() {
        actions.push(AppCommand::SetLocus { param, discrete }.into());
    }
    match state.cached_locus() {
        None => {}
        Some(Err(message)) => {
            ui.colored_label(theme::WARNING, message.clone());
        }
        Some(Ok(locus)) => {
            let mut dragged_to = None;
            let tip = pole_tip(
                locus.plane_is_z.then_some(sample_time_secs),
                Swept {
                    name: locus.param.name(),
                    points: SweptPoints::Shared {
                        values: &locus.values,
                        branches: &locus.branches,
                    },
                    current: locus.current_value,
                },
            );
            let figure = complex_plane(LOCUS_PLOT, ui)
                .label_formatter(tip)
                // Dragging moves a pole along the locus (scroll and pinch still zoom).
                .allow_drag(false)
                .show(ui, |plot| {
                    if plot.response().dragged() {
                        dragged_to = plot.pointer_coordinate();
                    }
                    // One legend entry for all branches: egui_plot groups items by name.
                    let at = *plot.transform();
                    for branch in &locus.branches {
                        branch_line("locus", branch.iter().copied(), &at).draw(plot);
                    }
                    plot.points(pole_marks("closed-loop poles", &locus.current_poles));
                    if locus.plane_is_z {
                        unit_circle(&at).draw(plot);
                    }
                });
            snapshot::offer_png(&figure.response, shots, "pendulab-root-locus.png");
            ui.weak("drag along the locus to place a pole");
            for crossing in locus.distinct_crossings() {
                ui.label(format!(
                    "{} at {} = {:.3}",
                    if crossing.destabilizing {
                        "unstable above"
                    } else {
                        "stable above"
                    },
                    locus.param.name(),
                    crossing.value
                ));
            }
            if let Some(point) = dragged_to {
                actions.push(
                    AppCommand::PlacePole {
                        re: point.x,
                        im: point.y,
                    }
                    .into(),
                );
            }
        }
    }
    actions
}
