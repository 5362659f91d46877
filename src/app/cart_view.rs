//! The cart, drawn with the egui painter: track with its ±1 m ends, cart body, wheels (red
//! while slipping), the stick on its pivot, the tilt limits, and the sensor's reading beside
//! the true angle.

use egui::{Pos2, Sense, Stroke};
use glam::DVec2;

use super::state::{AppCommand, AppState};
use super::theme;

/// Angular-velocity change per point of horizontal drag on the cart view, rad/s: a flick of
/// about 10 points is the arrow key's 0.15 rad/s nudge.
const DRAG_NUDGE_RAD_PER_S_PER_POINT: f64 = 0.015;
/// The largest nudge one frame's drag gives, rad/s.
const MAX_DRAG_NUDGE_RAD_PER_S: f64 = 0.6;

/// Draws the cart in the space given. Dragging sideways pushes the stick: the command to send
/// is returned.
pub fn cart_ui(ui: &mut egui::Ui, state: &AppState) -> Option<AppCommand> {
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::drag());
    let command = response.dragged().then(|| {
        let push = f64::from(response.drag_delta().x) * DRAG_NUDGE_RAD_PER_S_PER_POINT;
        AppCommand::Nudge(push.clamp(-MAX_DRAG_NUDGE_RAD_PER_S, MAX_DRAG_NUDGE_RAD_PER_S))
    });
    let command = command.filter(|c| !matches!(c, AppCommand::Nudge(v) if *v == 0.0));
    let response = response.on_hover_text("drag sideways to push the stick");
    let rect = response.rect;
    let params = state.params();
    let plant = state.simulation.state();
    let half_track_m = params.cart.track_half_length_m;
    let stick_m = params.stick.length_m;
    // Metres to points: the track and the tallest stick fit.
    let scale = (rect.width() / (2.4 * half_track_m as f32))
        .min(rect.height() / (1.3 * stick_m as f32 + 0.2));
    let ground_y = rect.bottom() - 0.1 * rect.height();
    let to_screen = |p: DVec2| {
        Pos2::new(
            rect.center().x + p.x as f32 * scale,
            ground_y - p.y as f32 * scale,
        )
    };

    // Track and its ends (the cable length).
    let left = to_screen(DVec2::new(-half_track_m, 0.0));
    let right = to_screen(DVec2::new(half_track_m, 0.0));
    painter.line_segment([left, right], Stroke::new(2.0, theme::TRACK));
    for end in [left, right] {
        painter.line_segment(
            [end, end - egui::vec2(0.0, 12.0)],
            Stroke::new(3.0, theme::WARNING),
        );
    }

    // Cart: a 20 cm plank (section 3.1) on wheels of 2 cm radius.
    let x = plant.cart_position_m;
    let wheel_m = params.motor.wheel_radius_m;
    let body_min = to_screen(DVec2::new(x - 0.1, 2.0 * wheel_m + 0.04));
    let body_max = to_screen(DVec2::new(x + 0.1, 2.0 * wheel_m));
    painter.rect_filled(
        egui::Rect::from_two_pos(body_min, body_max),
        2.0,
        theme::CART,
    );
    let slipping = !plant.modes.tire.is_holding();
    for dx in [-0.07, 0.07] {
        let centre = to_screen(DVec2::new(x + dx, wheel_m));
        painter.circle_filled(centre, wheel_m as f32 * scale, theme::WHEEL);
        // A spoke turning with the wheel's own travel shows slip against the floor.
        let turn = plant.wheel_travel_m / wheel_m;
        let spoke = DVec2::new(turn.sin(), turn.cos()) * wheel_m;
        let tip = to_screen(DVec2::new(x + dx, wheel_m) + spoke);
        let colour = if slipping { theme::SLIP } else { theme::STICK };
        painter.line_segment([centre, tip], Stroke::new(2.0, colour));
    }

    // The worm and gear on the driven (rear) axle, in an inset magnified so that the play of
    // the backlash shows: the worm sits against one flank of the gear tooth, or floats in the
    // gap (the play is drawn as a third of the tooth gap at full play); red when locked.
    let gear_centre = to_screen(DVec2::new(x - 0.07, wheel_m));
    let gear_radius = (0.6 * wheel_m as f32 * scale).max(6.0);
    painter.circle_stroke(gear_centre, gear_radius, Stroke::new(2.0, theme::GRID));
    let play_m = params.effects.backlash.play_m;
    let offset = if params.effects.backlash.enabled && play_m > 0.0 {
        (plant.mesh_gap_m / play_m).clamp(-0.5, 0.5) as f32
    } else {
        0.0
    };
    let tooth = gear_radius * 0.6;
    let worm_centre = gear_centre + egui::vec2(offset * tooth, -gear_radius - 3.0);
    let worm_colour = if plant.modes.worm.is_locked() {
        theme::WARNING
    } else if plant.modes.mesh == crate::plant::Mesh::Free {
        theme::MEASURED
    } else {
        theme::WHEEL
    };
    painter.rect_filled(
        egui::Rect::from_center_size(worm_centre, egui::vec2(tooth * 0.8, 5.0)),
        1.0,
        worm_colour,
    );
    if params.effects.backlash.enabled {
        for side in [-1.0_f32, 1.0] {
            let flank =
                gear_centre + egui::vec2(side * 0.5 * tooth + side * 0.4 * tooth, -gear_radius);
            painter.line_segment(
                [flank, flank - egui::vec2(0.0, 7.0)],
                Stroke::new(2.0, theme::GRID),
            );
        }
    }

    // The stick from the pivot on top of the cart, and the ±20° limits.
    let pivot = DVec2::new(x, 2.0 * wheel_m + 0.04);
    let along = |angle: f64| DVec2::new(angle.sin(), angle.cos()) * stick_m;
    let fall = params.stick.fall_angle_rad;
    for limit in [-fall, fall] {
        painter.line_segment(
            [to_screen(pivot), to_screen(pivot + along(limit) * 0.4)],
            Stroke::new(1.0, theme::GRID),
        );
    }
    painter.line_segment(
        [to_screen(pivot), to_screen(pivot + along(plant.angle_rad))],
        Stroke::new(5.0, theme::STICK),
    );
    if let Some(sample) = state.trace.back() {
        painter.line_segment(
            [
                to_screen(pivot),
                to_screen(pivot + along(sample.measured_angle_rad) * 0.5),
            ],
            Stroke::new(2.0, theme::MEASURED),
        );
    }
    painter.circle_filled(to_screen(pivot), 4.0, theme::WHEEL);
    let mesh = match plant.modes.mesh {
        crate::plant::Mesh::Free => "worm: free in its play",
        crate::plant::Mesh::Engaged { .. } if plant.modes.worm.is_locked() => "worm: locked",
        crate::plant::Mesh::Engaged { .. } => "worm: driving",
    };
    painter.text(
        rect.left_top() + egui::vec2(8.0, 8.0),
        egui::Align2::LEFT_TOP,
        format!(
            "angle {:+.4} rad (sensor {:+.4})   x {:+.3} m   {}{}",
            plant.angle_rad,
            state.trace.back().map_or(0.0, |s| s.measured_angle_rad),
            x,
            mesh,
            if slipping { "   tires slipping" } else { "" }
        ),
        egui::FontId::proportional(14.0),
        ui.visuals().text_color(),
    );
    command
}
