//! The closed-loop step and impulse responses, continuous or sampled like the locus.

use egui_plot::{Legend, Plot, PlotTransform};

use crate::analysis::response::Input;
use crate::app::snapshot::{self, Shots};
use crate::app::state::{AppCommand, AppState};
use crate::app::{lines, theme};

use super::{Action, RESPONSE_PLOT};

/// The closed loop's response to a 1 V step or impulse at the plant input.
pub fn response_ui(ui: &mut egui::Ui, state: &AppState, shots: &Shots) -> Vec<Action> {
    let mut input = state.response_input();
    ui.separator();
    ui.horizontal(|ui| {
        ui.strong("Closed-loop response to a 1 V");
        ui.selectable_value(&mut input, Input::Step, "step");
        ui.selectable_value(&mut input, Input::Impulse, "impulse");
    });
    let actions = if input == state.response_input() {
        Vec::new()
    } else {
        vec![AppCommand::SetResponseInput(input).into()]
    };
    match state.cached_response() {
        None => {}
        Some(Err(message)) => {
            ui.colored_label(theme::WARNING, message.clone());
        }
        Some(Ok(response)) => {
            let series = |name: &str, transform: &PlotTransform, y: &[f64]| -> lines::Drawn {
                let points: Vec<[f64; 2]> = response
                    .time_secs
                    .iter()
                    .zip(y)
                    .map(|(t, y)| [*t, *y])
                    .collect();
                lines::line(name, &points, transform)
            };
            let plot = Plot::new(RESPONSE_PLOT).id(egui::Id::unique(RESPONSE_PLOT));
            let plot = theme::narrow_x_axis(plot, "t (s)")
                .height(160.0)
                .legend(Legend::default())
                .label_formatter(theme::trace_hover(None, None));
            let figure = theme::small_y_axis(plot, "").show(ui, |plot| {
                let at = *plot.transform();
                series("angle (rad)", &at, &response.angle_rad)
                    .color(theme::TRUE)
                    .draw(plot);
                series("position (m)", &at, &response.position_m)
                    .color(theme::CONTROL)
                    .draw(plot);
            });
            snapshot::offer_png(&figure.response, shots, "pendulab-closed-loop-response.png");
        }
    }
    actions
}
