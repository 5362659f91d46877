//! The app driven through its widgets with egui_kittest, by label, asserting on its state.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use pendulab::app::PendulabApp;
use pendulab::effects::EffectId;
use pendulab::params::Params;

fn harness() -> Harness<'static, PendulabApp> {
    harness_of_size(egui::vec2(1400.0, 900.0))
}

/// The app in a test harness. A character that none of the app's fonts has is an error in
/// every UI test (the app itself draws a box for it): the fonts are cut down to the scripts
/// the app writes in (`theme::fonts`), and this checks every text the tests show.
fn harness_of_size(size: egui::Vec2) -> Harness<'static, PendulabApp> {
    let mut harness = Harness::builder().with_size(size).build_ui_state(
        |ui, app: &mut PendulabApp| app.show(ui),
        PendulabApp::with_params(Params::default()),
    );
    harness
        .ctx
        .set_missing_glyph_policy(egui::MissingGlyphPolicy::Panic);
    harness.run_steps(3);
    harness
}

#[test]
fn pause_step_and_reset_drive_the_simulation() {
    let mut harness = harness();
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    assert!(!harness.state().state.is_playing());
    let before = harness.state().state.simulation().time_secs();
    harness.get_by_label("Step").click();
    harness.run_steps(2);
    let after = harness.state().state.simulation().time_secs();
    assert!(
        (after - before - 0.01).abs() < 1e-9,
        "one sample: {before} -> {after}"
    );
    harness.get_by_label("Reset").click();
    harness.run_steps(2);
    assert_eq!(harness.state().state.simulation().time_secs(), 0.0);
    assert!(harness.state().state.trace().is_empty());
}

#[test]
fn the_nudge_button_and_the_arrow_keys_kick_the_stick() {
    let mut harness = harness();
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    let still = harness
        .state()
        .state
        .simulation()
        .state()
        .angular_velocity_rad_per_s;
    harness.get_by_label("Nudge").click();
    harness.run_steps(2);
    let kicked = harness
        .state()
        .state
        .simulation()
        .state()
        .angular_velocity_rad_per_s;
    assert!(kicked - still > 0.1, "{still} -> {kicked}");
    harness.key_press(egui::Key::ArrowLeft);
    harness.run_steps(2);
    let back = harness
        .state()
        .state
        .simulation()
        .state()
        .angular_velocity_rad_per_s;
    assert!(kicked - back > 0.1, "{kicked} -> {back}");
}

#[test]
fn toggling_an_effect_changes_the_running_model() {
    let mut harness = harness();
    assert!(!harness.state().state.params().effects.tire_slip.enabled);
    harness.get_by_label("tire slip").click();
    harness.run_steps(2);
    assert!(harness.state().state.params().effects.tire_slip.enabled);
    assert!(
        harness.state().state.simulation().time_secs() > 0.0,
        "no reset on a change"
    );
}

#[test]
fn the_controller_panel_shows_the_gains_of_the_chosen_law() {
    let mut harness = harness();
    // A slider and its value field both carry the slider's text.
    let shown = |harness: &Harness<'static, PendulabApp>, label: &str| {
        harness.query_all_by_label(label).next().is_some()
    };
    assert!(shown(&harness, "kp (V/rad)") && shown(&harness, "kx (V/m)"));
    harness.get_by_label("mode").click();
    harness.run_steps(2);
    // The open list's entry (the label alone would also find the combo box).
    harness
        .get_all_by_label("LQR")
        .last()
        .expect("the entry")
        .click();
    harness.run_steps(3);
    assert_eq!(
        harness.state().state.params().controller.mode,
        pendulab::control::ControllerMode::Lqr
    );
    assert!(
        !shown(&harness, "kp (V/rad)"),
        "PID gains do nothing under LQR"
    );
    assert!(shown(&harness, "angle weight (1/rad²)"));
    assert!(
        harness.query_by_label_contains("gain K of u").is_some(),
        "the LQR gain"
    );
    // The analysis panel shows the design's poles instead of a locus in a PID gain.
    assert!(harness.query_by_label("LQR design poles").is_some());
    assert!(harness.query_by_label("Root locus").is_none());
    assert!(harness.state_mut().state.lqr_locus().is_ok());
    assert!(
        harness.state_mut().state.response().is_ok(),
        "the closed-loop response, sampled"
    );

    harness.get_by_label("mode").click();
    harness.run_steps(2);
    harness
        .get_all_by_label("angle-zero shifting")
        .last()
        .expect("the entry")
        .click();
    harness.run_steps(3);
    assert!(shown(&harness, "kp (V/rad)") && shown(&harness, "zero shift (rad/m)"));
    assert!(
        !shown(&harness, "kx (V/m)"),
        "the position gain is not used here"
    );
}

#[test]
fn a_preset_loads_from_the_menu() {
    let mut harness = harness();
    harness.get_by_label("preset").click();
    harness.run_steps(2);
    harness.get_by_label("brass-30cm").click();
    harness.run_steps(2);
    let state = &harness.state().state;
    assert_eq!(state.preset(), Some("brass-30cm"));
    assert!((state.params().stick.length_m - 0.3).abs() < 1e-12);
}

#[test]
fn the_simulation_runs_while_playing_and_keeps_a_bounded_trace() {
    let mut harness = harness();
    // Each kittest step advances egui's clock by its frame time; at 10x the trace fills.
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetSpeed(10.0));
    harness.run_steps(200);
    let state = &harness.state().state;
    assert!(
        state.simulation().time_secs() > 0.5,
        "t = {}",
        state.simulation().time_secs()
    );
    assert!(state.trace().len() <= 6000);
    assert!(
        state.simulation().status().is_running(),
        "{}",
        state.simulation().status()
    );
}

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

/// Every drawn shape, nested ones included, in the order they are painted.
fn all_shapes(shapes: &[egui::epaint::ClippedShape]) -> Vec<&egui::Shape> {
    fn flatten<'a>(shape: &'a egui::Shape, out: &mut Vec<&'a egui::Shape>) {
        match shape {
            egui::Shape::Vec(inner) => inner.iter().for_each(|shape| flatten(shape, out)),
            shape => out.push(shape),
        }
    }
    let mut out = Vec::new();
    for clipped in shapes {
        flatten(&clipped.shape, &mut out);
    }
    out
}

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

/// The texts drawn with the painter (not widgets, so not in the accessibility tree).
fn painted_texts(harness: &Harness<'static, PendulabApp>) -> Vec<String> {
    all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) => Some(text.galley.text().to_owned()),
            _ => None,
        })
        .collect()
}

/// Where the painted texts that `wanted` accepts are drawn, in paint order.
fn painted_text_rects(
    harness: &Harness<'static, PendulabApp>,
    wanted: impl Fn(&str) -> bool,
) -> Vec<egui::Rect> {
    all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) if wanted(text.galley.text()) => {
                Some(text.visual_bounding_rect())
            }
            _ => None,
        })
        .collect()
}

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

/// Frames until the workspace's fit or diagnosis and its fit-by-horizon curve have finished
/// (at most `limit`).
fn run_until_idle(harness: &mut Harness<'static, PendulabApp>, limit: usize) {
    for _ in 0..limit {
        if !harness.state().measure.has_pending_work() {
            return;
        }
        harness.step();
    }
    panic!("the job did not finish in {limit} frames");
}

/// How soon the app asked for its next frame, s (egui's root viewport's repaint delay).
fn repaint_delay_secs(harness: &Harness<'static, PendulabApp>) -> f64 {
    harness.output().viewport_output[&egui::ViewportId::ROOT]
        .repaint_delay
        .as_secs_f64()
}

#[test]
fn the_still_measurement_workspace_repaints_a_few_times_a_second_not_every_frame() {
    let mut harness = harness();
    assert!(harness.state().state.is_playing());
    harness.run_steps(2);
    assert_eq!(repaint_delay_secs(&harness), 0.0, "the simulator, running");
    harness.get_by_label("Model vs measurement").click();
    // Until egui has laid the new panels out (it asks for frames at once while it does).
    harness.run();
    let delay = repaint_delay_secs(&harness);
    assert!(
        (delay - pendulab::app::BACKGROUND_FRAME_SECS).abs() < 1e-6,
        "behind the workspace: {delay} s"
    );
    // The simulation keeps real time behind it: 2 s of such frames, 2 s simulated.
    let before = harness.state().state.simulation().time_secs();
    let mut now_secs = harness.ctx.input(|i| i.time);
    for _ in 0..25 {
        now_secs += pendulab::app::BACKGROUND_FRAME_SECS;
        harness.input_mut().time = Some(now_secs);
        harness.step();
    }
    let simulated = harness.state().state.simulation().time_secs() - before;
    assert!(
        (simulated - 2.0).abs() < 0.02,
        "{simulated} s simulated in 2 s"
    );
    // Work in the workspace asks for every frame.
    harness.get_by_label("#12").click();
    harness.run_steps(1);
    assert!(harness.state().measure.has_pending_work());
    assert_eq!(repaint_delay_secs(&harness), 0.0, "a fit running");
}

#[test]
fn the_measurement_workspace_loads_a_mystery_cart_fits_and_keeps_the_history() {
    let mut harness = harness();
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label("#12").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 20);
    let app = harness.state();
    assert!(
        app.measure.record().is_some(),
        "{:?}",
        app.measure.message()
    );
    assert_eq!(app.measure.ledger().len(), 1);
    let white_box = app.measure.ledger()[0].fits.mean();
    // Fit by horizon: the prediction leaves the data as the horizon grows.
    let by_horizon = &app.measure.by_horizon();
    assert_eq!(by_horizon.len(), 6);
    let (first, last) = (by_horizon[0].1, by_horizon[5].1);
    assert!(first.fit_phi > last.fit_phi, "{by_horizon:?}");
    let hidden = app.measure.mystery().and_then(|m| m.hidden);

    // Add the effect the cart hides (or none), fit, and the fit rises over the white box.
    if let Some(effect) = hidden {
        harness.get_by_label(effect.label()).click();
        harness.run_steps(2);
        assert!(harness.state().measure.model().effects.is_enabled(effect));
    }
    harness.get_by_label("Fit").click();
    harness.run_steps(2);
    assert!(
        harness.state().measure.is_busy(),
        "the fit runs over frames"
    );
    run_until_idle(&mut harness, 200);
    let app = harness.state();
    let last = app.measure.ledger().last().expect("a ledger entry");
    assert!(last.label.starts_with("fit"), "{}", last.label);
    assert!(
        last.fits.mean() >= white_box,
        "{} -> {}",
        white_box,
        last.fits.mean()
    );

    // The lab checks an answer.
    let answer = hidden.map_or("none", |e| e.label());
    harness.get_by_label(&format!("answer: {answer}")).click();
    harness.run_steps(2);
    let verdict = harness
        .state()
        .measure
        .lab_verdict()
        .map(str::to_string)
        .expect("a verdict");
    assert!(verdict.starts_with("Right"), "{verdict}");
}

/// Every bundled mystery cart is one whose secret the diagnosis names from its record, so the
/// lab never marks the right method wrong.
#[test]
fn every_bundled_mystery_cart_is_solved_by_the_diagnosis() {
    use pendulab::app::measure_state::MYSTERY_SECONDS;
    use pendulab::identify::generate::{mystery_hidden, MYSTERY_SEEDS};
    use pendulab::identify::{diagnose::diagnose, fit::FitOptions, generate::generate};
    let mut secrets = std::collections::BTreeSet::new();
    for seed in MYSTERY_SEEDS {
        let hidden = mystery_hidden(seed);
        let (_, record) = generate(hidden, seed, MYSTERY_SECONDS).expect("a balanced run");
        let model = pendulab::identify::white_box_model(&record);
        let diagnosis = diagnose(&model, &record, &FitOptions::default()).expect("diagnosis");
        assert_eq!(
            diagnosis.verdict, hidden,
            "cart #{seed}: {}",
            diagnosis.summary
        );
        secrets.insert(hidden.map_or("none", |e| e.id()));
    }
    assert_eq!(
        secrets.len(),
        MYSTERY_SEEDS.len(),
        "one cart per secret: {secrets:?}"
    );
}

#[test]
fn the_workspace_diagnoses_over_frames() {
    let mut harness = harness();
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetWorkspace(
            pendulab::app::Workspace::Measurement,
        ));
    harness
        .state_mut()
        .measure
        .apply(pendulab::app::MeasureCommand::LoadMystery {
            hidden: Some(EffectId::DeadZone),
            seed: 1,
        });
    harness.run_steps(2);
    harness.get_by_label("Diagnose").click();
    harness.run_steps(3);
    assert!(harness.state().measure.is_busy());
    run_until_idle(&mut harness, 2000);
    let diagnosis = harness
        .state()
        .measure
        .diagnosis()
        .cloned()
        .expect("a diagnosis");
    assert_eq!(diagnosis.verdict, Some(EffectId::DeadZone));
}

#[test]
fn a_bad_file_is_refused_and_the_loaded_run_stays() {
    let mut harness = harness();
    let good = {
        let (_, record) = pendulab::identify::generate::generate(None, 3, 5.0).expect("a record");
        record.to_csv()
    };
    harness
        .state()
        .inbox
        .push("good.csv".into(), Ok(good.into_bytes()));
    harness.run_steps(2);
    assert_eq!(
        harness.state().state.workspace(),
        pendulab::app::Workspace::Measurement
    );
    assert_eq!(harness.state().measure.source(), "good.csv");
    let samples = harness.state().measure.record().map(|r| r.len());
    for (name, bytes) in [
        (
            "bad.csv",
            b"# stick_length_m: 1\n# sample_time_s: 0.01\nt,vc,x\n0,0,0\n".to_vec(),
        ),
        ("binary.csv", vec![0xff, 0xfe, 0x00, 0x80]),
    ] {
        harness.state().inbox.push(name.into(), Ok(bytes));
        harness.run_steps(2);
        let app = harness.state();
        let message = app.measure.message().map(str::to_string).unwrap_or_default();
        assert!(message.contains(name), "{message}");
        assert_eq!(app.measure.source(), "good.csv");
        assert_eq!(app.measure.record().map(|r| r.len()), samples);
    }
    // A column mapping that does not parse refuses the file (and says so only then).
    harness.state_mut().mapping_text = "phi".into();
    harness.run_steps(2);
    assert!(!harness
        .state()
        .measure
        .message()
        .map(str::to_string)
        .unwrap_or_default()
        .contains("columns"));
    let good_again = harness.state().measure.record().map(|r| r.to_csv());
    harness.state().inbox.push(
        "mapped.csv".into(),
        Ok(good_again.unwrap_or_default().into_bytes()),
    );
    harness.run_steps(2);
    let message = harness
        .state()
        .measure
        .message()
        .map(str::to_string)
        .unwrap_or_default();
    assert!(
        message.contains("mapped.csv") && message.contains("columns"),
        "{message}"
    );
    assert_eq!(harness.state().measure.source(), "good.csv");
    harness.state_mut().mapping_text.clear();
    harness
        .state()
        .inbox
        .push("gone.csv".into(), Err("permission denied".into()));
    harness.run_steps(2);
    assert!(harness
        .state()
        .measure
        .message()
        .map(str::to_string)
        .unwrap_or_default()
        .contains("permission"));
}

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
fn a_saved_configuration_loads_back_and_a_bad_one_changes_nothing() {
    let mut harness = harness();
    let mut params = Params::default();
    params.controller.pid.kp_v_per_rad = 23.5;
    let json = serde_json::to_string_pretty(&params).expect("json");
    harness
        .state()
        .inbox
        .push("mine.json".into(), Ok(json.into_bytes()));
    harness.run_steps(2);
    assert_eq!(
        harness.state().state.params().controller.pid.kp_v_per_rad,
        23.5
    );
    harness.state().inbox.push(
        "broken.json".into(),
        Ok(b"{\"controller\": {\"pid\": 7}}".to_vec()),
    );
    harness.run_steps(2);
    let message = harness.state().state.message().unwrap_or_default();
    assert!(message.contains("broken.json"), "{message}");
    assert_eq!(
        harness.state().state.params().controller.pid.kp_v_per_rad,
        23.5
    );
}

#[test]
fn the_share_link_carries_the_whole_configuration() {
    let mut params = Params::default();
    params.stick.length_m = 0.6;
    params.effects.backlash.enabled = true;
    let query = pendulab::app::files::share_query(&params).expect("a link");
    let encoded = query.strip_prefix("?params=").expect("the query");
    assert!(!encoded.contains(['{', '"', ' ', '&', '#']), "{encoded}");
    let json = percent_encoding::percent_decode_str(encoded)
        .decode_utf8()
        .expect("utf-8");
    assert_eq!(Params::from_json(&json).expect("params"), params);
}

#[test]
fn an_exported_trace_is_a_measurement_file() {
    let mut app = PendulabApp::with_params(Params::default());
    for _ in 0..30 {
        app.state.advance(0.1); // frames are capped; 3 s in 0.1 s frames
    }
    let trace: Vec<_> = app.state.trace().iter().cloned().collect();
    assert!(trace.len() > 250, "{}", trace.len());
    let mut text = Vec::new();
    pendulab::measurement::trace_csv(&mut text, app.state.params(), &trace).expect("csv");
    let record = pendulab::measurement::Record::from_csv(&String::from_utf8(text).expect("utf-8"))
        .expect("a measurement file");
    assert_eq!(record.len(), trace.len());
    assert_eq!(record.stick_length_m, 1.0);
}

#[test]
fn labs_check_their_goals_live() {
    use pendulab::app::labs::{check, Lab};
    use pendulab::app::AppCommand;
    use pendulab::control::ControllerMode;
    let run = |app: &mut PendulabApp, secs: f64| {
        for _ in 0..(secs * 10.0) as usize {
            app.state.advance(0.1);
        }
    };
    // The 30 cm stick on the 1 m stick's gains falls: not done; the tuned preset's gains do it.
    let mut app = PendulabApp::with_params(Params::default());
    app.state
        .apply(AppCommand::LoadParams(Box::new(Lab::ShortStick.setup())));
    run(&mut app, 31.0);
    assert!(!check(Lab::ShortStick, app.state.simulation(), app.state.trace()).done);
    let mut tuned = Lab::ShortStick.setup();
    tuned.controller = pendulab::presets::find("aluminium-30cm")
        .expect("preset")
        .controller;
    app.state.apply(AppCommand::LoadParams(Box::new(tuned)));
    run(&mut app, 31.0);
    let progress = check(Lab::ShortStick, app.state.simulation(), app.state.trace());
    assert!(progress.done, "{}", progress.status);

    // PID alone with the zero error drifts off; with the position loop it does not.
    let mut drift = Lab::PidDrift.setup();
    app.state
        .apply(AppCommand::LoadParams(Box::new(drift.clone())));
    run(&mut app, 20.0);
    assert!(!check(Lab::PidDrift, app.state.simulation(), app.state.trace()).done);
    drift.controller.mode = ControllerMode::Pid;
    drift.effects.angle_offset.offset_rad = 0.01;
    app.state.apply(AppCommand::LoadParams(Box::new(drift)));
    run(&mut app, 20.0);
    let progress = check(Lab::PidDrift, app.state.simulation(), app.state.trace());
    assert!(progress.done, "{}", progress.status);

    // The worm's limit cycle is there in the set-up.
    app.state
        .apply(AppCommand::LoadParams(Box::new(Lab::LimitCycle.setup())));
    run(&mut app, 61.0);
    let progress = check(Lab::LimitCycle, app.state.simulation(), app.state.trace());
    assert!(
        !progress.done && progress.status.contains("limit cycle"),
        "{}",
        progress.status
    );
}

#[test]
fn a_lab_starts_from_its_button() {
    let mut harness = harness();
    harness.get_by_label("Labs").click();
    harness.run_steps(2);
    harness.get_by_label("Balance the 30 cm stick").click();
    harness.run_steps(2);
    assert_eq!(
        harness.state().state.lab(),
        Some(pendulab::app::labs::Lab::ShortStick)
    );
    assert!((harness.state().state.params().stick.length_m - 0.3).abs() < 1e-12);
}

/// Drags with the primary button from `start` by `by`, moving in `steps` frames.
fn drag(
    harness: &mut Harness<'static, PendulabApp>,
    start: egui::Pos2,
    by: egui::Vec2,
    steps: u32,
) {
    harness.hover_at(start);
    harness.drag_at(start);
    harness.run_steps(1);
    for step in 1..=steps {
        harness.hover_at(start + by * (step as f32 / steps as f32));
        harness.run_steps(1);
    }
    harness.drop_at(start + by);
    harness.run_steps(1);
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

/// What egui_plot keeps of the plot `name` (its bounds and screen frame), which is shown.
fn plot_transform(harness: &Harness<'static, PendulabApp>, name: &str) -> egui_plot::PlotTransform {
    egui_plot::PlotMemory::load(&harness.ctx, egui::Id::unique(name))
        .unwrap_or_else(|| panic!("the {name} plot is shown"))
        .transform()
}

/// What egui_plot keeps of each of the simulator's three traces.
fn trace_transforms(harness: &Harness<'static, PendulabApp>) -> Vec<egui_plot::PlotTransform> {
    pendulab::app::TRACE_PLOTS
        .iter()
        .map(|name| plot_transform(harness, name))
        .collect()
}

/// The app run for `secs` of simulated time and then paused with its button.
fn paused_after(secs: f64) -> Harness<'static, PendulabApp> {
    let mut harness = harness();
    harness.state_mut().state.run_for(secs);
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    harness
}

/// The traces' frames are equally tall, whatever axes are under them (the last one's
/// frame was shorter by its "t (s)").
fn same_heights(shown: &[egui_plot::PlotTransform]) {
    let heights: Vec<f32> = shown.iter().map(|t| t.frame().height()).collect();
    assert!(
        heights.iter().all(|h| (h - heights[0]).abs() < 0.5),
        "{heights:?}"
    );
}

/// The traces' time ranges `[min, max]`, to compare them.
fn time_ranges(transforms: &[egui_plot::PlotTransform]) -> Vec<[f64; 2]> {
    transforms
        .iter()
        .map(|t| [t.bounds().min()[0], t.bounds().max()[0]])
        .collect()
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

/// The numbers written in `area`, ordered along x or (`along_y`) along y.
fn numbers_in(
    harness: &Harness<'static, PendulabApp>,
    area: egui::Rect,
    along_y: bool,
) -> Vec<f64> {
    let mut labels: Vec<(f32, f64)> = all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) if area.contains(text.pos) => {
                let at = if along_y { text.pos.y } else { text.pos.x };
                Some((at, text.galley.text().parse().ok()?))
            }
            _ => None,
        })
        .collect();
    labels.sort_by(|a, b| a.0.total_cmp(&b.0));
    labels.into_iter().map(|(_, value)| value).collect()
}

/// The numbers written just below `frame`: a plot's time-axis tick labels, left to right.
fn tick_labels_below(harness: &Harness<'static, PendulabApp>, frame: egui::Rect) -> Vec<f64> {
    let below = egui::Rect::from_x_y_ranges(
        frame.x_range(),
        frame.bottom() - 1.0..=frame.bottom() + 30.0,
    );
    numbers_in(harness, below, false)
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

#[test]
fn the_run_bar_keeps_every_label_on_the_screen_in_a_narrow_lecture() {
    // Lecture mode's large type on a 1024 x 768 projector: the speed slider's label ran off
    // the window's right edge, the slider being one widget the wrapping row did not break.
    let mut harness = harness_of_size(egui::vec2(1024.0, 768.0));
    harness.key_press(egui::Key::L);
    harness.run_steps(3);
    let screen = harness.ctx.content_rect();
    let texts = painted_text_rects(&harness, |text| text == "speed");
    assert_eq!(texts.len(), 1, "{texts:?}");
    assert!(
        screen.contains_rect(texts[0]),
        "{:?} in {screen:?}",
        texts[0]
    );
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

/// A scratch folder for files the app saves, emptied first.
fn scratch_folder(name: &str) -> std::path::PathBuf {
    let folder = std::env::temp_dir().join(format!("pendulab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("scratch folder");
    folder
}

#[test]
fn the_window_is_saved_as_png_when_its_screenshot_arrives() {
    use pendulab::app::files::SaveTarget;
    let folder = scratch_folder("png");
    let mut harness = harness();
    harness.state_mut().save_target = SaveTarget::Folder(folder.clone());
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Save window (PNG)").click();
    harness.run_steps(2);
    // The test harness paints nothing, so the screenshot eframe would deliver is made here:
    // the window's size at one pixel per point, a known colour.
    let shots = harness.state().shots.clone();
    assert_eq!(shots.pending(), 1, "the button asks for one screenshot");
    let image = egui::ColorImage::new(
        [1400, 900],
        vec![egui::Color32::from_rgb(12, 34, 56); 1400 * 900],
    );
    shots.arrive(0, std::sync::Arc::new(image));
    harness.run_steps(2);
    let path = folder.join("pendulab-window.png");
    let message = harness.state().state.message().unwrap_or_default();
    assert!(message.contains("pendulab-window.png"), "{message}");
    let bytes = std::fs::read(&path).expect("the PNG was written");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut pixels).expect("a frame");
    assert_eq!((info.width, info.height), (1400, 900));
    assert_eq!(&pixels[..4], &[12, 34, 56, 255]);
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn saving_the_configuration_writes_json_that_loads_back() {
    use pendulab::app::files::SaveTarget;
    let folder = scratch_folder("config");
    let mut harness = harness();
    harness.state_mut().save_target = SaveTarget::Folder(folder.clone());
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new({
            let mut params = Params::default();
            params.stick.length_m = 0.45;
            params
        })));
    harness.get_by_label("File").click();
    harness.run_steps(2);
    harness.get_by_label("Save configuration (JSON)").click();
    harness.run_steps(2);
    let text = std::fs::read_to_string(folder.join("pendulab-config.json")).expect("written");
    assert_eq!(
        Params::from_json(&text).expect("loads").stick.length_m,
        0.45
    );
    let _ = std::fs::remove_dir_all(&folder);
}

/// eframe's storage, in memory.
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_string(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn the_configuration_is_kept_across_reloads_and_old_or_broken_saves_are_handled() {
    use pendulab::app::{save_params, saved_params};
    let mut storage = MemoryStorage::default();
    assert_eq!(saved_params(&storage), None);
    let mut params = Params::default();
    params.stick.length_m = 0.5;
    params.controller.pid.kp_v_per_rad = 31.0;
    save_params(&mut storage, &params).expect("the configuration serializes");
    assert_eq!(saved_params(&storage), Some(params));
    // An older save without the fields added since: they take their defaults.
    storage.0.insert(
        "pendulab-params".into(),
        r#"{"stick": {"length_m": 0.7}}"#.into(),
    );
    let old = saved_params(&storage).expect("an old save loads");
    assert_eq!(old.stick.length_m, 0.7);
    assert_eq!(old.motor, Params::default().motor);
    // A broken or impossible save is ignored (the app starts from the defaults), never a panic.
    for broken in ["{\"stick\": ", "not json", r#"{"stick": {"length_m": -1}}"#] {
        storage.0.insert("pendulab-params".into(), broken.into());
        assert_eq!(saved_params(&storage), None, "{broken}");
    }
}

#[test]
fn the_workspace_compares_with_the_black_boxes() {
    // A tall window: the section is the last of the side panel.
    let mut harness = harness_of_size(egui::vec2(1400.0, 1600.0));
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label("#13").click();
    harness.run_steps(2);
    harness.get_by_label("Black boxes (chapter 5)").click();
    harness.run_steps(3);
    harness
        .get_by_label("Fit ARX and OE (4, 4, 1) at 20 ms")
        .click();
    harness.run_steps(2);
    let app = harness.state();
    let black = app.measure.black_box().expect("black boxes fitted");
    // Output error is fitted for the horizon's criterion from the ARX start: never worse there.
    assert!(black.fit_x >= black.arx_fit_x - 1e-9, "{black:?}");
    assert!(black.fit_phi >= black.arx_fit_phi - 1e-9, "{black:?}");
    assert_eq!(black.horizon_secs, app.measure.horizon_secs());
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

#[test]
fn every_effect_is_switched_by_its_name_in_words() {
    let harness = harness();
    let mut labels: Vec<&str> = EffectId::ALL.iter().map(|e| e.label()).collect();
    for (effect, label) in EffectId::ALL.iter().zip(&labels) {
        assert!(harness.query_by_label(label).is_some(), "{label}");
        // The id (files, the command line) is in the hover text, not on the switch.
        assert!(effect.physics_with_id().ends_with(effect.id()));
    }
    labels.sort_unstable();
    labels.dedup();
    assert_eq!(labels.len(), EffectId::ALL.len(), "labels are distinct");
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

/// The texts painted above the traces (in the cart view), exactly `text`.
fn cart_view_texts_equal(harness: &Harness<'static, PendulabApp>, text: &str) -> usize {
    let traces_top = trace_transforms(harness)[0].frame().top();
    all_shapes(&harness.output().shapes)
        .iter()
        .filter(|shape| {
            matches!(shape, egui::Shape::Text(t) if t.galley.text() == text && t.pos.y < traces_top)
        })
        .count()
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
