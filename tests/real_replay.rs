//! The shared real run's own experiment replayed (`identify::replay`): the ENME403 lab cart's
//! record states its gains and reference (`data/ucant_pend_set1.csv`, the `r` column and the
//! `state_feedback` lines added from its README), and a model of the rig runs them from the
//! record's first state. The figures are those of BENCHMARKS.md's "Replaying the real run".

#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::identify::fit::{effect_free_on, white_box_free, FitOptions};
use pendulab::identify::replay::replay;
use pendulab::identify::starts::fit_for_replay;
use pendulab::identify::white_box_model;
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::params::Params;
use pendulab::rig::Rig;

const REAL_RUN: &str = include_str!("data/ucant_pend_set1.csv");

fn real_run() -> Record {
    let rig = Rig::built_in("enme403").expect("built in");
    Record::from_csv_on(REAL_RUN, &ColumnMapping::default(), &rig).expect("loads")
}

/// `pendulab fit --criterion replay --effects coulomb_friction,constant_force` on `record`.
fn fitted_for_replay(record: &Record) -> Params {
    let mut model = white_box_model(record);
    let mut free = Vec::new();
    for effect in [EffectId::CoulombFriction, EffectId::ConstantForce] {
        model.effects.set_enabled(effect, true);
        free.extend(effect_free_on(effect, &model).expect("a candidate"));
    }
    free.extend(white_box_free(&record.rig));
    fit_for_replay(&model, &free, record, &FitOptions::default())
        .expect("fits")
        .params
}

#[test]
fn the_stated_law_reproduces_the_logged_command_and_the_stated_model_replays_the_run() {
    let record = real_run();
    let replayed = replay(&white_box_model(&record), &record, 0).expect("replays");
    let law = &replayed.law;
    println!(
        "stated facts: x {:.1} %, phi {:.1} %, vc {:.1} %; {law:?}",
        replayed.fit_x, replayed.fit_phi, replayed.fit_vc
    );
    // The program's velocity filter, found from the log: the law then reproduces the logged
    // command to well under a millivolt, computed from the same sample's signals.
    assert!(!law.filter_stated);
    assert!((0.06..0.07).contains(&law.velocity_filter_secs), "{law:?}");
    assert!(law.residual_v_rms < 1e-3, "{law:?}");
    assert_eq!(law.log_lag_samples, 0);
    assert!(replayed.status.is_running(), "{}", replayed.status);
    // For scale (the rig authors' own linear model replays it at about 63 % and 25 %).
    assert!(replayed.fit_x > 55.0 && replayed.fit_phi > 15.0);
}

#[test]
fn the_model_fitted_on_the_run_replays_it() {
    let record = real_run();
    let fitted = fitted_for_replay(&record);
    let replayed = replay(&fitted, &record, 0).expect("replays");
    println!(
        "fitted on the run: x {:.1} %, phi {:.1} %, vc {:.1} %",
        replayed.fit_x, replayed.fit_phi, replayed.fit_vc
    );
    // Measured: x 86.7 %, phi 37.8 %; the goal is 85 % and 30 %.
    assert!(replayed.fit_x >= 86.0, "x {:.1} %", replayed.fit_x);
    assert!(replayed.fit_phi >= 37.0, "phi {:.1} %", replayed.fit_phi);
}

#[test]
fn the_model_fitted_on_the_first_half_replays_the_second_better_than_the_stated_facts() {
    let record = real_run();
    let end = record.duration_secs() + record.sample_time_secs;
    let (first, second) = (
        record.span(0.0, 12.3).expect("first half"),
        record.span(12.3, end).expect("second half"),
    );
    let fitted = fitted_for_replay(&first);
    let held_out = replay(&fitted, &second, 0).expect("replays");
    let stated = replay(&white_box_model(&second), &second, 0).expect("replays");
    println!(
        "second half: fitted on the first x {:.1} %, phi {:.1} %; stated facts x {:.1} %, phi {:.1} %",
        held_out.fit_x, held_out.fit_phi, stated.fit_x, stated.fit_phi
    );
    assert!(held_out.fit_x > stated.fit_x + 5.0);
    assert!(held_out.fit_phi > stated.fit_phi + 5.0);
}
