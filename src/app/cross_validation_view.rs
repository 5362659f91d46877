//! The workspace's rig and cross-validation: the facts the record was read with (which the
//! file's header carried, which the rig gave, which were assumed), the stretch the model is
//! judged on, Save model and Load model, and where the model came from with both of its
//! figures named: the prediction (from the past only) and the segment fit (each segment's
//! start fitted to its own data). Reads the workspace's state, returns [`MeasureCommand`]s.

use super::files::{pick_file, FileInbox};
use super::measure_state::cross_validation::span_words;
use super::measure_state::{MeasureCommand, MeasureState, Stretch};
use super::panels::rig::facts_grid;
use super::rig_state::rows;

/// The rig's facts, the stretch, saving and loading the model, and the model's figures.
pub fn cross_validation_ui(
    ui: &mut egui::Ui,
    state: &MeasureState,
    inbox: &FileInbox,
) -> Vec<MeasureCommand> {
    let mut commands = Vec::new();
    let Some(record) = state.record() else {
        return commands;
    };
    let from_header = record
        .rig
        .facts()
        .filter(|(_, fact)| fact.origin == crate::rig::Origin::Header)
        .count();
    egui::CollapsingHeader::new(format!(
        "Rig: {} ({from_header} facts from the file's header)",
        record.rig.text("rig").unwrap_or(state.rig_name())
    ))
    .id_salt("record_rig")
    .show(ui, |ui| {
        // The facts the model now holds, those a fit changed marked fitted.
        let mut rig = record.rig.clone();
        rig.follow(state.model(), crate::rig::Origin::Fitted);
        facts_grid(ui, "record_facts", &rows(&rig, state.model()), false);
    });
    ui.separator();
    ui.heading("Cross-validation");
    ui.horizontal_wrapped(|ui| {
        ui.label("judge on");
        let mut stretch = state.stretch();
        for (choice, text) in [
            (Stretch::Whole, "whole run"),
            (Stretch::FirstHalf, "first half"),
            (Stretch::SecondHalf, "second half"),
        ] {
            ui.radio_value(&mut stretch, choice, text);
        }
        if stretch != state.stretch() {
            commands.push(MeasureCommand::UseStretch(stretch));
        }
    });
    ui.horizontal_wrapped(|ui| {
        let busy = state.is_busy();
        if ui
            .add_enabled(!busy, egui::Button::new("Save model"))
            .on_hover_text(
                "the model and its fitted values as JSON (as `pendulab fit --save` writes)",
            )
            .clicked()
        {
            commands.push(MeasureCommand::SaveModel);
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Load model…"))
            .on_hover_text("a saved model (JSON), judged on the stretch in use; or drop it")
            .clicked()
        {
            pick_file(inbox, ui.ctx());
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Run in the simulator"))
            .on_hover_text(
                "the model in the simulator, its fitted facts marked in the Rig panel; under \
                 the record's stated gains and reference when it has them",
            )
            .clicked()
        {
            commands.push(MeasureCommand::RunInSimulator);
        }
    });
    let model_line = match state.loaded_model() {
        Some(loaded) => format!(
            "model: {}, fitted on {} of {} ({} values)",
            loaded.name,
            span_words(loaded.fitted_on.span_secs),
            loaded.fitted_on.source.as_deref().unwrap_or("a record"),
            loaded.fitted_count
        ),
        None if state.has_fitted() => "model: fitted in this workspace".to_string(),
        None => "model: the white box, not fitted".to_string(),
    };
    ui.label(model_line);
    let figures = |fits: Option<crate::identify::predict::Fits>| {
        fits.map_or("–".to_string(), |f| {
            format!("x {:.1} %, φ {:.1} %", f.fit_x, f.fit_phi)
        })
    };
    ui.label(format!(
        "judged on {}: prediction {}; segment fit {}",
        state.stretch().label(),
        figures(state.fits()),
        figures(state.segment_fits())
    ))
    .on_hover_text(
        "prediction: each window starts from a state estimated from the data before it; \
         segment fit: each segment's start is fitted to its own data (not a prediction)",
    );
    commands
}

/// Where the model was fitted and what it is judged on, for the figures' head: `None` for a
/// model of the workspace judged on the whole record (the figures say all). A loaded model
/// judged on a stretch of the same source that its fit did not touch is called held out.
pub fn judged_line(state: &MeasureState) -> Option<String> {
    let record = state.record()?;
    let loaded = state.loaded_model();
    if state.stretch() == Stretch::Whole && loaded.is_none() {
        return None;
    }
    let span = state.stretch_span_secs();
    let mut words = format!("judged on {}", state.stretch().label());
    if let Some((from, to)) = span {
        words.push_str(&format!(" ({from:.2} to {to:.2} s)"));
    }
    if let Some(loaded) = loaded {
        words.push_str(&format!(
            "; model {}, fitted on {}",
            loaded.name,
            span_words(loaded.fitted_on.span_secs)
        ));
        let same_source = loaded.fitted_on.source.as_deref() == record.rig.text("source");
        // Disjoint stretches of the same record (within half a sample: a span ends before
        // the sample at its end).
        let half_sample = 0.5 * record.sample_time_secs;
        let held_out = match (loaded.fitted_on.span_secs, span) {
            (Some((fit_from, fit_to)), Some((from, to))) => {
                fit_to <= from + half_sample || fit_from >= to - half_sample
            }
            _ => false,
        };
        if same_source && held_out {
            words.push_str(": data the model was not fitted on");
        }
    }
    Some(words)
}
