//! Lecture mode: large type, high contrast, the cart beside the traces.

use super::support::*;

#[test]
fn lecture_mode_is_large_black_on_white_with_few_controls_and_shortcuts_on_question_mark() {
    let mut harness = harness();
    assert!(
        harness.query_by_label("Effects").is_some(),
        "the tuning panel"
    );
    harness.key_press(egui::Key::L);
    harness.run_steps(3);
    assert!(harness.state().state.lecture_mode());
    assert!(
        harness.ctx.zoom_factor() > 1.5,
        "{}",
        harness.ctx.zoom_factor()
    );
    let visuals = harness.ctx.global_style().visuals.clone();
    assert!(!visuals.dark_mode);
    assert_eq!(visuals.text_color(), egui::Color32::BLACK);
    assert_eq!(visuals.panel_fill, egui::Color32::WHITE);
    assert!(harness.query_by_label("Effects").is_none(), "tuning hidden");
    assert!(
        harness.query_by_label("Root locus").is_none(),
        "analysis hidden"
    );
    assert!(
        harness.query_by_label("Nudge").is_some(),
        "the run bar stays"
    );

    harness.event(egui::Event::Text("?".into()));
    harness.run_steps(2);
    assert!(harness.query_by_label("Keyboard shortcuts").is_some());
    for (key, what) in [("Space", "play / pause"), ("← →", "nudge the stick")] {
        assert!(harness.query_by_label(key).is_some(), "{key}");
        assert!(harness.query_by_label(what).is_some(), "{what}");
    }

    harness.key_press(egui::Key::L);
    harness.run_steps(3);
    assert!(!harness.state().state.lecture_mode());
    assert!((harness.ctx.zoom_factor() - 1.0).abs() < 1e-6);
    assert_ne!(
        harness.ctx.global_style().visuals.panel_fill,
        egui::Color32::WHITE
    );
    assert!(harness.query_by_label("Effects").is_some());
}

#[test]
fn in_lecture_mode_the_time_axis_is_numbered_once_and_each_trace_keeps_three_levels() {
    // Large type on a 1280 x 800 projector left each trace, under the cart, about 65 points
    // tall, and the angle and position traces two y labels each; the time ticks under every
    // trace took a row of the large type apiece, though the stack shares one time axis.
    let mut harness = harness_of_size(egui::vec2(1280.0, 800.0));
    harness.key_press(egui::Key::L);
    harness.state_mut().state.run_for(5.0);
    harness.run_steps(3);
    assert!(harness.state().state.lecture_mode());
    let shown = trace_transforms(&harness);
    let last = shown.len() - 1;
    same_heights(&shown);
    // The cart is drawn beside the traces, its readout wrapped within its column, and the
    // drive inset above the stick.
    let middle = harness.ctx.content_rect().center().x;
    assert!(shown.iter().all(|t| t.frame().left() > middle));
    let readout = *painted_text_rects(&harness, |text| text.contains("(sensor "))
        .first()
        .expect("the readout");
    assert!(readout.right() < middle, "{readout:?}");
    assert!(painted_texts(&harness)
        .iter()
        .any(|t| t == "drive, magnified"));
    for (k, (name, shown)) in pendulab::app::TRACE_PLOTS.iter().zip(&shown).enumerate() {
        let frame = shown.frame();
        let left = egui::Rect::from_x_y_ranges(frame.left() - 80.0..=frame.left(), frame.y_range());
        let levels = numbers_in(&harness, left, true);
        assert!(levels.len() >= 3, "{name}: {levels:?}");
        let ticks = tick_labels_below(&harness, *frame);
        if k == last {
            assert!(ticks.len() >= 3, "{name} numbers the time axis: {ticks:?}");
        } else {
            assert!(ticks.is_empty(), "{name}: {ticks:?}");
        }
    }
}
