//! The rate of naming the set of effects hidden, over our generator's carts hiding one, two and
//! three effects at once at random strengths on sticks of random length: the issue's
//! requirement, stated and held in a test.

#![cfg(not(target_arch = "wasm32"))]

use std::ops::Range;

use pendulab::control::ControllerMode;
use pendulab::effects::{EffectId, MYSTERY_SECRETS};
use pendulab::identify::diagnose::{diagnose, ranking_by_prediction};
use pendulab::identify::fit::FitOptions;
use pendulab::identify::generate::{mystery_params_hiding, record_turning_down, scale_strength};
use pendulab::identify::white_box_model;
use pendulab::measurement::Record;
use pendulab::params::{StickMaterial, StickParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The stream of a file's seed that draws what it hides, how strong, and its stick.
const DRAW_STREAM: u64 = 9;
/// The files drawn: enough that at least [`BALANCED_AT_LEAST`] stay balanced.
const FILES: Range<u64> = 0..70;
/// The files a rate is stated over, at least: the issue asks for 60.
const BALANCED_AT_LEAST: usize = 60;
/// Sets named exactly the test requires, of the balanced files, ranked by the true prediction
/// (the CLI's and the app's default): 50 of 64 were when it was set (23 of 23 single effects,
/// 17 of 19 pairs, 10 of 22 triples; BENCHMARKS.md), less two.
const REQUIRED_EXACT: usize = 48;
/// Single effects named exactly the test requires: 23 of 23 were, less one.
const REQUIRED_EXACT_ONE: usize = 22;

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
/// 0.5 to 2 times its typical strength (log-uniform), on an aluminium tube of 0.3 to 1.2 m
/// ([`cart_hiding`]), drawn from the seed's own stream.
fn cart(file: u64) -> Cart {
    let seed = 300 + file;
    let count = 1 + (file % 3) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Apart from the streams the generator draws the cart's parameters from.
    rng.set_stream(DRAW_STREAM);
    let mut effects = Vec::new();
    while effects.len() < count {
        let effect = MYSTERY_SECRETS[rng.random_range(0..MYSTERY_SECRETS.len())];
        if !effects.contains(&effect) {
            effects.push(effect);
        }
    }
    let hidden: Vec<(EffectId, f64)> = effects
        .into_iter()
        .map(|effect| (effect, 0.5 * 4f64.powf(rng.random_range(0.0..1.0))))
        .collect();
    let length_m = rng.random_range(0.3..1.2);
    cart_hiding(seed, &hidden, length_m)
}

/// The cart of `seed` hiding each effect of `hidden` at its factor times the strength
/// drawn ([`scale_strength`]), on an aluminium tube of `length_m`, balanced by the LQR
/// designed for its own stick (the mystery carts' PD gains are the 1 m stick's), 20 s at
/// 100 Hz, the excitation turned down until the cart stays up ([`record_turning_down`]).
fn cart_hiding(seed: u64, hidden: &[(EffectId, f64)], length_m: f64) -> Cart {
    let effects: Vec<EffectId> = hidden.iter().map(|(e, _)| *e).collect();
    let mut mystery = mystery_params_hiding(&effects, seed).expect("a cart");
    for &(effect, factor) in hidden {
        scale_strength(&mut mystery, effect, factor).expect("a strength");
    }
    mystery.params.stick = StickParams::of(StickMaterial::Aluminium, length_m);
    mystery.params.controller.mode = ControllerMode::Lqr;
    let record = record_turning_down(mystery, seed, 20.0)
        .ok()
        .map(|(_, record)| record);
    let hidden_words = hidden
        .iter()
        .map(|(effect, factor)| format!("{effect} x{factor:.2}"))
        .collect::<Vec<_>>()
        .join(", ");
    Cart {
        seed,
        hidden: effects,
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

/// The diagnosis of `cart` under `options`; `None` for a cart that could not be recorded
/// balanced.
fn judged(cart: &Cart, options: &FitOptions) -> Option<Judged> {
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
                        .filter_map(|&f| judged(&cart(f), options))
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

/// The requirement: over the [`FILES`] balanced, ranked by the true prediction (the CLI's and
/// the app's default, [`ranking_by_prediction`]), the diagnosis names exactly the set hidden on
/// at least [`REQUIRED_EXACT`] and on at least [`REQUIRED_EXACT_ONE`] of the carts hiding one
/// effect: the rates measured when the requirement was set, less a cart or two for numerical
/// changes that flip a near call either way. A floor against the diagnosis getting worse, not
/// the goal (every set named): what falls short, and why, is in BENCHMARKS.md. About
/// eight minutes on two cores.
#[test]
fn the_set_hidden_is_named_at_least_at_the_measured_rate() {
    let tally = tally(&ranking_by_prediction());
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
/// ranked by the segment fit (`--rank-by segment_fit`, the library's [`FitOptions`] default).
/// A measurement, in about half the time (`cargo test --release --test diagnosis_rate --
/// --ignored --nocapture`); its figures are in BENCHMARKS.md (31 of 64 when the default
/// changed).
#[test]
#[ignore]
fn the_rate_of_naming_the_set_hidden_ranked_by_the_segment_fit() {
    tally(&FitOptions::default());
}

/// Two carts whose hidden Coulomb friction the segment fit's ranking missed (beside a delay;
/// beside a zero error, named a dead zone instead), as first drawn for this test's rate
/// (files 52 and 43 of an earlier draw): ranked by the true prediction, each set is named
/// exactly.
#[test]
fn coulomb_friction_beside_another_effect_is_named_when_ranked_by_prediction() {
    use EffectId::{AngleOffset, CoulombFriction, InputDelay};
    let carts = [
        (
            352,
            [
                (CoulombFriction, 1.443_139_910_901_669_4),
                (InputDelay, 1.123_681_840_892_193_1),
            ],
            1.139_968_801_484_784_6,
        ),
        (
            343,
            [
                (CoulombFriction, 1.530_683_341_490_257_9),
                (AngleOffset, 0.792_028_395_524_938_4),
            ],
            1.026_853_482_040_439_6,
        ),
    ];
    for (seed, hidden, length_m) in carts {
        let cart = cart_hiding(seed, &hidden, length_m);
        let judged = judged(&cart, &ranking_by_prediction()).expect("balanced");
        println!("{}", judged.line);
        assert!(judged.exact, "{}", judged.line);
    }
}
