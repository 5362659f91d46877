//! The diagnosis as forward selection of nested candidates, on our generator's carts: no
//! candidate fits worse than the baseline it extends, and carts hiding two effects at once.

#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::identify::design::{design_between, DesignSearch};
use pendulab::identify::diagnose::{
    diagnose, ranking_by_prediction, Candidate, DiagnoseSession, Diagnosis, DiagnosisJob,
    DiagnosisOutcome, JobId,
};
use pendulab::identify::fit::{effect_free_on, Criterion, FitOptions};
use pendulab::identify::generate::{
    generate, generate_hiding, mystery_params, record_turning_down,
};
use pendulab::identify::predict::Fits;
use pendulab::identify::{white_box_model, CANDIDATES};
use pendulab::measurement::Record;
use proptest::prelude::*;

/// The cost the fits stand for, ||r_x||² + ||r_φ||² (each output's residual over its spread).
fn cost(fits: &Fits) -> f64 {
    (1.0 - fits.fit_x / 100.0).powi(2) + (1.0 - fits.fit_phi / 100.0).powi(2)
}

/// Every candidate of every step against the fits of the model it extends.
fn below_their_baseline(diagnosis: &Diagnosis) -> Vec<String> {
    let mut worse = Vec::new();
    let mut check = |base: &Fits, candidates: &[Candidate], step: usize| {
        for c in candidates {
            if cost(&c.fits) > cost(base) * (1.0 + 1e-12) {
                worse.push(format!(
                    "step {step}: {} {:?} below its baseline {base:?}",
                    c.effect, c.fits
                ));
            }
        }
    };
    check(&diagnosis.baseline, &diagnosis.candidates, 1);
    for (i, step) in diagnosis.steps.iter().enumerate() {
        check(&step.before, &step.runners_up, i + 1);
    }
    worse
}

/// The first step fitted every candidate but `left_out`.
fn fitted_all_but(diagnosis: &Diagnosis, left_out: EffectId) {
    let fitted: Vec<EffectId> = diagnosis.candidates.iter().map(|c| c.effect).collect();
    for effect in CANDIDATES {
        assert_eq!(
            fitted.contains(&effect),
            effect != left_out,
            "{effect}: {fitted:?}"
        );
    }
}

#[test]
fn no_candidate_of_any_effect_fits_worse_than_the_baseline_it_extends() {
    // A cart with nothing hidden and one with backlash: every candidate effect of the thesis's
    // drive is fitted on each, nested in the baseline, but the play before the worm, which
    // without a self-locking worm would fit as the play after it.
    for hidden in [None, Some(EffectId::Backlash)] {
        let (_, record) = generate(hidden, 3, 12.0).expect("a run");
        let diagnosis =
            diagnose(&white_box_model(&record), &record, &FitOptions::default()).expect("runs");
        fitted_all_but(&diagnosis, EffectId::BacklashBeforeWorm);
        let worse = below_their_baseline(&diagnosis);
        assert!(worse.is_empty(), "{hidden:?}: {worse:?}");
    }
    // A model whose worm self-locks: the play before the worm is a candidate of its own, with
    // its second start, and loses nothing either.
    let (_, record) = generate_hiding(
        &[EffectId::WormSelfLocking, EffectId::BacklashBeforeWorm],
        3,
        12.0,
    )
    .expect("a run");
    let mut model = white_box_model(&record);
    model.effects.set_enabled(EffectId::WormSelfLocking, true);
    let diagnosis = diagnose(&model, &record, &FitOptions::default()).expect("runs");
    fitted_all_but(&diagnosis, EffectId::WormSelfLocking);
    let worse = below_their_baseline(&diagnosis);
    assert!(worse.is_empty(), "self-locking: {worse:?}");
}

#[test]
fn ranked_by_the_true_prediction_no_candidate_predicts_worse_than_its_baseline() {
    // The CLI's and the app's ranking: each candidate's fits are its true prediction, and a
    // nested model predicts at least as well as the model it extends.
    for (hidden, seed) in [(None, 4), (Some(EffectId::CoulombFriction), 5)] {
        let (_, record) = generate(hidden, seed, 12.0).expect("a run");
        let diagnosis =
            diagnose(&white_box_model(&record), &record, &ranking_by_prediction()).expect("runs");
        assert_eq!(diagnosis.ranked_by, Criterion::Prediction);
        fitted_all_but(&diagnosis, EffectId::BacklashBeforeWorm);
        let worse = below_their_baseline(&diagnosis);
        assert!(worse.is_empty(), "{hidden:?}: {worse:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, ..ProptestConfig::default() })]
    #[test]
    fn on_random_carts_no_candidate_fits_worse_than_its_baseline(
        seed in 100_u64..10_000,
        pick in 0_usize..4,
    ) {
        let hidden = [None, Some(EffectId::DeadZone), Some(EffectId::CoulombFriction), Some(EffectId::AngleOffset)][pick];
        let (_, record) = generate(hidden, seed, 8.0).expect("a run");
        let diagnosis =
            diagnose(&white_box_model(&record), &record, &FitOptions::default()).expect("runs");
        let worse = below_their_baseline(&diagnosis);
        prop_assert!(worse.is_empty(), "seed {seed}, {hidden:?}: {worse:?}");
    }
}

#[test]
fn stepped_between_frames_or_on_threads_the_diagnosis_is_the_same() {
    let (_, record) = generate(Some(EffectId::DeadZone), 4, 8.0).expect("a run");
    let model = white_box_model(&record);
    let options = FitOptions::default();
    let mut stepped = DiagnoseSession::new(&model, &record, &options).expect("starts");
    while stepped.step().expect("steps") {}
    let mut threaded = DiagnoseSession::new(&model, &record, &options).expect("starts");
    threaded.run_on_threads(2).expect("runs");
    let (a, b) = (
        stepped.diagnosis().expect("done"),
        threaded.diagnosis().expect("done"),
    );
    assert_eq!(a.effects, b.effects);
    assert_eq!(a.summary, b.summary);
    let scores = |d: &Diagnosis| {
        d.candidates
            .iter()
            .map(|c| (c.effect, c.score))
            .collect::<Vec<_>>()
    };
    assert_eq!(scores(a), scores(b));
    assert_eq!(stepped.sample_runs(), threaded.sample_runs());
}

/// The browser's workers' path: the baseline, every candidate and the prediction-error fit
/// handed out as jobs, each job and its outcome through bytes (as they cross a worker's
/// message), a step's candidates run and delivered in the reverse order.
/// Diagnoses `record` twice, stepped here and with every job it hands out run through bytes (a
/// batch's jobs in reverse order, as helpers may answer); asserts the two diagnoses are the
/// same, and returns the diagnosis and the ids of each batch handed out.
fn diagnosed_as_jobs(record: &Record) -> (Diagnosis, Vec<Vec<JobId>>) {
    let model = white_box_model(record);
    let options = FitOptions::default();
    let mut stepped = DiagnoseSession::new(&model, record, &options).expect("starts");
    while stepped.step().expect("steps") {}
    let mut jobs_out = DiagnoseSession::new(&model, record, &options).expect("starts");
    let mut batches = Vec::new();
    loop {
        let jobs = jobs_out.jobs().expect("jobs");
        if !jobs.is_empty() {
            assert!(jobs_out.waits_for_jobs());
            let bytes: Vec<Vec<u8>> = jobs.iter().map(|j| j.to_bytes().expect("bytes")).collect();
            for job in bytes.iter().rev() {
                let outcome = DiagnosisJob::from_bytes(job).expect("a job").run();
                let outcome = outcome.to_bytes().expect("bytes");
                jobs_out
                    .deliver(DiagnosisOutcome::from_bytes(&outcome).expect("an outcome"))
                    .expect("asked for");
            }
            assert!(!jobs_out.waits_for_jobs());
            batches.push(jobs.iter().map(DiagnosisJob::id).collect::<Vec<_>>());
            // What follows goes out too, before anything is stepped here.
            continue;
        }
        if !jobs_out.step().expect("steps") {
            break;
        }
    }
    let json =
        |s: &DiagnoseSession| serde_json::to_string(s.diagnosis().expect("done")).expect("json");
    assert_eq!(json(&stepped), json(&jobs_out));
    assert_eq!(stepped.sample_runs(), jobs_out.sample_runs());
    (stepped.diagnosis().cloned().expect("done"), batches)
}

#[test]
fn a_diagnosis_done_as_jobs_through_bytes_in_any_order_is_the_stepped_one() {
    let hidden = [EffectId::DeadZone, EffectId::AngleOffset];
    let (_, record) = generate_hiding(&hidden, 4, 8.0).expect("a run");
    let (diagnosis, batches) = diagnosed_as_jobs(&record);
    let steps = diagnosis.steps.len();
    // Everything went out as jobs: the baseline, every step's candidates (one step per
    // effect found, and the last), after each step that found one the check of its baseline
    // against the candidates' points, the prediction-error fit.
    assert!(steps >= 1, "{batches:?}");
    let candidate_steps = (steps + 1).min(3);
    assert_eq!(batches.len(), candidate_steps + steps + 2, "{batches:?}");
    assert_eq!(batches[0], [JobId::Baseline]);
    assert_eq!(batches[batches.len() - 1], [JobId::Refit]);
    let middle = &batches[1..batches.len() - 1];
    for (i, batch) in middle.iter().enumerate() {
        if i % 2 == 1 {
            assert_eq!(batch, &[JobId::Rebase], "{batches:?}");
        } else {
            assert!(
                batch.len() > 1 && batch.iter().all(|id| matches!(id, JobId::Candidate(_))),
                "{batches:?}"
            );
        }
    }
}

/// A baseline whose fit stopped short, fitted again from a candidate's point through a job:
/// the independent cart's sagging battery under a 0.75 m stick (its baseline fitted x 91.7 %
/// where every candidate reached 97.3 %, `identify::rebase`).
#[test]
fn a_baseline_fitted_again_from_a_candidates_point_as_a_job_is_the_stepped_one() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/independent/data/battery_sag-22.csv"
    );
    let record = Record::from_csv(&std::fs::read_to_string(path).expect("the file"))
        .expect("a measurement file");
    let (diagnosis, batches) = diagnosed_as_jobs(&record);
    assert!(batches.contains(&vec![JobId::Rebase]), "{batches:?}");
    // The first step's baseline was fitted again, higher, and the diagnosis says so.
    let [rebased] = diagnosis.rebased[..] else {
        panic!("one baseline fitted again: {:?}", diagnosis.rebased);
    };
    assert_eq!(rebased.step, 1);
    assert!(
        rebased.after.mean() > rebased.before.mean() + 1.0,
        "{rebased:?}"
    );
    assert_eq!(diagnosis.baseline, rebased.after);
    assert!(diagnosis
        .summary
        .contains("fitted again from a candidate's point"));
    // Scored against the baseline fitted again, no candidate is significant.
    assert!(diagnosis.steps.is_empty(), "{}", diagnosis.summary);
}

#[test]
fn an_outcome_the_diagnosis_did_not_ask_for_is_refused_and_changes_nothing() {
    let (_, record) = generate(Some(EffectId::DeadZone), 4, 4.0).expect("a run");
    let model = white_box_model(&record);
    let mut session =
        DiagnoseSession::new(&model, &record, &FitOptions::default()).expect("starts");
    let baseline = session.jobs().expect("jobs");
    assert_eq!(baseline.len(), 1);
    let baseline = baseline[0].run();
    // Nothing else is handed out while the baseline is away, and stepping waits.
    assert!(session.jobs().expect("jobs").is_empty());
    assert!(session.step().expect("steps") && session.waits_for_jobs());
    session.deliver(baseline.clone()).expect("asked for");
    let jobs = session.jobs().expect("jobs");
    assert!(jobs.len() > 1);
    // The baseline again: not asked for.
    assert!(session.deliver(baseline).is_err());
    let outcome = jobs[0].run();
    session.deliver(outcome.clone()).expect("asked for");
    let runs = session.sample_runs();
    // Delivered twice: the second is not asked for.
    assert!(session.deliver(outcome).is_err());
    assert_eq!(session.sample_runs(), runs);
    // A job taken back is done here: the step goes on without the helper's outcome.
    for job in &jobs[1..] {
        session.fit_here(job.id()).expect("taken back");
    }
    assert!(!session.waits_for_jobs());
    // Bytes that are not an outcome are an error, not a panic.
    assert!(DiagnosisOutcome::from_bytes(&[0xff, 0x00, 0x13]).is_err());
    assert!(DiagnosisJob::from_bytes(&[]).is_err());
}

#[test]
fn two_effects_hidden_at_once_are_found_in_turn() {
    let hidden = [EffectId::Backlash, EffectId::AngleOffset];
    let (_, record) = generate_hiding(&hidden, 5, 20.0).expect("a run");
    let diagnosis =
        diagnose(&white_box_model(&record), &record, &FitOptions::default()).expect("runs");
    println!("{}", diagnosis.summary);
    let mut found = diagnosis.effects.clone();
    found.sort();
    let mut expected = hidden.to_vec();
    expected.sort();
    assert_eq!(found, expected, "{}", diagnosis.summary);
    assert_eq!(diagnosis.verdict, diagnosis.effects.first().copied());
    assert_eq!(diagnosis.steps.len(), 2);
    // With both found, what is left is the sensors' steps and noise.
    let remaining = diagnosis.remaining.expect("the floor");
    assert!(!remaining.something_else, "{remaining:?}");
    assert!(remaining.error_over_floor_x < 1.5 && remaining.error_over_floor_phi < 1.5);
    // Each step raised the fit it started from.
    for step in &diagnosis.steps {
        assert!(cost(&step.after) < cost(&step.before), "{step:?}");
        assert!(step.score > 10.0);
    }
}

#[test]
fn no_design_is_offered_for_models_that_cannot_stay_up() {
    // Without its controller the upright stick falls under every excitation: a clear error.
    let mut params = pendulab::params::Params::default();
    params.controller.mode = pendulab::control::ControllerMode::Off;
    params.initial.angle_rad = 0.02;
    let error = pendulab::identify::design::design_between(&params, &params, 5.0, 1)
        .expect_err("nothing stays balanced");
    assert!(
        error.to_string().contains("keeps both models balanced"),
        "{error}"
    );
}

#[test]
fn models_a_step_cannot_tell_apart_are_rebuilt_and_an_experiment_separates_them() {
    // A short record of a cart with dry friction and a dead zone: the first step cannot tell
    // the dead zone from the friction (both hold the cart against small commands). (A short
    // record of a sagging battery served here until the baseline was fitted again from the
    // candidates' points: its look-alikes had scored what a baseline that stopped short gave
    // every candidate.)
    let hidden = [EffectId::CoulombFriction, EffectId::DeadZone];
    let (_, record) = generate_hiding(&hidden, 4, 4.0).expect("a run");
    let model = white_box_model(&record);
    let diagnosis = diagnose(&model, &record, &FitOptions::default()).expect("runs");
    let (step, chosen) = diagnosis
        .steps
        .iter()
        .enumerate()
        .find(|(_, s)| !s.cannot_tell_from.is_empty())
        .expect("a step that cannot tell its candidates apart");
    let models = diagnosis
        .alike_models(step, &model, &record)
        .expect("the models");
    assert_eq!(models.len(), 1 + chosen.cannot_tell_from.len());
    assert_eq!(models[0].0, chosen.effect);
    for (k, (effect, params)) in models.iter().enumerate() {
        // Each has its own effect and those found before the step on, no other.
        for candidate in CANDIDATES {
            let expected = candidate == *effect || diagnosis.effects[..step].contains(&candidate);
            assert_eq!(
                params.effects.is_enabled(candidate),
                expected,
                "{effect}: {candidate}"
            );
        }
        // Its strength is the one fitted.
        let fitted = if k == 0 {
            &chosen.params
        } else {
            &chosen
                .runners_up
                .iter()
                .find(|c| c.effect == *effect)
                .expect("a runner-up")
                .params
        };
        let strength = effect.spec().strength.expect("a strength").param;
        assert_eq!(fitted[0].path, strength.path);
        assert_eq!(
            (strength.read)(&params.effects),
            fitted[0].value,
            "{effect}"
        );
    }
    // The stepped search between the first two: the same as the search at once, and their
    // runs under the designed excitation, full length, differ as it says.
    let (first, second) = (&models[0].1, &models[1].1);
    let at_once = design_between(first, second, 4.0, 1).expect("a design");
    let mut search = DesignSearch::new(first, second, 4.0, 1);
    let mut steps = 0;
    while search.step() {
        steps += 1;
    }
    let (tried, total) = search.progress();
    assert_eq!(tried, total);
    assert!(steps > total, "{steps} steps for {total} excitations");
    let found = search.finish().expect("a design");
    assert_eq!(
        found.best.difference_in_noise,
        at_once.0.difference_in_noise
    );
    assert!(found.best.difference_in_noise >= found.own.map_or(0.0, |o| o.difference_in_noise));
    let [one, two] = &found.runs;
    assert_eq!(one.time_secs.len(), 400);
    assert_eq!(two.angle_rad.len(), 400);
    let rms = (one.position_m.iter().zip(&two.position_m))
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / 400.0;
    assert!((rms.sqrt() - found.best.difference_x_m).abs() < 1e-12);
}

#[test]
fn a_sagging_battery_is_named_with_the_kind_of_driver_that_passes_its_sag() {
    // The same carts and batteries (the seed draws the same internal resistance) behind a
    // linear driver, whose sag shows only near the command's ceiling, and behind a PWM
    // chopper, whose sag shows at every command: where named, each is named with its own
    // driver, and nothing else is named instead. Before the PWM candidate existed, three of
    // these four PWM carts went unnamed (the linear candidate scored under 10 on them).
    // Measured: all four PWM carts and the linear ones of seeds 1 and 4 named. The linear
    // sag of seeds 2 and 3 goes unnamed since a baseline that stopped short is fitted again
    // from the candidates' points: before, five candidates of seed 3 had scored 116 to 126
    // (the sag 126) from that baseline, and from the baseline fitted again none scores above
    // -3.8, the model leaving the sensors' floor alone.
    let mut named = 0;
    for seed in 1..=4 {
        for hidden in [EffectId::BatterySag, EffectId::BatterySagPwm] {
            let (_, record) = generate(Some(hidden), seed, 20.0).expect("a run");
            let diagnosis =
                diagnose(&white_box_model(&record), &record, &FitOptions::default()).expect("runs");
            match diagnosis.effects.first() {
                Some(first) => {
                    assert_eq!(first, &hidden, "seed {seed}: {}", diagnosis.summary);
                    named += 1;
                }
                None => assert_eq!(hidden, EffectId::BatterySag, "seed {seed}"),
            }
        }
    }
    assert!(named >= 6, "{named} of 8 named");
}

/// The first step of a diagnosis, from a model whose worm self-locks, of a 20 s cart hiding
/// the worm's lock and the play at `place`: each place's candidate, its fits and its play.
fn both_places_fitted(place: EffectId, seed: u64) -> Vec<(EffectId, Fits, f64, f64)> {
    let (cart, record) =
        generate_hiding(&[EffectId::WormSelfLocking, place], seed, 20.0).expect("a run");
    let truth_m = cart.params.effects.backlash.play_m;
    let mut model = white_box_model(&record);
    model.effects.set_enabled(EffectId::WormSelfLocking, true);
    let mut session =
        DiagnoseSession::new(&model, &record, &FitOptions::default()).expect("a session");
    while session.steps().is_empty() {
        assert!(
            session.step().expect("a step"),
            "ended before its first step"
        );
    }
    let step = &session.steps()[0];
    let chosen = (step.effect, step.after, &step.params);
    std::iter::once(chosen)
        .chain(
            step.runners_up
                .iter()
                .map(|c| (c.effect, c.fits, &c.params)),
        )
        .filter(|(effect, ..)| matches!(effect, EffectId::Backlash | EffectId::BacklashBeforeWorm))
        .map(|(effect, fits, params)| {
            let play_m = params
                .iter()
                .find(|p| p.path == "effects.backlash.play_m")
                .expect("the play fitted")
                .value;
            (effect, fits, play_m, truth_m)
        })
        .collect()
}

#[test]
fn the_play_before_a_self_locking_worm_is_told_from_the_play_after_it() {
    // Seeds whose carts stay balanced (most with the play before the worm fall: the worm
    // stops the cart each time the motor reverses).
    for (place, seed) in [(EffectId::BacklashBeforeWorm, 1), (EffectId::Backlash, 3)] {
        let fitted = both_places_fitted(place, seed);
        println!("{place} seed {seed}: {fitted:?}");
        assert_eq!(fitted.len(), 2, "{fitted:?}");
        let (right, wrong) = if fitted[0].0 == place {
            (&fitted[0], &fitted[1])
        } else {
            (&fitted[1], &fitted[0])
        };
        assert!(
            cost(&right.1) < cost(&wrong.1),
            "{place} seed {seed}: the other place fits better: {fitted:?}"
        );
        // The play is found (not at off, the search's 0.05 mm), but its size is not checked:
        // before the worm it trades against the worm's back-drive efficiency, which the data
        // do not fix (seed 1: 2.05 mm for the true 0.90 mm from this model, 0.83 mm in the
        // white box's second step).
        let (play_m, truth_m) = (right.2, right.3);
        assert!(
            play_m > 0.1 * truth_m,
            "{place} seed {seed}: play {play_m} m for {truth_m} m"
        );
    }
}

/// A candidate's "off" is where its effect is nearest to absent within its bounds: for tire
/// slip the most grip searched (the upper bound), not the least. The more grip, the nearer the
/// run comes to the same cart's run without slip (same seed: the same noise and excitation);
/// at the least grip the cart cannot even be kept up.
#[test]
fn a_tire_at_its_off_grip_runs_nearest_a_cart_without_slip() {
    let seed = 1;
    let cart = mystery_params(None, seed).expect("a cart");
    let (_, without) = record_turning_down(cart.clone(), seed, 10.0).expect("records");
    let grip = effect_free_on(EffectId::TireSlip, &cart.params).expect("a strength")[0];
    // The largest position deviation from the cart without slip, m; infinite where the cart
    // cannot be kept up at all.
    let deviation = |value: f64| {
        let mut slipping = cart.clone();
        slipping
            .params
            .effects
            .set_enabled(EffectId::TireSlip, true);
        grip.set(&mut slipping.params, value);
        record_turning_down(slipping, seed, 10.0).map_or(f64::INFINITY, |(_, record)| {
            record
                .position_m
                .iter()
                .zip(&without.position_m)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
    };
    assert_eq!(grip.off_value(), grip.hi);
    let typical = EffectId::TireSlip
        .spec()
        .strength
        .expect("a strength")
        .typical;
    let grips = [grip.lo, typical.0, typical.1, grip.off_value()];
    let deviations = grips.map(deviation);
    assert!(
        deviations.windows(2).all(|d| d[1] < d[0]) && deviations[3].is_finite(),
        "largest position deviations {deviations:?} m at the grips {grips:?}"
    );
}
