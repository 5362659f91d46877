//! The simulator's traces: the angle, the position, and the control voltage with the motor
//! current, stacked on one time axis (pan or zoom one and all follow), each true signal under
//! the measured one, with a data tip; pointing at a paused trace recalls the cart as it was.

use egui_plot::PlotTransform;

use crate::app::lines;
use crate::app::snapshot::{self, Shots};
use crate::app::state::{AppCommand, AppState};
use crate::app::theme::{self, TimeAxis};

use super::{Action, TRACE_PLOTS};

/// The angle, position and drive traces on one time axis. Returns the recalled moment: the
/// time the data tip reads on a paused trace, else the pointer's.
pub fn traces_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let trace = state.trace();
    let width = theme::line_width(state.lecture_mode());
    // Each line with the samples that show at the plot's scale (`lines::line`).
    let series = |name: &str,
                  transform: &PlotTransform,
                  f: fn(&crate::sim::Sample) -> f64|
     -> lines::Drawn {
        let points: Vec<[f64; 2]> = trace.iter().map(|s| [s.time_secs, f(s)]).collect();
        lines::line(name, &points, transform).width(width)
    };
    // The time axis is labelled once, under the last trace. In a lecture, whose large type
    // leaves the traces little height, it is numbered only there too (the stack shares one
    // time axis); elsewhere each trace keeps its numbers, as its PNG does.
    let count = TRACE_PLOTS.len();
    let time_axes: [TimeAxis; TRACE_PLOTS.len()] = std::array::from_fn(|k| {
        if k + 1 == count {
            TimeAxis::Labelled
        } else if state.lecture_mode() {
            TimeAxis::Hidden
        } else {
            TimeAxis::Numbered
        }
    });
    // Each trace's frame gets an equal share of the height its axes and the gaps leave.
    let axes_pt: f32 = time_axes.iter().map(|axis| axis.height_pt(ui)).sum();
    let gaps_pt = (count - 1) as f32 * ui.spacing().item_spacing.y;
    let frame_pt = ((ui.available_height() - axes_pt - gaps_pt) / count as f32).max(40.0);
    let stack = egui::Id::unique("simulator_traces");
    // The time of the sample the data tip reads, if it reads one.
    let tipped = std::cell::Cell::new(None);
    // A line of a trace: its name, the signal, its colour.
    type TraceLine = (&'static str, fn(&crate::sim::Sample) -> f64, egui::Color32);
    // Each plot: its y label, its lines in the order they are drawn (the true signal first,
    // the measured one over it; the control voltage over the motor current, which at the
    // driver's gain of 8 is several times larger and hid it), the PNG's file name.
    let plots: [(&str, [TraceLine; 2], &str); 3] = [
        (
            "angle (rad)",
            [
                ("angle, true", |s| s.angle_rad, theme::TRUE),
                ("angle, measured", |s| s.measured_angle_rad, theme::MEASURED),
            ],
            "pendulab-angle-trace.png",
        ),
        (
            "position (m)",
            [
                ("position, true", |s| s.position_m, theme::TRUE),
                (
                    "position, encoder",
                    |s| s.measured_position_m,
                    theme::MEASURED,
                ),
            ],
            "pendulab-position-trace.png",
        ),
        (
            "V, A",
            [
                ("motor current (A)", |s| s.motor_current_a, theme::CURRENT),
                ("control voltage (V)", |s| s.control_v, theme::CONTROL),
            ],
            "pendulab-drive-trace.png",
        ),
    ];
    let mut hovered_time_secs = None;
    let traces = TRACE_PLOTS.iter().zip(plots).zip(time_axes);
    for ((name, (y_label, lines, png)), time_axis) in traces {
        let plot = theme::stacked_trace(name, ui, stack, y_label, time_axis, Some(&tipped))
            .height(frame_pt + time_axis.height_pt(ui))
            .legend(theme::trace_legend());
        let figure = plot.show(ui, |plot| {
            let at = *plot.transform();
            for (series_name, signal, color) in lines {
                series(series_name, &at, signal).color(color).draw(plot);
            }
        });
        hovered_time_secs = hovered_time_secs.or(hovered_time(&figure));
        snapshot::offer_png(&figure.response, shots, png);
    }
    // Only a paused run is recalled: a running one's trace moves under the pointer. The
    // moment is the data tip's, else the pointer's.
    let recalled = tipped
        .get()
        .or(hovered_time_secs)
        .filter(|_| !state.is_playing());
    if recalled == state.recalled_time_secs() {
        Vec::new()
    } else {
        vec![AppCommand::Recall(recalled).into()]
    }
}

/// The time under the pointer on a plot whose x axis is time, if it is hovered.
fn hovered_time<R>(figure: &egui_plot::PlotResponse<R>) -> Option<f64> {
    let pointer = figure.response.hover_pos()?;
    Some(figure.transform.value_from_position(pointer).x)
}
