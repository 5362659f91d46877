//! Diagnose and compare of a 20 s record at 100 Hz (a mystery cart with backlash): the issue's
//! goal is a diagnose with all candidates within 2 s on the 2-core machine. Each diagnosis is
//! timed ranked by the segment fit (the library's default) and by the true prediction (the
//! CLI's and the app's).

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::effects::EffectId;
use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
use pendulab::identify::fit::{fit, white_box_free, FitOptions};
use pendulab::identify::generate::{generate, generate_hiding};
use pendulab::identify::oe::compare_oe;
use pendulab::identify::predict::predict;
use pendulab::identify::white_box_model;
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::rig::Rig;

fn identify(c: &mut Criterion) {
    let (_, record) = match generate(Some(EffectId::Backlash), 1, 20.0) {
        Ok(run) => run,
        Err(error) => panic!("the bench's record: {error}"),
    };
    let model = white_box_model(&record);
    let mut group = c.benchmark_group("identify_20s");
    group.sample_size(10);
    group.bench_function("compare_0.5s_horizon", |b| {
        b.iter(|| predict(&model, &record, 50).map(|p| p.fits(&record)))
    });
    // The white-box fit alone, on a cart with nothing hidden (the record `scripts/bench` gives
    // scipy's least_squares): K_c, J and f.
    let (_, plain) = match generate(None, 1, 20.0) {
        Ok(run) => run,
        Err(error) => panic!("the bench's record: {error}"),
    };
    let plain_model = white_box_model(&plain);
    let free = white_box_free(&record.rig);
    group.bench_function("fit_white_box", |b| {
        b.iter(|| fit(&plain_model, &free, &plain, &FitOptions::default()).map(|r| r.cost))
    });
    // The black boxes of chapter 5 on the same record: ARX(4,4,1) and OE(4,4,1) at 20 ms,
    // both outputs, fitted for the 0.5 s horizon (the CLI's `compare`).
    group.bench_function("arx_and_oe_4_4_1", |b| {
        b.iter(|| compare_oe(&record, (4, 4, 1), 2, 0.5).map(|c| c.fit_phi))
    });
    group.bench_function("diagnose_all_candidates", |b| {
        b.iter(|| diagnose(&model, &record, &FitOptions::default()).map(|d| d.verdict))
    });
    // The CLI's and the app's default: every candidate ranked by the true prediction.
    group.bench_function("diagnose_ranked_by_prediction", |b| {
        b.iter(|| diagnose(&model, &record, &ranking_by_prediction()).map(|d| d.verdict))
    });
    group.finish();
}

/// A 30 s record at 100 Hz with three effects hidden at once (Coulomb friction, backlash and
/// the dead zone): the goal is a diagnosis within 4 s on the 2-core machine.
fn diagnose_three_effects(c: &mut Criterion) {
    let hidden = [
        EffectId::CoulombFriction,
        EffectId::Backlash,
        EffectId::DeadZone,
    ];
    let (_, record) = match generate_hiding(&hidden, 1, 30.0) {
        Ok(run) => run,
        Err(error) => panic!("the bench's record: {error}"),
    };
    let model = white_box_model(&record);
    let mut group = c.benchmark_group("identify_30s_three_effects");
    group.sample_size(10);
    group.bench_function("diagnose_by_segment_fit", |b| {
        b.iter(|| diagnose(&model, &record, &FitOptions::default()).map(|d| d.effects))
    });
    group.bench_function("diagnose_ranked_by_prediction", |b| {
        b.iter(|| diagnose(&model, &record, &ranking_by_prediction()).map(|d| d.effects))
    });
    group.finish();
}

/// Ten minutes at 1 kHz (600,000 rows, about 24 MB) on the ENME403 rig: the goal is a
/// load in under 1 s natively. The file is the real run's first 10 s repeated (times
/// continued), so that the values are a real encoder's.
fn load_a_long_record(c: &mut Criterion) {
    let real = include_str!("../tests/data/ucant_pend_set1.csv");
    let mut text: String = real
        .lines()
        .filter(|line| line.starts_with('#'))
        .map(|line| format!("{line}\n"))
        .collect();
    text.push_str("t,vc,x,phi\n");
    let rows: Vec<&str> = real
        .lines()
        .filter(|line| !line.starts_with('#') && !line.starts_with('t'))
        .take(10_000)
        .collect();
    for k in 0..600_000_usize {
        let cells: Vec<&str> = rows[k % rows.len()].split(',').collect();
        text.push_str(&format!(
            "{:.3},{},{},{}\n",
            k as f64 * 1e-3,
            cells[1],
            cells[2],
            cells[3]
        ));
    }
    let rig = match Rig::built_in("enme403") {
        Ok(rig) => rig,
        Err(error) => panic!("the built-in rig: {error}"),
    };
    let mut group = c.benchmark_group("load");
    group.sample_size(10);
    group.bench_function("600k_rows_1kHz", |b| {
        b.iter(|| Record::from_csv_on(&text, &ColumnMapping::default(), &rig).map(|r| r.len()))
    });
    group.finish();
}

/// The shared real run, 24.6 s at 1 kHz on the ENME403 rig, diagnosed with every candidate
/// its gear drive has (fitted at 10 ms, `diagnose::fit_decimation`): the goal is 3 s.
fn diagnose_a_real_run(c: &mut Criterion) {
    let rig = match Rig::built_in("enme403") {
        Ok(rig) => rig,
        Err(error) => panic!("the built-in rig: {error}"),
    };
    let text = include_str!("../tests/data/ucant_pend_set1.csv");
    let record = match Record::from_csv_on(text, &ColumnMapping::default(), &rig) {
        Ok(record) => record,
        Err(error) => panic!("the real run: {error}"),
    };
    let model = white_box_model(&record);
    let mut group = c.benchmark_group("real_run_1kHz");
    group.sample_size(10);
    group.bench_function("diagnose_24.6s", |b| {
        b.iter(|| diagnose(&model, &record, &FitOptions::default()).map(|d| d.verdict))
    });
    group.bench_function("diagnose_24.6s_ranked_by_prediction", |b| {
        b.iter(|| diagnose(&model, &record, &ranking_by_prediction()).map(|d| d.verdict))
    });
    group.finish();
}

criterion_group!(
    benches,
    identify,
    diagnose_three_effects,
    load_a_long_record,
    diagnose_a_real_run
);
criterion_main!(benches);
