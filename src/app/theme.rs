//! Colours and sizes in one place (design tokens), and lecture mode's large type.

use egui::Color32;

pub const TRUE: Color32 = Color32::from_rgb(40, 110, 220);
pub const MEASURED: Color32 = Color32::from_rgb(230, 120, 30);
pub const CONTROL: Color32 = Color32::from_rgb(60, 160, 80);
pub const CURRENT: Color32 = Color32::from_rgb(170, 60, 170);
pub const BRANCH: Color32 = Color32::from_rgb(90, 90, 200);
pub const POLE: Color32 = Color32::from_rgb(220, 40, 40);
pub const GRID: Color32 = Color32::from_gray(140);
pub const WARNING: Color32 = Color32::from_rgb(210, 60, 30);
pub const CART: Color32 = Color32::from_rgb(150, 110, 70);
pub const STICK: Color32 = Color32::from_rgb(190, 190, 200);
pub const WHEEL: Color32 = Color32::from_gray(40);
pub const SLIP: Color32 = Color32::from_rgb(240, 60, 40);
pub const TRACK: Color32 = Color32::from_gray(110);

/// Larger text and stronger contrast in lecture mode.
pub fn apply(ctx: &egui::Context, lecture_mode: bool) {
    let zoom = if lecture_mode { 1.6 } else { 1.0 };
    if (ctx.zoom_factor() - zoom).abs() > 1e-3 {
        ctx.set_zoom_factor(zoom);
    }
}
