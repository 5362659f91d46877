//! The replay of a record's own experiment in the workspace: one button runs the model's
//! closed loop under the gains and reference the record states and overlays it on the measured
//! run (x, φ, V_c) with the fits; the gains are editable, and a change replays at once, so a
//! student sees what the real cart would have done with other gains. Draws the workspace's
//! replay and sends [`MeasureCommand`]s.

use egui_plot::{Legend, Plot};

use super::lines;
use super::measure_state::{MeasureCommand, MeasureState};
use super::snapshot::{self, Shots};
use super::theme;

/// The height of each of the replay's plots, points.
const REPLAY_PLOT_HEIGHT: f32 = 90.0;

/// The replay section of the workspace's controls, for a record that states its controller.
pub fn replay_ui(ui: &mut egui::Ui, state: &MeasureState, shots: &Shots) -> Vec<MeasureCommand> {
    let mut commands = Vec::new();
    let Some(record) = state.record() else {
        return commands;
    };
    if record.state_feedback.is_empty() {
        return commands;
    }
    ui.separator();
    ui.heading("Replay the experiment");
    ui.label(
        "The model's closed loop under the gains and the reference the file states, from its \
         first state, nothing measured after: what the model says the cart did.",
    );
    let Some((replayed, gains)) = state.replay() else {
        if ui.button("Replay").clicked() {
            commands.push(MeasureCommand::Replay);
        }
        return commands;
    };
    ui.strong(format!(
        "replay: x {:.1} %   φ {:.1} %   V_c {:.1} %",
        replayed.fit_x, replayed.fit_phi, replayed.fit_vc
    ));
    ui.label(format!("the model's run: {}", replayed.status));
    let law = &replayed.law;
    ui.weak(format!(
        "the stated law reproduces the logged command to {:.4} V rms (velocity filter {:.4} s, {})",
        law.residual_v_rms,
        law.velocity_filter_secs,
        if law.filter_stated {
            "stated"
        } else {
            "found from the log"
        }
    ));
    for warning in &replayed.warnings {
        ui.colored_label(theme::WARNING, warning);
    }
    // The gains, editable: a change replays at once.
    let mut edited = gains.clone();
    let mut changed = false;
    for line in &mut edited {
        ui.horizontal_wrapped(|ui| {
            ui.label(format!("from {:.3} s:", line.from_secs));
            for (label, value) in [
                ("kx", &mut line.kx_v_per_m),
                ("kφ", &mut line.kphi_v_per_rad),
                ("kxd", &mut line.kxd_v_secs_per_m),
                ("kφd", &mut line.kphid_v_secs_per_rad),
            ] {
                ui.label(label);
                changed |= ui
                    .add(egui::DragValue::new(value).speed(0.05).max_decimals(2))
                    .changed();
            }
        });
    }
    ui.horizontal(|ui| {
        if changed {
            commands.push(MeasureCommand::ReplayWithGains(edited.clone()));
        }
        if ui
            .button("the stated gains")
            .on_hover_text("replay with the gains the file states")
            .clicked()
        {
            commands.push(MeasureCommand::Replay);
        }
    });
    let t = &record.time_secs;
    let link = egui::Id::unique("replay_time_axis");
    for (name, y_label, measured, model, png) in [
        (
            "replay_x",
            "x (m)",
            &record.position_m,
            &replayed.position_m,
            "pendulab-replay-x.png",
        ),
        (
            "replay_phi",
            "φ (rad)",
            &record.angle_rad,
            &replayed.angle_rad,
            "pendulab-replay-phi.png",
        ),
        (
            "replay_vc",
            "V_c (V)",
            &record.control_v,
            &replayed.control_v,
            "pendulab-replay-vc.png",
        ),
    ] {
        // Scrolled out of the panel's view, the plot keeps its place but draws no lines: the
        // simplification of a 1 kHz record's two signals is most of what the plot costs.
        let place = egui::Rect::from_min_size(
            ui.cursor().min,
            egui::vec2(ui.available_width(), REPLAY_PLOT_HEIGHT),
        );
        let shown = ui.is_rect_visible(place);
        let figure = theme::small_y_axis(Plot::new(name), y_label)
            .height(REPLAY_PLOT_HEIGHT)
            .link_axis(link, [true, false])
            .legend(Legend::default())
            .show(ui, |plot| {
                if !shown {
                    return;
                }
                lines::memory::signal(plot, "measured", t, measured)
                    .color(theme::MEASURED)
                    .draw(plot);
                lines::memory::signal(plot, "replayed", t, model)
                    .color(theme::TRUE)
                    .draw(plot);
            });
        snapshot::offer_png(&figure.response, shots, png);
    }
    commands
}
