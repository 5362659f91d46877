//! The drive, magnified: one driven wheel on the floor, and the worm wheel on the same axle
//! with the worm above it, drawn large in a corner of the cart view. To scale, the wheel is
//! 4 cm across (13 cm circumference, section 3.1), a few pixels on a projector; the effects a
//! lecture points at (chapter 3: slip, the play of the worm wheel, the self-locking worm) show
//! only magnified.
//!
//! What is drawn comes from the plant's state (`plant::PlantState`), through [`DriveFigure`]:
//! - The wheel turns by its own travel, θ = s_w / r_w (the encoder's count), over marks on the
//!   floor that move with the cart, by −x / r_w in the same units. Rolling, the two agree and a
//!   point of the rim stays on the floor where it touches it; slipping (the `tire_slip` effect,
//!   section 3.3), the wheel turns against the floor, drawn red, with the slip speed.
//! - The worm in axial section, which is a rack (the worm's thread cut along its axis): it
//!   moves with the motor side of the mesh, the worm wheel's travel plus the position in the
//!   play (`mesh_gap_m`, ±play/2; the `backlash` effect, section 3.4). The play is magnified
//!   to 30 % of a tooth pitch, so that the rack's tooth shows floating between the flanks.
//!   Red while the self-locking worm blocks being driven back, orange while it floats free.
//!
//! Schematic, not to scale: tooth counts, sizes and the magnified play are the drawing's, and
//! the rack is laid straight along the top of the wheel (exact only at the top tooth).

use std::f64::consts::TAU;

use egui::{Color32, Pos2, Rect, Stroke};

use crate::params::{DriveKind, Params};
use crate::plant::{Mesh, PlantState};

use super::theme;

/// Size of the inset, points.
pub const SIZE: egui::Vec2 = egui::vec2(250.0, 128.0);

/// Teeth drawn on the worm wheel.
const GEAR_TEETH: u32 = 18;
/// The clearance between the worm's tooth and the wheel's flanks at full play, in tooth
/// pitches: the magnified play.
const PLAY_PITCHES: f32 = 0.3;
/// Width of a gear tooth, tooth pitches.
const GEAR_TOOTH_PITCHES: f32 = 0.35;
/// Below this slip speed, m/s, a slipping tire is not reported as a speed (it is stopping).
const SLIP_SHOWN_M_PER_S: f64 = 1e-3;

/// The state of the worm, as the inset colours it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WormShown {
    /// In mesh: the motor drives the wheel, or the wheel drives the motor back.
    Driving,
    /// Self-locking: the worm blocks the wheel from driving it back.
    Locked,
    /// Free inside the play, touching neither flank.
    Free,
    /// Holding the wheel while the motor crosses the play before the worm
    /// (`backlash_before_worm`): the self-locking worm stays in the wheel's teeth.
    Holding,
}

impl WormShown {
    /// What the cart view and the inset write for it, on a cart of `drive`.
    pub fn label(self, drive: DriveKind) -> &'static str {
        if drive == DriveKind::Gear {
            // A back-drivable gear never locks: in mesh or in its play.
            return match self {
                WormShown::Free => "gear: free in its play",
                _ => "gear: in mesh",
            };
        }
        match self {
            WormShown::Driving => "worm: in mesh",
            WormShown::Locked => "worm: self-locking",
            WormShown::Free => "worm: free in its play",
            WormShown::Holding => "worm: holds the wheel, motor in its play",
        }
    }
}

/// What the inset draws, from the plant's state: angles in rad, speeds in m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveFigure {
    /// The wheel's rotation from the start, θ = s_w / r_w, rad; positive when it rolls
    /// towards +x (clockwise on the screen).
    pub wheel_turn_rad: f64,
    /// How far the floor has moved under the axle, −x / r_w, rad of wheel rotation: rolling
    /// without slip, this is −`wheel_turn_rad`.
    pub floor_shift_rad: f64,
    /// Whether the tires slide on the floor (`Modes::tire`).
    pub slipping: bool,
    /// Wheel surface speed minus cart speed, m/s.
    pub slip_m_per_s: f64,
    /// Where the worm sits in the play: −0.5 against the flank that drives towards −x, +0.5
    /// against the one that drives towards +x; `None` without backlash (no play) and with
    /// the play before a self-locking worm, which stays in the wheel's teeth.
    pub play_fraction: Option<f64>,
    pub worm: WormShown,
}

impl DriveFigure {
    /// The figure for a plant state under `params`.
    pub fn of(plant: &PlantState, params: &Params) -> Self {
        let wheel_m = params.motor.wheel_radius_m;
        let backlash = &params.effects.backlash;
        let held_by_worm =
            params.motor.drive == DriveKind::WormTyre && params.effects.play_held_by_worm();
        let play_fraction = (backlash.enabled && backlash.play_m > 0.0 && !held_by_worm)
            .then(|| (plant.mesh_gap_m / backlash.play_m).clamp(-0.5, 0.5));
        let worm = if plant.modes.mesh == Mesh::Free {
            if held_by_worm {
                WormShown::Holding
            } else {
                WormShown::Free
            }
        } else if plant.modes.worm.is_locked() {
            WormShown::Locked
        } else {
            WormShown::Driving
        };
        Self {
            wheel_turn_rad: plant.wheel_travel_m / wheel_m,
            floor_shift_rad: -plant.cart_position_m / wheel_m,
            slipping: !plant.modes.tire.is_holding(),
            slip_m_per_s: plant.wheel_velocity_m_per_s - plant.cart_velocity_m_per_s,
            play_fraction,
            worm,
        }
    }
}

/// Draws `figure` in `rect` (of about [`SIZE`]).
pub fn paint(painter: &egui::Painter, rect: Rect, figure: &DriveFigure, visuals: &egui::Visuals) {
    painter.rect(
        rect,
        4.0,
        visuals.extreme_bg_color.gamma_multiply(0.9),
        Stroke::new(1.0, visuals.widgets.noninteractive.bg_stroke.color),
        egui::StrokeKind::Inside,
    );
    let ink = Ink {
        painter,
        line: visuals.widgets.noninteractive.fg_stroke.color,
        text: visuals.text_color(),
        font: egui::FontId::proportional(12.0),
    };
    painter.text(
        rect.left_top() + egui::vec2(6.0, 4.0),
        egui::Align2::LEFT_TOP,
        "drive, magnified",
        ink.font.clone(),
        ink.text,
    );
    let half = rect.width() / 2.0;
    paint_wheel(
        &ink,
        Rect::from_min_size(rect.min, egui::vec2(half, rect.height())),
        figure,
    );
    paint_worm(
        &ink,
        Rect::from_min_size(
            rect.min + egui::vec2(half, 0.0),
            egui::vec2(half, rect.height()),
        ),
        figure,
    );
}

/// What the inset's two drawings paint with.
struct Ink<'a> {
    painter: &'a egui::Painter,
    /// Lines of the parts in their ordinary state.
    line: Color32,
    text: Color32,
    font: egui::FontId,
}

impl Ink<'_> {
    /// A drawing's caption, along the bottom of its `rect`.
    fn caption(&self, rect: Rect, text: &str, colour: Color32) {
        self.painter.text(
            egui::pos2(rect.center().x, rect.bottom() - 4.0),
            egui::Align2::CENTER_BOTTOM,
            text,
            self.font.clone(),
            colour,
        );
    }
}

/// The wheel on the floor, its spokes turned by the wheel's travel and the floor's marks moved
/// by the cart's.
fn paint_wheel(ink: &Ink<'_>, rect: Rect, figure: &DriveFigure) {
    let (painter, line) = (ink.painter, ink.line);
    let radius = 0.28 * rect.height();
    let floor_y = rect.bottom() - 22.0;
    let centre = egui::pos2(rect.center().x, floor_y - radius);
    // The floor and its marks, half a spoke's arc apart, moving with the floor under the axle.
    let (left, right) = (rect.left() + 8.0, rect.right() - 8.0);
    painter.line_segment(
        [egui::pos2(left, floor_y), egui::pos2(right, floor_y)],
        Stroke::new(2.0, theme::TRACK),
    );
    let spacing = radius * std::f32::consts::FRAC_PI_4;
    let shift = (figure.floor_shift_rad * f64::from(radius)).rem_euclid(f64::from(spacing)) as f32;
    let mut mark = centre.x + shift - spacing * ((centre.x - left) / spacing).ceil();
    while mark <= right {
        if mark >= left {
            painter.line_segment(
                [
                    egui::pos2(mark, floor_y),
                    egui::pos2(mark - 4.0, floor_y + 5.0),
                ],
                Stroke::new(1.5, theme::TRACK),
            );
        }
        mark += spacing;
    }
    let tire = if figure.slipping { theme::SLIP } else { line };
    painter.circle_stroke(centre, radius, Stroke::new(4.0, tire));
    for spoke in 0..4 {
        let angle = figure.wheel_turn_rad + f64::from(spoke) * TAU / 4.0;
        let tip = on_circle(centre, radius - 2.0, angle);
        let colour = if spoke == 0 { theme::MEASURED } else { line };
        painter.line_segment([centre, tip], Stroke::new(2.0, colour));
    }
    painter.circle_filled(centre, 3.0, line);
    let label = if !figure.slipping {
        "wheel: rolling".to_owned()
    } else if figure.slip_m_per_s.abs() >= SLIP_SHOWN_M_PER_S {
        format!("wheel: slipping {:+.2} m/s", figure.slip_m_per_s)
    } else {
        "wheel: slipping".to_owned()
    };
    let colour = if figure.slipping {
        theme::SLIP
    } else {
        ink.text
    };
    ink.caption(rect, &label, colour);
}

/// The worm wheel (turning with the wheel, on its axle) and the worm's rack above it, shifted
/// within the play.
fn paint_worm(ink: &Ink<'_>, rect: Rect, figure: &DriveFigure) {
    let (painter, line) = (ink.painter, ink.line);
    let radius = 0.24 * rect.height();
    let tooth_height = 6.0;
    let centre = egui::pos2(rect.center().x, rect.top() + 28.0 + tooth_height + radius);
    let pitch_rad = TAU / f64::from(GEAR_TEETH);
    let pitch = radius * pitch_rad as f32;
    painter.circle_stroke(centre, radius, Stroke::new(2.0, line));
    for tooth in 0..GEAR_TEETH {
        let angle = figure.wheel_turn_rad + f64::from(tooth) * pitch_rad;
        painter.line_segment(
            [
                on_circle(centre, radius - 1.0, angle),
                on_circle(centre, radius + tooth_height, angle),
            ],
            Stroke::new(GEAR_TOOTH_PITCHES * pitch, line),
        );
    }
    painter.line_segment(
        [
            on_circle(centre, 0.0, 0.0),
            on_circle(centre, radius, figure.wheel_turn_rad),
        ],
        Stroke::new(2.0, theme::MEASURED),
    );
    // The rack's teeth sit in the gaps of the top teeth: at the wheel's travel along the top,
    // half a pitch on, plus the position in the play (with backlash, a narrower tooth).
    let colour = match figure.worm {
        WormShown::Driving => line,
        WormShown::Locked | WormShown::Holding => theme::WARNING,
        WormShown::Free => theme::MEASURED,
    };
    let gap = (1.0 - GEAR_TOOTH_PITCHES) * pitch;
    let (tooth_width, shift) = match figure.play_fraction {
        Some(fraction) => (
            gap - PLAY_PITCHES * pitch,
            fraction as f32 * PLAY_PITCHES * pitch,
        ),
        None => (gap, 0.0),
    };
    let half_length = 2.2 * pitch;
    let bar_bottom = centre.y - radius - tooth_height - 1.0;
    painter.rect_filled(
        Rect::from_min_max(
            egui::pos2(centre.x - half_length, bar_bottom - 7.0),
            egui::pos2(centre.x + half_length, bar_bottom),
        ),
        1.0,
        colour,
    );
    let travel = (figure.wheel_turn_rad * f64::from(radius)).rem_euclid(f64::from(pitch)) as f32;
    for k in -3..=3 {
        let x = centre.x + travel + (k as f32 + 0.5) * pitch + shift;
        if (x - centre.x).abs() + tooth_width / 2.0 > half_length {
            continue;
        }
        painter.rect_filled(
            Rect::from_min_max(
                egui::pos2(x - tooth_width / 2.0, bar_bottom - 1.0),
                egui::pos2(x + tooth_width / 2.0, centre.y - radius + 1.0),
            ),
            0.0,
            colour,
        );
    }
    let caption_colour = match figure.worm {
        WormShown::Driving => ink.text,
        WormShown::Locked | WormShown::Free | WormShown::Holding => colour,
    };
    ink.caption(rect, figure.worm.label(DriveKind::WormTyre), caption_colour);
}

/// The point at `radius` from `centre` at `angle` from the top, clockwise on the screen.
fn on_circle(centre: Pos2, radius: f32, angle: f64) -> Pos2 {
    let (sin, cos) = angle.sin_cos();
    centre + radius * egui::vec2(sin as f32, -cos as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::{EffectId, Effects};
    use crate::plant::Plant;

    /// The plant with only `effects` and a weightless stick, at rest at x = 0.
    fn plant_with(effects: &[EffectId]) -> (Params, Plant, PlantState) {
        let mut params = Params::default();
        params.stick.mass_kg = 1e-6;
        params.effects = Effects::none();
        for &effect in effects {
            params.effects.set_enabled(effect, true);
        }
        let plant = Plant::new(&params);
        let state = plant.initial_state(0.0, 0.0);
        (params, plant, state)
    }

    /// The figures of 1 ms steps at `control_v` for `secs`.
    fn drive(
        params: &Params,
        plant: &Plant,
        state: &mut PlantState,
        control_v: f64,
        secs: f64,
    ) -> Vec<DriveFigure> {
        let steps = (secs / 1e-3).round() as usize;
        (0..steps)
            .map(|_| {
                plant.advance(state, control_v, 1e-3, 1).expect("finite");
                DriveFigure::of(state, params)
            })
            .collect()
    }

    #[test]
    fn rolling_the_floor_moves_with_the_wheel_and_slipping_it_does_not() {
        let (params, plant, mut state) = plant_with(&[EffectId::TireSlip]);
        // Gently: the tires hold, and a rim point stays on the floor where it touches it.
        let gentle = drive(&params, &plant, &mut state, 0.3, 0.5);
        let last = gentle.last().expect("steps");
        assert!(gentle.iter().all(|f| !f.slipping));
        assert!(
            last.wheel_turn_rad > 1.0,
            "the wheel turned {}",
            last.wheel_turn_rad
        );
        assert!((last.wheel_turn_rad + last.floor_shift_rad).abs() < 1e-9);
        // A voltage reversing every 0.1 s makes them slip (Figure 3.4): the wheel turns against
        // the floor, and the slip speed is what the figure reports.
        let mut hard = Vec::new();
        for half_period in 0..6 {
            let control_v = if half_period % 2 == 0 { -1.5 } else { 1.5 };
            hard.extend(drive(&params, &plant, &mut state, control_v, 0.1));
        }
        let slipping: Vec<&DriveFigure> = hard.iter().filter(|f| f.slipping).collect();
        assert!(!slipping.is_empty(), "no slip");
        assert!(slipping.iter().any(|f| f.slip_m_per_s.abs() > 0.01));
        let last = hard.last().expect("steps");
        assert!(
            (last.wheel_turn_rad + last.floor_shift_rad).abs() > 0.01,
            "the wheel should have turned against the floor: {last:?}"
        );
        assert!(hard.iter().all(|f| f.play_fraction.is_none()));
    }

    #[test]
    fn the_worm_sits_against_the_flank_it_drives_and_crosses_the_play_on_reversal() {
        let (params, plant, mut state) = plant_with(&[EffectId::Backlash]);
        let forward = drive(&params, &plant, &mut state, 1.0, 0.3);
        let last = forward.last().expect("steps");
        assert_eq!(last.worm, WormShown::Driving);
        let at_flank = last.play_fraction.expect("backlash has play");
        assert!((at_flank - 0.5).abs() < 1e-6, "{at_flank}");
        let reversed = drive(&params, &plant, &mut state, -1.0, 0.3);
        let free: Vec<f64> = reversed
            .iter()
            .filter(|f| f.worm == WormShown::Free)
            .filter_map(|f| f.play_fraction)
            .collect();
        assert!(!free.is_empty(), "the worm never floated in its play");
        assert!(free.iter().all(|p| p.abs() < 0.5 + 1e-9));
        assert!(
            free.iter().any(|p| p.abs() < 0.25),
            "it crossed the gap: {free:?}"
        );
        let back = reversed.last().and_then(|f| f.play_fraction).expect("play");
        assert!((back + 0.5).abs() < 1e-6, "{back}");
    }

    #[test]
    fn before_a_self_locking_worm_the_worm_shows_holding_while_the_motor_crosses_the_play() {
        let (params, plant, mut state) =
            plant_with(&[EffectId::BacklashBeforeWorm, EffectId::WormSelfLocking]);
        let mut figures = drive(&params, &plant, &mut state, 1.0, 0.3);
        figures.extend(drive(&params, &plant, &mut state, -1.0, 0.3));
        assert!(figures.iter().all(|f| f.play_fraction.is_none()));
        assert!(figures.iter().any(|f| f.worm == WormShown::Holding));
        assert!(figures.iter().all(|f| f.worm != WormShown::Free));
    }

    #[test]
    fn the_self_locking_worm_shows_when_it_blocks() {
        let (params, plant, mut state) = plant_with(&[EffectId::WormSelfLocking]);
        let driven = drive(&params, &plant, &mut state, 1.0, 0.5);
        assert!(driven.iter().all(|f| f.worm != WormShown::Locked));
        // Voltage off at speed: the cart's momentum would drive the worm back, and it blocks.
        let coasting = drive(&params, &plant, &mut state, 0.0, 0.2);
        assert!(coasting.iter().any(|f| f.worm == WormShown::Locked));
    }
}
