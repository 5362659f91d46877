//! An hour of simulated lecture at full speed: random nudges, parameter changes, preset
//! switches and effect toggles, with the traces bounded and no NaN anywhere; and determinism:
//! the same seed gives the same run, and a copy taken mid-run continues exactly as the run.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::app::{AppCommand, AppState};
use pendulab::effects::EffectId;
use pendulab::params::Params;
use pendulab::presets;
use pendulab::sim::Simulation;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn an_hour_of_lecture_stays_bounded_and_finite() {
    let mut app = AppState::new(Params::default());
    app.apply(AppCommand::SetSpeed(10.0));
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let names: Vec<&str> = presets::all().iter().map(|p| p.name).collect();
    let mut simulated = 0.0;
    let mut events = 0;
    while simulated < 3600.0 {
        let before = app.simulation().time_secs();
        app.advance(0.1); // a frame: 1 s simulated at 10 times real time
        simulated += 1.0;
        match rng.random_range(0..40) {
            0 => app.apply(AppCommand::Nudge(rng.random_range(-0.5..0.5))),
            1 => app.apply(AppCommand::LoadPreset(
                names[rng.random_range(0..names.len())].into(),
            )),
            2 => {
                let effect = EffectId::ALL[rng.random_range(0..EffectId::ALL.len())];
                let on = !app.params().effects.is_enabled(effect);
                app.apply(AppCommand::SetEffect(effect, on));
            }
            3 => {
                let mut params = app.params().clone();
                params.controller.pid.kp_v_per_rad *= rng.random_range(0.8..1.25);
                params.stick.length_m = rng.random_range(0.3..1.5);
                app.apply(AppCommand::SetParams(Box::new(params)));
            }
            4 => {
                let _ = app.locus();
                let _ = app.response();
            }
            _ => {}
        }
        if !app.simulation().status().is_running() {
            app.apply(AppCommand::Reset);
            events += 1;
        }
        // The trace holds the last TRACE_SECS at the current preset's sample time.
        let keep = (pendulab::app::state::TRACE_SECS / app.params().interface.sample_time_secs)
            .round() as usize;
        assert!(
            app.trace().len() <= keep + 1,
            "trace {} > {keep}",
            app.trace().len()
        );
        let s = app.simulation().state();
        for value in [
            s.cart_position_m,
            s.cart_velocity_m_per_s,
            s.angle_rad,
            s.angular_velocity_rad_per_s,
            s.motor_velocity_m_per_s,
        ] {
            assert!(value.is_finite(), "not finite at {simulated} s: {s:?}");
        }
        assert!(app.simulation().time_secs() >= before || app.simulation().time_secs() == 0.0);
    }
    assert!(app
        .trace()
        .iter()
        .all(|s| s.control_v.is_finite() && s.measured_angle_rad.is_finite()));
    println!("an hour simulated, {events} restarts after a fall or the track's end");
}

#[test]
fn the_same_seed_gives_the_same_run_and_a_copy_continues_it_exactly() {
    let params = presets::find("all-effects").expect("preset");
    let mut first = Simulation::new(params.clone(), 7).expect("sim");
    let mut second = Simulation::new(params.clone(), 7).expect("sim");
    let a = first.run(10.0);
    let b = second.run(10.0);
    assert_eq!(a, b);

    let mut whole = Simulation::new(params.clone(), 7).expect("sim");
    let mut part = Simulation::new(params, 7).expect("sim");
    let uninterrupted = whole.run(8.0);
    let mut resumed = part.run(3.0);
    let mut copy = part.clone();
    drop(part);
    resumed.extend(copy.run(5.0));
    assert_eq!(uninterrupted, resumed);
}

#[test]
fn a_configuration_saved_and_restored_runs_the_same() {
    let params = presets::find("thesis-1m").expect("preset");
    let json = serde_json::to_string(&params).expect("json");
    let restored = Params::from_json(&json).expect("restored");
    assert_eq!(restored, params);
    let a = Simulation::new(params, 3).expect("sim").run(5.0);
    let b = Simulation::new(restored, 3).expect("sim").run(5.0);
    assert_eq!(a, b);
}
