//! The `pendulab` binary as a user runs it.

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use std::process::Command;

fn pendulab(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pendulab"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout_json(args: &[&str]) -> serde_json::Value {
    let output = pendulab(args);
    assert!(
        output.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("stdout is one JSON object")
}

#[test]
fn simulate_json_has_the_documented_fields() {
    let summary = stdout_json(&[
        "simulate",
        "--preset",
        "thesis-1m",
        "--seconds",
        "10",
        "--json",
    ]);
    assert_eq!(summary["balanced"], true);
    assert!(summary["fell_at_secs"].is_null());
    for key in ["max_abs_angle_rad", "max_abs_position_m", "rms_angle_rad"] {
        assert!(
            summary[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {summary}"
        );
    }
    assert!(summary.get("limit_cycle").is_some());
}

#[test]
fn a_fall_is_reported_with_its_time() {
    let summary = stdout_json(&[
        "simulate",
        "--set",
        "controller.mode=off",
        "--seconds",
        "10",
        "--json",
    ]);
    assert_eq!(summary["balanced"], false);
    assert_eq!(summary["status"], "fell");
    let fell = summary["fell_at_secs"].as_f64().expect("a time");
    assert!(fell > 0.3 && fell < 5.0, "fell at {fell} s");
}

#[test]
fn enable_and_disable_switch_effects() {
    let params = stdout_json(&[
        "params",
        "--preset",
        "thesis-1m",
        "--enable",
        "backlash",
        "--disable",
        "tire_slip",
        "--json",
    ]);
    assert_eq!(params["effects.backlash.enabled"]["value"], true);
    assert_eq!(params["effects.tire_slip.enabled"]["value"], false);
    assert_eq!(params["motor.armature_resistance_ohm"]["unit"], "ohm");
    assert_eq!(params["motor.armature_resistance_ohm"]["value"], 2.25);
    assert_eq!(params["interface.sample_time_secs"]["unit"], "s");
}

#[test]
fn params_json_round_trips_through_config() {
    let dir = std::env::temp_dir().join(format!("pendulab-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("config.json");
    let printed = pendulab(&[
        "params",
        "--preset",
        "brass-30cm",
        "--set",
        "cart.mass_kg=0.5",
        "--json",
    ]);
    std::fs::write(&path, &printed.stdout).expect("write");
    let again = stdout_json(&[
        "params",
        "--config",
        path.to_str().expect("utf-8"),
        "--json",
    ]);
    let first: serde_json::Value = serde_json::from_slice(&printed.stdout).expect("json");
    assert_eq!(first, again);
}

#[test]
fn trace_csv_has_the_measured_columns_first_and_the_header_facts() {
    let dir = std::env::temp_dir().join(format!("pendulab-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("trace.csv");
    let output = pendulab(&[
        "simulate",
        "--seconds",
        "2",
        "--out",
        path.to_str().expect("utf-8"),
    ]);
    assert!(output.status.success());
    let text = std::fs::read_to_string(&path).expect("trace written");
    assert!(text.contains("# stick_length_m: 1"));
    assert!(text.contains("# sample_time_s: 0.01"));
    let header = text
        .lines()
        .find(|line| !line.starts_with('#'))
        .expect("a header");
    assert!(header.starts_with("t,vc,x,phi,x_true,"), "{header}");
    let rows = text.lines().filter(|l| !l.starts_with('#')).count() - 1;
    assert_eq!(rows, 200);
}

#[test]
fn lists_name_every_preset_and_effect() {
    let presets = stdout_json(&["presets", "--json"]);
    let names: Vec<&str> = presets
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|p| p["name"].as_str())
        .collect();
    for name in [
        "thesis-1m",
        "thesis-1m-angle-only",
        "aluminium-30cm",
        "brass-30cm",
        "batteries",
        "zero-adjust",
        "worm-limit-cycle",
        "no-worm",
        "lqr",
    ] {
        assert!(names.contains(&name), "{name} missing from {names:?}");
    }
    let effects = stdout_json(&["effects", "--json"]);
    let ids: Vec<&str> = effects
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|e| e["id"].as_str())
        .collect();
    assert_eq!(
        ids,
        [
            "dead_zone",
            "backlash",
            "backlash_before_worm",
            "worm_self_locking",
            "tire_slip",
            "coulomb_friction",
            "pivot_friction",
            "angle_offset",
            "battery_sag",
            "battery_sag_pwm",
            "quantization",
            "sensor_noise",
            "input_delay",
            "constant_force"
        ]
    );
    let slip = &effects[4]["parameters"];
    assert!(slip
        .as_array()
        .expect("parameters")
        .iter()
        .any(|p| p["unit"] == "m/s"));
}

/// Bad input: a clear message on stderr, a failing exit code, no panic.
#[test]
fn bad_arguments_are_refused_clearly() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["simulate", "--set", "motor.nonsense=1"],
            "valid paths are",
        ),
        (
            &["simulate", "--set", "stick.mass_kg=-0.1"],
            "stick.mass_kg",
        ),
        (&["simulate", "--set", "stick.length_m=0"], "stick.length_m"),
        (
            &["simulate", "--set", "motor.armature_resistance_ohm=-2"],
            "armature_resistance_ohm",
        ),
        (&["simulate", "--set", "cart.mass_kg=NaN"], "cart.mass_kg"),
        (&["simulate", "--set", "cart.mass_kg"], "PATH=VALUE"),
        (
            &["simulate", "--set", "controller.mode=sideways"],
            "controller.mode",
        ),
        (
            &["simulate", "--set", "effects.quantization.angle_bits=0"],
            "angle_bits",
        ),
        (&["simulate", "--enable", "warp_drive"], "valid effects are"),
        (&["simulate", "--preset", "thesis-2m"], "valid presets are"),
        (&["simulate", "--seconds", "-1"], "duration"),
        (
            &["simulate", "--config", "/nonexistent/config.json"],
            "/nonexistent/config.json",
        ),
    ];
    for (args, expected) in cases {
        let output = pendulab(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?} should fail");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    }
}

#[test]
fn a_malformed_config_file_is_refused() {
    let dir = std::env::temp_dir().join(format!("pendulab-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (name, text) in [
        ("truncated.json", "{\"cart\": {\"mass_kg\": 0.4"),
        ("unknown.json", "{\"cart\": {\"mass_lb\": 1.0}}"),
        ("impossible.json", "{\"stick\": {\"length_m\": -1.0}}"),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        let output = pendulab(&["simulate", "--config", path.to_str().expect("utf-8")]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{name} accepted");
        assert!(
            stderr.starts_with("error:") && !stderr.contains("panicked"),
            "{name}: {stderr}"
        );
    }
}

#[test]
fn linearize_json_has_the_state_space_and_transfer_functions() {
    let value = stdout_json(&["linearize", "--preset", "thesis-1m", "--json"]);
    assert_eq!(
        value["states"],
        serde_json::json!(["x", "x_dot", "phi", "phi_dot"])
    );
    for key in ["A", "B", "C", "D"] {
        assert!(value[key].is_array(), "{key}: {value}");
    }
    assert_eq!(value["A"].as_array().map(Vec::len), Some(4));
    let den = value["tf"]["angle"]["den"].as_array().expect("den");
    assert_eq!(den.len(), 5, "s^4 .. s^0");
    assert!(value["eq_4_15"]["A"].is_array());
    let k_f = value["eq_4_20_4_22"]["k_f_m_per_v_s"]
        .as_f64()
        .expect("K_f");
    assert!((k_f - 4.0 / 3.0).abs() < 0.1, "K_f {k_f}");
    let force = stdout_json(&["linearize", "--no-motor", "--json"]);
    assert_eq!(force["input"], "force_n");
    let sampled = stdout_json(&["linearize", "--discrete", "--json"]);
    assert_eq!(sampled["sample_time_secs"], 0.01);
}

#[test]
fn rlocus_json_has_branches_matching_values() {
    let value = stdout_json(&[
        "rlocus", "--param", "kp", "--from", "0", "--to", "60", "--steps", "50", "--json",
    ]);
    assert_eq!(value["param"], "kp");
    let values = value["values"].as_array().expect("values");
    assert_eq!(values.len(), 50);
    let branches = value["branches"].as_array().expect("branches");
    assert!(!branches.is_empty());
    for branch in branches {
        assert_eq!(branch.as_array().map(Vec::len), Some(50));
    }
    assert!(value["current_poles"]
        .as_array()
        .is_some_and(|p| p.len() == branches.len()));
    assert!(value["crossings"].is_array() && value["open_loop_poles"].is_array());
    let z = stdout_json(&[
        "rlocus",
        "--param",
        "stick_length",
        "--discrete",
        "--steps",
        "20",
        "--json",
    ]);
    assert_eq!(z["plane"], "z");
}

#[test]
fn rlocus_refuses_bad_requests() {
    for (args, expected) in [
        (&["rlocus", "--param", "kq"][..], "valid parameters are"),
        (
            &["rlocus", "--param", "kp", "--from", "5", "--to", "1"][..],
            "range",
        ),
        (&["rlocus", "--param", "kp", "--steps", "1"][..], "steps"),
        (
            &[
                "rlocus",
                "--param",
                "stick_length",
                "--from",
                "-1",
                "--to",
                "1",
            ][..],
            "range",
        ),
        (
            &["rlocus", "--set", "controller.mode=lqr"][..],
            "PID controller mode",
        ),
    ] {
        let output = pendulab(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?} should fail");
        assert!(
            stderr.contains(expected) && !stderr.contains("panicked"),
            "{args:?}: {stderr}"
        );
    }
}

#[test]
fn generate_then_compare_fit_and_diagnose_speak_json() {
    let dir = std::env::temp_dir().join(format!("pendulab-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("cart.csv");
    let answer = dir.join("answer.json");
    let path = file.to_str().expect("utf-8 path");
    let output = pendulab(&[
        "generate",
        "--hidden",
        "dead_zone",
        "--seed",
        "4",
        "--out",
        path,
        "--answer",
        answer.to_str().expect("utf-8 path"),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let secret: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&answer).expect("answer")).expect("json");
    assert_eq!(secret["hidden"], "dead_zone");

    let compare = stdout_json(&["compare", path, "--horizon-secs", "0.5", "--json"]);
    for key in [
        "fit_x",
        "fit_phi",
        "segment_fit_x",
        "segment_fit_phi",
        "horizon_secs",
    ] {
        assert!(
            compare[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {compare}"
        );
    }
    // The black boxes beside the white box: output error, fitted for the horizon's criterion
    // from the ARX start, predicts there at least as well as ARX.
    for output in ["fit_x", "fit_phi"] {
        let arx = compare["arx"][output].as_f64().expect("ARX fit");
        let oe = compare["oe"][output].as_f64().expect("OE fit");
        assert!(oe >= arx - 1e-9, "{output}: OE {oe} against ARX {arx}");
    }
    let fit = stdout_json(&["fit", path, "--effects", "dead_zone", "--json"]);
    let threshold = fit["params"]
        .as_array()
        .and_then(|p| {
            p.iter()
                .find(|p| p["path"] == "effects.dead_zone.threshold_v")
        })
        .expect("the dead zone's threshold");
    assert!(threshold["value"].as_f64().is_some_and(|v| v > 0.0));
    // The fit minimises the segment fit: it beats the white box's segment fit.
    assert!(
        fit["fit_x"].as_f64().expect("fit_x")
            > compare["segment_fit_x"].as_f64().expect("segment_fit_x")
    );

    let diagnosis = stdout_json(&["diagnose", path, "--json"]);
    assert_eq!(diagnosis["verdict"], "dead_zone", "{diagnosis}");
    assert!(diagnosis["baseline"]["fit_x"].as_f64().is_some());
    // What the model leaves, and, when something else is missing, where the angle's rest lies.
    let something_else = diagnosis["remaining"]["something_else"]
        .as_bool()
        .expect("what the model leaves");
    assert_eq!(
        diagnosis["angle_split"]["driven_fit_phi"].is_f64(),
        something_else,
        "{diagnosis}"
    );
    // The strength found, fitted again by the true prediction, with its deviation.
    let refined = &diagnosis["prediction_fit"]["params"]["effects.dead_zone.threshold_v"];
    assert!(
        refined["value"].as_f64().is_some_and(|v| v > 0.0),
        "{diagnosis}"
    );
    assert!(refined["std"].as_f64().is_some(), "{diagnosis}");
    let candidates = diagnosis["candidates"].as_array().expect("candidates");
    // Every candidate on the thesis's drive, which has the worm and the tyres, but the play
    // before the worm, which the white box's worm (not self-locking) cannot tell from the
    // play after it.
    assert_eq!(candidates.len(), pendulab::effects::CANDIDATES.len() - 1);
    assert!(candidates
        .iter()
        .all(|c| c["effect"] != "backlash_before_worm"));
    let scores: Vec<f64> = candidates
        .iter()
        .filter_map(|c| c["score"].as_f64())
        .collect();
    assert!(
        scores.windows(2).all(|w| w[0] >= w[1]),
        "best first: {scores:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn identification_commands_refuse_bad_files_clearly() {
    let dir = std::env::temp_dir().join(format!("pendulab-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.csv");
    std::fs::write(
        &bad,
        "# stick_length_m: 1\n# sample_time_s: 0.01\nt,vc,x,phi\n0,0,0,x\n",
    )
    .expect("write");
    for command in ["compare", "fit", "diagnose"] {
        let output = pendulab(&[command, bad.to_str().expect("path")]);
        assert!(!output.status.success());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("line 4") && stderr.contains("not a number"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let output = pendulab(&["compare", dir.join("missing.csv").to_str().expect("path")]);
    assert!(!output.status.success());
    let output = pendulab(&["generate", "--hidden", "gremlins", "--out", "x.csv"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("gremlins"));
    // A diagnosis ranks by the segment fit or the prediction, not by a replay.
    let output = pendulab(&[
        "diagnose",
        bad.to_str().expect("path"),
        "--rank-by",
        "replay",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("segment_fit` or `prediction"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_real_run_compares_on_its_rig_and_bad_rigs_are_refused() {
    let real = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/ucant_pend_set1.csv"
    );
    let compare = stdout_json(&["compare", real, "--rig", "enme403", "--json"]);
    for key in ["fit_x", "fit_phi", "segment_fit_x", "segment_fit_phi"] {
        assert!(
            compare[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {compare}"
        );
    }
    assert!(compare["hold_last_value"]["fit_x"].as_f64().is_some());
    assert_eq!(compare["arx"]["sample_time_secs"], 0.002);
    let arx = &compare["arx_two_outputs"];
    assert!(arx["fit_phi"].as_f64().is_some_and(f64::is_finite), "{arx}");
    assert!(
        arx["fitted_on"]
            .as_str()
            .is_some_and(|s| s.contains("in-sample")),
        "{arx}"
    );

    // Held out: the second half predicted from the first half's data before it, pooled over
    // the grids of restarts, the black boxes fitted on the first half. The OE of the angle
    // from vc fitted on this balancing loop is stable, and `compare` says what that means.
    let held_out = [
        "compare",
        real,
        "--rig",
        "enme403",
        "--span",
        "12.3:24.6",
        "--black-box-span",
        "0:12.3",
        "--horizon-secs",
        "0.5",
    ];
    let compare = stdout_json(&[&held_out[..], &["--json"]].concat());
    assert!((compare["past_secs"].as_f64().expect("past") - 12.3).abs() < 2e-3);
    assert_eq!(compare["restart_phases"], 10);
    let poles = compare["oe"]["phi_poles_rad_per_s"]
        .as_array()
        .expect("the OE's poles");
    assert_eq!(poles.len(), 4, "{poles:?}");
    assert!(
        poles
            .iter()
            .all(|p| p[0].as_f64().is_some_and(|re| re < 0.0)),
        "{poles:?}"
    );
    let text = String::from_utf8(pendulab(&held_out).stdout).expect("text");
    assert!(
        text.contains("describes the balancing loop's response to vc, not the cart"),
        "{text}"
    );
    assert!(text.contains("from the file's 12.30 s before it"), "{text}");
    // The angle from the cart's measured motion is named for what it is.
    assert!(compare["angle_from_measured_cart_fit_phi"]
        .as_f64()
        .is_some_and(f64::is_finite));
    assert!(
        text.contains("the angle from the cart's measured motion over 0.50 s")
            && text.contains("not a prediction"),
        "{text}"
    );
    // With whose the angle's error is, as the two figures say.
    let driven = compare["angle_from_measured_cart_fit_phi"]
        .as_f64()
        .expect("driven");
    let predicted = compare["fit_phi"].as_f64().expect("predicted");
    assert_eq!(
        compare["angle_error_in_the_cart"].as_bool(),
        Some(driven - predicted >= pendulab::identify::driven_pendulum::CART_SHARE_POINTS),
        "{compare}"
    );

    let output = pendulab(&["compare", real]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("control_limit_v") && stderr.contains("--rig"),
        "{stderr}"
    );

    let output = pendulab(&["compare", real, "--rig", "quanser"]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("thesis, enme403"), "{stderr}");

    let dir = std::env::temp_dir().join(format!("pendulab-cli-rig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rig = dir.join("bad.rig");
    std::fs::write(&rig, "drive: gear\ngear_ratio: 0.2\n").expect("write");
    let output = pendulab(&["compare", real, "--rig", rig.to_str().expect("path")]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("line 2: `gear_ratio`"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn fit_saves_a_model_that_compare_loads_for_the_rest_of_the_run() {
    let dir = std::env::temp_dir().join(format!("pendulab-cli-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("cart.csv");
    let path = file.to_str().expect("utf-8 path");
    let output = pendulab(&["generate", "--hidden", "none", "--seed", "3", "--out", path]);
    assert!(output.status.success());
    let model = dir.join("model.json");
    let model_path = model.to_str().expect("utf-8 path");
    let fit = stdout_json(&[
        "fit", path, "--span", "0:10", "--save", model_path, "--json",
    ]);
    assert!(fit["fit_x"].as_f64().is_some());
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).expect("saved")).expect("JSON");
    assert_eq!(saved["format"], "pendulab-model-1");
    assert_eq!(saved["fitted_on"]["span_secs"][1], 10.0);
    let compare = stdout_json(&[
        "compare", path, "--span", "10:20", "--model", model_path, "--json",
    ]);
    assert!(
        compare["fit_x"].as_f64().is_some_and(f64::is_finite),
        "{compare}"
    );
    let diagnosed = dir.join("diagnosed.json");
    let output = pendulab(&[
        "diagnose",
        path,
        "--span",
        "0:10",
        "--save",
        diagnosed.to_str().expect("utf-8 path"),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(std::fs::read_to_string(&diagnosed)
        .expect("saved")
        .contains("pendulab-model-1"));
    for (span, words) in [("12", "FROM:TO"), ("5:2", "below TO"), ("0:0.5", "samples")] {
        let output = pendulab(&["compare", path, "--span", span]);
        assert!(!output.status.success());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(words), "{span}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_run_with_the_pendulum_hanging_compares_through_every_angle() {
    // A cart of our generator hanging down, open loop under a random binary command, written
    // as a file: `compare` predicts it with the nonlinear equations at every angle.
    use pendulab::identify::generate::{hanging_experiment, mystery_params, record_run};
    let cart = hanging_experiment(&mystery_params(None, 4).expect("a cart"));
    let record = record_run(&cart, 4, 10.0).expect("a run on the track");
    let dir = std::env::temp_dir().join(format!("pendulab-cli-hanging-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("hanging.csv");
    std::fs::write(&path, record.to_csv()).expect("writes");
    let compare = stdout_json(&["compare", path.to_str().expect("utf-8"), "--json"]);
    let fit_phi = compare["fit_phi"].as_f64().expect("fit_phi");
    assert!(fit_phi > 90.0, "{compare}");
    assert!(compare["segment_fit_phi"]
        .as_f64()
        .is_some_and(|f| f > 90.0));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_record_that_never_moves_is_warned_of_and_scores_no_fit() {
    // Constant signals, 5 s at 10 ms on the thesis cart: every fit would be "100 %" of nothing.
    let dir = std::env::temp_dir().join(format!("pendulab-still-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("still.csv");
    let mut text = String::from("# stick_length_m: 0.5\n# sample_time_s: 0.01\nt,vc,x,phi\n");
    for k in 0..500 {
        text.push_str(&format!("{:.2},0.1,0.02,0.0\n", f64::from(k) * 0.01));
    }
    std::fs::write(&path, text).expect("written");
    let path = path.to_str().expect("a path");
    let output = pendulab(&["compare", path, "--json"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    for words in [
        "the command vc is constant",
        "the cart never moves",
        "the stick never moves",
    ] {
        assert!(stderr.contains(words), "{stderr}");
    }
    let compared: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert!(compared["fit_x"].is_null(), "{compared}");
    assert!(compared["fit_phi"].is_null(), "{compared}");
    let diagnosis = stdout_json(&["diagnose", path, "--json"]);
    let shortfalls = diagnosis["shortfalls"].as_array().expect("a list");
    assert_eq!(shortfalls.len(), 3, "{diagnosis}");
    assert!(
        diagnosis["summary"]
            .as_str()
            .is_some_and(|s| s.starts_with("warning: the record carries too little information")),
        "{diagnosis}"
    );
    assert!(diagnosis["baseline"]["fit_x"].is_null(), "{diagnosis}");
    assert!(diagnosis["verdict"].is_null(), "{diagnosis}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `pendulab generate --seed 1` with `args` into `cart.csv` of a temporary directory of its
/// own (`name`): the directory, to remove, and the file's path.
fn generated_cart(name: &str, args: &[&str]) -> (std::path::PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("pendulab-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("cart.csv").to_str().expect("a path").to_string();
    let mut command = vec!["generate", "--seed", "1", "--out", path.as_str()];
    command.extend_from_slice(args);
    let generated = pendulab(&command);
    assert!(generated.status.success(), "{generated:?}");
    (dir, path)
}

#[test]
fn design_proposes_the_experiment_that_tells_two_effects_apart() {
    let (dir, path) = generated_cart("design", &["--hidden", "backlash", "--seconds", "10"]);
    let path = path.as_str();
    let designed = stdout_json(&[
        "design",
        path,
        "--between",
        "backlash,input_delay",
        "--json",
    ]);
    let design = &designed["design"];
    assert_eq!(design["excitation"]["kind"], "random_binary", "{designed}");
    let best = design["difference_in_noise"].as_f64().expect("a number");
    // The designed excitation separates the two fitted models at least as well as the one
    // the record was made with (it is searched for that), and visibly (over the noise).
    let own = designed["under_the_models_own_excitation"]["difference_in_noise"]
        .as_f64()
        .expect("the own excitation's run stays balanced");
    assert!(best >= own && best > 1.0, "{designed}");
    let refused = pendulab(&["design", path, "--between", "backlash"]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("names two effects"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_two_places_of_the_play_are_designed_apart_with_the_worm_s_lock_in_both_models() {
    // Several effects hidden at once, by their ids.
    let (dir, path) = generated_cart(
        "places",
        &["--hidden", "worm_self_locking,backlash_before_worm"],
    );
    let path = path.as_str();
    let designed = stdout_json(&[
        "design",
        path,
        "--between",
        "backlash,backlash_before_worm",
        "--json",
    ]);
    // Without the lock the play before the worm is the play after it: both models get it.
    assert_eq!(
        designed["both_with"],
        serde_json::json!(["worm_self_locking"])
    );
    let (after, before) = (&designed["fits"][0], &designed["fits"][1]);
    let mean = |fits: &serde_json::Value| {
        fits["fit_x"].as_f64().expect("fit_x") + fits["fit_phi"].as_f64().expect("fit_phi")
    };
    assert!(
        mean(before) > mean(after),
        "the hidden place fits better: {designed}"
    );
    let best = designed["design"]["difference_in_noise"]
        .as_f64()
        .expect("a number");
    assert!(best > 1.0, "{designed}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_json_has_the_fits_and_the_laws_check_and_refuses_a_record_without_a_controller() {
    let replayed = stdout_json(&[
        "replay",
        "tests/data/ucant_pend_set1.csv",
        "--rig",
        "enme403",
        "--json",
    ]);
    for key in ["fit_x", "fit_phi", "fit_vc"] {
        assert!(replayed[key].as_f64().is_some_and(f64::is_finite), "{key}");
    }
    assert_eq!(replayed["status"]["status"], "balanced");
    assert_eq!(replayed["law"]["filter_stated"], false);
    assert!(replayed["law"]["residual_v_rms"]
        .as_f64()
        .is_some_and(|v| v < 1e-3));

    // A generated record of a PID-controlled cart states no gains.
    let dir = std::env::temp_dir().join(format!("pendulab-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("pid.csv");
    let path_text = path.to_str().expect("utf-8");
    let generated = pendulab(&[
        "generate",
        "--hidden",
        "none",
        "--seconds",
        "3",
        "--out",
        path_text,
    ]);
    assert!(generated.status.success());
    let refused = pendulab(&["replay", path_text]);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(message.contains("states no controller"), "{message}");
    assert!(message.contains("# state_feedback: from_s=0"), "{message}");
}
