//! The rate of naming the set of effects hidden, over our generator's carts hiding one, two and
//! three effects at once at random strengths on sticks of random length: the issue's
//! requirement, stated and held in a test.

#![cfg(not(target_arch = "wasm32"))]

use std::ops::Range;

use pendulab::control::ControllerMode;
use pendulab::effects::{EffectId, MYSTERY_SECRETS};
use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
use pendulab::identify::fit::FitOptions;
use pendulab::identify::generate::{mystery_params_hiding, record_run};
use pendulab::identify::white_box_model;
use pendulab::measurement::Record;
use pendulab::params::{StickMaterial, StickParams};

/// The files drawn: enough that at least [`BALANCED_AT_LEAST`] stay balanced.
const FILES: Range<u64> = 0..70;
/// The files a rate is stated over, at least: the issue asks for 60.
const BALANCED_AT_LEAST: usize = 60;
/// Sets named exactly the test requires, of the balanced files: 28 of 60 were when it was set
/// (17 of 20 single effects, 6 of 21 pairs, 5 of 19 triples; BENCHMARKS.md), less two.
const REQUIRED_EXACT: usize = 26;
/// Single effects named exactly the test requires: 17 of 20 were, less one.
const REQUIRED_EXACT_ONE: usize = 16;

/// One of the carts: what it hides, and its record (`None` if it could not be recorded
/// balanced).
struct Cart {
    seed: u64,
    hidden: Vec<EffectId>,
    /// The hidden effects with their strengths' factors over the typical, in words.
    hidden_words: String,
    length_m: f64,
    record: Option<Record>,
}

/// File `file`: seed 300 + `file`, hiding 1 + `file` mod 3 distinct mystery effects, each at
/// 0.5 to 2 times its typical strength (log-uniform), on an aluminium tube of 0.3 to 1.2 m,
/// balanced by the LQR designed for its own stick (the mystery carts' PD gains are the 1 m
/// stick's), 20 s at 100 Hz; the excitation is lowered by a fifth up to eight times until the
/// cart stays up.
fn cart(file: u64) -> Cart {
    let seed = 300 + file;
    let count = 1 + (file % 3) as usize;
    let mut draw = {
        let mut state = seed.wrapping_mul(2654435761).wrapping_add(1);
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    };
    let mut hidden = Vec::new();
    while hidden.len() < count {
        let effect = MYSTERY_SECRETS[(draw() * MYSTERY_SECRETS.len() as f64) as usize];
        if !hidden.contains(&effect) {
            hidden.push(effect);
        }
    }
    let mut mystery = mystery_params_hiding(&hidden, seed).expect("a cart");
    let mut factors = Vec::new();
    for effect in &hidden {
        let factor = 0.5 * 4f64.powf(draw());
        let param = effect.spec().strength.expect("a strength").param;
        let value = (param.read)(&mystery.params.effects) * factor;
        (param.write)(&mut mystery.params.effects, value);
        factors.push(factor);
    }
    let length_m = 0.3 + 0.9 * draw();
    mystery.params.stick = StickParams::of(StickMaterial::Aluminium, length_m);
    mystery.params.controller.mode = ControllerMode::Lqr;
    let mut record = None;
    for _ in 0..8 {
        match record_run(&mystery, seed, 20.0) {
            Ok(run) => {
                record = Some(run);
                break;
            }
            Err(_) => mystery.params.excitation.amplitude_v *= 0.8,
        }
    }
    let hidden_words = hidden
        .iter()
        .zip(&factors)
        .map(|(effect, factor)| format!("{effect} x{factor:.2}"))
        .collect::<Vec<_>>()
        .join(", ");
    Cart {
        seed,
        hidden,
        hidden_words,
        length_m,
        record,
    }
}

/// A diagnosed cart: how many effects it hides, whether the diagnosis named exactly that set,
/// and a report line.
struct Judged {
    hidden: usize,
    exact: bool,
    line: String,
}

/// The diagnosis of `file` under `options`; `None` for a cart that could not be recorded
/// balanced.
fn judged(file: u64, options: &FitOptions) -> Option<Judged> {
    let cart = cart(file);
    let (seed, length_m, words) = (cart.seed, cart.length_m, &cart.hidden_words);
    let Some(record) = &cart.record else {
        println!("seed {seed} ({length_m:.2} m; {words}): not balanced");
        return None;
    };
    if let Ok(dir) = std::env::var("PENDULAB_DUMP_DIR") {
        std::fs::write(format!("{dir}/s{seed}.csv"), record.to_csv()).ok();
    }
    let started = std::time::Instant::now();
    let diagnosis = diagnose(&white_box_model(record), record, options).expect("runs");
    let secs = started.elapsed().as_secs_f64();
    let mut found = diagnosis.effects.clone();
    found.sort();
    let mut expected = cart.hidden.clone();
    expected.sort();
    let exact = found == expected;
    Some(Judged {
        hidden: cart.hidden.len(),
        exact,
        line: format!(
            "seed {seed} ({length_m:.2} m): hidden {words}; found {:?} {} ({secs:.1} s)",
            diagnosis.effects,
            if exact { "right" } else { "WRONG" }
        ),
    })
}

/// The sets named exactly over [`FILES`], by how many effects were hidden (index 0 for one),
/// as (named exactly, balanced); printed with each cart's line. Two diagnoses at a time.
fn tally(options: &FitOptions) -> [(usize, usize); 3] {
    let files: Vec<u64> = FILES.collect();
    let judged: Vec<Judged> = std::thread::scope(|scope| {
        let halves: Vec<_> = files
            .chunks(files.len().div_ceil(2))
            .map(|half| {
                scope.spawn(move || {
                    half.iter()
                        .filter_map(|&f| judged(f, options))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        halves
            .into_iter()
            .flat_map(|half| half.join().expect("a diagnosis thread"))
            .collect()
    });
    let mut tally = [(0, 0); 3];
    for cart in &judged {
        println!("{}", cart.line);
        let kind = &mut tally[cart.hidden - 1];
        kind.0 += usize::from(cart.exact);
        kind.1 += 1;
    }
    for (count, (exact, of)) in tally.iter().enumerate() {
        println!("{} hidden: {exact} of {of} sets named exactly", count + 1);
    }
    let (exact, of) = total(&tally);
    println!("{exact} of {of} sets named exactly");
    tally
}

fn total(tally: &[(usize, usize); 3]) -> (usize, usize) {
    tally
        .iter()
        .fold((0, 0), |(e, o), (exact, of)| (e + exact, o + of))
}

/// The requirement: over the [`FILES`] balanced, ranked by the segment fit (the default), the
/// diagnosis names exactly the set hidden on at least [`REQUIRED_EXACT`] and on at least
/// [`REQUIRED_EXACT_ONE`] of the carts hiding one effect: the rates measured when the
/// requirement was set, less a cart or two for numerical changes that flip a near call
/// either way. A floor against the diagnosis getting worse, not the goal (every set named):
/// what falls short, and why, is in BENCHMARKS.md. About five minutes on two cores.
#[test]
fn the_set_hidden_is_named_at_least_at_the_measured_rate() {
    let tally = tally(&FitOptions::default());
    let (exact, of) = total(&tally);
    assert!(of >= BALANCED_AT_LEAST, "only {of} carts balanced");
    assert!(
        exact >= REQUIRED_EXACT,
        "{exact} of {of} sets named exactly, fewer than the {REQUIRED_EXACT} required"
    );
    assert!(
        tally[0].0 >= REQUIRED_EXACT_ONE,
        "{} of {} single effects named exactly, fewer than the {REQUIRED_EXACT_ONE} required",
        tally[0].0,
        tally[0].1
    );
}

/// [`the_set_hidden_is_named_at_least_at_the_measured_rate`]'s carts with the candidates
/// ranked by the true prediction ([`ranking_by_prediction`]). A measurement, about three
/// times as long (`cargo test --release --test diagnosis_rate -- --ignored --nocapture`);
/// its figures are in BENCHMARKS.md.
#[test]
#[ignore]
fn the_rate_of_naming_the_set_hidden_ranked_by_prediction() {
    tally(&ranking_by_prediction());
}

/// Two of the carts whose hidden Coulomb friction the segment fit's ranking misses (beside a
/// delay; beside a zero error, named a dead zone instead): ranked by the true prediction,
/// each set is named exactly.
#[test]
fn coulomb_friction_beside_another_effect_is_named_when_ranked_by_prediction() {
    for file in [52, 43] {
        let judged = judged(file, &ranking_by_prediction()).expect("balanced");
        println!("{}", judged.line);
        assert!(judged.exact, "{}", judged.line);
    }
}
