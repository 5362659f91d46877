//! The measurement file: native and mapped import, and every kind of malformed file refused
//! with a clear message (and the line, where there is one).

// Native only: under wasm32 the library is tested by `tests/wasm.rs`.
#![cfg(not(target_arch = "wasm32"))]

use pendulab::measurement::{ColumnMapping, MeasurementError, Record, MAX_FILE_BYTES};

fn good_lines(samples: usize) -> String {
    let mut text = String::from(
        "# stick_length_m: 1.0\n# sample_time_s: 0.01\n# cart_mass_kg: 0.5\nt,vc,x,phi\n",
    );
    for k in 0..samples {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t:.2},{:.4},{:.4},{:.5}\n",
            0.2 * (t * 3.0).sin(),
            0.1 * (t * 0.5).sin(),
            0.01 * (t * 2.0).sin()
        ));
    }
    text
}

#[test]
fn a_mapped_file_with_a_step_at_the_sampling_tolerance_writes_back_and_reads_again() {
    // Times in ms; one sample 0.5 ms late makes a step of 10.5 ms, 5 % off the 10 ms the
    // file declares: just accepted. Written with times rounded, the step read back came out
    // a hair over 5 % and the file was refused (found by the measurement fuzz target).
    let mut text = String::from("# stick_length_m: 1\n# sample_time_s: 0.01\ntime,u,pos,angle\n");
    for k in 0..300 {
        let t_ms = 5000.0 + 10.0 * k as f64 + if k == 36 { 0.5 } else { 0.0 };
        text.push_str(&format!("{t_ms:.1},0.05,-23.438,0.6249\n"));
    }
    let mapping = ColumnMapping::parse("t=time:ms,x=pos:mm,phi=angle:deg,vc=u").expect("mapping");
    let record = Record::from_csv_mapped(&text, &mapping).expect("accepted");
    let again = Record::from_csv(&record.to_csv()).expect("its own output reads back");
    assert_eq!(again.time_secs, record.time_secs, "times written exactly");
}

#[test]
fn a_native_file_reads_and_writes_back_the_same() {
    let record = Record::from_csv(&good_lines(300)).expect("a good file");
    assert_eq!(record.len(), 300);
    assert_eq!(record.stick_length_m, 1.0);
    assert_eq!(record.sample_time_secs, 0.01);
    assert_eq!(record.cart_mass_kg, Some(0.5));
    assert_eq!(record.stick_mass_kg, None);
    let again = Record::from_csv(&record.to_csv()).expect("its own output");
    assert_eq!(again.len(), record.len());
    for k in 0..record.len() {
        assert!((again.angle_rad[k] - record.angle_rad[k]).abs() < 1e-6);
        assert!((again.position_m[k] - record.position_m[k]).abs() < 1e-6);
    }
}

#[test]
fn other_headers_and_units_import_through_a_mapping() {
    let native = Record::from_csv(&good_lines(300)).expect("native");
    let mut text = String::from(
        "# stick_length_m: 1.0\n# sample_time_s: 0.01\ntime_ms;u;pos_mm;angle_deg;extra\n",
    );
    for k in 0..native.len() {
        text.push_str(&format!(
            "{};{};{};{};7\n",
            native.time_secs[k] * 1e3,
            native.control_v[k],
            native.position_m[k] * 1e3,
            native.angle_rad[k].to_degrees()
        ));
    }
    let mapping =
        ColumnMapping::parse("t=time_ms:ms,vc=u,x=pos_mm:mm,phi=angle_deg:deg").expect("a mapping");
    let mapped = Record::from_csv_mapped(&text, &mapping).expect("mapped file");
    for k in 0..native.len() {
        assert!((mapped.time_secs[k] - native.time_secs[k]).abs() < 1e-12);
        assert!((mapped.position_m[k] - native.position_m[k]).abs() < 1e-12);
        assert!((mapped.angle_rad[k] - native.angle_rad[k]).abs() < 1e-12);
    }
}

/// Replaces data line `index` (0-based, after the header) of a good file.
fn with_line(index: usize, line: &str) -> String {
    let text = good_lines(300);
    let mut lines: Vec<&str> = text.lines().collect();
    lines[4 + index] = line;
    lines.join("\n")
}

fn line_of(error: &MeasurementError) -> Option<usize> {
    match error {
        MeasurementError::Line { line, .. } => Some(*line),
        _ => None,
    }
}

#[test]
fn malformed_files_are_refused_with_the_line() {
    // (file, expected line or None, words the message must contain)
    let cases: Vec<(String, Option<usize>, &str)> = vec![
        (with_line(10, "0.10,0.1,abc,0.0"), Some(15), "not a number"),
        (with_line(10, "0.10,0.1,NaN,0.0"), Some(15), "not finite"),
        (with_line(10, "0.10,0.1,inf,0.0"), Some(15), "not finite"),
        (with_line(10, "0.10,0.1,0.0"), Some(15), "cells"),
        (
            with_line(10, "0.05,0.1,0.0,0.0"),
            Some(15),
            "time does not increase",
        ),
        (
            with_line(10, "0.10,0.1,0.0,0.5"),
            Some(15),
            "outside the sensor",
        ),
        (
            with_line(10, "0.10,0.1,1.5,0.0"),
            Some(15),
            "outside the ±1 m",
        ),
        (
            with_line(10, "0.10,3.0,0.0,0.0"),
            Some(15),
            "outside the DAC",
        ),
        (with_line(10, "0.10,0.1,,0.0"), Some(15), "not a number"),
    ];
    for (text, line, words) in cases {
        let error = Record::from_csv(&text).expect_err("a bad line");
        assert_eq!(line_of(&error), line, "{error}");
        assert!(error.to_string().contains(words), "{error} lacks `{words}`");
    }
}

#[test]
fn malformed_files_are_refused_with_a_clear_message() {
    let good = good_lines(300);
    let irregular = {
        let mut text = good_lines(300);
        text = text.replace("\n1.00,", "\n0.995,");
        text
    };
    let cases: Vec<(String, &str)> = vec![
        (String::new(), "empty"),
        ("   \n\n".into(), "empty"),
        (
            "# stick_length_m: 1\n# sample_time_s: 0.01\n".into(),
            "no header",
        ),
        (good.replace("t,vc,x,phi", "t,vc,x"), "no column `phi`"),
        (good.replace("t,vc,x,phi", "t,vc,x,x,phi"), "twice"),
        (
            good.replace("# stick_length_m: 1.0\n", ""),
            "stick_length_m",
        ),
        (good.replace("# sample_time_s: 0.01\n", ""), "sample_time_s"),
        (
            good.replace("# stick_length_m: 1.0", "# stick_length_m: long"),
            "not a number",
        ),
        (
            good.replace("# stick_length_m: 1.0", "# stick_length_m: -1"),
            "positive",
        ),
        (
            good.replace("# stick_length_m: 1.0", "# stick_length_m: 40"),
            "not a stick",
        ),
        (good_lines(50), "only 50 samples"),
        (irregular, "irregular"),
        (
            good.replace("# sample_time_s: 0.01", "# sample_time_s: 0.02"),
            "irregular",
        ),
    ];
    for (text, words) in cases {
        let error = Record::from_csv(&text).expect_err("a bad file");
        assert!(
            error.to_string().contains(words),
            "`{error}` lacks `{words}`"
        );
    }
    let huge = "#".repeat(MAX_FILE_BYTES + 1);
    let error = Record::from_csv(&huge).expect_err("too large");
    assert!(matches!(error, MeasurementError::TooLarge { .. }));
}

#[test]
fn bad_mappings_are_refused() {
    for (text, words) in [
        ("t", "not signal=column"),
        ("t=", "names no column"),
        ("t=time:hours", "use s or ms"),
        ("x=pos:inch", "use m, cm or mm"),
        ("phi=a:grad", "use rad or deg"),
        ("speed=v", "unknown signal"),
    ] {
        let error = ColumnMapping::parse(text).expect_err(text);
        assert!(
            error.to_string().contains(words),
            "`{error}` lacks `{words}`"
        );
    }
    let mapping = ColumnMapping::parse("x=pos").expect("mapping");
    let error = Record::from_csv_mapped(&good_lines(300), &mapping).expect_err("no pos");
    assert!(error.to_string().contains("no column `pos`"), "{error}");
}
