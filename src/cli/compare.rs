//! `pendulab compare`: the model against a measured run (the true prediction from the
//! record's past, pooled over grids of restarts; the segment fit; holding the last value; the
//! residual tests) beside the black boxes of chapter 5, fitted where `--black-box-span` says.

use std::io::Write;

use serde_json::json;

use crate::identify::arx::{self, best_arx, resampled};
use crate::identify::driven_pendulum::{self, AngleSplit};
use crate::identify::oe;
use crate::identify::predict::{
    horizon_samples, samples_in, stays_upright, Fits, Predictor, CURVE_HORIZONS_SECS,
};
use crate::identify::residuals::analyse;
use crate::identify::restarts::{self, RESTART_PHASES};
use crate::identify::segment::segment_predict;

use super::config::CliError;
use super::identify::{json_line, load_for_compare, Loaded, RecordArgs};

/// Orders (na or nf, nb, nk) of `compare`'s black boxes of each output from vc alone.
const SINGLE_OUTPUT_ORDERS: (usize, usize, usize) = (4, 4, 1);
/// Their resampling, record samples per model sample.
const SINGLE_OUTPUT_DECIMATION: usize = 2;

/// The fits of one of `compare`'s black boxes of each output from vc alone on the compared
/// record's `signals` (x, φ and vc resampled as the black box is: `arx::resampled`), `horizon`
/// of its samples ahead: fitted where the ARX of both outputs is, judged on grids
/// of restarts too ([`restarts::single_output_fits`]), from the record's own first samples
/// (their regressors are a few samples of it).
fn single_output_fits(
    signals: &[Vec<f64>; 3],
    horizon: usize,
    predict: impl Fn(usize, &[f64], &[f64]) -> Vec<f64>,
) -> Fits {
    let (na, nb, nk) = SINGLE_OUTPUT_ORDERS;
    let [x, phi, u] = signals;
    restarts::single_output_fits([x, phi, u], horizon, na.max(nb + nk), predict)
}

/// The OE's angle poles in words, and, for a record that stays upright, what they say of the
/// model: the upright pendulum has an unstable pole, so a stable model of its angle from vc
/// fitted on that (closed-loop) data describes the loop's response to the command rather than
/// the cart, and amplifies no start state's error however far ahead it predicts.
fn pole_words(poles: &[(f64, f64)], upright: bool) -> String {
    let listed: Vec<String> = poles
        .iter()
        .map(|(re, im)| {
            if im.abs() < 1e-9 {
                format!("{re:.2}")
            } else {
                format!("{re:.2}{im:+.2}i")
            }
        })
        .collect();
    let unstable = poles.iter().filter(|(re, _)| *re > 0.0).count();
    let reading = match (unstable, upright) {
        (0, true) => "all stable: the upright pendulum has an unstable pole, so this describes the balancing loop's response to vc, not the cart".to_string(),
        (0, false) => "all stable".to_string(),
        (n, _) => format!("{n} unstable"),
    };
    format!(
        "its model of phi has poles at s = {} rad/s: {reading}",
        listed.join(", ")
    )
}

/// `pendulab compare`.
pub fn compare(args: &RecordArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let Loaded {
        record,
        black_box_record,
        with_past: (with_past, first),
        model,
        options,
    } = load_for_compare(args)?;
    let horizon = horizon_samples(&record, options.horizon_secs);
    let arx2 = best_arx(&black_box_record, 6, options.horizon_secs).ok();
    // The predictions of a span start from the file's data before it, as a predictor at
    // the span's first moment has them; the figures are the span's.
    let arx2_fits = arx2
        .as_ref()
        .map(|m| m.pooled_fits(&with_past, first, options.horizon_secs));
    let black_box_fitted_on = match args.black_box_span {
        Some((from, to)) => format!("{from} to {to} s of the file"),
        None => "the compared record itself (in-sample)".to_string(),
    };
    // One observer run along the record serves every horizon.
    let predictor = Predictor::new(&model, &with_past)?;
    // The figures pool the predictions from several grids of restarts (`restarts`); the
    // residuals are those of one grid, from the span's first sample.
    let (fits, prediction) = restarts::pooled_prediction(&predictor, &with_past, first, horizon);
    let driven_angle_fit = driven_pendulum::angle_fit(&predictor, &with_past, first, horizon);
    // Whose the angle's error is at this horizon: the driven angle beside the prediction's.
    let angle_split = AngleSplit {
        horizon_secs: options.horizon_secs,
        predicted_fit_phi: fits.fit_phi,
        driven_fit_phi: driven_angle_fit,
    };
    let free_run = predictor
        .predict_after(&with_past, first, record.len())
        .fits(&record);
    let by_horizon: Vec<(f64, Fits)> = CURVE_HORIZONS_SECS
        .iter()
        .map(|&h| match horizon_samples(&record, h) {
            samples if samples == horizon => (h, fits),
            samples => (
                h,
                restarts::prediction_fits(&predictor, &with_past, first, samples),
            ),
        })
        .collect();
    let segment = segment_predict(&model, &record, horizon)?.fits(&record);
    let hold = restarts::hold_fits(&with_past, first, horizon);
    let past_secs = first as f64 * record.sample_time_secs;
    let residuals = analyse(&record, &prediction);
    // Chapter 5's black boxes of each output from vc alone (`single_output_fits`).
    let black_box_rate_secs = SINGLE_OUTPUT_DECIMATION as f64 * record.sample_time_secs;
    let black_box_horizon = samples_in(options.horizon_secs, black_box_rate_secs);
    let signals = resampled(&record, SINGLE_OUTPUT_DECIMATION);
    let arx = arx::fit_each_output(
        &black_box_record,
        SINGLE_OUTPUT_ORDERS,
        SINGLE_OUTPUT_DECIMATION,
    )
    .ok()
    .map(|models| {
        single_output_fits(&signals, black_box_horizon, |output, u, y| {
            models[output].predict(u, y, black_box_horizon)
        })
    });
    let oe = oe::fit_each_output(
        &black_box_record,
        SINGLE_OUTPUT_ORDERS,
        SINGLE_OUTPUT_DECIMATION,
        options.horizon_secs,
    )
    .ok()
    .map(|models| {
        let fits = single_output_fits(&signals, black_box_horizon, |output, u, y| {
            models[output].predict(u, y, black_box_horizon)
        });
        let [position, angle] = &models;
        let angle_poles = angle.poles_rad_per_s(black_box_rate_secs);
        (fits, position.converged && angle.converged, angle_poles)
    });
    let black_box_rate_ms = black_box_rate_secs * 1e3;
    let (na, nb, nk) = SINGLE_OUTPUT_ORDERS;
    let single_output_orders = [na, nb, nk];
    if args.json {
        return json_line(
            out,
            &json!({
                "fit_x": fits.fit_x,
                "fit_phi": fits.fit_phi,
                "segment_fit_x": segment.fit_x,
                "segment_fit_phi": segment.fit_phi,
                "angle_from_measured_cart_fit_phi": driven_angle_fit,
                "angle_error_in_the_cart": angle_split.in_the_cart(),
                "hold_last_value": hold,
                "arx_two_outputs": arx2.as_ref().zip(arx2_fits).map(|(m, f)| json!({
                    "orders": [m.na, m.nb, m.nk],
                    "sample_time_secs": m.sample_time_secs,
                    "fitted_on": black_box_fitted_on,
                    "fit_x": f.fit_x,
                    "fit_phi": f.fit_phi,
                })),
                "horizon_secs": options.horizon_secs,
                "past_secs": past_secs,
                "restart_phases": RESTART_PHASES,
                "free_run": free_run,
                "by_horizon": by_horizon.iter().map(|(h, f)| json!({"horizon_secs": h, "fit_x": f.fit_x, "fit_phi": f.fit_phi})).collect::<Vec<_>>(),
                "whiteness_failures": {"x": residuals.x.whiteness_failures, "phi": residuals.phi.whiteness_failures},
                "independence_failures": {"x": residuals.x.independence_failures, "phi": residuals.phi.independence_failures},
                "failing_segments": {"x": residuals.x.failing.len(), "phi": residuals.phi.failing.len()},
                "signatures": residuals.signatures,
                "arx": arx.map(|a| json!({"orders": single_output_orders, "decimation": SINGLE_OUTPUT_DECIMATION, "sample_time_secs": black_box_rate_secs, "fit_x": a.fit_x, "fit_phi": a.fit_phi})),
                "oe": oe.as_ref().map(|(o, converged, poles)| json!({"orders": single_output_orders, "decimation": SINGLE_OUTPUT_DECIMATION, "sample_time_secs": black_box_rate_secs, "fit_x": o.fit_x, "fit_phi": o.fit_phi, "converged": converged, "phi_poles_rad_per_s": poles})),
            }),
        );
    }
    writeln!(
        out,
        "prediction up to {:.2} s ahead (the state from the data before each restart; {RESTART_PHASES} grids of restarts pooled): x {:.1} %, phi {:.1} %",
        options.horizon_secs, fits.fit_x, fits.fit_phi
    )?;
    if first > 0 {
        writeln!(
            out,
            "  the span's first restart starts from the file's {past_secs:.2} s before it, as every later one from the data before it (the ARX of x and phi and holding the last value too)"
        )?;
    }
    writeln!(
        out,
        "segment fit over {:.2} s (each segment's start fitted to its own data, not a prediction): x {:.1} %, phi {:.1} %",
        options.horizon_secs, segment.fit_x, segment.fit_phi
    )?;
    writeln!(
        out,
        "the angle from the cart's measured motion over {:.2} s (the pendulum's equation 4.2 alone from the same start states, driven by the measured cart: not a prediction, it tells the pendulum's error from the cart's): phi {driven_angle_fit:.1} %",
        options.horizon_secs
    )?;
    if driven_angle_fit.is_finite() && fits.fit_phi.is_finite() {
        writeln!(out, "  {}", angle_split.reading())?;
    }
    writeln!(
        out,
        "holding the last measured value over {:.2} s (the same grids): x {:.1} %, phi {:.1} %",
        options.horizon_secs, hold.fit_x, hold.fit_phi
    )?;
    writeln!(
        out,
        "free run: x {:.1} %, phi {:.1} % (the stick is unstable: a free run leaves the data)",
        free_run.fit_x, free_run.fit_phi
    )?;
    for (h, f) in &by_horizon {
        writeln!(
            out,
            "  horizon {h:>4.2} s: x {:6.1} %, phi {:6.1} %",
            f.fit_x, f.fit_phi
        )?;
    }
    writeln!(
        out,
        "residual autocorrelation outside the 99 % band: x {:.0} %, phi {:.0} % of lags",
        100.0 * residuals.x.whiteness_failures,
        100.0 * residuals.phi.whiteness_failures
    )?;
    if let (Some(m), Some(f)) = (&arx2, arx2_fits) {
        writeln!(
            out,
            "black box ARX of x and phi from x, phi, vc ({}, {}, {}) at {} ms, orders chosen on held-out data, fitted on {black_box_fitted_on}: x {:.1} %, phi {:.1} %",
            m.na,
            m.nb,
            m.nk,
            m.sample_time_secs * 1e3,
            f.fit_x,
            f.fit_phi
        )?;
    }
    if let Some(a) = arx {
        writeln!(
            out,
            "black box ARX({na},{nb},{nk}) of each output from vc alone at {black_box_rate_ms} ms, fitted on {black_box_fitted_on}: x {:.1} %, phi {:.1} %",
            a.fit_x, a.fit_phi
        )?;
    }
    if let Some((o, _, poles)) = oe {
        writeln!(
            out,
            "black box OE({na},{nb},{nk}) of each output from vc alone at {black_box_rate_ms} ms, fitted {:.2} s ahead on {black_box_fitted_on}: x {:.1} %, phi {:.1} %",
            options.horizon_secs, o.fit_x, o.fit_phi
        )?;
        writeln!(out, "  {}", pole_words(&poles, stays_upright(&record)))?;
    }
    Ok(())
}
