//! Colours and sizes in one place (design tokens), lecture mode's large type, and the fonts.

use std::cell::Cell;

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

/// The plot `name` (its memory under `egui::Id::unique(name)`) as one of the stack of time
/// traces `stack`, which share their time axis:
/// - panning or zooming one pans or zooms them all, and the hovered time is marked on each
///   (egui_plot's `link_axis` and `link_cursor`);
/// - the y axes have one width, so that the time axes line up. egui_plot sizes a y axis by its
///   widest tick label, and the angle's ("0.01"), the position's ("-0.005") and the voltage's
///   ("1") differ, so each time axis started at a different x. The width holds a six-character
///   tick label ("-0.005") and the axis label beside it, measured as egui_plot 0.38 does
///   (`axis.rs`: the widest tick label with 4 points either side, then the label's row and a
///   quarter of it as a gap). A wider tick label still widens its own axis;
/// - the time ticks are on a `decimal_grid` (every 1, 2 or 5 times a power of ten seconds, at
///   least `TIME_LABEL_PX` apart). On egui_plot's powers of ten, a trace 500 points wide
///   labelled every second up to 8 s, then faded those out and labelled only 0 and 10;
/// - the y axis, labelled `y_label`, is a `small_y_axis`. egui_plot's own labelled a trace's
///   centimetres with "0.01" and "0" only;
/// - hovering writes the nearest sample's time and value with its unit (`trace_hover`), and
///   notes that time in `tipped`, if given;
/// - the time axis under it is as `time_axis` says, [`TimeAxis::height_pt`] tall.
pub fn stacked_trace<'a>(
    name: &str,
    ui: &egui::Ui,
    stack: egui::Id,
    y_label: &str,
    time_axis: TimeAxis,
    tipped: Option<&'a Cell<Option<f64>>>,
) -> egui_plot::Plot<'a> {
    let plot = egui_plot::Plot::new(name).id(egui::Id::unique(name));
    const SIDE_MARGIN_PT: f32 = 4.0;
    let font = egui::TextStyle::Body.resolve(ui.style());
    let row_pt = ui.text_style_height(&egui::TextStyle::Body);
    let widest_tick_pt = ui
        .painter()
        .layout_no_wrap("-0.005".to_owned(), font, Color32::PLACEHOLDER)
        .size()
        .x;
    let label = if time_axis == TimeAxis::Labelled {
        TIME_AXIS_LABEL
    } else {
        ""
    };
    // The axis's least height is its whole height, so that a stack's frames are as tall as
    // planned from the first frame (egui_plot sizes it by the labels of the frame before).
    small_y_axis(plot, y_label)
        .custom_x_axes(vec![
            decimal_x_hints(label, TIME_LABEL_PX).min_thickness(time_axis.height_pt(ui))
        ])
        .x_grid_spacer(decimal_grid(TIME_LABEL_PX))
        .show_axes([time_axis != TimeAxis::Hidden, true])
        .link_axis(stack, [true, false])
        .link_cursor(stack, [true, false])
        .y_axis_min_width(widest_tick_pt + 2.0 * SIDE_MARGIN_PT + row_pt * (1.0 + LABEL_GAP))
        .label_formatter(trace_hover(unit_in(y_label).map(str::to_owned), tipped))
}

/// The label of a stack's time axis.
const TIME_AXIS_LABEL: &str = "t (s)";

/// What a trace of a stack shows of the time axis under it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeAxis {
    /// Only the grid: the trace below numbers the shared axis.
    Hidden,
    /// The tick labels.
    Numbered,
    /// The tick labels and "t (s)" under them: the stack's last trace.
    Labelled,
}

impl TimeAxis {
    /// The height the axis takes under the plot's frame, points, as egui_plot 0.38 lays it
    /// out (`axis.rs`): a row of tick labels, then for the label its row and a quarter of it
    /// as a gap; at least the axis's 14-point least thickness.
    pub fn height_pt(self, ui: &egui::Ui) -> f32 {
        let row_pt = ui.text_style_height(&egui::TextStyle::Body);
        match self {
            Self::Hidden => 0.0,
            Self::Numbered => row_pt.max(14.0),
            Self::Labelled => (row_pt * (2.0 + LABEL_GAP)).max(14.0),
        }
    }
}

/// The gap between an axis label and the plot, a fraction of its row (egui_plot 0.38's
/// `AXIS_LABEL_GAP`).
const LABEL_GAP: f32 = 0.25;

/// The text beside the pointer on a plot over time (a trace, a response): the nearest
/// sample's series, time and value with its unit (the series's own, as in "control voltage
/// (V)", else `axis_unit`), so that a paused trace can be read. Away from the samples, the
/// time under the pointer. egui_plot shows no text at all without a formatter, only the
/// crosshair. The time of the sample read is noted in `tipped`, if given: on a simplified line
/// (`lines::simplify`) the nearest drawn sample can be some way from the pointer's time, and
/// what else shows the moment (the recalled cart) shows this one.
pub fn trace_hover<'a>(
    axis_unit: Option<String>,
    tipped: Option<&'a Cell<Option<f64>>>,
) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> + 'a {
    move |hover| match *hover {
        egui_plot::HoverPosition::NearDataPoint {
            plot_name,
            position,
            ..
        } => {
            if let Some(tipped) = tipped {
                tipped.set(Some(position.x));
            }
            let unit = unit_in(plot_name).or(axis_unit.as_deref());
            let value = significant(position.y, 4);
            Some(match unit {
                Some(unit) => format!("{plot_name}\nt = {:.2} s\n{value} {unit}", position.x),
                None => format!("{plot_name}\nt = {:.2} s\n{value}", position.x),
            })
        }
        egui_plot::HoverPosition::Elsewhere { position } => {
            Some(format!("t = {:.2} s", position.x))
        }
    }
}

/// The unit a label ends with in parentheses: "rad" of "angle (rad)".
fn unit_in(label: &str) -> Option<&str> {
    let inner = label.trim_end().strip_suffix(')')?;
    let open = inner.rfind('(')?;
    Some(&inner[open + 1..]).filter(|unit| !unit.is_empty())
}

/// A duration in milliseconds as a label writes it: "10 ms", "2.5 ms", to the microsecond
/// (0.0041 s is "4.1 ms", not the "4.1000000000000005 ms" of the product in floating point).
pub fn milliseconds(secs: f64) -> String {
    format!("{} ms", (secs * 1e6).round() / 1e3)
}

/// `value` with `digits` significant digits in fixed notation (at most 9 decimals): a trace's
/// angles are thousandths of a radian and its voltages units.
pub(crate) fn significant(value: f64, digits: i32) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let decimals = (digits - 1 - value.abs().log10().floor() as i32).clamp(0, 9) as usize;
    format!("{value:.decimals$}")
}

/// `plot` with the x axis of a narrow plot, labelled `label`. egui_plot labels x ticks only
/// where they are 60 points or more apart, which on the root locus (about 300 points wide,
/// ticks every 10 1/s) left a single "0"; 36 to 45 points still fit a number of three or four
/// characters, and a label that does not fit is skipped. The ticks are on a `decimal_grid`:
/// on egui_plot's powers of ten, a locus 290 points wide put its labels every 10 at 31
/// points, too close to draw, and labelled only 0.
pub fn narrow_x_axis<'a>(plot: egui_plot::Plot<'a>, label: &str) -> egui_plot::Plot<'a> {
    decimal_x_axis(plot, label, NARROW_X_LABEL_PX)
}

/// `plot` with an x axis labelled `label` whose ticks are on a `decimal_grid` at least
/// `label_px` points apart, drawn fully from there and faded in from 0.8 of it, with the
/// decimals of their step (`decimal_label`).
fn decimal_x_axis<'a>(
    plot: egui_plot::Plot<'a>,
    label: &str,
    label_px: f64,
) -> egui_plot::Plot<'a> {
    plot.custom_x_axes(vec![decimal_x_hints(label, label_px)])
        .x_grid_spacer(decimal_grid(label_px))
}

/// The x axis of [`decimal_x_axis`], without its grid.
fn decimal_x_hints(label: &str, label_px: f64) -> egui_plot::AxisHints<'static> {
    egui_plot::AxisHints::new_x()
        .label(label)
        .label_spacing((0.8 * label_px) as f32..=label_px as f32)
        .formatter(decimal_label)
}

/// Least distance in points between labelled ticks on a narrow plot's x axis.
const NARROW_X_LABEL_PX: f64 = 45.0;

/// Grid lines for a small plot's y axis, with its tick labels at least `label_px` points apart:
/// the labelled lines are the smallest 1, 2 or 5 times a power of ten that far apart, with
/// finer lines between (a fifth or a half of them) and coarser ones ten times apart.
/// egui_plot's default spacer steps by powers of ten only, so a small plot whose range is
/// about one unit (a correlogram from -0.2 to 1 in 80 points) had lines every 0.1, too close
/// to label, and every 1: it labelled only 0 and 1. Each level is a multiple of the finer
/// ones, as egui_plot's line strengths need. `GridInput::base_step_size` is 8 points of value
/// (egui_plot's default `grid_spacing`), which gives the value per point.
fn decimal_grid(label_px: f64) -> impl Fn(egui_plot::GridInput) -> Vec<egui_plot::GridMark> {
    egui_plot::uniform_grid_spacer(move |input| {
        let per_point = input.base_step_size.max(f64::MIN_POSITIVE) / 8.0;
        let wanted = per_point * label_px;
        let decade = 10f64.powf(wanted.log10().floor());
        let mantissa = wanted / decade;
        let (labelled, finer) = if mantissa <= 1.0 {
            (decade, 5.0)
        } else if mantissa <= 2.0 {
            (2.0 * decade, 2.0)
        } else if mantissa <= 5.0 {
            (5.0 * decade, 5.0)
        } else {
            (10.0 * decade, 5.0)
        };
        [labelled / finer, labelled, 10.0 * labelled]
    })
}

/// `plot` with the y axis of a small plot, labelled `label`: tick labels as close as their
/// text allows (16 to 20 points, fully drawn from 20), on a `decimal_grid` labelled every
/// 20 points or more, with the decimals of their step (`decimal_label`).
pub fn small_y_axis<'a>(plot: egui_plot::Plot<'a>, label: &str) -> egui_plot::Plot<'a> {
    plot.custom_y_axes(vec![egui_plot::AxisHints::new_y()
        .label(label)
        .label_spacing(16.0..=SMALL_Y_LABEL_PX as f32)
        .formatter(decimal_label)])
        .y_grid_spacer(decimal_grid(SMALL_Y_LABEL_PX))
}

/// A tick label with the decimals its grid level needs: one for steps of 0.1 to 0.5, two for
/// 0.01 to 0.05; zero as "0". egui_plot's default rounds the logarithm, which gives 0.5 no
/// decimals and wrote the tick at 0.5 as "0".
fn decimal_label(mark: egui_plot::GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    // Zero is written "0", also when computed as a tiny negative multiple of the step. It is
    // labelled by the coarsest grid level, whose decimals ("0.0" among "0.005" and "0.010")
    // looked like a loss of precision at the axis's most read value.
    if mark.value.abs() < 1e-9 * mark.step_size {
        return "0".to_owned();
    }
    let decimals = (-mark.step_size.log10() - 1e-9).ceil().max(0.0) as usize;
    format!("{:.decimals$}", mark.value)
}

/// Where [`small_y_axis`] draws its labels fully, points.
const SMALL_Y_LABEL_PX: f64 = 20.0;

/// Least distance in points between labelled ticks on a trace's time axis: a label such as
/// "12.5" is about 30 points wide, and twice that keeps the labels apart at a glance.
const TIME_LABEL_PX: f64 = 60.0;

/// egui's default fonts (Ubuntu Light, Hack, egui's icons) cut down to the scripts the app
/// writes in (`scripts/subset-fonts`): 133 KB instead of the 675 KB of eframe's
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

/// `frame` without its fill, for the panels: the app clears the screen to the panels' colour
/// (its `clear_color`), so that a software renderer has one full-screen fill less to
/// rasterize a frame. In headless Chromium with SwiftShader that took the frame rate from 13.0
/// to 14.6 frames per second at 1280 x 800 and from 38.7 to 48.5 at 800 x 500
/// (BENCHMARKS.md, "Frames per second").
pub fn unfilled(frame: egui::Frame) -> egui::Frame {
    frame.fill(Color32::TRANSPARENT)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step sizes of the marks the spacer gives, smallest first.
    fn steps(bounds: (f64, f64), points_per_unit: f64) -> Vec<f64> {
        let marks = decimal_grid(SMALL_Y_LABEL_PX)(egui_plot::GridInput {
            bounds,
            base_step_size: 8.0 / points_per_unit,
        });
        let mut steps: Vec<f64> = marks.iter().map(|m| m.step_size).collect();
        steps.sort_by(f64::total_cmp);
        steps.dedup();
        steps
    }

    #[test]
    fn a_sample_time_is_written_in_milliseconds_without_floating_point_residue() {
        assert_eq!(milliseconds(0.01), "10 ms");
        assert_eq!(milliseconds(0.003), "3 ms");
        assert_eq!(milliseconds(0.0041), "4.1 ms");
        assert_eq!(milliseconds(0.0025), "2.5 ms");
        assert_eq!(milliseconds(0.0001), "0.1 ms");
        // What the product alone would have written.
        assert_eq!(format!("{} ms", 0.0041 * 1e3), "4.1000000000000005 ms");
    }

    #[test]
    fn a_hovered_sample_is_read_with_its_unit() {
        assert_eq!(unit_in("angle (rad)"), Some("rad"));
        assert_eq!(unit_in("control voltage (V)"), Some("V"));
        assert_eq!(unit_in("V, A"), None);
        assert_eq!(unit_in("x ()"), None);
        assert_eq!(significant(0.0041234, 4), "0.004123");
        assert_eq!(significant(-1.23456, 4), "-1.235");
        assert_eq!(significant(12.5, 4), "12.50");
        assert_eq!(significant(0.0, 4), "0");
        let hover = trace_hover(Some("rad".into()), None);
        let near = |name| egui_plot::HoverPosition::NearDataPoint {
            plot_name: name,
            position: egui_plot::PlotPoint::new(3.214, 0.0041234),
            index: 0,
        };
        assert_eq!(
            hover(&near("angle, true")).as_deref(),
            Some("angle, true\nt = 3.21 s\n0.004123 rad")
        );
        // A series with its own unit keeps it.
        assert_eq!(
            hover(&near("motor current (A)")).as_deref(),
            Some("motor current (A)\nt = 3.21 s\n0.004123 A")
        );
        let elsewhere = egui_plot::HoverPosition::Elsewhere {
            position: egui_plot::PlotPoint::new(1.0, 2.0),
        };
        assert_eq!(hover(&elsewhere).as_deref(), Some("t = 1.00 s"));
    }

    #[test]
    fn tick_labels_have_the_decimals_of_their_step() {
        let label = |value, step_size| {
            decimal_label(egui_plot::GridMark { value, step_size }, &(0.0..=1.0))
        };
        assert_eq!(label(0.5, 0.5), "0.5");
        assert_eq!(label(1.0, 0.5), "1.0");
        assert_eq!(label(-0.2, 0.2), "-0.2");
        assert_eq!(label(0.05, 0.05), "0.05");
        assert_eq!(label(20.0, 20.0), "20");
        assert_eq!(label(-1e-17, 0.1), "0");
        assert_eq!(label(0.0, 0.05), "0");
    }

    #[test]
    fn the_decimal_grid_labels_one_two_or_five_times_a_power_of_ten_at_least_20_points_apart() {
        // A correlogram from -0.2 to 1 in 80 points: labels every 0.5 (32 points), not only at
        // 0 and 1 (0 is also a line of the coarsest level, 5).
        assert_eq!(steps((-0.2, 1.0), 80.0 / 1.2), vec![0.1, 0.5, 5.0]);
        for k in 0..200 {
            let points_per_unit = 10f64.powf(-3.0 + f64::from(k) * 0.037);
            let reach = 1000.0 / points_per_unit;
            let found = steps((-reach, reach), points_per_unit);
            let labelled_px = found[1] * points_per_unit;
            assert!(
                (SMALL_Y_LABEL_PX..2.5 * SMALL_Y_LABEL_PX + 1e-9).contains(&labelled_px),
                "{points_per_unit} points per unit: {found:?}"
            );
            for step in &found {
                let mantissa = step / 10f64.powf(step.log10().floor());
                let nice = [1.0, 2.0, 5.0, 10.0]
                    .iter()
                    .any(|m| (mantissa - m).abs() < 1e-9);
                assert!(nice, "{points_per_unit}: step {step}");
                let multiple = step / found[0];
                assert!((multiple - multiple.round()).abs() < 1e-9, "{found:?}");
            }
        }
    }
}
