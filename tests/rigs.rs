//! Real rigs: the shared ENME403 run on its rig, the rig vocabulary in measurement files, the
//! prediction that uses no data after its restart, the gear-and-rack drive's laws and the
//! general pendulum's.

#![cfg(not(target_arch = "wasm32"))]

use pendulab::effects::EffectId;
use pendulab::identify::predict::predict;
use pendulab::identify::segment::segment_predict;
use pendulab::identify::white_box_model;
use pendulab::measurement::{ColumnMapping, Record};
use pendulab::params::{DriveKind, Params, GRAVITY_M_PER_S2};
use pendulab::plant::{pendulum_of, Plant};
use pendulab::rig::Rig;

const REAL_RUN: &str = include_str!("data/ucant_pend_set1.csv");

fn load_on(text: &str, rig: &str) -> Result<Record, String> {
    let rig = Rig::built_in(rig).map_err(|e| e.to_string())?;
    Record::from_csv_on(text, &ColumnMapping::default(), &rig).map_err(|e| e.to_string())
}

#[test]
fn the_shared_real_run_loads_on_its_rig_and_the_thesis_cart_refuses_it_by_name() {
    let record = load_on(REAL_RUN, "enme403").expect("the ENME403 run on its rig");
    assert_eq!(record.len(), 24_589);
    assert_eq!(record.sample_time_secs, 0.001);
    let model = white_box_model(&record);
    assert_eq!(model.motor.drive, DriveKind::Gear);
    // The stated mass and inertia make a pendulum equivalent to 0.419 m (the README).
    assert!((model.stick.equivalent_length_m() - 0.419).abs() < 1e-3);
    // The file's own `# stick_length_m` header fact is the header's, over the rig's.
    let fact = record.rig.fact("stick_length_m").expect("stated");
    assert_eq!(fact.origin, pendulab::rig::Origin::Header);

    let error = Record::from_csv(REAL_RUN).expect_err("outside the thesis cart's DAC");
    let message = error.to_string();
    assert!(message.contains("control_limit_v"), "{message}");
    assert!(message.contains("`thesis`"), "{message}");
}

/// A short record of a cart balancing, as a file with these header lines.
fn generated_with_header(header: &str) -> String {
    let (_, record) = pendulab::identify::generate::generate(None, 2, 3.0).expect("a run");
    let csv = record.to_csv();
    let body = csv
        .lines()
        .filter(|line| !line.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n");
    format!("{header}{body}\n")
}

#[test]
fn a_header_overrides_the_rig_and_an_unknown_key_warns_with_the_nearest() {
    let text = generated_with_header(
        "# stick_length_m: 1\n# sample_time_s: 0.01\n# drive: gear\n# cart_mas_kg: 1\n",
    );
    let record = load_on(&text, "thesis").expect("loads with a warning");
    assert_eq!(white_box_model(&record).motor.drive, DriveKind::Gear);
    let warnings: Vec<String> = record
        .rig
        .warnings()
        .iter()
        .map(|w| w.to_string())
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("`cart_mass_kg`"), "{warnings:?}");
    assert!(warnings[0].contains("line 4"), "{warnings:?}");
}

#[test]
fn bad_rig_facts_in_a_file_are_refused_with_their_line() {
    for (header, words) in [
        (
            "# stick_length_m: 1\n# sample_time_s: 0.01\n# cart_mass_kg: -1\n",
            "line 3: `cart_mass_kg`: -1 must be positive",
        ),
        (
            "# stick_length_m: 1\n# sample_time_s: 0.1\n",
            "line 2: `sample_time_s`: 0.1 s is not a sample time",
        ),
        (
            "# stick_length_m: 1\n# sample_time_s: 0.0001\n",
            "is not a sample time",
        ),
        (
            "# stick_length_m: 1\n# sample_time_s: 0.01\n# drive: belt_and_braces\n",
            "line 3: `drive`: no drive `belt_and_braces`",
        ),
    ] {
        let error = load_on(&generated_with_header(header), "thesis").expect_err(header);
        assert!(error.contains(words), "`{error}` lacks `{words}`");
    }
    // Data beyond the rig's range: the message names the fact and where it came from.
    let text = generated_with_header(
        "# stick_length_m: 1\n# sample_time_s: 0.01\n# position_range_m: 0.01\n",
    );
    let error = load_on(&text, "thesis").expect_err("the cart leaves ±1 cm");
    assert!(
        error.contains("`position_range_m` of the measurement's header"),
        "{error}"
    );
}

/// The honesty of the prediction: changing the data from sample `s` on changes no predicted
/// sample before the segment that starts at `s` ends, and the segment fit (which looks at
/// its segment's data) does change there, so the check can fail.
#[test]
fn a_prediction_uses_no_data_after_its_restart() {
    let (_, record) =
        pendulab::identify::generate::generate(Some(EffectId::DeadZone), 3, 6.0).expect("run");
    let model = white_box_model(&record);
    let horizon = 20;
    let s = 5 * horizon;
    let mut changed = record.clone();
    for k in s..changed.len() {
        changed.position_m[k] += 0.05;
        changed.angle_rad[k] -= 0.01;
    }
    let before = predict(&model, &record, horizon).expect("prediction");
    let after = predict(&model, &changed, horizon).expect("prediction");
    for k in 0..s + horizon {
        assert_eq!(before.position_m[k], after.position_m[k], "x at sample {k}");
        assert_eq!(before.angle_rad[k], after.angle_rad[k], "phi at sample {k}");
    }
    assert_ne!(
        before.position_m[s + horizon],
        after.position_m[s + horizon],
        "the next segment starts from the changed data"
    );
    let segments_before = segment_predict(&model, &record, horizon).expect("segments");
    let segments_after = segment_predict(&model, &changed, horizon).expect("segments");
    assert!(
        (s..s + horizon).any(|k| segments_before.position_m[k] != segments_after.position_m[k]),
        "the segment fit looks at its own segment's data"
    );
}

/// A stretch predicted with the record's past (`compare --span`): from a restart that is one
/// of the whole record's, the stretch's prediction is the whole record's prediction from
/// there on; its first segment starts from the data before the stretch (changing them
/// changes it) and uses none at or after its restart beyond it; holding the last value and
/// the ARX of both outputs start from that past too.
#[test]
fn a_stretch_is_predicted_from_the_data_before_it() {
    use pendulab::identify::arx::ArxTwoOutputs;
    use pendulab::identify::predict::{hold_last_value_after, Predictor};
    let (_, record) =
        pendulab::identify::generate::generate(Some(EffectId::CoulombFriction), 5, 8.0)
            .expect("run");
    let model = white_box_model(&record);
    let horizon = 25;
    let first = 8 * horizon;
    let whole = predict(&model, &record, horizon).expect("prediction");
    let predictor = Predictor::new(&model, &record).expect("an observer");
    let stretch = predictor.predict_after(&record, first, horizon);
    assert_eq!(stretch.position_m.len(), record.len() - first);
    assert_eq!(stretch.position_m, whole.position_m[first..]);
    assert_eq!(stretch.angle_rad, whole.angle_rad[first..]);

    // Off the whole record's restarts: the data before `first` decide the first segment.
    let first = first + 7;
    let mut past_changed = record.clone();
    past_changed.angle_rad[first - 1] += 0.02;
    let mut future_changed = record.clone();
    for k in first + horizon..record.len() {
        future_changed.position_m[k] += 0.05;
    }
    let of = |r: &pendulab::measurement::Record| {
        Predictor::new(&model, r)
            .expect("an observer")
            .predict_after(r, first, horizon)
    };
    let (base, past, future) = (of(&record), of(&past_changed), of(&future_changed));
    assert_ne!(base.angle_rad[horizon - 1], past.angle_rad[horizon - 1]);
    assert_eq!(base.angle_rad[..horizon], future.angle_rad[..horizon]);
    assert_eq!(base.position_m[..horizon], future.position_m[..horizon]);

    let hold = hold_last_value_after(&record, first, horizon);
    assert!(hold.position_m[..horizon]
        .iter()
        .all(|&x| x == record.position_m[first - 1]));
    assert_eq!(
        hold.position_m[horizon],
        record.position_m[first + horizon - 1]
    );

    let arx = ArxTwoOutputs::fit(&record, 2, 2, 1, 1).expect("an ARX");
    let arx_of = |r: &pendulab::measurement::Record| arx.predict_after(r, first, horizon).1;
    let (base, past, future) = (
        arx_of(&record),
        arx_of(&past_changed),
        arx_of(&future_changed),
    );
    assert_ne!(base[1][first + horizon - 1], past[1][first + horizon - 1]);
    assert_eq!(base[0][..first + horizon], future[0][..first + horizon]);
    assert_eq!(
        arx.fits(&record, 0.25),
        arx.fits_after(&record, 0, 0.25),
        "from the first sample it is the plain prediction"
    );
}

/// The ENME403 cart's model with every effect off and the driver as given.
fn gear_cart(connected: bool) -> Params {
    let mut params = Rig::built_in("enme403")
        .expect("built in")
        .model()
        .expect("a cart");
    params.effects = pendulab::effects::Effects::none();
    params.motor.connected = connected;
    params
}

#[test]
fn a_gear_drive_is_back_driven_and_has_no_tyre_or_worm() {
    // Pushed (the cart given 0.3 m/s) with the motor's terminals open, the gear cart coasts
    // (only the motor's viscous friction slows it) and turns the motor with it.
    let run = |params: &Params| {
        let plant = Plant::new(params);
        let mut state = plant.initial_state(0.0, std::f64::consts::PI);
        state.cart_velocity_m_per_s = 0.3;
        state.wheel_velocity_m_per_s = 0.3;
        state.motor_velocity_m_per_s = 0.3;
        plant.reconcile(&mut state);
        plant.advance(&mut state, 0.0, 0.2, 200).expect("steps");
        state
    };
    let gear = gear_cart(false);
    let state = run(&gear);
    assert!(
        state.cart_velocity_m_per_s > 0.29,
        "{}",
        state.cart_velocity_m_per_s
    );
    assert!((state.motor_velocity_m_per_s - state.cart_velocity_m_per_s).abs() < 1e-9);
    // The worm's self-locking and the tyres' slip are the thesis drive's: on a gear drive
    // they do not exist, and switching them on changes nothing.
    let mut with_worm_and_tyres = gear.clone();
    with_worm_and_tyres
        .effects
        .set_enabled(EffectId::WormSelfLocking, true);
    with_worm_and_tyres
        .effects
        .set_enabled(EffectId::TireSlip, true);
    assert_eq!(run(&with_worm_and_tyres), state);
}

#[test]
fn a_gear_drive_balances_its_energy_with_the_motors_losses() {
    // At a constant command the electrical power V_m I goes into the copper (I² R), the
    // motor's viscous friction (f ω²) and the mechanical energy of cart, pendulum, rotor and
    // pinion: integrated over 0.3 s from rest, the balance closes to 0.1 %. The armature is
    // quasi-static here (the rig's estimated inductance set to zero): the balance below has no
    // term for the magnetic energy ½ L I².
    let mut params = gear_cart(true);
    params.motor.viscous_friction_nm_s_per_rad = 2e-4;
    params.motor.armature_inductance_h = 0.0;
    let plant = Plant::new(&params);
    let motor = params.motor.clone();
    let travel_m = motor.travel_per_motor_rad_m();
    let control_v = 3.0;
    let mut state = plant.initial_state(0.0, std::f64::consts::PI - 0.2);
    let energy_start = plant.energy_j(&state);
    let (mut electrical_j, mut copper_j, mut viscous_j) = (0.0, 0.0, 0.0);
    let dt = 1e-4;
    let power = |v_m: f64| {
        let current = plant.driver().quasi_static_current_a(control_v, v_m);
        let omega = v_m / travel_m;
        let voltage =
            current * motor.armature_resistance_ohm + motor.back_emf_constant_v_s_per_rad() * omega;
        (
            voltage * current,
            current * current * motor.armature_resistance_ohm,
            motor.viscous_friction_nm_s_per_rad * omega * omega,
        )
    };
    for _ in 0..3000 {
        let before = power(state.motor_velocity_m_per_s);
        plant.advance(&mut state, control_v, dt, 1).expect("a step");
        let after = power(state.motor_velocity_m_per_s);
        electrical_j += 0.5 * (before.0 + after.0) * dt;
        copper_j += 0.5 * (before.1 + after.1) * dt;
        viscous_j += 0.5 * (before.2 + after.2) * dt;
    }
    let mechanical_j = plant.energy_j(&state) - energy_start;
    assert!(mechanical_j > 0.05, "the cart moves: {mechanical_j} J");
    let imbalance = electrical_j - copper_j - viscous_j - mechanical_j;
    assert!(
        imbalance.abs() < 1e-3 * electrical_j,
        "in {electrical_j} J, copper {copper_j} J, viscous {viscous_j} J, mechanical {mechanical_j} J"
    );
}

#[test]
fn an_inductive_armatures_current_rises_with_its_time_constant_over_samples_ten_times_longer() {
    // A locked rotor (a cart of a thousand tonnes, no back-EMF to speak of) is an R-L circuit:
    // I(t) = V/R (1 - e^{-t R/L}) (eq. 4.9). With L/R = 0.1 ms and samples of 1.5 and 10
    // time constants each asked in one step, RK4 over the whole sample would diverge
    // (its growth factor at λh = -10 is 291); the plant resolves the current.
    let mut params = gear_cart(true);
    params.cart.mass_kg = 1e6;
    let resistance_ohm = params.motor.armature_resistance_ohm;
    let tau_secs = 1e-4;
    params.motor.armature_inductance_h = tau_secs * resistance_ohm;
    let plant = Plant::new(&params);
    let volts = 1.0;
    for sample_secs in [1.5 * tau_secs, 10.0 * tau_secs] {
        let mut state = plant.initial_state(0.0, std::f64::consts::PI);
        for k in 1..=4 {
            let report = plant
                .advance(&mut state, volts, sample_secs, 1)
                .expect("steps");
            let t = f64::from(k) * sample_secs;
            let expected_a = volts / resistance_ohm * (1.0 - (-t / tau_secs).exp());
            assert!(
                (report.motor_current_a.abs() - expected_a).abs() < 0.01 * expected_a,
                "{} A at {t} s against {expected_a} A",
                report.motor_current_a
            );
        }
    }
}

#[test]
fn a_constant_force_drives_a_braked_gear_cart_at_its_terminal_velocity() {
    // At zero command the motor's back-EMF through the armature brakes the gear cart with
    // c = (K_t K_e / R + f) / (r/G)² N s/m at the rack (eq. 4.8 to 4.12, 4.18); a constant
    // push F on it settles at F / c. The pendulum hangs (φ = π) and swings a little from the
    // start; averaged over the last 4 s the velocity is F / c within 1 %.
    let mut params = gear_cart(true);
    params.effects.set_enabled(EffectId::ConstantForce, true);
    params.effects.constant_force.force_n = 3.0;
    let motor = params.motor.clone();
    let damping_n_s_per_m = (motor.torque_constant_nm_per_a
        * motor.back_emf_constant_v_s_per_rad()
        / motor.armature_resistance_ohm
        + motor.viscous_friction_nm_s_per_rad)
        / motor.travel_per_motor_rad_m().powi(2);
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, std::f64::consts::PI);
    plant.advance(&mut state, 0.0, 1.0, 1000).expect("steps");
    let start_m = state.cart_position_m;
    plant.advance(&mut state, 0.0, 4.0, 4000).expect("steps");
    let mean_velocity = (state.cart_position_m - start_m) / 4.0;
    let terminal = 3.0 / damping_n_s_per_m;
    assert!(
        (mean_velocity - terminal).abs() < 0.01 * terminal,
        "{mean_velocity} m/s against F / c = {terminal} m/s"
    );
    // Within the drive's stiction the same push holds the cart where it stands.
    params.effects.set_enabled(EffectId::CoulombFriction, true);
    params.effects.coulomb_friction.sliding_force_n = 3.0;
    params.effects.coulomb_friction.static_force_n = 4.0;
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, std::f64::consts::PI);
    plant.advance(&mut state, 0.0, 1.0, 1000).expect("steps");
    assert!(
        state.cart_position_m.abs() < 1e-12,
        "{}",
        state.cart_position_m
    );
}

#[test]
fn a_weighted_rod_swings_with_the_physical_pendulums_period() {
    // A 0.3 kg pendulum whose centre of mass is 0.5 m below the pivot, 1e-3 kg m² about it,
    // on a cart so heavy that the pivot stays put: T = 2π √(J_p / (m g l_c)).
    let mut params = gear_cart(false);
    params.cart.mass_kg = 1e5;
    params.stick.length_m = 0.6;
    params.stick.mass_kg = 0.3;
    params.stick.com_m = Some(0.5);
    params.stick.inertia_com_kg_m2 = Some(1e-3);
    params.validate().expect("a cart");
    let pendulum = pendulum_of(&params.stick);
    let expected = pendulum.small_swing_period_secs(GRAVITY_M_PER_S2);
    let uniform = 2.0 * std::f64::consts::PI * (2.0 * 0.6 / (3.0 * GRAVITY_M_PER_S2)).sqrt();
    assert!((expected - uniform).abs() > 0.1, "not the uniform rod's");
    let plant = Plant::new(&params);
    let mut state = plant.initial_state(0.0, std::f64::consts::PI + 0.01);
    let dt = 1e-3;
    let mut crossings = Vec::new();
    let mut previous = state.angle_rad - std::f64::consts::PI;
    for k in 1..=10_000 {
        plant.advance(&mut state, 0.0, dt, 1).expect("a step");
        let now = state.angle_rad - std::f64::consts::PI;
        if previous < 0.0 && now >= 0.0 {
            // The crossing time by linear interpolation within the step.
            crossings.push((k as f64 - now / (now - previous)) * dt);
        }
        previous = now;
    }
    let periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(periods.len() >= 5, "{crossings:?}");
    let mean = periods.iter().sum::<f64>() / periods.len() as f64;
    assert!(
        (mean - expected).abs() < 1e-3 * expected,
        "{mean} s against {expected} s"
    );
}

#[test]
fn a_saved_model_reloads_for_its_rig_and_is_refused_for_another() {
    use pendulab::identify::fit::{fit, white_box_free, FitOptions};
    use pendulab::identify::saved::SavedModel;
    let (_, record) = pendulab::identify::generate::generate(None, 2, 4.0).expect("a run");
    let first_half = record.span(0.0, 2.0).expect("two seconds");
    assert_eq!(first_half.len(), 200);
    let options = FitOptions {
        max_iterations: 3,
        ..FitOptions::default()
    };
    let model = white_box_model(&first_half);
    let result = fit(
        &model,
        &white_box_free(&first_half.rig),
        &first_half,
        &options,
    )
    .expect("a fit");
    let saved = SavedModel::new(
        &result.params,
        &result.fitted,
        &first_half,
        Some((0.0, 2.0)),
    );
    let text = saved.to_json().expect("JSON");
    let loaded = SavedModel::from_json(&text).expect("reads back");
    assert_eq!(loaded, saved);
    let second_half = record.span(2.0, 4.0).expect("two seconds");
    assert_eq!(
        loaded.model_for(&second_half).expect("the same rig"),
        result.params
    );

    // The ENME403 run is another rig: a gear drive, another pendulum.
    let real = load_on(REAL_RUN, "enme403").expect("the real run");
    let error = loaded.model_for(&real).expect_err("another rig");
    assert!(error.to_string().contains("drive"), "{error}");
    let mut same_drive = loaded.clone();
    same_drive.params.motor.drive = DriveKind::Gear;
    let error = same_drive.model_for(&real).expect_err("another pendulum");
    assert!(error.to_string().contains("stick_length_m"), "{error}");

    for bad in [
        text.replace("pendulab-model-1", "pendulab-model-0"),
        text.replace("\"length_m\": 1.0", "\"length_m\": -1.0"),
        "{}".to_string(),
    ] {
        assert!(SavedModel::from_json(&bad).is_err(), "{bad:.80}");
    }
    for (from, to) in [(3.5, 4.0), (2.0, 1.0), (0.0, f64::NAN)] {
        let error = record.span(from, to).expect_err("not a usable stretch");
        assert!(error.to_string().starts_with("span:"), "{error}");
    }
}

#[test]
fn every_fact_the_vocabulary_calls_estimable_is_fitted_within_its_stated_range() {
    use pendulab::identify::fit::{white_box_free, FreeParam};
    use pendulab::rig::model::value_in;
    use pendulab::rig::{FactValue, Origin};
    for key in pendulab::rig::ESTIMABLE_KEYS {
        let mut rig = Rig::built_in("enme403").expect("built in");
        let Some(FactValue::Number(value)) = value_in(&rig.model().expect("a cart"), key) else {
            panic!("{key} is not a number of the model");
        };
        rig.add(key, &format!("{value} ±10%"), 1, Origin::RigFile)
            .expect("a fact");
        assert!(rig.warnings().is_empty(), "{key}: {:?}", rig.warnings());
        let within = |p: &FreeParam| {
            (p.lo - 0.9 * value).abs() < 1e-9 * value && (p.hi - 1.1 * value).abs() < 1e-9 * value
        };
        assert!(
            white_box_free(&rig).iter().any(within),
            "{key} is not estimated"
        );
    }
}

#[test]
fn a_pendulum_stated_with_its_uncertainty_is_fitted_within_it_and_its_model_reloads() {
    // A rig that states its pendulum's centre of mass only roughly (20 % short, within a
    // stated ±40 %): the fit estimates it inside that range and moves it most of the way to
    // the cart's own; the saved model reloads for a record of that rig, and a rig that states
    // the centre of mass as known refuses a model fitted away from it.
    use pendulab::identify::fit::{fit, white_box_free, FitOptions};
    use pendulab::identify::saved::SavedModel;
    use pendulab::rig::Origin;
    let (cart, record) = pendulab::identify::generate::generate(None, 2, 20.0).expect("a run");
    let true_com_m = cart.params.stick.com_from_pivot_m();
    let stated_com_m = 0.8 * true_com_m;
    let rough = |uncertainty: &str| {
        let mut record = record.clone();
        let fact = format!("stick_com_m: {stated_com_m} {uncertainty}");
        record
            .rig
            .overlay(&Rig::parse(&fact, Origin::RigFile).expect("a fact"));
        record
    };
    let record = rough("±40%");
    let free = white_box_free(&record.rig);
    let com = free
        .iter()
        .find(|p| p.path == "stick.com_m")
        .expect("the centre of mass is free");
    assert!((com.lo - 0.6 * stated_com_m).abs() < 1e-12, "{}", com.lo);
    assert!((com.hi - 1.4 * stated_com_m).abs() < 1e-12, "{}", com.hi);
    let model = white_box_model(&record);
    assert!((model.stick.com_from_pivot_m() - stated_com_m).abs() < 1e-12);
    let result = fit(&model, &free, &record, &FitOptions::default()).expect("a fit");
    let fitted_com_m = result.params.stick.com_from_pivot_m();
    println!("stated {stated_com_m} m, fitted {fitted_com_m} m, true {true_com_m} m");
    assert!(
        (fitted_com_m - true_com_m).abs() < 0.25 * (stated_com_m - true_com_m).abs(),
        "stated {stated_com_m} m, fitted {fitted_com_m} m, true {true_com_m} m"
    );

    let saved = SavedModel::new(&result.params, &result.fitted, &record, None);
    let loaded = SavedModel::from_json(&saved.to_json().expect("JSON")).expect("reads back");
    let params = loaded.model_for(&record).expect("the same rig");
    assert_eq!(params.stick.com_from_pivot_m(), fitted_com_m);
    let error = loaded
        .model_for(&rough(""))
        .expect_err("the centre of mass stated as known");
    assert!(error.to_string().contains("stick_com_m"), "{error}");
}

#[test]
fn an_unstated_rotor_inertia_is_searched_over_the_rigs_own_masses() {
    // The ENME403 rig states no rotor inertia: its range is the rotor's mass at the pinion,
    // J (G / r)², from a thousandth to a hundred times the cart and pendulum, not a factor
    // around the thesis's small motor. The thesis's rig file states its own range (×8).
    use pendulab::identify::free::white_box_free;
    let inertia_bounds = |rig: &Rig| {
        let param = white_box_free(rig)
            .into_iter()
            .find(|p| p.path == "motor.rotor_inertia_kg_m2")
            .expect("the rotor inertia is free");
        (param.lo, param.hi)
    };
    let rig = Rig::built_in("enme403").expect("built in");
    let model = rig.model().expect("a cart");
    let per_reflected_kg = model.motor.travel_per_motor_rad_m().powi(2);
    let moving_kg = model.cart.mass_kg + model.stick.mass_kg;
    let (lo, hi) = inertia_bounds(&rig);
    assert!(
        (hi / per_reflected_kg / moving_kg - 100.0).abs() < 1e-9,
        "{hi}"
    );
    assert!(
        (lo / per_reflected_kg / moving_kg - 1e-3).abs() < 1e-12,
        "{lo}"
    );
    let thesis = Rig::built_in("thesis").expect("built in");
    let stated = thesis.model().expect("a cart").motor.rotor_inertia_kg_m2;
    let (lo, hi) = inertia_bounds(&thesis);
    assert!((hi / stated - 8.0).abs() < 1e-9 && (stated / lo - 8.0).abs() < 1e-9);
}

#[test]
fn the_observers_noise_fitted_on_a_record_predicts_it_no_worse_and_is_saved() {
    // The process noise is fitted on a grid that holds the stated levels: the fitted filter
    // predicts its own record at the fit's horizon at least as well, and a saved model brings
    // the levels back for the next record.
    use pendulab::identify::observer::process_noise_levels;
    use pendulab::identify::predict::{fit_noise, horizon_samples, NOISE_FIT_HORIZON_SECS};
    use pendulab::identify::saved::SavedModel;
    let record = load_on(REAL_RUN, "enme403")
        .expect("loads")
        .span(0.0, 3.0)
        .expect("a span");
    let model = white_box_model(&record);
    let fitted = fit_noise(&model, &record).expect("fits");
    let horizon = horizon_samples(&record, NOISE_FIT_HORIZON_SECS);
    let mean_fit = |params: &Params| {
        predict(params, &record, horizon)
            .expect("predicts")
            .fits(&record)
            .mean()
    };
    let (stated, tuned) = (mean_fit(&model), mean_fit(&fitted));
    assert!(
        tuned >= stated,
        "fitted {tuned} % against stated {stated} %"
    );
    let levels = process_noise_levels(&fitted);
    assert!(levels.0 > 0.0 && levels.1 > 0.0, "{levels:?}");
    let text = SavedModel::new(&fitted, &[], &record, None)
        .to_json()
        .expect("serializes");
    let reloaded = SavedModel::from_json(&text)
        .expect("reads")
        .model_for(&record)
        .expect("the same rig");
    assert_eq!(process_noise_levels(&reloaded), levels);
    // An impossible level is refused by name.
    let mut bad = fitted.clone();
    bad.estimation.cart_force_noise_n = Some(-1.0);
    let error = bad.validate().expect_err("refused").to_string();
    assert!(error.contains("estimation.cart_force_noise_n"), "{error}");
}

#[test]
fn a_model_fitted_hanging_down_predicts_the_cart_upright_and_the_other_way_round() {
    // A lab identifies its cart with the pendulum hanging (safe, open loop) and controls it
    // upright. On a cart of our generator: a 20 s balanced run, and the same cart hanging
    // under a random binary command (the cart runs to and fro, the pendulum swings), its angle
    // sensor turning through every angle. The white-box parameters fitted on either run
    // predict the other 0.5 s ahead with less error than the white box, with the full nonlinear
    // equations at every angle (no "fallen" cut-off in a run that hangs): less error left.
    use pendulab::identify::fit::{fit, white_box_free, FitOptions};
    use pendulab::identify::generate::{generate, hanging_experiment, record_run};
    use pendulab::identify::predict::horizon_samples;
    use std::f64::consts::PI;
    let (cart, upright) = generate(None, 4, 20.0).expect("a balanced run");
    let hanging = record_run(&hanging_experiment(&cart), 4, 20.0).expect("a run on the track");
    // Read back from its file, as a user would load it: the header carries the sensor.
    let hanging = Record::from_csv(&hanging.to_csv()).expect("loads");
    let swing = hanging
        .angle_rad
        .iter()
        .map(|a| (a - PI).abs())
        .fold(0.0, f64::max);
    // It swings far from hanging (beyond a right angle on this cart), never over the top.
    assert!(
        swing > 0.5 && swing < PI,
        "the pendulum swings about hanging: {swing}"
    );
    let free = white_box_free(&upright.rig);
    let fitted_on = |record: &Record| {
        fit(
            &white_box_model(record),
            &free,
            record,
            &FitOptions::default(),
        )
        .expect("fits")
        .params
    };
    // The fitted physical values in the model of the other record (its own interface).
    let carried = |from: &Params, to: &Record| {
        let mut model = white_box_model(to);
        for param in &free {
            param.set(&mut model, param.value(from));
        }
        model
    };
    let mean_fit = |params: &Params, record: &Record| {
        predict(params, record, horizon_samples(record, 0.5))
            .expect("predicts")
            .fits(record)
            .mean()
    };
    for (from, to, name) in [
        (&hanging, &upright, "upright"),
        (&upright, &hanging, "hanging"),
    ] {
        let white = mean_fit(&white_box_model(to), to);
        let cross = mean_fit(&carried(&fitted_on(from), to), to);
        println!("{name}: white box {white:.2} %, fitted on the other run {cross:.2} %");
        // The error left (100 - fit) falls by at least 5 %: the hanging run is predicted to
        // within a percent by either, and measured: 19.2 → 17.6 upright, 0.77 → 0.53 hanging.
        assert!(
            100.0 - cross < 0.95 * (100.0 - white),
            "{name}: fitted on the other run {cross} % against the white box's {white} %"
        );
    }
}

#[test]
fn a_fast_record_is_diagnosed_at_ten_milliseconds_with_the_commands_impulse_kept() {
    use pendulab::identify::diagnose::{diagnose, fit_decimation};
    use pendulab::identify::fit::FitOptions;
    let record = load_on(REAL_RUN, "enme403").expect("loads");
    assert_eq!(fit_decimation(&record), 10);
    let coarse = record.decimated(10).expect("decimates");
    assert_eq!(coarse.len(), record.len() / 10);
    assert!((coarse.sample_time_secs - 0.01).abs() < 1e-15);
    assert_eq!(
        coarse.rig.number("sample_time_s"),
        Some(coarse.sample_time_secs)
    );
    // x and φ as sampled; the command's impulse over each block as the fine record's.
    assert_eq!(coarse.position_m[7], record.position_m[70]);
    assert_eq!(coarse.angle_rad[7], record.angle_rad[70]);
    let fine_impulse: f64 = record.control_v[..coarse.len() * 10].iter().sum::<f64>() * 1e-3;
    let coarse_impulse: f64 = coarse.control_v.iter().sum::<f64>() * 1e-2;
    assert!((fine_impulse - coarse_impulse).abs() < 1e-9 * fine_impulse.abs().max(1.0));
    // A thesis-rate record is fitted as it is.
    let (_, thesis_run) =
        pendulab::identify::generate::generate(None, 1, 5.0).expect("a balanced run");
    assert_eq!(fit_decimation(&thesis_run), 1);
    // The diagnosis says at which rate it fitted.
    let short = record.span(0.0, 3.0).expect("a span");
    let diagnosis =
        diagnose(&white_box_model(&short), &short, &FitOptions::default()).expect("a diagnosis");
    assert!((diagnosis.fit_sample_time_secs - 0.01).abs() < 1e-12);
}

/// A rig states its controller's computation delay in whole samples; the thesis's is MACS's
/// one sample (section 2.5), a rig that states none gets the same, and a fraction is refused.
#[test]
fn a_rig_states_its_computation_delay_in_whole_samples() {
    use pendulab::rig::{Origin, RigError};
    let model_of = |text: &str| -> Result<Params, RigError> {
        Rig::parse(text, Origin::RigFile).expect("facts").model()
    };
    let delay_of = |text: &str| {
        model_of(text)
            .expect("model")
            .interface
            .computation_delay_samples
    };
    let thesis = Rig::built_in("thesis")
        .expect("built in")
        .model()
        .expect("model");
    assert_eq!(thesis.interface.computation_delay_samples, 1);
    assert_eq!(delay_of("cart_mass_kg: 1\n"), 1, "unstated");
    assert_eq!(delay_of("computation_delay_samples: 0\n"), 0);
    let error = model_of("computation_delay_samples: 1.5\n").expect_err("a fraction of a sample");
    assert!(error.to_string().contains("whole number"), "{error}");
    assert!(Rig::parse("computation_delay_samples: 11\n", Origin::RigFile).is_err());
    assert_eq!(pendulab::params::MAX_COMPUTATION_DELAY_SAMPLES, 10);
}
