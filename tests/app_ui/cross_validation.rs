//! Cross-validation in the workspace: fit on the first half, save the model, judge it on the
//! second half; the record's rig facts with where each came from.

use super::support::*;
use pendulab::app::files::SaveTarget;

/// The workspace's tab, then the button that opens a record (a mystery cart, the real run).
fn open_in_workspace(harness: &mut Harness<'static, PendulabApp>, button: &str) {
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label(button).click();
    harness.run_steps(2);
}

#[test]
fn a_model_fitted_on_the_first_half_is_saved_and_judged_on_the_second() {
    let folder = scratch_folder("cross-validation");
    // Tall enough that the workspace's controls need no scrolling.
    let mut harness = harness_of_size(egui::vec2(1400.0, 1800.0));
    harness.state_mut().save_target = SaveTarget::Folder(folder.clone());
    open_in_workspace(&mut harness, "#12");
    run_until_idle(&mut harness, 20);
    let whole = harness.state().measure.record().expect("loaded").clone();
    let whole_len = whole.len();

    harness.get_by_label("first half").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 20);
    let first_len = harness.state().measure.record().expect("a stretch").len();
    assert!(
        (first_len as f64 - 0.5 * whole_len as f64).abs() <= 1.0,
        "{first_len} of {whole_len}"
    );
    harness.get_by_label("Fit").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 400);
    assert!(harness.state().measure.has_fitted());
    let fitted_model = harness.state().measure.model().clone();

    harness.get_by_label("Save model").click();
    harness.run_steps(2);
    let path = folder.join("pendulab-model.json");
    let text = std::fs::read_to_string(&path).expect("the model was saved");
    let saved = pendulab::identify::saved::SavedModel::from_json(&text).expect("a model file");
    assert_eq!(saved.fitted_on.samples, first_len);
    assert!(!saved.fitted.is_empty());

    // The second half, with the white box, then the saved model loaded on it.
    harness.get_by_label("second half").click();
    harness.run_steps(2);
    // The figures and the curve settle the layout before the next click.
    run_until_idle(&mut harness, 20);
    harness.get_by_label("White box").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 20);
    let white_box_second = harness.state().measure.fits().expect("fits");
    // The figure is `pendulab compare --span`'s: the second half predicted from the first
    // half's data before it, pooled over the grids of restarts.
    {
        use pendulab::app::measure_state::Stretch;
        use pendulab::identify::predict::{horizon_samples, Predictor};
        let measure = &harness.state().measure;
        let (from, to) = Stretch::SecondHalf
            .span_secs(whole.duration_secs())
            .expect("a stretch");
        let (with_past, first) = whole.span_with_past(from, to).expect("the second half");
        let predictor = Predictor::new(measure.model(), &with_past).expect("an observer");
        let horizon = horizon_samples(&with_past, measure.horizon_secs());
        let compared =
            pendulab::identify::restarts::prediction_fits(&predictor, &with_past, first, horizon);
        assert_eq!(white_box_second, compared);
        // And beside it, as `compare` gives it, the angle from the cart's measured motion.
        let driven =
            pendulab::identify::driven_pendulum::angle_fit(&predictor, &with_past, first, horizon);
        assert_eq!(measure.curve().driven_fit_phi, Some(driven));
    }
    assert!(harness
        .query_all_by_label_contains("angle from the measured cart over")
        .next()
        .is_some());
    harness
        .state()
        .inbox
        .push("pendulab-model.json".into(), Ok(text.into_bytes()));
    harness.run_steps(2);
    run_until_idle(&mut harness, 20);
    let measure = &harness.state().measure;
    assert!(measure.message().is_none(), "{:?}", measure.message());
    let loaded = measure.loaded_model().expect("a loaded model");
    assert_eq!(loaded.fitted_on.samples, first_len);
    assert_eq!(measure.model().cart, fitted_model.cart);
    assert_eq!(
        measure.record().expect("a stretch").len(),
        whole_len - first_len
    );
    let held_out = measure.fits().expect("fits");
    assert_ne!(
        held_out, white_box_second,
        "the loaded model is the one judged"
    );
    assert!(measure
        .ledger()
        .last()
        .is_some_and(|entry| entry.label.starts_with("model pendulab-model.json")));
    // The figures say what the model is judged on, and that it was not fitted on it.
    assert!(harness
        .query_all_by_label_contains("data the model was not fitted on")
        .next()
        .is_some());
    // Both figures are shown, named.
    assert!(harness
        .query_all_by_label_contains("judged on its second half: prediction x")
        .next()
        .is_some());
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn a_model_of_another_cart_is_refused_and_changes_nothing() {
    let mut harness = harness();
    open_in_workspace(&mut harness, "#12");
    run_until_idle(&mut harness, 20);
    let before = harness.state().measure.model().clone();
    let rig = pendulab::rig::Rig::built_in("enme403").expect("built in");
    let record = pendulab::measurement::Record::from_csv_on(
        include_str!("../data/ucant_pend_set1.csv"),
        &pendulab::measurement::ColumnMapping::default(),
        &rig,
    )
    .expect("the real run");
    let model = rig.model().expect("a cart");
    let text = pendulab::identify::saved::SavedModel::new(&model, &[], &record, None)
        .to_json()
        .expect("json");
    harness
        .state()
        .inbox
        .push("lab-cart.json".into(), Ok(text.into_bytes()));
    harness.run_steps(2);
    let measure = &harness.state().measure;
    let message = measure.message().unwrap_or_default();
    assert!(
        message.contains("lab-cart.json not loaded") && message.contains("drive"),
        "{message}"
    );
    assert_eq!(measure.model(), &before);
    assert!(measure.loaded_model().is_none());
}

#[test]
fn the_real_runs_rig_shows_which_facts_its_header_and_its_rig_gave() {
    let mut harness = harness_of_size(egui::vec2(1400.0, 1800.0));
    open_in_workspace(&mut harness, "ENME403 lab cart");
    let header = harness
        .state()
        .measure
        .record()
        .expect("loaded")
        .rig
        .facts()
        .filter(|(_, fact)| fact.origin == pendulab::rig::Origin::Header)
        .count();
    let title = format!(
        "Rig: ENME403 lab cart (University of Canterbury) ({header} facts from the file's header)"
    );
    harness.get_by_label(&title).click();
    harness.run_steps(2);
    for wanted in ["built in (enme403)", "assumed (thesis cart)", "kg"] {
        assert!(
            harness.query_all_by_label(wanted).next().is_some(),
            "`{wanted}` is not shown"
        );
    }
}

#[test]
fn the_fitted_model_runs_in_the_simulator_with_its_fitted_facts_marked() {
    let mut harness = harness_of_size(egui::vec2(1400.0, 1800.0));
    open_in_workspace(&mut harness, "#12");
    run_until_idle(&mut harness, 20);
    let controller = harness.state().state.params().controller.clone();
    harness.get_by_label("Fit").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 400);
    let fitted = harness.state().measure.model().clone();
    harness.get_by_label("Run in the simulator").click();
    harness.run_steps(2);
    let state = &harness.state().state;
    assert_eq!(state.workspace(), pendulab::app::Workspace::Simulator);
    assert!(
        state.rig().name.starts_with("fitted on mystery cart #12"),
        "{}",
        state.rig().name
    );
    assert_eq!(state.params().motor.driver_gain, fitted.motor.driver_gain);
    // A mystery cart states no controller: the simulator keeps its own.
    assert_eq!(state.params().controller, controller);
    let marked: Vec<&str> = state
        .rig()
        .rig
        .facts()
        .filter(|(_, fact)| fact.origin == pendulab::rig::Origin::Fitted)
        .map(|(key, _)| key)
        .collect();
    assert!(marked.contains(&"driver_gain"), "{marked:?}");
}

#[test]
fn the_real_run_goes_to_the_simulator_under_its_stated_gains() {
    let mut harness = harness_of_size(egui::vec2(1400.0, 1800.0));
    open_in_workspace(&mut harness, "ENME403 lab cart");
    harness.get_by_label("Run in the simulator").click();
    harness.run_steps(2);
    let state = &harness.state().state;
    let record = harness.state().measure.record().expect("loaded");
    let params = state.params();
    assert_eq!(
        params.controller.mode,
        pendulab::control::ControllerMode::StateFeedback
    );
    let stated = &record.state_feedback[0];
    assert_eq!(
        params.controller.state_feedback.kx_v_per_m,
        stated.kx_v_per_m
    );
    assert_eq!(
        params.controller.state_feedback.kphi_v_per_rad,
        stated.kphi_v_per_rad
    );
    assert!(
        !params.controller.reference.steps.is_empty(),
        "the reference came along"
    );
    assert_eq!(params.initial.position_m, record.position_m[0]);
    assert_eq!(params.motor.drive, pendulab::params::DriveKind::Gear);
    // It balances on the simulator as the lab cart did.
    harness.state_mut().state.run_for(10.0);
    assert!(harness.state().state.simulation().status().is_running());
}
