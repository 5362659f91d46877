//! The workloads whose results must be the same natively and in wasm: a closed-loop run of a
//! preset, a root locus, a measurement file parsed (plain and through a unit mapping) and a
//! model compared with it. `tests/determinism.rs` checks the native results against the
//! recorded reference `tests/reference/determinism.json`; `tests/support/wasm_cases.rs` checks the wasm
//! results against the same file, so the two builds are compared through it.

use pendulab::analysis::rlocus::{self, LocusParam, LocusRequest};
use pendulab::effects::EffectId;
use pendulab::identify::generate::generate;
use pendulab::identify::predict::{horizon_samples, predict};
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::{presets, Simulation};
use serde::{Deserialize, Serialize};

/// What is compared: every number is a plain f64 so that one tolerance rule covers all.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// `all-effects`, seed 7, 10 s: [t, V_c, measured x, measured φ, true x, true φ] every
    /// 0.5 s (SI units).
    pub closed_loop: Vec<[f64; 6]>,
    /// The run's end status, as its Debug text.
    pub closed_loop_status: String,
    /// `thesis-1m`, continuous-time locus over k_p (200 values): the closed-loop poles at
    /// the configuration's own gain, sorted by real then imaginary part, as [re, im] (1/s).
    pub locus_current_poles: Vec<[f64; 2]>,
    /// The same locus: every branch's pole at every 20th value, [re, im] (1/s).
    pub locus_samples: Vec<[f64; 2]>,
    /// A 20 s mystery cart (hidden backlash, seed 1) written as CSV and parsed back:
    /// [samples, duration s, Σx m, Σφ rad, Σ V_c V].
    pub csv_summary: [f64; 5],
    /// The same file in ms, mm and degrees, through a column and unit mapping: the same
    /// sums, which must equal `csv_summary` to rounding.
    pub mapped_csv_summary: [f64; 5],
    /// The white-box model of the mystery cart compared with it at a 0.5 s horizon:
    /// [fit_x %, fit_phi %].
    pub compare_fits: [f64; 2],
}

fn summary(record: &Record) -> [f64; 5] {
    [
        record.len() as f64,
        record.duration_secs(),
        record.position_m.iter().sum(),
        record.angle_rad.iter().sum(),
        record.control_v.iter().sum(),
    ]
}

/// The file in other units, as an acquisition program might write it.
fn in_lab_units(record: &Record) -> String {
    let mut text = format!(
        "# stick_length_m: {}\n# sample_time_s: {}\ntime,volts,pos,angle\n",
        record.stick_length_m, record.sample_time_secs
    );
    for k in 0..record.len() {
        text.push_str(&format!(
            "{},{},{},{}\n",
            record.time_secs[k] * 1e3,
            record.control_v[k],
            record.position_m[k] * 1e3,
            record.angle_rad[k].to_degrees()
        ));
    }
    text
}

/// Computes every result; any failure is a test failure with its message.
pub fn compute() -> Result<Results, String> {
    let params = presets::find("all-effects").map_err(|e| e.to_string())?;
    let mut simulation = Simulation::new(params, 7).map_err(|e| e.to_string())?;
    let trace = simulation.run(10.0);
    let closed_loop = trace
        .iter()
        .step_by(50)
        .map(|s| {
            [
                s.time_secs,
                s.control_v,
                s.measured_position_m,
                s.measured_angle_rad,
                s.position_m,
                s.angle_rad,
            ]
        })
        .collect();
    let closed_loop_status = format!("{:?}", simulation.status());

    let thesis = presets::find("thesis-1m").map_err(|e| e.to_string())?;
    let request = LocusRequest::default_for(LocusParam::Kp, &thesis, false);
    let locus = rlocus::root_locus(&thesis, &request).map_err(|e| e.to_string())?;
    let mut locus_current_poles: Vec<[f64; 2]> =
        locus.current_poles.iter().map(|p| [p.re, p.im]).collect();
    locus_current_poles.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let locus_samples = locus
        .branches
        .iter()
        .flat_map(|branch| branch.iter().step_by(20).map(|p| [p.re, p.im]))
        .collect();

    let (cart, record) = generate(Some(EffectId::Backlash), 1, 20.0).map_err(|e| e.to_string())?;
    let parsed = Record::from_csv(&record.to_csv()).map_err(|e| e.to_string())?;
    let mapping = ColumnMapping::parse("t=time:ms,vc=volts,x=pos:mm,phi=angle:deg")
        .map_err(|e| e.to_string())?;
    let mapped =
        Record::from_csv_mapped(&in_lab_units(&parsed), &mapping).map_err(|e| e.to_string())?;

    let _ = cart;
    let model = pendulab::identify::white_box_model(&parsed);
    let prediction =
        predict(&model, &parsed, horizon_samples(&parsed, 0.5)).map_err(|e| e.to_string())?;
    let fits = prediction.fits(&parsed);

    Ok(Results {
        closed_loop,
        closed_loop_status,
        locus_current_poles,
        locus_samples,
        csv_summary: summary(&parsed),
        mapped_csv_summary: summary(&mapped),
        compare_fits: [fits.fit_x, fits.fit_phi],
    })
}

/// Relative tolerance of the comparison, with an absolute floor for values near zero. Both
/// builds compute in IEEE 754 binary64, but the math library differs (the platform's libm
/// natively, Rust's own port in wasm): `sin`, `exp` and `powf` may differ in the last bit, and
/// the closed loop then carries that difference forward through the 8-bit quantizer.
pub const RELATIVE_TOLERANCE: f64 = 1e-9;
pub const ABSOLUTE_TOLERANCE: f64 = 1e-12;

/// The largest difference found and where, or the first structural mismatch.
pub fn compare(actual: &Results, reference: &Results) -> Result<f64, String> {
    if actual.closed_loop_status != reference.closed_loop_status {
        return Err(format!(
            "status {} vs reference {}",
            actual.closed_loop_status, reference.closed_loop_status
        ));
    }
    let mut worst = 0.0_f64;
    let mut check = |what: &str, a: &[f64], b: &[f64]| -> Result<(), String> {
        if a.len() != b.len() {
            return Err(format!(
                "{what}: {} values vs reference {}",
                a.len(),
                b.len()
            ));
        }
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            let difference = (x - y).abs();
            let allowed = ABSOLUTE_TOLERANCE + RELATIVE_TOLERANCE * y.abs();
            // NaN on either side fails too.
            if difference.is_nan() || difference > allowed {
                return Err(format!("{what}[{k}]: {x} vs reference {y}"));
            }
            worst = worst.max(difference / (ABSOLUTE_TOLERANCE + y.abs()));
        }
        Ok(())
    };
    let flat = |rows: &[[f64; 6]]| rows.iter().flatten().copied().collect::<Vec<_>>();
    let flat2 = |rows: &[[f64; 2]]| rows.iter().flatten().copied().collect::<Vec<_>>();
    check(
        "closed_loop",
        &flat(&actual.closed_loop),
        &flat(&reference.closed_loop),
    )?;
    check(
        "locus_current_poles",
        &flat2(&actual.locus_current_poles),
        &flat2(&reference.locus_current_poles),
    )?;
    check(
        "locus_samples",
        &flat2(&actual.locus_samples),
        &flat2(&reference.locus_samples),
    )?;
    check("csv_summary", &actual.csv_summary, &reference.csv_summary)?;
    check(
        "mapped_csv_summary",
        &actual.mapped_csv_summary,
        &reference.mapped_csv_summary,
    )?;
    check(
        "compare_fits",
        &actual.compare_fits,
        &reference.compare_fits,
    )?;
    Ok(worst)
}
