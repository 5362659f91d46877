//! The cart, drawn with the egui painter: track with its ±1 m ends, cart body, wheels (red
//! while slipping), the stick on its pivot, the tilt limits, the sensor's reading beside the
//! true angle, and the drive magnified in a corner (`drive_view`).

use egui::{Pos2, Sense, Stroke};
use glam::DVec2;

use super::drive_view;
use super::state::{AppCommand, AppState};
use super::theme;
use crate::params::DriveKind;
use crate::sim::Sample;

/// Angular-velocity change per point of horizontal drag on the cart view, rad/s: a flick of
/// about 10 points is the arrow key's 0.15 rad/s nudge.
const DRAG_NUDGE_RAD_PER_S_PER_POINT: f64 = 0.015;
/// The largest nudge one frame's drag gives, rad/s.
const MAX_DRAG_NUDGE_RAD_PER_S: f64 = 0.6;

/// Draws the cart in the space given. Dragging sideways pushes the stick: the command to send
/// is returned.
pub fn cart_ui(
    ui: &mut egui::Ui,
    state: &AppState,
    recalled: Option<&Sample>,
) -> Option<AppCommand> {
    let (response, painter) = ui.allocate_painter(ui.available_size(), Sense::drag());
    let command = response.dragged().then(|| {
        let push = f64::from(response.drag_delta().x) * DRAG_NUDGE_RAD_PER_S_PER_POINT;
        AppCommand::Nudge(push.clamp(-MAX_DRAG_NUDGE_RAD_PER_S, MAX_DRAG_NUDGE_RAD_PER_S))
    });
    let command = command.filter(|c| !matches!(c, AppCommand::Nudge(v) if *v == 0.0));
    let response = response.on_hover_text("drag sideways to push the stick");
    let rect = response.rect;
    let params = state.params();
    let plant = state.simulation().state();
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

    // Track and its ends (where the cable runs out).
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
    // The plank sits on the wheels and is 4 cm thick; the cable meets it halfway up.
    let (deck_bottom_m, deck_top_m) = (2.0 * wheel_m, 2.0 * wheel_m + 0.04);
    cable(
        &painter,
        &to_screen,
        x,
        0.5 * (deck_bottom_m + deck_top_m),
        half_track_m,
    );
    let along = |angle: f64| DVec2::new(angle.sin(), angle.cos()) * stick_m;
    // The plank of a cart at `x_m`, and its stick on the pivot at `angle_rad` (returning the
    // stick's top): the live cart and a recalled one are drawn alike.
    let plank = |x_m: f64, colour| {
        painter.rect_filled(
            egui::Rect::from_two_pos(
                to_screen(DVec2::new(x_m - 0.1, deck_top_m)),
                to_screen(DVec2::new(x_m + 0.1, deck_bottom_m)),
            ),
            2.0,
            colour,
        );
    };
    let stick = |x_m: f64, angle_rad: f64, colour| {
        let pivot = DVec2::new(x_m, deck_top_m);
        let top = to_screen(pivot + along(angle_rad));
        painter.line_segment([to_screen(pivot), top], Stroke::new(5.0, colour));
        top
    };
    plank(x, theme::CART);
    // What the drive inset draws; the wheels and the readout show the same state.
    let figure = drive_view::DriveFigure::of(plant, params);
    let geared = params.motor.drive == DriveKind::Gear;
    if geared {
        rack_and_pinion(
            &painter,
            &to_screen,
            scale,
            x,
            wheel_m,
            half_track_m,
            &figure,
        );
    }
    for dx in [-0.07, 0.07].into_iter().filter(|_| !geared) {
        let centre = to_screen(DVec2::new(x + dx, wheel_m));
        painter.circle_filled(centre, wheel_m as f32 * scale, theme::WHEEL);
        // A spoke turning with the wheel's own travel shows slip against the floor.
        let turn = figure.wheel_turn_rad;
        let spoke = DVec2::new(turn.sin(), turn.cos()) * wheel_m;
        let tip = to_screen(DVec2::new(x + dx, wheel_m) + spoke);
        let colour = if figure.slipping {
            theme::SLIP
        } else {
            theme::STICK
        };
        painter.line_segment([centre, tip], Stroke::new(2.0, colour));
    }

    // The stick from the pivot on top of the cart, and the ±20° limits (none for a run that
    // may swing through hanging: it does not fall).
    let pivot = DVec2::new(x, deck_top_m);
    let fall = params.stick.fall_angle_rad;
    if fall < std::f64::consts::PI {
        for limit in [-fall, fall] {
            painter.line_segment(
                [to_screen(pivot), to_screen(pivot + along(limit) * 0.4)],
                Stroke::new(1.0, theme::GRID),
            );
        }
    }
    stick(x, plant.angle_rad, theme::STICK);
    if let Some(sample) = state.trace().back() {
        painter.line_segment(
            [
                to_screen(pivot),
                to_screen(pivot + along(sample.measured_angle_rad) * 0.5),
            ],
            Stroke::new(2.0, theme::MEASURED),
        );
    }
    painter.circle_filled(to_screen(pivot), 4.0, theme::WHEEL);
    // A paused trace hovered at time t: the cart and the stick as they were then, faded, with
    // the time over the stick's top.
    if let Some(then) = recalled {
        let faded = |colour: egui::Color32| colour.gamma_multiply(0.35);
        plank(then.position_m, faded(theme::CART));
        let then_top = stick(then.position_m, then.angle_rad, faded(theme::STICK));
        painter.text(
            then_top - egui::vec2(0.0, 4.0),
            egui::Align2::CENTER_BOTTOM,
            format!("t = {:.2} s", then.time_secs),
            egui::FontId::proportional(14.0),
            ui.visuals().weak_text_color(),
        );
    }
    // The readout along the top; in a narrow view (the lecture's column) each of its parts
    // on a line of its own.
    let mut parts = vec![
        format!(
            "angle {:+.4} rad (sensor {:+.4})",
            plant.angle_rad,
            state.trace().back().map_or(0.0, |s| s.measured_angle_rad)
        ),
        format!("x {:+.3} m", x),
        figure.worm.label(params.motor.drive).to_owned(),
    ];
    if figure.slipping {
        parts.push("tires slipping".to_owned());
    }
    let font = egui::FontId::proportional(14.0);
    let colour = ui.visuals().text_color();
    let mut readout = painter.layout_no_wrap(parts.join("   "), font.clone(), colour);
    if readout.size().x > rect.width() - 16.0 {
        readout = painter.layout_no_wrap(parts.join("\n"), font, colour);
    }
    let readout_bottom = rect.top() + 8.0 + readout.size().y;
    painter.galley(
        rect.left_top() + egui::vec2(8.0, 8.0),
        readout,
        egui::Color32::PLACEHOLDER,
    );
    // The drive magnified, in the top right corner below the readout, where there is room:
    // a view twice its width, or one where it stays above the upright stick's top.
    let inset = egui::Rect::from_min_size(
        egui::pos2(
            rect.right() - drive_view::SIZE.x - 8.0,
            readout_bottom + 6.0,
        ),
        drive_view::SIZE,
    );
    let upright_top_y = to_screen(pivot + DVec2::new(0.0, stick_m)).y;
    let room = rect.width() >= 2.0 * drive_view::SIZE.x || inset.bottom() + 8.0 <= upright_top_y;
    // The inset magnifies the thesis's worm and tyre; a geared cart's pinion is drawn on its
    // rack at full size.
    let shows_inset =
        !geared && room && rect.contains_rect(inset) && inset.bottom() + 60.0 <= ground_y;
    if shows_inset {
        drive_view::paint(&painter, inset, &figure, ui.visuals());
    }
    // How a run ended, where a lecture looks: large, on a plate, between the drive inset and
    // the track.
    let status = state.simulation().status();
    if !status.is_running() {
        let galley = painter.layout_no_wrap(
            status.to_string(),
            egui::FontId::proportional(28.0),
            theme::WARNING,
        );
        let above = if shows_inset {
            inset.bottom()
        } else {
            readout_bottom
        };
        let centre = egui::pos2(rect.center().x, 0.5 * (above + ground_y - 12.0));
        let plate = egui::Rect::from_center_size(centre, galley.size() + egui::vec2(16.0, 8.0));
        painter.rect(
            plate,
            4.0,
            ui.visuals().panel_fill.gamma_multiply(0.85),
            Stroke::new(1.5, theme::WARNING),
            egui::StrokeKind::Outside,
        );
        painter.galley(plate.center() - 0.5 * galley.size(), galley, theme::WARNING);
    }
    command
}

/// Rack teeth drawn per metre, and the pinion's: schematic (a lab rack's pitch is 2 to 3 mm,
/// too fine to see), enough to see the pinion roll along the rack without slipping.
const RACK_TEETH_PER_M: f64 = 60.0;
const PINION_TEETH: u32 = 12;

/// A geared cart (`drive: gear`, `plant::gear`): the rack along the track and the pinion under
/// the cart's middle, meshing with it, turned by the cart's travel (θ = x / r: the teeth cannot
/// slip); the cart rides on idler wheels, drawn plain. `points_per_m` is `to_screen`'s scale.
fn rack_and_pinion(
    painter: &egui::Painter,
    to_screen: &impl Fn(DVec2) -> Pos2,
    points_per_m: f32,
    cart_m: f64,
    pinion_m: f64,
    half_track_m: f64,
    figure: &drive_view::DriveFigure,
) {
    let tooth_m = 0.25 * pinion_m;
    let rack_top_m = 0.0;
    let teeth = (2.0 * half_track_m * RACK_TEETH_PER_M).round() as i64;
    let pitch_m = 2.0 * half_track_m / teeth.max(1) as f64;
    let rack = Stroke::new(1.0, theme::TRACK);
    for k in 0..=teeth {
        let at = -half_track_m + k as f64 * pitch_m;
        painter.line_segment(
            [
                to_screen(DVec2::new(at, rack_top_m)),
                to_screen(DVec2::new(at + 0.5 * pitch_m, rack_top_m + tooth_m)),
            ],
            rack,
        );
    }
    let idler_radius = 0.7 * pinion_m as f32 * points_per_m;
    for dx in [-0.07, 0.07] {
        let centre = to_screen(DVec2::new(cart_m + dx, pinion_m));
        painter.circle_stroke(centre, idler_radius, Stroke::new(1.5, theme::WHEEL));
    }
    let centre_m = DVec2::new(cart_m, pinion_m + tooth_m);
    let centre = to_screen(centre_m);
    painter.circle_filled(centre, pinion_m as f32 * points_per_m, theme::WHEEL);
    for k in 0..PINION_TEETH {
        let turn =
            figure.wheel_turn_rad + std::f64::consts::TAU * f64::from(k) / f64::from(PINION_TEETH);
        let direction = DVec2::new(turn.sin(), turn.cos());
        painter.line_segment(
            [
                to_screen(centre_m + direction * pinion_m),
                to_screen(centre_m + direction * (pinion_m + tooth_m)),
            ],
            Stroke::new(2.0, theme::WHEEL),
        );
    }
}

/// The interface cable from the middle of the track (where it leaves for the PC) to the cart's
/// deck, `deck_m` high. The interface cables were about two metres (chapter 3, introduction:
/// "hardly enough to balance the stick for about eight seconds"); here, as the track ends
/// are, it reaches exactly to them: a run ends where it is taut. It hangs as a parabola, whose
/// sag h over a chord c for a length s is h = √(3 c (s − c) / 8) (the shallow-cable
/// approximation s ≈ c + 8h²/3c), and lies on the floor where the parabola would pass through
/// it; drawn in the warning colour when less than 10 % of it is slack.
fn cable(
    painter: &egui::Painter,
    to_screen: &impl Fn(DVec2) -> Pos2,
    cart_m: f64,
    deck_m: f64,
    length_m: f64,
) {
    let anchor = DVec2::new(0.0, 0.0);
    let end = DVec2::new(cart_m, deck_m);
    let chord_m = (end - anchor).length();
    let slack_m = (length_m - chord_m).max(0.0);
    let sag_m = (3.0 * chord_m * slack_m / 8.0).sqrt();
    let points: Vec<Pos2> = (0..=24)
        .map(|k| {
            let t = f64::from(k) / 24.0;
            let along = anchor + (end - anchor) * t;
            let y = (along.y - 4.0 * sag_m * t * (1.0 - t)).max(0.0);
            to_screen(DVec2::new(along.x, y))
        })
        .collect();
    let colour = if slack_m < 0.1 * length_m {
        theme::WARNING
    } else {
        theme::TRACK
    };
    painter.add(egui::Shape::line(points, Stroke::new(1.5, colour)));
    let box_min = to_screen(DVec2::new(-0.04, 0.03));
    let box_max = to_screen(DVec2::new(0.04, 0.0));
    painter.rect_filled(
        egui::Rect::from_two_pos(box_min, box_max),
        1.0,
        theme::TRACK,
    );
}
