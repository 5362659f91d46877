//! The effect ledger: fitting over frames with its history, and the diagnosis.

use super::support::*;

#[test]
fn the_measurement_workspace_loads_a_mystery_cart_fits_and_keeps_the_history() {
    // Tall enough that the lab's answers, below the ledger's eleven effects, are in view.
    let mut harness = harness_of_size(egui::vec2(1400.0, 1100.0));
    harness.get_by_label("Model vs measurement").click();
    harness.run_steps(2);
    harness.get_by_label("#12").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 20);
    let app = harness.state();
    assert!(
        app.measure.record().is_some(),
        "{:?}",
        app.measure.message()
    );
    assert_eq!(app.measure.ledger().len(), 1);
    let white_box = app.measure.ledger()[0].fits.mean();
    // Fit by horizon: the prediction leaves the data as the horizon grows.
    let by_horizon = &app.measure.curve().by_horizon;
    assert_eq!(by_horizon.len(), 6);
    let (first, last) = (by_horizon[0].1, by_horizon[5].1);
    assert!(first.fit_phi > last.fit_phi, "{by_horizon:?}");
    let hidden = app.measure.mystery().and_then(|m| m.hidden);

    // Add the effect the cart hides (or none), fit, and the fit rises over the white box.
    if let Some(effect) = hidden {
        harness.get_by_label(effect.label()).click();
        harness.run_steps(2);
        assert!(harness.state().measure.model().effects.is_enabled(effect));
    }
    harness.get_by_label("Fit").click();
    harness.run_steps(2);
    assert!(
        harness.state().measure.is_busy(),
        "the fit runs over frames"
    );
    run_until_idle(&mut harness, 200);
    let app = harness.state();
    let last = app.measure.ledger().last().expect("a ledger entry");
    assert!(last.label.starts_with("fit"), "{}", last.label);
    assert!(
        last.fits.mean() >= white_box,
        "{} -> {}",
        white_box,
        last.fits.mean()
    );

    // The lab checks an answer.
    let answer = hidden.map_or("none", |e| e.label());
    harness.get_by_label(&format!("answer: {answer}")).click();
    harness.run_steps(2);
    let verdict = harness
        .state()
        .measure
        .lab_verdict()
        .map(str::to_string)
        .expect("a verdict");
    assert!(verdict.starts_with("Right"), "{verdict}");
}

/// The app in the measurement workspace with the mystery cart of seed 1 hiding a dead zone
/// loaded.
fn workspace_with_dead_zone_cart() -> Harness<'static, PendulabApp> {
    let mut harness = harness();
    harness
        .state_mut()
        .state
        .apply(pendulab::app::AppCommand::SetWorkspace(
            pendulab::app::Workspace::Measurement,
        ));
    harness
        .state_mut()
        .measure
        .apply(pendulab::app::MeasureCommand::LoadMystery {
            hidden: Some(EffectId::DeadZone),
            seed: 1,
        });
    harness.run_steps(2);
    harness
}

#[test]
fn the_workspace_diagnoses_over_frames() {
    let mut harness = workspace_with_dead_zone_cart();
    harness.get_by_label("Diagnose").click();
    harness.run_steps(3);
    assert!(harness.state().measure.is_busy());
    // Each frame works for a wall-clock budget, so how many frames the diagnosis takes depends
    // on the machine and its load (an unoptimized build on a loaded machine took over 2000):
    // the limit only stops a job that never ends.
    run_until_idle(&mut harness, 50_000);
    let diagnosis = harness
        .state()
        .measure
        .diagnosis()
        .cloned()
        .expect("a diagnosis");
    assert_eq!(diagnosis.verdict, Some(EffectId::DeadZone));
}

/// The workspace's helpers (natively threads, in the browser workers) fit each step's
/// candidates away from the frame: the diagnosis is the library's, stepped through on one
/// thread, to the last figure.
#[test]
fn the_workspace_diagnoses_with_its_helpers_as_the_library_steps() {
    let mut harness = workspace_with_dead_zone_cart();
    let (model, record) = {
        let measure = &harness.state().measure;
        (
            measure.model().clone(),
            measure.record().cloned().expect("a record"),
        )
    };
    harness.get_by_label("Diagnose").click();
    run_until_idle(&mut harness, 50_000);
    let measure = &harness.state().measure;
    assert!(measure.helper_count() >= 1);
    let in_app = measure.diagnosis().cloned().expect("a diagnosis");
    // The app ranks by the true prediction unless told otherwise.
    let options = pendulab::identify::diagnose::ranking_by_prediction();
    let mut stepped = pendulab::identify::diagnose::DiagnoseSession::new(&model, &record, &options)
        .expect("starts");
    while stepped.step().expect("steps") {}
    let json =
        |d: &pendulab::identify::diagnose::Diagnosis| serde_json::to_string(d).expect("json");
    assert_eq!(json(&in_app), json(stepped.diagnosis().expect("done")));
}

#[test]
fn by_default_the_diagnosis_ranks_by_the_true_prediction_and_says_so() {
    let mut harness = workspace_with_dead_zone_cart();
    assert!(harness.state().measure.rank_by_prediction());
    let (diagnosis, glance) = diagnosed_with_glance(&mut harness);
    assert_eq!(
        diagnosis.ranked_by,
        pendulab::identify::fit::Criterion::Prediction
    );
    assert_eq!(diagnosis.verdict, Some(EffectId::DeadZone));
    // The glance names its fits for what they are, and the strength the refit's.
    assert!(glance.contains("prediction 0.1 s ahead x"), "{glance}");
    assert!(!glance.contains("segment fit"), "{glance}");
    assert!(glance.contains("by the prediction-error fit"), "{glance}");
}

#[test]
fn unticked_by_prediction_the_diagnosis_ranks_by_the_segment_fit_and_says_so() {
    let mut harness = workspace_with_dead_zone_cart();
    harness.get_by_label("by prediction").click();
    harness.run_steps(2);
    assert!(!harness.state().measure.rank_by_prediction());
    let (diagnosis, glance) = diagnosed_with_glance(&mut harness);
    assert_eq!(
        diagnosis.ranked_by,
        pendulab::identify::fit::Criterion::SegmentFit
    );
    assert_eq!(diagnosis.verdict, Some(EffectId::DeadZone));
    assert!(glance.contains("segment fit x"), "{glance}");
    assert!(!glance.contains("prediction 0.1 s ahead x"), "{glance}");
}

/// Diagnoses the dead-zone cart of `harness` from its button: the diagnosis, and the
/// glance's text of its step.
fn diagnosed_with_glance(
    harness: &mut Harness<'static, PendulabApp>,
) -> (pendulab::identify::diagnose::Diagnosis, String) {
    harness.get_by_label("Diagnose").click();
    harness.run_steps(2);
    run_until_idle(harness, 50_000);
    harness.run_steps(2);
    let diagnosis = harness
        .state()
        .measure
        .diagnosis()
        .cloned()
        .expect("a diagnosis");
    let glance = harness
        .output()
        .shapes
        .iter()
        .find_map(|clipped| match &clipped.shape {
            egui::Shape::Text(text) if text.galley.text().contains("+ dead zone:") => {
                Some(text.galley.text().to_owned())
            }
            _ => None,
        })
        .expect("the diagnosis at a glance");
    (diagnosis, glance)
}

#[test]
fn a_step_that_cannot_tell_two_effects_apart_designs_the_test_and_runs_it_in_the_simulator() {
    // A short record of a cart with dry friction and a dead zone: the diagnosis cannot tell
    // the dead zone from the friction (as in tests/diagnosis_selection.rs).
    let mut harness = diagnosed_look_alike_cart(egui::vec2(1400.0, 1800.0));
    let diagnosis = harness
        .state()
        .measure
        .diagnosis()
        .cloned()
        .expect("a diagnosis");
    let step = diagnosis
        .steps
        .iter()
        .find(|s| !s.cannot_tell_from.is_empty())
        .expect("a step with look-alikes");
    let other = step.cannot_tell_from[0];
    harness
        .get_by_label(&format!("{}: design the test", other.label()))
        .click();
    harness.run_steps(2);
    assert!(
        harness.state().measure.is_busy(),
        "the search runs over frames"
    );
    run_until_idle(&mut harness, 50_000);
    harness.run_steps(2);
    let outcome = harness.state().measure.design().cloned().expect("a design");
    assert_eq!(outcome.pair.effects, [step.effect, other]);
    let texts = painted_texts(&harness);
    assert!(
        texts.iter().any(|t| t.starts_with(&format!(
            "To tell {} from {}",
            step.effect.label(),
            other.label()
        ))),
        "{texts:?}"
    );
    // The designed excitation's runs are drawn, both models' in each of the two plots.
    for name in [step.effect.label(), other.label()] {
        assert!(
            texts.iter().filter(|t| t.as_str() == name).count() >= 2,
            "{name}"
        );
    }
    harness.get_by_label("Run it in the simulator").click();
    harness.run_steps(2);
    let app = harness.state();
    assert_eq!(app.state.workspace(), pendulab::app::Workspace::Simulator);
    let params = app.state.simulation().params();
    assert_eq!(params.excitation, outcome.found.best.excitation);
    assert!(params.effects.is_enabled(step.effect));
    assert!(!params.effects.is_enabled(other));
}

/// The app of `size` with a short record of a cart with dry friction and a dead zone loaded
/// and diagnosed, ranked by the segment fit: that diagnosis cannot tell the dead zone from
/// the friction (as in tests/diagnosis_selection.rs; ranked by the prediction, the dead zone
/// leads by 16).
fn diagnosed_look_alike_cart(size: egui::Vec2) -> Harness<'static, PendulabApp> {
    let hidden = [EffectId::CoulombFriction, EffectId::DeadZone];
    let (_, record) =
        pendulab::identify::generate::generate_hiding(&hidden, 4, 4.0).expect("a record");
    let mut harness = harness_of_size(size);
    harness
        .state()
        .inbox
        .push("look-alikes.csv".into(), Ok(record.to_csv().into_bytes()));
    harness.run_steps(2);
    harness.get_by_label("by prediction").click();
    harness.run_steps(2);
    harness.get_by_label("Diagnose").click();
    harness.run_steps(2);
    run_until_idle(&mut harness, 50_000);
    harness.run_steps(2);
    harness
}

#[test]
fn the_diagnosis_with_its_look_alikes_and_what_is_left_shows_without_scrolling_at_1280_by_800() {
    let harness = diagnosed_look_alike_cart(egui::vec2(1280.0, 800.0));
    let diagnosis = harness
        .state()
        .measure
        .diagnosis()
        .cloned()
        .expect("a diagnosis");
    let step = &diagnosis.steps[0];
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1280.0, 800.0));
    // The glance's text, drawn where it is not clipped away, inside the window.
    let shown: Vec<String> = harness
        .output()
        .shapes
        .iter()
        .filter_map(|clipped| match &clipped.shape {
            egui::Shape::Text(text)
                if clipped.clip_rect.contains_rect(text.visual_bounding_rect())
                    && screen.contains_rect(text.visual_bounding_rect()) =>
            {
                Some(text.galley.text().to_owned())
            }
            _ => None,
        })
        .collect();
    let glance = shown
        .iter()
        .find(|t| t.contains(&format!("+ {}:", step.effect.label())))
        .unwrap_or_else(|| panic!("the diagnosis is not in view: {shown:?}"));
    assert!(glance.contains("cannot tell it from"), "{glance}");
    for other in &step.cannot_tell_from {
        assert!(glance.contains(other.label()), "{glance}");
    }
    assert!(glance.contains("times the sensors' floor"), "{glance}");
}

#[test]
fn the_residual_keeps_the_first_analysis_scale_with_the_last_one_behind_it() {
    use pendulab::app::measure_state::{MeasureCommand, MeasureState};
    use pendulab::effects::EffectId;
    let mut state = MeasureState::default();
    state.apply(MeasureCommand::LoadMystery {
        hidden: Some(EffectId::Backlash),
        seed: 13,
    });
    let scale = state.residual_scale_rad().expect("analysed");
    assert!(scale > 0.0);
    assert!(state.ghost_residual().is_none(), "nothing before the first");
    let before = state.analysis().expect("analysed").phi.residual.clone();
    state.apply(MeasureCommand::SetEffect(EffectId::Backlash, true));
    assert_eq!(state.residual_scale_rad(), Some(scale));
    assert_eq!(state.ghost_residual(), Some(before.as_slice()));
    // A new record starts a new scale and no ghost.
    state.apply(MeasureCommand::LoadMystery {
        hidden: None,
        seed: 12,
    });
    assert!(state.ghost_residual().is_none());
    assert_ne!(state.residual_scale_rad(), Some(scale));
}
