//! The traces: lines and bands, paint order, one time axis, axis labels, the data tip.

use super::support::*;

#[test]
fn the_quantized_traces_are_drawn_as_lines_and_only_gapless_runs_as_bands() {
    // The encoder's steps are 7.8 mm, so with the cart within a centimetre the measured
    // position is a staircase of a few levels. egui_plot's default would draw its simplified
    // points as a band filled from step to step; `app::lines::line` bands only the runs whose
    // points are in every pixel column (a noisy trace's), where the band is the line's pixels.
    let mut harness = harness();
    harness.state_mut().state.run_for(10.0);
    harness.run_steps(3);
    let trace = &harness.state().state.trace();
    let levels: std::collections::BTreeSet<i64> = trace
        .iter()
        .map(|s| (s.measured_position_m * 1e6).round() as i64)
        .collect();
    assert!(
        (2..10).contains(&levels.len()),
        "a staircase of a few levels: {levels:?}"
    );
    let position_frame = *trace_transforms(&harness)[1].frame();
    let shapes = all_shapes(&harness.output().shapes);
    let lines = shapes
        .iter()
        .filter(|shape| {
            matches!(
                shape,
                egui::Shape::Path(_) | egui::Shape::LineSegment { .. }
            )
        })
        .count();
    assert!(lines > 10, "{lines} lines drawn");
    for shape in &shapes {
        let egui::Shape::Band(band) = shape else {
            continue;
        };
        // egui_plot's band points are its one-point buckets, the later ones shifted by half a
        // point: neighbours of a gapless run are at most two and a half points apart.
        let widest = band
            .points
            .windows(2)
            .map(|w| w[1].x - w[0].x)
            .fold(0.0, f32::max);
        assert!(widest <= 2.5, "a band across a gap of {widest} points");
        let x = band.points[0].x;
        assert!(
            !(position_frame.x_range().contains(x)
                && position_frame.y_range().contains(band.points[0].y.min)),
            "a band in the position trace, the staircase's or the smooth line's"
        );
    }
}

#[test]
fn the_control_voltage_is_drawn_over_the_motor_current() {
    // At the driver's gain of 8 the current swings several times as far as the control
    // voltage; drawn over it, it hid the controller's output.
    let mut harness = harness();
    harness.state_mut().state.run_for(10.0);
    harness.run_steps(3);
    let trace = &harness.state().state.trace();
    let swing =
        |f: fn(&pendulab::sim::Sample) -> f64| trace.iter().map(|s| f(s).abs()).fold(0.0, f64::max);
    assert!(swing(|s| s.motor_current_a) > 2.0 * swing(|s| s.control_v));
    let drive = *trace_transforms(&harness)[2].frame();
    let colour = |shape: &egui::Shape| match shape {
        egui::Shape::Path(path) if drive.intersects(path.visual_bounding_rect()) => {
            Some(path.stroke.color.clone())
        }
        egui::Shape::Band(band) if drive.intersects(band.visual_bounding_rect()) => {
            Some(egui::epaint::ColorMode::Solid(band.fill))
        }
        _ => None,
    };
    let shapes = all_shapes(&harness.output().shapes);
    let last_of = |wanted: egui::Color32| {
        shapes
            .iter()
            .rposition(|shape| colour(shape) == Some(egui::epaint::ColorMode::Solid(wanted)))
            .unwrap_or_else(|| panic!("no line of {wanted:?} in the drive trace"))
    };
    assert!(last_of(pendulab::app::theme::CONTROL) > last_of(pendulab::app::theme::CURRENT));
}

#[test]
fn the_traces_share_one_time_axis_in_view_and_on_the_screen() {
    let mut harness = harness();
    harness.run_steps(30);
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    let shown = trace_transforms(&harness);
    let angle = shown[0].frame();
    for other in &shown[1..] {
        // The time axes start and end at the same x, whatever their tick labels are.
        assert!(
            (other.frame().left() - angle.left()).abs() < 0.5,
            "{:?} vs {angle:?}",
            other.frame()
        );
        assert!(
            (other.frame().right() - angle.right()).abs() < 0.5,
            "{:?} vs {angle:?}",
            other.frame()
        );
    }
    same_heights(&shown);
    let ranges = time_ranges(&shown);
    assert!(ranges[0][1] > ranges[0][0], "{ranges:?}");
    assert!(ranges.iter().all(|r| r == &ranges[0]), "{ranges:?}");

    // Dragging the angle trace to the right pans all three back in time.
    drag(&mut harness, angle.center(), egui::vec2(150.0, 0.0), 5);
    harness.run_steps(1);
    let panned = time_ranges(&trace_transforms(&harness));
    let seconds_per_point = (ranges[0][1] - ranges[0][0]) / f64::from(angle.width());
    assert!(
        ranges[0][0] - panned[0][0] > 100.0 * seconds_per_point,
        "{ranges:?} -> {panned:?}"
    );
    assert!(panned.iter().all(|r| r == &panned[0]), "{panned:?}");
}

#[test]
fn each_trace_labels_its_y_axis_at_three_levels_or_more() {
    // egui_plot's own labels gave the angle and position traces "0.01" and "0" only.
    let mut harness = harness();
    harness.state_mut().state.run_for(5.0);
    harness.run_steps(3);
    for (name, shown) in pendulab::app::TRACE_PLOTS
        .iter()
        .zip(trace_transforms(&harness))
    {
        let frame = shown.frame();
        let left = egui::Rect::from_x_y_ranges(frame.left() - 80.0..=frame.left(), frame.y_range());
        let labels = numbers_in(&harness, left, true);
        assert!(labels.len() >= 3, "{name}: {labels:?}");
    }
}

#[test]
fn hovering_a_paused_trace_reads_the_sample_with_its_time_and_unit() {
    let mut harness = paused_after(3.0);
    let sample = harness
        .state()
        .state
        .trace()
        .back()
        .expect("samples")
        .clone();
    let angle = trace_transforms(&harness)[0];
    let at = angle.position_from_point(&egui_plot::PlotPoint::new(
        sample.time_secs,
        sample.angle_rad,
    ));
    harness.hover_at(at);
    harness.run_steps(2);
    let texts = painted_texts(&harness);
    let read = format!("t = {:.2} s", sample.time_secs);
    let label = texts
        .iter()
        .find(|t| t.contains(&read) && t.ends_with(" rad"))
        .unwrap_or_else(|| panic!("no hover text with {read} in {texts:?}"));
    assert!(label.starts_with("angle, "), "{label}");
}

#[test]
fn the_time_axis_is_labelled_in_steps_of_1_2_or_5_whatever_the_window_holds() {
    // On egui_plot's powers of ten, a trace of 8 to 10 s faded its labels every second out
    // and kept only 0 and 10.
    let mut harness = harness();
    for seconds in [3.0, 6.0, 9.0, 30.0] {
        harness.state_mut().state.run_for(seconds);
        harness.run_steps(3);
        let drive = *trace_transforms(&harness)[2].frame();
        let labels = tick_labels_below(&harness, drive);
        assert!(labels.len() >= 4, "{seconds} s more: {labels:?}");
        let step = labels[1] - labels[0];
        assert!(
            labels
                .windows(2)
                .all(|w| ((w[1] - w[0]) - step).abs() < 1e-9),
            "uneven: {labels:?}"
        );
        let mantissa = step / 10f64.powf(step.log10().floor());
        assert!(
            [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
            "step {step}: {labels:?}"
        );
    }
}
