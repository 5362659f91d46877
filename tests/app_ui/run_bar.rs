//! The run bar: play, pause, step, reset, nudge, presets, the clock, and its layout.

use super::support::*;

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
