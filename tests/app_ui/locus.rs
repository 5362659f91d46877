//! The analysis panel: the root locus, the LQR poles, the closed-loop response, their data tips.

use super::support::*;

#[test]
fn placing_a_pole_on_the_locus_sets_the_gain_that_puts_it_there() {
    use pendulab::analysis::rlocus::LocusParam;
    use pendulab::app::AppCommand;
    let mut app = PendulabApp::with_params(Params::default());
    app.state.apply(AppCommand::SetLocus {
        param: LocusParam::Kp,
        discrete: false,
    });
    let (point, value) = {
        let locus = app.state.locus().as_ref().expect("a locus");
        let k = locus.values.len() / 3;
        let z = locus.branches[0][k];
        (z, locus.values[k])
    };
    app.state.apply(AppCommand::PlacePole {
        re: point.re,
        im: point.im,
    });
    assert!(app.state.message().is_none(), "{:?}", app.state.message());
    let kp = LocusParam::Kp.current(app.state.params());
    assert!(
        (kp - value).abs() < 1e-6 * value.max(1.0),
        "{kp} for {value}"
    );
    // Far off the locus: refused, the gain stays.
    app.state.apply(AppCommand::PlacePole { re: 3.0, im: 40.0 });
    assert!(app.state.message().is_some());
    assert_eq!(LocusParam::Kp.current(app.state.params()), kp);
}

#[test]
fn the_response_panel_shows_the_closed_loop_step_and_impulse() {
    use pendulab::analysis::response::Input;
    let mut app = PendulabApp::with_params(Params::default());
    let step = app.state.response().clone().expect("a step response");
    assert_eq!(step.time_secs.len(), step.angle_rad.len());
    // A positive voltage pushes the cart towards +x, and the stick first leans back (φ < 0,
    // eq. 4.1 and 4.2: the cart's acceleration tilts the stick the other way).
    let early = 5;
    assert!(
        step.position_m[early] > 0.0,
        "{:?}",
        &step.position_m[..early + 1]
    );
    assert!(
        step.angle_rad[early] < 0.0,
        "{:?}",
        &step.angle_rad[..early + 1]
    );
    assert!(step
        .angle_rad
        .iter()
        .chain(&step.position_m)
        .all(|v| v.is_finite()));
    app.state
        .apply(pendulab::app::AppCommand::SetResponseInput(Input::Impulse));
    let impulse = app.state.response().clone().expect("an impulse response");
    assert_ne!(impulse.angle_rad, step.angle_rad);
}

#[test]
fn hovering_a_pole_gives_its_damping_natural_frequency_and_gain() {
    let mut harness = harness();
    let pole = {
        let locus = harness.state_mut().state.locus().as_ref().expect("a locus");
        *locus
            .current_poles
            .iter()
            .find(|p| p.im > 1.0)
            .expect("a complex closed-loop pole")
    };
    let plot = plot_transform(&harness, pendulab::app::LOCUS_PLOT);
    harness.hover_at(plot.position_from_point(&egui_plot::PlotPoint::new(pole.re, pole.im)));
    harness.run_steps(2);
    let damping = pendulab::analysis::damping::Damping::of_s(pole).expect("defined");
    let texts = painted_texts(&harness);
    let tip = texts
        .iter()
        .find(|t| t.starts_with("closed-loop poles\ns = "))
        .unwrap_or_else(|| panic!("no pole tip in {texts:?}"));
    assert!(tip.contains(&format!("ζ = {:.3}", damping.ratio)), "{tip}");
    assert!(tip.contains(" ± "), "a complex pair: {tip}");
    assert!(tip.ends_with("kp = 25.00"), "the current gain: {tip}");
}

#[test]
fn the_lqr_poles_are_read_in_the_s_plane_or_the_z_plane() {
    use pendulab::analysis::damping::{s_of_z, Damping};
    let mut harness = harness();
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::LoadPreset("lqr".into()));
    harness.run_steps(2);
    let sample_time_secs = harness.state().state.params().interface.sample_time_secs;
    let z = {
        let locus = harness
            .state_mut()
            .state
            .lqr_locus()
            .as_ref()
            .expect("a locus");
        *locus
            .current_poles
            .iter()
            .find(|p| p.im > 0.01)
            .expect("a complex design pole")
    };
    let damping = Damping::of_z(z, sample_time_secs).expect("defined");
    let tip_at = |harness: &mut Harness<'static, PendulabApp>, pole: egui_plot::PlotPoint| {
        let plot = plot_transform(harness, pendulab::app::LQR_PLOT);
        harness.hover_at(plot.position_from_point(&pole));
        harness.run_steps(2);
        let texts = painted_texts(harness);
        texts
            .into_iter()
            .find(|t| t.starts_with("design poles\n"))
            .unwrap_or_else(|| panic!("no pole tip at {pole:?}"))
    };
    // The s-plane first (the locus panel's default): the same pole as s = ln(z) / T, with
    // the same damping.
    assert!(!harness.state().state.locus_discrete());
    let s = s_of_z(z, sample_time_secs).expect("defined");
    let tip = tip_at(&mut harness, egui_plot::PlotPoint::new(s.re, s.im));
    assert!(tip.contains("\ns = "), "{tip}");
    assert!(tip.contains(&format!("ζ = {:.3}", damping.ratio)), "{tip}");
    assert!(tip.ends_with("voltage weight (1/V²) = 5.000"), "{tip}");
    // The fast poles the s-plane leaves out are said.
    assert!(painted_texts(&harness)
        .iter()
        .any(|t| t.contains("faster than π/T")));
    harness.get_by_label("z-plane (10 ms)").click();
    harness.run_steps(2);
    let tip = tip_at(&mut harness, egui_plot::PlotPoint::new(z.re, z.im));
    assert!(tip.contains("\nz = "), "{tip}");
    assert!(tip.contains(&format!("ζ = {:.3}", damping.ratio)), "{tip}");
}

#[test]
fn the_z_plane_switches_name_the_configured_sample_time() {
    // Both pole plots sample at the interface's period; their switches say which.
    let mut harness = harness();
    let mut params = Params::default();
    params.interface.sample_time_secs = 0.02;
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new(
            params.clone(),
        )));
    harness.run_steps(2);
    assert_eq!(
        harness.state().state.params().interface.sample_time_secs,
        0.02
    );
    assert!(harness
        .query_by_label("z-plane (20 ms, 1 sample delay)")
        .is_some());
    params.controller.mode = pendulab::control::ControllerMode::Lqr;
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new(params)));
    harness.run_steps(2);
    assert!(harness.query_by_label("LQR design poles").is_some());
    assert!(harness.query_by_label("z-plane (20 ms)").is_some());
}

#[test]
fn the_root_locus_labels_its_real_axis_at_four_values_or_more() {
    // At the browser's 1280 points the locus is about 290 points wide: on egui_plot's powers
    // of ten its labels every 10 were 31 points apart, too close to draw, and only 0 was.
    for size in [egui::vec2(1280.0, 800.0), egui::vec2(1400.0, 900.0)] {
        let harness = harness_of_size(size);
        let plot = plot_transform(&harness, pendulab::app::LOCUS_PLOT);
        let labels = tick_labels_below(&harness, *plot.frame());
        assert!(labels.len() >= 4, "{size:?}: {labels:?}");
    }
}

#[test]
fn hovering_the_closed_loop_response_reads_its_value_with_the_unit() {
    let mut harness = harness();
    let response = plot_transform(&harness, pendulab::app::RESPONSE_PLOT);
    let (t, position_m) = {
        let shown = harness
            .state_mut()
            .state
            .response()
            .as_ref()
            .expect("a response");
        let k = shown.time_secs.len() / 2;
        (shown.time_secs[k], shown.position_m[k])
    };
    harness.hover_at(response.position_from_point(&egui_plot::PlotPoint::new(t, position_m)));
    harness.run_steps(2);
    let texts = painted_texts(&harness);
    assert!(
        texts
            .iter()
            .any(|text| text.starts_with("position (m)\nt = ") && text.ends_with(" m")),
        "{texts:?}"
    );
}

#[test]
fn under_state_feedback_the_panel_shows_the_running_loops_poles_as_the_gains_scale() {
    let mut harness = harness();
    choose_mode(&mut harness, "state feedback");
    harness.run_steps(3);
    assert!(harness
        .query_all_by_label("State-feedback poles")
        .next()
        .is_some());
    let app = harness.state_mut();
    let plane = app.state.gain_plane().clone().expect("the poles");
    // The default gains balance the thesis cart (tests/runs.rs): every pole of the running
    // loop at the stated gains inside the unit circle, or in the left half of the s-plane.
    let discrete = app.state.locus_discrete();
    assert!(!plane.current_poles.is_empty());
    for pole in &plane.current_poles {
        if discrete {
            assert!(pole.norm() < 1.0, "{pole}");
        } else {
            assert!(pole.re < 0.0, "{pole}");
        }
    }
    // The plant's four poles at least trace branches (the delay's and the filters' fastest
    // may be left out of the s-plane, as faster than the samples show).
    assert!(plane.branches.iter().filter(|b| !b.is_empty()).count() >= 4);
}
