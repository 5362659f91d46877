//! The cart and drive view: the magnified drive, dragging the cart, the ended run, the recalled moment.

use super::support::*;

#[test]
fn the_drive_is_shown_magnified_with_the_state_of_its_wheel_and_worm() {
    let mut harness = harness();
    harness.run_steps(2);
    let texts = painted_texts(&harness);
    assert!(texts.iter().any(|t| t == "drive, magnified"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "wheel: rolling"), "{texts:?}");
    assert!(texts.iter().any(|t| t == "worm: in mesh"), "{texts:?}");
    // Where there is no room (a narrow window), the cart is drawn without it.
    let narrow = harness_of_size(egui::vec2(800.0, 500.0));
    let texts = painted_texts(&narrow);
    assert!(!texts.iter().any(|t| t == "drive, magnified"), "{texts:?}");
}

#[test]
fn dragging_the_cart_view_pushes_the_stick() {
    let mut harness = harness();
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    let still = harness
        .state()
        .state
        .simulation()
        .state()
        .angular_velocity_rad_per_s;
    drag(
        &mut harness,
        egui::pos2(700.0, 200.0),
        egui::vec2(32.0, 0.0),
        4,
    );
    let pushed = harness
        .state()
        .state
        .simulation()
        .state()
        .angular_velocity_rad_per_s;
    assert!(pushed - still > 0.2, "{still} -> {pushed}");
}

#[test]
fn a_run_that_left_the_track_says_so_over_the_cart_and_whole_in_the_run_bar() {
    // The browser's 1280 points: the run bar's last row had "left the track at 3.78" and a
    // lone "s" below it.
    let mut harness = harness_of_size(egui::vec2(1280.0, 800.0));
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::LoadPreset(
            "thesis-1m-angle-only".into(),
        ));
    harness.state_mut().state.run_for(20.0);
    harness.run_steps(2);
    let status = harness.state().state.simulation().status().to_string();
    assert!(status.starts_with("left the track at "), "{status}");
    let shown: Vec<_> = all_shapes(&harness.output().shapes)
        .into_iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) if text.galley.text() == status => Some(text.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(shown.len(), 2, "in the run bar and over the cart");
    for text in &shown {
        assert_eq!(text.galley.rows.len(), 1, "on one row: {status}");
    }
}

#[test]
fn hovering_a_paused_trace_recalls_the_cart_as_it_was_then() {
    let mut harness = paused_after(3.0);
    let then = harness.state().state.trace()[100].clone();
    let angle = trace_transforms(&harness)[0];
    // At the top of the plot, away from the lines: the moment under the pointer.
    let at = egui::pos2(
        angle
            .position_from_point(&egui_plot::PlotPoint::new(then.time_secs, 0.0))
            .x,
        angle.frame().top() + 4.0,
    );
    let label = format!("t = {:.2} s", then.time_secs);
    assert_eq!(cart_view_texts_equal(&harness, &label), 0);
    harness.hover_at(at);
    harness.run_steps(2);
    assert_eq!(
        cart_view_texts_equal(&harness, &label),
        1,
        "the moment is recalled"
    );
    // Running again, the trace moves under the pointer: nothing is recalled.
    harness.get_by_label("Play").click();
    harness.hover_at(at);
    harness.run_steps(2);
    assert_eq!(cart_view_texts_equal(&harness, &label), 0);
}

#[test]
fn the_recalled_cart_is_at_the_moment_the_data_tip_reads() {
    // The tip reads the nearest drawn sample, which on a simplified line can be a few
    // samples from the pointer's time; the cart recalled must be that sample's.
    let mut harness = paused_after(3.0);
    let angle = trace_transforms(&harness)[0];
    let trace = harness.state().state.trace().clone();
    let mut compared = 0;
    for index in (20..trace.len()).step_by(23) {
        let sample = &trace[index];
        // Beside the line, a few milliseconds after the sample.
        let at = angle.position_from_point(&egui_plot::PlotPoint::new(
            sample.time_secs + 0.004,
            sample.angle_rad,
        )) + egui::vec2(0.0, 3.0);
        harness.hover_at(at);
        harness.run_steps(2);
        let texts = painted_texts(&harness);
        // The tip, not the legend's entries.
        let Some(tip) = texts
            .iter()
            .find(|t| t.starts_with("angle, ") && t.contains('\n'))
        else {
            continue;
        };
        let read = tip.lines().nth(1).expect("the tip's time").to_owned();
        assert_eq!(
            cart_view_texts_equal(&harness, &read),
            1,
            "{tip:?}, {texts:?}"
        );
        compared += 1;
    }
    assert!(compared >= 5, "{compared} tips compared");
}
