//! The Rig panel: the cart the simulator runs, its facts with units and where each came from,
//! edits, rig files, and the geared cart's drawing.

use super::support::*;
use pendulab::app::rig_state::RigChoice;
use pendulab::app::AppCommand;
use pendulab::params::DriveKind;
use pendulab::rig::{FactValue, Origin, Rig};

/// Where the simulator's rig fact `key` came from.
fn origin(harness: &Harness<'static, PendulabApp>, key: &str) -> Option<Origin> {
    harness
        .state()
        .state
        .rig()
        .rig
        .fact(key)
        .map(|f| f.origin.clone())
}

/// Whether a widget labelled exactly `label` is shown.
fn shown(harness: &Harness<'static, PendulabApp>, label: &str) -> bool {
    harness.query_all_by_label(label).next().is_some()
}

fn use_lab_cart(harness: &mut Harness<'static, PendulabApp>) {
    let rig = Rig::built_in("enme403").expect("built in");
    let choice = RigChoice {
        name: "enme403".into(),
        rig,
    };
    harness
        .state_mut()
        .state
        .apply(AppCommand::UseRig(Box::new(choice)));
    harness.run_steps(2);
}

#[test]
fn picking_the_lab_cart_runs_it_and_its_facts_show_units_and_origins() {
    let mut harness = harness();
    harness.get_by_label("rig in use").click();
    harness.run_steps(2);
    harness.get_by_label("enme403").click();
    harness.run_steps(3);
    let state = &harness.state().state;
    assert_eq!(state.rig().name, "enme403");
    let params = state.params();
    assert_eq!(params.motor.drive, DriveKind::Gear);
    assert_eq!(params.cart.mass_kg, 1.608);
    assert_eq!(params.interface.sample_time_secs, 0.001);
    // The controller came along (the thesis's PID, now on the lab cart).
    assert_eq!(
        params.controller,
        Params::default().controller,
        "the controller changed with the rig"
    );
    harness.get_by_label("Facts…").click();
    harness.run_steps(3);
    for wanted in [
        "cart_mass_kg",
        "kg",
        "V s/rad",
        "±50%",
        "built in (enme403)",
        "assumed (thesis cart)",
        "known",
    ] {
        assert!(shown(&harness, wanted), "`{wanted}` is not shown");
    }
    assert!(!shown(&harness, "edited"));
}

#[test]
fn an_edited_fact_is_marked_and_the_model_follows_it_live() {
    let mut harness = harness();
    use_lab_cart(&mut harness);
    harness.state_mut().state.apply(AppCommand::ToggleRigPanel);
    let time_before = harness.state().state.simulation().time_secs();
    harness.state_mut().state.apply(AppCommand::SetRigFact {
        key: "cart_mass_kg".into(),
        value: FactValue::Number(2.5),
    });
    harness.run_steps(2);
    let state = &harness.state().state;
    assert_eq!(state.params().cart.mass_kg, 2.5);
    assert!(
        state.simulation().time_secs() >= time_before,
        "the run went on"
    );
    assert_eq!(origin(&harness, "cart_mass_kg"), Some(Origin::Edited));
    assert!(shown(&harness, "edited"));
    // A value no cart has is refused with the key, and nothing changes.
    harness.state_mut().state.apply(AppCommand::SetRigFact {
        key: "cart_mass_kg".into(),
        value: FactValue::Number(-1.0),
    });
    let state = &harness.state().state;
    assert!(
        state.message().unwrap_or_default().contains("cart_mass_kg"),
        "{:?}",
        state.message()
    );
    assert_eq!(state.params().cart.mass_kg, 2.5);
}

#[test]
fn a_slider_moved_is_an_edited_fact_and_the_weighted_pendulum_scales_whole() {
    let mut harness = harness();
    use_lab_cart(&mut harness);
    let mut params = harness.state().state.params().clone();
    let before = params.stick.clone();
    // What the tuning panel's length slider writes for a rig's pendulum.
    params.stick.length_m = 0.5;
    harness
        .state_mut()
        .state
        .apply(AppCommand::SetParams(Box::new(params)));
    let rig = &harness.state().state.rig().rig;
    assert_eq!(rig.number("stick_length_m"), Some(0.5));
    assert_eq!(origin(&harness, "stick_length_m"), Some(Origin::Edited));
    assert_eq!(rig.number("stick_mass_kg"), Some(before.mass_kg));
    assert_eq!(
        origin(&harness, "stick_mass_kg"),
        Some(Origin::BuiltIn("enme403".into()))
    );
}

#[test]
fn a_dropped_rig_file_runs_its_cart_and_a_bad_one_changes_nothing() {
    let mut harness = harness();
    let text = "rig: our bench cart\ndrive: gear\ncart_mass_kg: 0.9 ±10%\nstick_length_m: 0.6\n";
    harness
        .state()
        .inbox
        .push("bench.rig".into(), Ok(text.as_bytes().to_vec()));
    harness.run_steps(2);
    let state = &harness.state().state;
    assert_eq!(state.rig().name, "bench.rig");
    assert_eq!(state.params().motor.drive, DriveKind::Gear);
    assert_eq!(state.params().cart.mass_kg, 0.9);
    assert_eq!(origin(&harness, "cart_mass_kg"), Some(Origin::RigFile));
    harness
        .state()
        .inbox
        .push("broken.rig".into(), Ok(b"cart_mass_kg: heavy\n".to_vec()));
    harness.run_steps(2);
    let state = &harness.state().state;
    let message = state.message().unwrap_or_default();
    assert!(
        message.contains("broken.rig") && message.contains("line 1"),
        "{message}"
    );
    assert_eq!(state.rig().name, "bench.rig");
    assert_eq!(state.params().cart.mass_kg, 0.9);
}

#[test]
fn a_geared_cart_is_drawn_on_a_rack_with_its_pinion() {
    let mut harness = harness();
    harness.run_steps(2);
    let worm_texts = painted_texts(&harness);
    assert!(worm_texts.iter().any(|t| t.contains("drive, magnified")));
    use_lab_cart(&mut harness);
    harness.run_steps(2);
    let texts = painted_texts(&harness);
    assert!(
        texts.iter().any(|t| t.contains("gear: in mesh")),
        "{texts:?}"
    );
    assert!(!texts.iter().any(|t| t.contains("drive, magnified")));
    assert!(!texts.iter().any(|t| t.starts_with("worm: ")));
}

#[test]
fn a_dropped_rig_file_is_the_rig_the_next_measurement_is_read_on() {
    let mut harness = harness();
    let rig_text =
        "rig: our bench cart\ncart_mass_kg: 0.9 ±10%\nsample_time_s: 0.02\nstick_length_m: 0.8\n";
    harness
        .state()
        .inbox
        .push("bench.rig".into(), Ok(rig_text.as_bytes().to_vec()));
    harness.run_steps(2);
    assert_eq!(harness.state().measure.rig_name(), "bench.rig");
    // A run of 8 s at 20 ms that states nothing of its rig.
    let mut csv = String::from("t,vc,x,phi\n");
    for k in 0..400 {
        let t = 0.02 * f64::from(k);
        let (vc, x, phi) = (0.5 * (3.0 * t).sin(), 0.1 * t.sin(), 0.01 * (2.0 * t).cos());
        csv.push_str(&format!("{t},{vc},{x},{phi}\n"));
    }
    harness
        .state()
        .inbox
        .push("run.csv".into(), Ok(csv.into_bytes()));
    harness.run_steps(2);
    let measure = &harness.state().measure;
    let record = measure
        .record()
        .unwrap_or_else(|| panic!("{:?}", measure.message()));
    assert_eq!(record.sample_time_secs, 0.02);
    assert_eq!(record.rig.number("cart_mass_kg"), Some(0.9));
    assert_eq!(
        record.rig.fact("cart_mass_kg").map(|f| f.origin.clone()),
        Some(Origin::RigFile)
    );
}
