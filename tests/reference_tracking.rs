//! The position reference (`controller.reference`): every law with a position loop tracks it,
//! with the sign of the position gain the laws share (k_x (x - r)).

use pendulab::control::{ControllerMode, ReferenceStep};
use pendulab::presets;
use pendulab::sim::Simulation;

/// Mean true cart position over [from, to) s of a run of `mode` on the thesis cart with a step
/// of the reference to `step_m` at 2 s.
fn settled_position_m(mode: ControllerMode, step_m: f64, from_secs: f64, to_secs: f64) -> f64 {
    let mut params = match mode {
        ControllerMode::Lqr => presets::find("lqr").expect("preset"),
        _ => presets::find("thesis-1m").expect("preset"),
    };
    params.controller.mode = mode;
    params.controller.reference.steps = vec![ReferenceStep {
        from_secs: 2.0,
        position_m: step_m,
    }];
    let mut sim = Simulation::new(params, 1).expect("valid");
    let trace = sim.run(to_secs);
    assert!(sim.status().is_running(), "{mode:?}: {}", sim.status());
    let settled: Vec<f64> = trace
        .iter()
        .filter(|s| s.time_secs >= from_secs)
        .map(|s| s.position_m)
        .collect();
    settled.iter().sum::<f64>() / settled.len() as f64
}

#[test]
fn every_law_with_a_position_loop_follows_a_reference_step() {
    for mode in [
        ControllerMode::PidPosition,
        ControllerMode::ZeroShift,
        ControllerMode::Lqr,
        ControllerMode::StateFeedback,
    ] {
        let at_rest = settled_position_m(mode, 0.0, 25.0, 35.0);
        let moved = settled_position_m(mode, 0.2, 25.0, 35.0);
        println!("{mode:?}: {at_rest:.4} m without the step, {moved:.4} m with it");
        assert!(
            (moved - at_rest - 0.2).abs() < 0.04,
            "{mode:?}: the step of 0.2 m moved the cart {:.3} m",
            moved - at_rest
        );
    }
}

#[test]
fn the_angle_loop_alone_ignores_the_reference() {
    let mut params = presets::find("thesis-1m").expect("preset");
    params.controller.mode = ControllerMode::Pid;
    let plain = Simulation::new(params.clone(), 3).expect("valid").run(5.0);
    params.controller.reference.square_amplitude_m = 0.1;
    params.controller.reference.square_start_secs = 0.0;
    let with = Simulation::new(params, 3).expect("valid").run(5.0);
    assert_eq!(plain, with);
}
