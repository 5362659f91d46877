//! The model-versus-measurement workspace: loading, refusing bad files, mystery carts, the black boxes, its frame rate.

use pendulab::app::MeasureCommand;

use super::support::*;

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

/// Every bundled mystery cart is one whose secret the diagnosis names from its record, so the
/// lab never marks the right method wrong.
#[test]
fn every_bundled_mystery_cart_is_solved_by_the_diagnosis() {
    use pendulab::app::measure_state::MYSTERY_SECONDS;
    use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
    use pendulab::identify::generate::generate;
    use pendulab::identify::generate::{mystery_hidden, MYSTERY_SEEDS};
    let mut secrets = std::collections::BTreeSet::new();
    for seed in MYSTERY_SEEDS {
        let hidden = mystery_hidden(seed);
        let (_, record) = generate(hidden, seed, MYSTERY_SECONDS).expect("a balanced run");
        let model = pendulab::identify::white_box_model(&record);
        // Ranked as the app ranks by default.
        let diagnosis = diagnose(&model, &record, &ranking_by_prediction()).expect("diagnosis");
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
        let message = app
            .measure
            .message()
            .map(str::to_string)
            .unwrap_or_default();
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
fn the_workspace_compares_with_the_black_boxes() {
    // A tall window: the section is the last of the side panel.
    let mut harness = harness_of_size(egui::vec2(1400.0, 1600.0));
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label("#13").click();
    harness.run_steps(2);
    // The figures and the curve settle the layout before the next click.
    run_until_idle(&mut harness, 20);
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

#[test]
fn the_real_run_opens_on_its_rig_and_its_experiment_replays_with_other_gains() {
    let mut harness = harness_of_size(egui::vec2(1400.0, 1800.0));
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label("ENME403 lab cart").click();
    harness.run_steps(2);
    {
        let measure = &harness.state().measure;
        let record = measure.record().expect("the real run loaded");
        assert_eq!(measure.rig_name(), "enme403");
        assert_eq!(record.sample_time_secs, 0.001);
        assert_eq!(record.state_feedback.len(), 2);
        assert!(measure.source().contains("ENME403"));
    }
    harness.get_by_label("Replay").click();
    harness.run_steps(2);
    let (stated, gains) = harness.state().measure.replay().cloned().expect("replayed");
    assert!(stated.status.is_running(), "{}", stated.status);
    assert!(stated.fit_x > 50.0, "x {:.1} %", stated.fit_x);
    // Another angle gain, as the drag value would send it: the replay follows.
    let mut other = gains.clone();
    other[1].kphi_v_per_rad *= 0.8;
    harness
        .state_mut()
        .measure
        .apply(MeasureCommand::ReplayWithGains(other));
    harness.run_steps(2);
    let (changed, ran_with) = harness.state().measure.replay().cloned().expect("replayed");
    assert_eq!(ran_with[1].kphi_v_per_rad, 0.8 * gains[1].kphi_v_per_rad);
    assert_ne!(changed.angle_rad, stated.angle_rad);
    // Back to the stated gains by the button.
    harness.get_by_label("the stated gains").click();
    harness.run_steps(2);
    let (again, _) = harness.state().measure.replay().cloned().expect("replayed");
    assert_eq!(again.angle_rad, stated.angle_rad);
}
