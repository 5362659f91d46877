//! Replay (`identify::replay`, `pendulab replay`): a record's own experiment on a model, and
//! the controller facts it needs.

#![cfg(not(target_arch = "wasm32"))]

use pendulab::control::{ControllerMode, ReferenceStep};
use pendulab::excitation::ExcitationKind;
use pendulab::identify::generate::{record_run, MysteryCart};
use pendulab::identify::replay::{replay, ReplayError};
use pendulab::measurement::{MeasurementError, Record};
use pendulab::params::Params;
use pendulab::presets;

/// The thesis cart under state feedback (the LQR's gains, rounded) with reference steps of
/// ±0.1 m, its writer one sample late, and its record as `pendulab generate` writes it.
fn state_feedback_run() -> (Params, Record) {
    let mut params = presets::thesis_cart();
    params.controller.mode = ControllerMode::StateFeedback;
    params.controller.reference.steps = [(4.0, 0.1), (9.0, -0.1), (14.0, 0.0)]
        .map(|(from_secs, position_m)| ReferenceStep {
            from_secs,
            position_m,
        })
        .to_vec();
    params.initial.angle_rad = 0.0;
    // What ran is all the file states: no excitation beside the law.
    params.excitation.kind = ExcitationKind::None;
    params.controller.dead_zone_compensation.enabled = false;
    let cart = MysteryCart {
        hidden: None,
        strength: None,
        params: params.clone(),
        also_hidden: Vec::new(),
    };
    let record = record_run(&cart, 7, 18.0).expect("balances");
    (params, record)
}

#[test]
fn the_true_model_replays_its_own_record_from_the_file() {
    let (params, record) = state_feedback_run();
    // Through the file: the gains line and the `r` column are written and read back.
    let text = record.to_csv();
    assert!(text.contains("# state_feedback: from_s=0 kx=0.9 kphi=12 kxd=2.4 kphid=2.3"));
    let read = Record::from_csv(&text).expect("reads back");
    assert_eq!(read.state_feedback.len(), 1);
    assert!(read.reference_m.is_some());
    let replayed = replay(&params, &read, 11).expect("replays");
    println!(
        "x {:.2} %, phi {:.2} %, vc {:.2} %, law {:?}",
        replayed.fit_x, replayed.fit_phi, replayed.fit_vc, replayed.law
    );
    assert!(replayed.status.is_running(), "{}", replayed.status);
    assert!(replayed.warnings.is_empty(), "{:?}", replayed.warnings);
    // The log shows the writer's one sample of computation delay.
    assert_eq!(replayed.law.log_lag_samples, 1);
    // Only the sensor noise's draws and the start state's estimate differ; the angle's small
    // motion about upright is mostly the noise's and the slipping tyres' doing, which a free
    // run cannot repeat, so the angle and the command fit less than the position.
    assert!(replayed.fit_x > 90.0, "x {:.1} %", replayed.fit_x);
    assert!(replayed.fit_phi > 40.0, "phi {:.1} %", replayed.fit_phi);
    // A model with a weaker motor (K_m x 0.6) replays it worse.
    let mut weaker = params.clone();
    weaker.motor.torque_constant_nm_per_a *= 0.6;
    let wrong = replay(&weaker, &read, 11).expect("replays");
    println!(
        "weaker motor: x {:.2} %, phi {:.2} %, vc {:.2} %",
        wrong.fit_x, wrong.fit_phi, wrong.fit_vc
    );
    assert!(wrong.fit_x < replayed.fit_x - 2.0 && wrong.fit_phi < replayed.fit_phi);
}

#[test]
fn an_unstated_velocity_filter_is_found_from_the_logged_command() {
    let (_, mut record) = state_feedback_run();
    for gains in &mut record.state_feedback {
        gains.velocity_filter_secs = None;
    }
    let (params, _) = state_feedback_run();
    let replayed = replay(&params, &record, 11).expect("replays");
    let law = &replayed.law;
    println!("{law:?}");
    assert!(!law.filter_stated);
    assert!(
        (law.velocity_filter_secs - 0.03).abs() < 0.03 * 0.05,
        "found {} s where the run's filter was 0.03 s",
        law.velocity_filter_secs
    );
    // What is left is the DAC's rounding: steps of 3 V / 256, 3.4 mV rms.
    let rounding_v_rms = 3.0 / 256.0 / 12f64.sqrt();
    assert!(
        law.residual_v_rms < 1.2 * rounding_v_rms,
        "{} V rms",
        law.residual_v_rms
    );
}

#[test]
fn gains_of_the_wrong_sign_are_warned_of() {
    let (params, mut record) = state_feedback_run();
    record.state_feedback[0].kphi_v_per_rad *= -1.0;
    let replayed = replay(&params, &record, 11).expect("replays");
    assert!(
        replayed
            .warnings
            .iter()
            .any(|w| w.contains("do not reproduce the logged command")),
        "{:?}",
        replayed.warnings
    );
}

#[test]
fn a_record_without_its_controller_cannot_be_replayed() {
    let (params, mut record) = state_feedback_run();
    record.state_feedback.clear();
    assert_eq!(
        replay(&params, &record, 1).err(),
        Some(ReplayError::NoController)
    );
    let (_, mut late) = state_feedback_run();
    late.state_feedback[0].from_secs = 2.0;
    late.state_feedback[0].line = 4;
    match replay(&params, &late, 1) {
        Err(error @ ReplayError::StartsLate { line: 4, .. }) => {
            assert!(error.to_string().starts_with("line 4:"), "{error}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_bad_gains_line_is_refused_with_its_line() {
    let (_, record) = state_feedback_run();
    let text = record.to_csv();
    for (bad, says) in [
        ("from_s=0 kx=1 kphi=2 kxd=3", "`kphid` is missing"),
        ("from_s=0 kx=1 kphi=two kxd=3 kphid=4", "`two` for `kphi`"),
    ] {
        let broken = text.replacen(
            "# state_feedback: from_s=0 kx=0.9 kphi=12 kxd=2.4 kphid=2.3 filter_s=0.03",
            &format!("# state_feedback: {bad}"),
            1,
        );
        let line = broken
            .lines()
            .position(|l| l.starts_with("# state_feedback"))
            .expect("the line")
            + 1;
        match Record::from_csv(&broken) {
            Err(MeasurementError::Line { line: at, message }) => {
                assert_eq!(at, line);
                assert!(message.contains(says), "{message}");
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
    // Gains out of time order.
    let twice = text.replacen(
        "# state_feedback: from_s=0 kx=0.9 kphi=12 kxd=2.4 kphid=2.3 filter_s=0.03",
        "# state_feedback: from_s=3 kx=1 kphi=12 kxd=2 kphid=2\n# state_feedback: from_s=1 kx=1 kphi=12 kxd=2 kphid=2",
        1,
    );
    let error = Record::from_csv(&twice).expect_err("out of order");
    assert!(error.to_string().contains("is not after line"), "{error}");
}
