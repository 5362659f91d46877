//! The tuning panel: the controller's gains by mode and the effects' switches.

use super::support::*;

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
    choose_mode(&mut harness, "LQR");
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

    choose_mode(&mut harness, "angle-zero shifting");
    assert!(shown(&harness, "kp (V/rad)") && shown(&harness, "zero shift (rad/m)"));
    assert!(
        !shown(&harness, "kx (V/m)"),
        "the position gain is not used here"
    );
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
fn the_computation_delay_is_tuned_live_and_the_locus_follows() {
    let mut harness = harness();
    assert!(harness
        .query_all_by_label("computation delay (samples)")
        .next()
        .is_some());
    assert!(harness
        .query_by_label("z-plane (10 ms, 1 sample delay)")
        .is_some());
    let mut params = harness.state().state.params().clone();
    params.interface.computation_delay_samples = 0;
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new(params)));
    harness.run_steps(2);
    let running = harness.state().state.simulation().params();
    assert_eq!(running.interface.computation_delay_samples, 0);
    assert!(harness
        .query_by_label("z-plane (10 ms, 0 samples delay)")
        .is_some());
}

#[test]
fn state_feedback_shows_its_four_gains_and_runs() {
    let mut harness = harness();
    choose_mode(&mut harness, "state feedback");
    assert_eq!(
        harness.state().state.params().controller.mode,
        pendulab::control::ControllerMode::StateFeedback
    );
    for label in ["kx (V/m)", "kφ (V/rad)", "kxd (V s/m)", "kφd (V s/rad)"] {
        assert!(
            harness.query_all_by_label(label).next().is_some(),
            "{label}"
        );
    }
    assert!(harness.query_all_by_label("kp (V/rad)").next().is_none());
    // The closed-loop response exists only sampled, and is computed.
    assert!(harness.state_mut().state.response().is_ok());
    harness.run_steps(30);
    assert!(harness.state().state.simulation().status().is_running());
}

#[test]
fn a_lab_rigs_preset_keeps_its_numbers_when_the_panel_shows_them() {
    let mut harness = harness();
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::LoadPreset(
            "enme403-replay".into(),
        ));
    harness.run_steps(10);
    // A 1.608 kg cart and gains beyond the thesis cart's slider ranges: drawn, not clamped.
    let expected = pendulab::presets::find("enme403-replay").expect("preset");
    let params = harness.state().state.params();
    assert_eq!(params.cart.mass_kg, expected.cart.mass_kg);
    assert_eq!(params.controller, expected.controller);
    assert!(harness.state().state.simulation().status().is_running());
}

#[test]
fn the_reference_square_wave_is_tuned_live() {
    let mut harness = harness();
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::LoadPreset("lqr".into()));
    harness.run_steps(2);
    assert!(harness
        .query_all_by_label("reference square wave (m)")
        .next()
        .is_some());
    let mut params = harness.state().state.params().clone();
    params.controller.reference.square_amplitude_m = 0.1;
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetParams(Box::new(params)));
    harness.run_steps(2);
    assert_eq!(
        harness
            .state()
            .state
            .params()
            .controller
            .reference
            .square_amplitude_m,
        0.1
    );
}
