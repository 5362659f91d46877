//! Under LQR there is no gain to sweep: the LQR design's closed-loop poles as its voltage
//! weight varies, and the running loop's, in the s- or the z-plane. Under state feedback with
//! stated gains, the running loop's poles as the gains scale together.

use crate::app::snapshot::{self, Shots};
use crate::app::state::{AppCommand, AppState};
use crate::app::theme;

use super::plane::{
    branch_line, complex_plane, pole_marks, pole_tip, unit_circle, Swept, SweptPoints,
};
use super::{Action, LQR_PLOT};

/// What a sweep of a state-feedback loop's poles is called in the panel.
struct SweepWords {
    heading: &'static str,
    swept: &'static str,
    range: &'static str,
    branch: &'static str,
    current: &'static str,
    footer: &'static str,
    png: &'static str,
}

/// Under LQR there is no gain to sweep: the design's poles as its voltage weight varies,
/// in the z-plane or mapped to the s-plane (`AppState::lqr_plane`).
pub fn lqr_locus_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let words = SweepWords {
        heading: "LQR design poles",
        swept: "voltage weight (1/V²)",
        range: "as the voltage weight goes from 1/1000 to 100 times its value",
        branch: "as the weight varies",
        current: "design poles",
        footer: "design: full state feedback on the rigid model; the running loop estimates the \
                 velocities by filtered differences (quantization left out)",
        png: "pendulab-lqr-poles.png",
    };
    let weight = state.params().controller.lqr.voltage_weight_per_v2;
    sweep_ui(ui, state, shots, &words, weight, state.cached_lqr_plane())
}

/// Under state feedback with stated gains: the running loop's poles as the four gains scale
/// together (`AppState::gain_plane`), the root locus in the loop's gain.
pub fn gain_locus_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let words = SweepWords {
        heading: "State-feedback poles",
        swept: "gains' scale",
        range: "as the four gains scale together from 1/10 to 3 times their values",
        branch: "as the gains scale",
        current: "at the stated gains",
        footer: "the running loop: the sampled rigid model with the computation delay, the \
                 velocities by filtered differences (quantization and effects left out)",
        png: "pendulab-state-feedback-poles.png",
    };
    sweep_ui(ui, state, shots, &words, 1.0, state.cached_gain_plane())
}

/// A sweep's poles in the plane the locus panel shows, the ones at `current` marked.
fn sweep_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    shots: &Shots,
    words: &SweepWords,
    current: f64,
    plane: Option<&Result<crate::analysis::lqr_locus::LqrPlane, String>>,
) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.heading(words.heading);
    let sample_time_secs = state.params().interface.sample_time_secs;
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
    ui.weak(words.range);
    let plane = match plane {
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
            name: words.swept,
            points: SweptPoints::Paired(&plane.branches),
            current,
        },
    );
    let figure = complex_plane(LQR_PLOT, ui)
        .label_formatter(tip)
        .show(ui, |plot| {
            let at = *plot.transform();
            for branch in &plane.branches {
                branch_line(words.branch, branch.iter().map(|p| p.1), &at).draw(plot);
            }
            plot.points(pole_marks(words.current, &plane.current_poles));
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
    snapshot::offer_png(&figure.response, shots, words.png);
    ui.weak(words.footer);
    actions
}
