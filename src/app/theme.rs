//! Colours and sizes in one place (design tokens), lecture mode's large type, and the fonts.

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

/// Lecture mode for a projector: 1.6 times the type, black on white whatever the system's
/// theme, and plot lines twice as thick ([`line_width`]). Leaving it restores egui's zoom, its
/// light visuals and the system's theme.
pub fn apply(ctx: &egui::Context, lecture_mode: bool) {
    let zoom = if lecture_mode { 1.6 } else { 1.0 };
    if (ctx.zoom_factor() - zoom).abs() > 1e-3 {
        ctx.set_zoom_factor(zoom);
    }
    let (preference, visuals) = if lecture_mode {
        (egui::ThemePreference::Light, high_contrast())
    } else {
        (egui::ThemePreference::System, egui::Visuals::light())
    };
    if ctx.options(|o| o.theme_preference) != preference {
        ctx.set_theme(preference);
    }
    if ctx.style_of(egui::Theme::Light).visuals != visuals {
        ctx.set_visuals_of(egui::Theme::Light, visuals);
    }
}

/// The width of a plot line, points: egui_plot's 1.5, doubled in lecture mode.
pub fn line_width(lecture_mode: bool) -> f32 {
    if lecture_mode {
        3.0
    } else {
        1.5
    }
}

/// egui's light visuals with black text and strokes on white panels, and darker widget
/// frames: the grey-on-grey of the defaults washes out on a projector.
pub fn high_contrast() -> egui::Visuals {
    let mut visuals = egui::Visuals::light();
    visuals.override_text_color = Some(Color32::BLACK);
    visuals.panel_fill = Color32::WHITE;
    visuals.window_fill = Color32::WHITE;
    visuals.extreme_bg_color = Color32::WHITE;
    visuals.faint_bg_color = Color32::from_gray(230);
    let widgets = &mut visuals.widgets;
    for state in [
        &mut widgets.noninteractive,
        &mut widgets.inactive,
        &mut widgets.hovered,
        &mut widgets.active,
        &mut widgets.open,
    ] {
        state.fg_stroke = egui::Stroke::new(state.fg_stroke.width.max(1.5), Color32::BLACK);
        state.bg_stroke = egui::Stroke::new(state.bg_stroke.width.max(1.0), Color32::from_gray(60));
    }
    widgets.noninteractive.bg_stroke.color = Color32::from_gray(90);
    widgets.inactive.weak_bg_fill = Color32::from_gray(215);
    widgets.inactive.bg_fill = Color32::from_gray(200);
    visuals
}

/// The legend of a trace that scrolls: in the top left corner, over the oldest samples, so
/// that the newest ones (at the right, where a lecture looks) are never hidden.
pub fn trace_legend() -> egui_plot::Legend {
    egui_plot::Legend::default().position(egui_plot::Corner::LeftTop)
}

/// The x axis of a narrow plot, labelled `label`. egui_plot labels x ticks only where they are
/// 60 points or more apart, which on the root locus (about 300 points wide, ticks every 10 1/s)
/// left a single "0"; 30 points still fit a number of three or four characters, and a label
/// that does not fit is skipped.
pub fn narrow_x_axis(label: &str) -> Vec<egui_plot::AxisHints<'static>> {
    vec![egui_plot::AxisHints::new_x()
        .label(label)
        .label_spacing(30.0..=45.0)]
}

/// egui's default fonts (Ubuntu Light, Hack, egui's icons) cut down to the scripts the app
/// writes in (`scripts/subset-fonts`): 167 KB instead of the 675 KB of eframe's
/// `default_fonts`, most of the web build's difference to a bare eframe app. Text outside
/// them (a file name in another script) shows as boxes.
pub fn fonts() -> egui::FontDefinitions {
    use egui::{FontData, FontFamily, FontTweak};
    use std::sync::Arc;
    let mut fonts = egui::FontDefinitions::empty();
    let data = [
        (
            "Ubuntu-Light",
            include_bytes!("../../assets/fonts/Ubuntu-Light.ttf").as_slice(),
            1.0,
        ),
        (
            "Hack",
            include_bytes!("../../assets/fonts/Hack-Regular.ttf").as_slice(),
            1.0,
        ),
        // As egui scales its icons.
        (
            "egui-icons",
            include_bytes!("../../assets/fonts/egui-icons.ttf").as_slice(),
            0.9,
        ),
    ];
    for (name, bytes, scale) in data {
        let font = FontData::from_static(bytes).tweak(FontTweak {
            scale,
            ..Default::default()
        });
        fonts.font_data.insert(name.into(), Arc::new(font));
    }
    // Each family falls back on the other (Hack has the arrows Ubuntu Light lacks).
    let family = |names: [&str; 3]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
    fonts.families.insert(
        FontFamily::Proportional,
        family(["Ubuntu-Light", "Hack", "egui-icons"]),
    );
    fonts.families.insert(
        FontFamily::Monospace,
        family(["Hack", "Ubuntu-Light", "egui-icons"]),
    );
    fonts
}
