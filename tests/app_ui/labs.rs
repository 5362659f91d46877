//! The labs: their goals checked live, and starting one.

use super::support::*;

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
