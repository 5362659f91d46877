//! The app as a whole: the panels' background and the fonts.

use super::support::*;

#[test]
fn the_panels_leave_their_background_to_the_clear_colour() {
    // A panel's fill covers its whole area, which a software renderer rasterizes every frame;
    // the clear colour paints it for nothing.
    let mut harness = harness();
    for lecture in [false, true] {
        if lecture {
            harness.key_press(egui::Key::L);
            harness.run_steps(3);
        }
        let screen = harness.ctx.content_rect();
        // The harness's own frame around the app's ui (egui_kittest's `AppKind::run_ui`, 8
        // points in from the screen's left, top and right); eframe gives the app the bare
        // screen.
        let is_harness_frame = |rect: egui::Rect| {
            rect.min == screen.min + egui::vec2(8.0, 8.0) && rect.max.x == screen.max.x - 8.0
        };
        let large_fills: Vec<String> = all_shapes(&harness.output().shapes)
            .into_iter()
            .filter_map(|shape| match shape {
                egui::Shape::Rect(r)
                    if r.fill.a() > 0
                        && r.rect.area() > 0.2 * screen.area()
                        && !is_harness_frame(r.rect) =>
                {
                    Some(format!("{:?} {:?}", r.rect, r.fill))
                }
                _ => None,
            })
            .collect();
        assert!(large_fills.is_empty(), "lecture {lecture}: {large_fills:?}");
        let visuals = harness.ctx.global_style().visuals.clone();
        assert_eq!(
            eframe::App::clear_color(harness.state(), &visuals),
            visuals.panel_fill.to_normalized_gamma_f32(),
            "lecture {lecture}"
        );
    }
}

/// Every character of the string literals in `src` (the labels, the diagnosis's words, the
/// error messages) has a glyph in both of the app's font families: text the other tests do not
/// show is checked here.
#[test]
fn the_fonts_have_every_character_the_app_writes() {
    let mut harness = harness();
    harness.run_steps(1);
    let mut literals = String::new();
    let mut pending = vec![std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")];
    while let Some(path) = pending.pop() {
        if path.is_dir() {
            pending.extend(
                std::fs::read_dir(&path)
                    .expect("src")
                    .map(|e| e.expect("entry").path()),
            );
        } else if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).expect("source");
            for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
                // The text between quotes (escapes and all; only their characters matter).
                for (i, part) in line.split('"').enumerate() {
                    if i % 2 == 1 {
                        literals.push_str(part);
                    }
                }
            }
        }
    }
    let mut missing = std::collections::BTreeSet::new();
    harness.ctx.fonts_mut(|fonts| {
        for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
            let font = egui::FontId::new(14.0, family);
            for c in literals.chars().filter(|c| !c.is_control()) {
                if !fonts.has_glyph(&font, c) {
                    missing.insert(c);
                }
            }
        }
    });
    assert!(literals.contains('φ'), "the scan found the literals");
    assert!(missing.is_empty(), "no glyph for {missing:?}");
}
