//! The app driven through its widgets with egui_kittest, by label, asserting on its state.

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use pendulab::app::PendulabApp;
use pendulab::params::Params;

fn harness() -> Harness<'static, PendulabApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .build_ui_state(
            |ui, app: &mut PendulabApp| app.show(ui),
            PendulabApp::with_params(Params::default()),
        );
    harness.run_steps(3);
    harness
}

#[test]
fn pause_step_and_reset_drive_the_simulation() {
    let mut harness = harness();
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    assert!(!harness.state().state.playing);
    let before = harness.state().state.simulation.time_secs();
    harness.get_by_label("Step").click();
    harness.run_steps(2);
    let after = harness.state().state.simulation.time_secs();
    assert!(
        (after - before - 0.01).abs() < 1e-9,
        "one sample: {before} -> {after}"
    );
    harness.get_by_label("Reset").click();
    harness.run_steps(2);
    assert_eq!(harness.state().state.simulation.time_secs(), 0.0);
    assert!(harness.state().state.trace.is_empty());
}

#[test]
fn the_nudge_button_and_the_arrow_keys_kick_the_stick() {
    let mut harness = harness();
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    let still = harness
        .state()
        .state
        .simulation
        .state()
        .angular_velocity_rad_per_s;
    harness.get_by_label("Nudge").click();
    harness.run_steps(2);
    let kicked = harness
        .state()
        .state
        .simulation
        .state()
        .angular_velocity_rad_per_s;
    assert!(kicked - still > 0.1, "{still} -> {kicked}");
    harness.key_press(egui::Key::ArrowLeft);
    harness.run_steps(2);
    let back = harness
        .state()
        .state
        .simulation
        .state()
        .angular_velocity_rad_per_s;
    assert!(kicked - back > 0.1, "{kicked} -> {back}");
}

#[test]
fn toggling_an_effect_changes_the_running_model() {
    let mut harness = harness();
    assert!(!harness.state().state.params().effects.tire_slip.enabled);
    harness.get_by_label("tire_slip").click();
    harness.run_steps(2);
    assert!(harness.state().state.params().effects.tire_slip.enabled);
    assert!(
        harness.state().state.simulation.time_secs() > 0.0,
        "no reset on a change"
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
    assert_eq!(state.preset.as_deref(), Some("brass-30cm"));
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
        state.simulation.time_secs() > 0.5,
        "t = {}",
        state.simulation.time_secs()
    );
    assert!(state.trace.len() <= 6000);
    assert!(
        state.simulation.status().is_running(),
        "{}",
        state.simulation.status()
    );
}
