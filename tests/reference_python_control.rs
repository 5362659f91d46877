//! The linear analysis against python-control 0.10.2: fixtures written by
//! `tests/reference/make_fixtures.py` (see that file for how to regenerate them).

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use nalgebra::{Matrix4, Vector4};
use pendulab::analysis::loops;
use pendulab::analysis::model::{LinearModel, ModelKind, ANGLE, POSITION};
use pendulab::analysis::poly::C64;
use pendulab::analysis::response::{self, Input};
use pendulab::analysis::rlocus::{self, LocusParam, LocusRequest};
use pendulab::control::ControllerMode;
use pendulab::linear::{self, StateSpace};
use pendulab::params::Params;
use serde_json::Value;

fn fixture() -> Value {
    serde_json::from_str(include_str!("reference/python_control.json")).expect("fixture parses")
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .expect("array")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect()
}

fn points(value: &Value) -> Vec<C64> {
    value
        .as_array()
        .expect("array")
        .iter()
        .map(|p| {
            let p = numbers(p);
            C64::new(p[0], p[1])
        })
        .collect()
}

fn state_space(model: &Value) -> StateSpace {
    let rows: Vec<Vec<f64>> = model["A"]
        .as_array()
        .expect("A")
        .iter()
        .map(numbers)
        .collect();
    let b: Vec<f64> = model["B"]
        .as_array()
        .expect("B")
        .iter()
        .map(|r| numbers(r)[0])
        .collect();
    StateSpace {
        a: Matrix4::from_fn(|i, j| rows[i][j]),
        b: Vector4::from_fn(|i, _| b[i]),
        sample_time_secs: None,
    }
}

/// Every point of `ours` has its own point of `theirs` within `tolerance` (relative).
fn assert_same_points(ours: &[C64], theirs: &[C64], tolerance: f64, what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: {ours:?} vs {theirs:?}");
    let mut used = vec![false; theirs.len()];
    for z in ours {
        let (j, d) = theirs
            .iter()
            .enumerate()
            .filter(|(j, _)| !used[*j])
            .map(|(j, t)| (j, (t - z).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a point left");
        used[j] = true;
        assert!(
            d <= tolerance * (1.0 + z.norm()),
            "{what}: {z} is {d:e} away\n{ours:?}\n{theirs:?}"
        );
    }
}

fn assert_close(ours: &[f64], theirs: &[f64], tolerance: f64, what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}");
    let scale = theirs
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= tolerance * scale,
            "{what}[{k}]: {a} vs {b}"
        );
    }
}

/// Transfer-function coefficients agree after scaling both to a monic denominator.
fn assert_same_tf(ours: &pendulab::analysis::model::TransferFunction, theirs: &Value, what: &str) {
    let num = numbers(&theirs["num"]);
    let den = numbers(&theirs["den"]);
    let their_lead = den[0];
    let our_lead = ours.den.leading();
    let scaled = |c: &[f64], lead: f64| c.iter().map(|v| v / lead).collect::<Vec<_>>();
    assert_close(
        &scaled(&ours.den.coefficients, our_lead),
        &scaled(&den, their_lead),
        1e-9,
        what,
    );
    // python-control keeps leading zeros of the numerator; compare from the same power.
    let their_num: Vec<f64> = scaled(&num, their_lead);
    let our_num = scaled(&ours.num.coefficients, our_lead);
    let skip = their_num.len().saturating_sub(our_num.len());
    assert!(
        their_num[..skip].iter().all(|c| c.abs() < 1e-9),
        "{what}: {their_num:?}"
    );
    assert_close(&our_num, &their_num[skip..], 1e-8, what);
}

#[test]
fn eq_4_15_matches_an_independent_computation() {
    let reference = fixture();
    let ours = linear::voltage_model_eq_4_15(&Params::default());
    let theirs = state_space(&reference["eq_4_15"]);
    let difference = (ours.a - theirs.a).abs().max() / theirs.a.abs().max();
    let difference_b = (ours.b - theirs.b).abs().max() / theirs.b.abs().max();
    assert!(
        difference < 1e-12 && difference_b < 1e-12,
        "{difference:e} {difference_b:e}"
    );
}

#[test]
fn poles_zeros_transfer_functions_and_step_responses_match_python_control() {
    let reference = fixture();
    for name in ["eq_4_15", "plant"] {
        let model_json = &reference[name];
        let model = LinearModel {
            kind: ModelKind::Plant,
            state_space: state_space(model_json),
            delay_samples: 0,
        };
        let angle = model.transfer_function(ANGLE);
        let position = model.transfer_function(POSITION);
        assert_same_points(&angle.poles(), &points(&model_json["poles"]), 1e-8, name);
        assert_same_tf(&angle, &model_json["angle_tf"], name);
        assert_same_tf(&position, &model_json["position_tf"], name);
        // python-control's ss2tf keeps the cancelling zero at the origin as we do; it also
        // leaves a rounding residue as a leading numerator coefficient, a "zero" near 1e15
        // that is really at infinity, which we trim: drop those before comparing.
        let their_zeros: Vec<C64> = points(&model_json["angle_zeros"])
            .into_iter()
            .filter(|z| z.norm() < 1e6)
            .collect();
        assert_same_points(&angle.zeros(), &their_zeros, 1e-6, name);
        let step = response::response(&model, None, Input::Step, 1.0, 0.01).expect("response");
        assert_close(
            &step.time_secs,
            &numbers(&model_json["step_time_secs"]),
            1e-12,
            name,
        );
        assert_close(
            &step.position_m,
            &numbers(&model_json["step_position_m"]),
            1e-8,
            name,
        );
        assert_close(
            &step.angle_rad,
            &numbers(&model_json["step_angle_rad"]),
            1e-8,
            name,
        );
    }
}

#[test]
fn the_pid_root_locus_matches_python_controls_root_locus_map() {
    let reference = fixture();
    let mut params = Params::default();
    params.controller.mode = ControllerMode::Pid;
    let pid = &reference["pid"];
    assert_eq!(pid["kp"].as_f64(), Some(params.controller.pid.kp_v_per_rad));
    assert_eq!(
        pid["kd"].as_f64(),
        Some(params.controller.pid.kd_v_secs_per_rad)
    );
    // The fixture's plant is this configuration's linearization.
    let ours = linear::linearize(&params).expect("linearizes");
    let theirs = state_space(&reference["plant"]);
    assert!((ours.a - theirs.a).abs().max() < 1e-9 * theirs.a.abs().max());
    let gains = numbers(&reference["rlocus_gains"]);
    let request = LocusRequest {
        param: LocusParam::Gain,
        from: gains[0],
        to: gains[gains.len() - 1],
        steps: gains.len(),
        discrete: false,
        delay_samples: 0,
    };
    let locus = rlocus::root_locus(&params, &request).expect("locus");
    let roots = reference["rlocus_roots"].as_array().expect("roots");
    // python-control counts the poles of L: the plant's 4 and the PID's 2.
    let model = LinearModel::new(ModelKind::Plant, &params).expect("model");
    let controllers = loops::controllers(&params.controller, None).expect("pid");
    assert_eq!(loops::characteristic(&model, &controllers).degree(), 6);
    for (k, gain) in gains.iter().enumerate() {
        assert!((locus.values[k] - gain).abs() < 1e-12);
        let ours: Vec<C64> = locus.branches.iter().map(|b| b[k]).collect();
        assert_same_points(&ours, &points(&roots[k]), 1e-6, &format!("gain {gain}"));
    }
}
