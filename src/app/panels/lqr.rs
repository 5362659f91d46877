//! Under LQR there is no gain to sweep: the LQR design's closed-loop poles as its voltage
//! weight varies, and the running loop's, in the s- or the z-plane.

use crate::app::snapshot::{self, Shots};
use crate::app::state::{AppCommand, AppState};
use crate::app::theme;

use super::plane::{
    branch_line, complex_plane, pole_marks, pole_tip, unit_circle, Swept, SweptPoints,
};
use super::{Action, LQR_PLOT};

/// Under LQR there is no gain to sweep: the design's poles as its voltage weight varies,
/// in the z-plane or mapped to the s-plane (`AppState::lqr_plane`).
pub fn lqr_locus_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.heading("LQR design poles");
    let params = state.params();
    let (sample_time_secs, weight_per_v2) = (
        params.interface.sample_time_secs,
        params.controller.lqr.voltage_weight_per_v2,
    );
    let mut discrete = state.locus_discrete();
    ui.checkbox(
        &mut discrete,
        format!("z-plane ({})", theme::milliseconds(sample_time_secs)),
    );
    if discrete != state.locus_discrete() {
        actions.push(
            AppCommand::SetLocus {
                param: state.locus_param(),
                discrete,
            }
            .into(),
        );
    }
    ui.weak("as the voltage weight goes from 1/1000 to 100 times its value");
    let plane = match state.cached_lqr_plane() {
        None => return actions,
        Some(Err(message)) => {
            ui.colored_label(theme::WARNING, message.clone());
            return actions;
        }
        Some(Ok(plane)) => plane,
    };
    let tip = pole_tip(
        discrete.then_some(sample_time_secs),
        Swept {
            name: "voltage weight (1/V²)",
            points: SweptPoints::Paired(&plane.branches),
            current: weight_per_v2,
        },
    );
    let figure = complex_plane(LQR_PLOT, ui)
        .label_formatter(tip)
        .show(ui, |plot| {
            let at = *plot.transform();
            for branch in &plane.branches {
                branch_line("as the weight varies", branch.iter().map(|p| p.1), &at).draw(plot);
            }
            plot.points(pole_marks("design poles", &plane.current_poles));
            plot.points(
                pole_marks("running loop's poles", &plane.running_poles)
                    .radius(3.0)
                    .color(theme::MEASURED),
            );
            if discrete {
                unit_circle(&at).draw(plot);
            }
        });
    if plane.left_out > 0 {
        ui.weak(format!(
            "{} poles faster than π/T = {:.0} 1/s (|z| < e^-π, gone within a sample) are \
             not shown",
            plane.left_out,
            std::f64::consts::PI / sample_time_secs
        ));
    }
    snapshot::offer_png(&figure.response, shots, "pendulab-lqr-poles.png");
    ui.weak(
        "design: full state feedback on the rigid model; the running loop estimates the \
         velocities by filtered differences (quantization left out)",
    );
    actions
}
