//! Cross-validation on the shared real run (`data/ucant_pend_set1.csv`, the ENME403 lab cart
//! at 1 kHz): the physical model fitted on the first half predicts the second half, which
//! the fit did not see, against the best ARX fitted on the same first half, holding the last
//! value, and the rig's stated facts alone.

#![cfg(not(target_arch = "wasm32"))]

use std::sync::OnceLock;

use pendulab::effects::EffectId;
use pendulab::identify::arx::best_arx;
use pendulab::identify::diagnose::diagnose;
use pendulab::identify::fit::{
    fit, observer_noise_free, white_box_free, with_effects, Criterion, FitOptions,
};
use pendulab::identify::information::{shortfalls, Shortfall};
use pendulab::identify::predict::{horizon_samples, predict, Fits, Predictor};
use pendulab::identify::restarts;
use pendulab::identify::starts::fit_for_prediction;
use pendulab::identify::white_box_model;
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::params::Params;
use pendulab::rig::Rig;

const REAL_RUN: &str = include_str!("data/ucant_pend_set1.csv");

/// The horizon the ordering is judged at, s.
const HORIZON_SECS: f64 = 0.2;

fn halves() -> (Record, Record) {
    let rig = Rig::built_in("enme403").expect("built in");
    let record = Record::from_csv_on(REAL_RUN, &ColumnMapping::default(), &rig).expect("loads");
    let end = record.duration_secs() + record.sample_time_secs;
    (
        record.span(0.0, 12.3).expect("first half"),
        record.span(12.3, end).expect("second half"),
    )
}

/// The whole run and where its second half begins: the held-out half with the data before
/// it, the past its predictions start from (as `compare --span` gives it).
fn second_half_with_past() -> (Record, usize) {
    let rig = Rig::built_in("enme403").expect("built in");
    let record = Record::from_csv_on(REAL_RUN, &ColumnMapping::default(), &rig).expect("loads");
    let end = record.duration_secs() + record.sample_time_secs;
    record.span_with_past(12.3, end).expect("second half")
}

/// The first half's diagnosis and, for each effect it names in turn, the model with the
/// effects named up to there fitted for prediction on the first half: what the tests below
/// judge on the held-out second half. Computed once for the tests that share it.
struct CrossValidation {
    first: Record,
    second: Record,
    /// The effects the first half's diagnosis names, in the order found.
    effects: Vec<EffectId>,
    /// `models[k]`: the model with the first `k` effects, fitted on the first half as
    /// `pendulab fit --effects .. --criterion prediction` fits it.
    models: Vec<Params>,
    /// The whole run and the first sample of the second half in it.
    with_past: (Record, usize),
}

fn cross_validation() -> &'static CrossValidation {
    static SHARED: OnceLock<CrossValidation> = OnceLock::new();
    SHARED.get_or_init(|| {
        let (first, second) = halves();
        let white_box = white_box_model(&first);
        let diagnosis = diagnose(&white_box, &first, &FitOptions::default()).expect("runs");
        println!("{}", diagnosis.summary);
        let models = (0..=diagnosis.effects.len())
            .map(|named| {
                let (model, free) =
                    with_effects(&white_box, &diagnosis.effects[..named], &first.rig)
                        .expect("candidates");
                fit_for_prediction(&model, &free, &first, &FitOptions::default())
                    .expect("fits")
                    .params
            })
            .collect();
        CrossValidation {
            first,
            second,
            effects: diagnosis.effects,
            models,
            with_past: second_half_with_past(),
        }
    })
}

/// The true prediction of the held-out half by `params`, `horizon_secs` ahead, from the
/// data before each restart (the first half's before the half's first), pooled over grids of
/// restarts as `compare` pools it.
fn predicted(params: &Params, cv: &CrossValidation, horizon_secs: f64) -> Fits {
    let (record, first) = (&cv.with_past.0, cv.with_past.1);
    let predictor = Predictor::new(params, record).expect("an observer");
    restarts::prediction_fits(
        &predictor,
        record,
        first,
        horizon_samples(record, horizon_secs),
    )
}

#[test]
fn the_model_fitted_on_one_half_predicts_the_other_no_worse_than_the_best_arx() {
    // The model with the effects the first half's diagnosis named, fitted on that half.
    let cv = cross_validation();
    let (first, second) = (&cv.first, &cv.second);
    let (whole, from) = (&cv.with_past.0, cv.with_past.1);
    let physical = predicted(cv.models.last().expect("a model"), cv, HORIZON_SECS);
    let stated = predicted(&white_box_model(second), cv, HORIZON_SECS);
    let hold = restarts::hold_fits(whole, from, horizon_samples(second, HORIZON_SECS));
    let arx: Fits = best_arx(first, 6, HORIZON_SECS)
        .expect("an ARX")
        .pooled_fits(whole, from, HORIZON_SECS);
    let table = format!(
        "physical with {:?} {physical:?}, ARX {arx:?}, hold {hold:?}, stated facts {stated:?}",
        cv.effects
    );
    println!("{HORIZON_SECS} s ahead on the held-out half: {table}");
    assert!(physical.fit_x >= arx.fit_x, "{table}");
    assert!(physical.fit_phi >= arx.fit_phi, "{table}");
    for other in [hold, stated] {
        assert!(physical.fit_x > other.fit_x + 5.0, "{table}");
        assert!(physical.fit_phi > other.fit_phi + 20.0, "{table}");
    }
}

#[test]
fn each_effect_the_first_halfs_diagnosis_names_raises_the_held_out_halfs_prediction() {
    // Not only the fitted half's: each effect added in the diagnosis's order, the model
    // fitted again on the first half, predicts the second half better, both outputs, 0.2 and
    // 0.5 s ahead. The rail's friction and push are among them (the data show the cart
    // sticking and slipping, and standing under a command not zero on average).
    let cv = cross_validation();
    assert!(
        cv.effects.contains(&EffectId::CoulombFriction),
        "{:?}",
        cv.effects
    );
    for horizon_secs in [0.2, 0.5] {
        let fits: Vec<Fits> = cv
            .models
            .iter()
            .map(|model| predicted(model, cv, horizon_secs))
            .collect();
        println!(
            "{horizon_secs} s ahead, with {:?} added in turn: {fits:?}",
            cv.effects
        );
        for (named, pair) in fits.windows(2).enumerate() {
            assert!(
                pair[1].fit_x > pair[0].fit_x && pair[1].fit_phi > pair[0].fit_phi,
                "{horizon_secs} s ahead, adding {:?}: {:?} -> {:?}",
                cv.effects[named],
                pair[0],
                pair[1]
            );
        }
    }
}

#[test]
fn the_real_run_carries_information_and_its_still_stretch_is_told_apart() {
    let rig = Rig::built_in("enme403").expect("built in");
    let record = Record::from_csv_on(REAL_RUN, &ColumnMapping::default(), &rig).expect("loads");
    let model = white_box_model(&record);
    assert_eq!(shortfalls(&record, &model), []);
    // The same record with the cart held where it stands and the command frozen.
    let mut held = record.clone();
    let (x0, vc0) = (held.position_m[0], held.control_v[0]);
    held.position_m.iter_mut().for_each(|x| *x = x0);
    held.control_v.iter_mut().for_each(|v| *v = vc0);
    assert_eq!(
        shortfalls(&held, &model),
        [Shortfall::ConstantCommand, Shortfall::CartStill]
    );
}

#[test]
fn the_prediction_error_fit_moves_the_observers_noise_and_loses_nothing_on_its_record() {
    // Started from the white box of the first half, the prediction-error fit ends at a
    // prediction of that half no worse than where it started (the search takes no step that
    // raises the cost), with the observer's noise among the fitted values.
    let (first, _) = halves();
    let first = first.span(0.0, 3.0).expect("three seconds");
    let model = white_box_model(&first);
    let mut free = white_box_free(&first.rig);
    free.extend(observer_noise_free(&model));
    let options = FitOptions {
        criterion: Criterion::Prediction,
        horizon_secs: 0.1,
        max_iterations: 5,
        ..FitOptions::default()
    };
    let horizon = horizon_samples(&first, 0.1);
    let before = predict(&model, &first, horizon)
        .expect("predicts")
        .fits(&first);
    let fitted = fit(&model, &free, &first, &options).expect("fits");
    let after = predict(&fitted.params, &first, horizon)
        .expect("predicts")
        .fits(&first);
    assert!(
        after.mean() >= before.mean() - 1e-9,
        "{before:?} -> {after:?}"
    );
    assert!((after.mean() - fitted.fits.mean()).abs() < 1e-6);
    assert!(fitted
        .fitted
        .iter()
        .any(|p| p.path == "estimation.cart_force_noise_n"));
    assert!(fitted.params.estimation.pivot_torque_noise_nm.is_some());
}

#[test]
fn the_real_runs_diagnosis_finds_effects_in_turn_and_says_something_else_is_left() {
    // The whole run: the cart's rail friction and push are named, and the position's error
    // stays far above what its fine encoder leaves, which the diagnosis says.
    let rig = Rig::built_in("enme403").expect("built in");
    let record = Record::from_csv_on(REAL_RUN, &ColumnMapping::default(), &rig).expect("loads");
    let diagnosis =
        diagnose(&white_box_model(&record), &record, &FitOptions::default()).expect("runs");
    println!("{}", diagnosis.summary);
    assert!(
        diagnosis.effects.contains(&EffectId::CoulombFriction),
        "{}",
        diagnosis.summary
    );
    let remaining = diagnosis.remaining.expect("the floor");
    assert!(remaining.something_else, "{remaining:?}");
    assert!(diagnosis.summary.contains("something else is missing"));
    for step in &diagnosis.steps {
        assert!(
            step.score > 10.0 && step.after.mean() > step.before.mean(),
            "{step:?}"
        );
    }
}
