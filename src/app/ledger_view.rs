//! The effect ledger of the model-versus-measurement workspace: the candidate effects ticked
//! into the model with their fitted strengths, Fit, Diagnose, Stop and White box, the fit's
//! progress, the history of mean fits after each step, and the diagnosis with its
//! explanations and the experiment designed between two look-alikes. Reads the workspace's
//! state and returns [`MeasureCommand`]s.

use egui_plot::{Bar, BarChart, Line, Plot};

use crate::identify::diagnose::{Diagnosis, SelectionStep};
use crate::identify::fit::effect_free;
use crate::identify::CANDIDATES;

use super::lines;
use super::measure_state::{DesignOutcome, MeasureCommand, MeasureState};
use super::snapshot::{self, Shots};
use super::theme;

/// The ledger, its buttons, the history and the diagnosis.
pub fn ledger_ui(ui: &mut egui::Ui, state: &MeasureState, shots: &Shots) -> Vec<MeasureCommand> {
    let mut commands = Vec::new();
    ui.separator();
    ui.heading("Effect ledger");
    let busy = state.is_busy();
    for effect in CANDIDATES {
        let mut enabled = state.model().effects.is_enabled(effect);
        ui.horizontal(|ui| {
            if ui
                .add_enabled(!busy, egui::Checkbox::new(&mut enabled, effect.label()))
                .on_hover_text(effect.physics_with_id())
                .changed()
            {
                commands.push(MeasureCommand::SetEffect(effect, enabled));
            }
            if let Some(strength) = effect_free(effect).ok().and_then(|f| f.into_iter().next()) {
                if enabled {
                    ui.weak(format!(
                        "{:.3e} {}",
                        strength.value(state.model()),
                        strength.unit
                    ));
                }
            }
        });
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!busy, egui::Button::new("Fit"))
            .on_hover_text("fit K_c, J, f and the strengths of the ticked effects")
            .clicked()
        {
            commands.push(MeasureCommand::Fit);
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Diagnose"))
            .on_hover_text("fit each missing effect in turn and rank them")
            .clicked()
        {
            commands.push(MeasureCommand::Diagnose);
        }
        let mut by_prediction = state.rank_by_prediction();
        if ui
            .add_enabled(
                !busy,
                egui::Checkbox::new(&mut by_prediction, "by prediction"),
            )
            .on_hover_text(
                "rank the candidates by the true prediction 0.1 s ahead (the default): it \
                 finds the frictions and sags the segment fit's start states take up; \
                 unticked, the segment fit ranks them, in about half the time",
            )
            .changed()
        {
            commands.push(MeasureCommand::RankByPrediction(by_prediction));
        }
        if ui.add_enabled(busy, egui::Button::new("Stop")).clicked() {
            commands.push(MeasureCommand::Cancel);
        }
        if ui
            .add_enabled(!busy, egui::Button::new("White box"))
            .clicked()
        {
            commands.push(MeasureCommand::ResetModel);
        }
    });
    let (words, history) = state.progress().unzip();
    if let Some(words) = words {
        ui.label(words);
    }
    // A fit's or a diagnosis's mean fits so far (a design has none).
    if let Some(history) = history.filter(|h| !h.is_empty()) {
        let figure = theme::small_y_axis(Plot::new("fit_progress"), "mean fit (%)")
            .height(110.0)
            .show(ui, |plot| {
                let points: Vec<[f64; 2]> = history
                    .iter()
                    .enumerate()
                    .map(|(i, f)| [i as f64, *f])
                    .collect();
                plot.line(Line::new("fit", points).color(theme::TRUE));
            });
        snapshot::offer_png(&figure.response, shots, "pendulab-fit-progress.png");
    }
    ui.label("History (mean segment fit after each step)");
    let bars: Vec<Bar> = state
        .ledger()
        .iter()
        .enumerate()
        .map(|(i, entry)| Bar::new(i as f64, entry.fits.mean()).name(&entry.label))
        .collect();
    // Room for a few bars from the start, so that the first is not the plot's whole width.
    let last_step = bars.len().max(4) as f64 - 1.0;
    let plot = theme::narrow_x_axis(Plot::new("ledger_waterfall"), "step")
        .height(130.0)
        .include_x(-0.6)
        .include_x(last_step + 0.6)
        .include_y(0.0)
        .include_y(100.0);
    let figure = theme::small_y_axis(plot, "fit (%)").show(ui, |plot| {
        plot.bar_chart(BarChart::new("fit", bars).color(theme::CONTROL));
    });
    snapshot::offer_png(&figure.response, shots, "pendulab-ledger-waterfall.png");
    for entry in state.ledger().iter().rev().take(6) {
        ui.weak(format!(
            "{}: x {:.1} %, φ {:.1} %",
            entry.label, entry.fits.fit_x, entry.fits.fit_phi
        ));
    }
    if let Some(diagnosis) = state.diagnosis() {
        ui.separator();
        ui.heading("Diagnosis");
        ui.label(&diagnosis.summary);
        // The forward selection's steps: each effect found, and the fits it raised; where
        // the step could not tell its effect from others, a button per look-alike designs the
        // experiment that would.
        for (i, step) in diagnosis.steps.iter().enumerate() {
            ui.strong(format!(
                "Step {}: + {}   {}",
                i + 1,
                step.effect.label(),
                raised(step, &diagnosis.fits_are())
            ));
            if step.cannot_tell_from.is_empty() {
                continue;
            }
            ui.horizontal_wrapped(|ui| {
                ui.label("Cannot tell it from:");
                for other in &step.cannot_tell_from {
                    let button = egui::Button::new(format!("{}: design the test", other.label()));
                    if ui
                        .add_enabled(!busy, button)
                        .on_hover_text(format!(
                            "search the excitation under which the model with {} and the model with {} differ most (pendulab design)",
                            step.effect.label(),
                            other.label()
                        ))
                        .clicked()
                    {
                        commands.push(MeasureCommand::Design {
                            step: i,
                            other: *other,
                        });
                    }
                }
            });
        }
        if let Some(outcome) = state.design() {
            design_ui(ui, outcome, busy, shots, &mut commands);
        }
        for candidate in diagnosis.candidates.iter().take(4) {
            ui.collapsing(
                format!(
                    "{}  (score {:.0})",
                    candidate.effect.label(),
                    candidate.score
                ),
                |ui| {
                    ui.label(&candidate.physics);
                    ui.label(format!("In this record: {}", candidate.signature));
                    ui.label(format!(
                        "fit with it: x {:.1} %, φ {:.1} %",
                        candidate.fits.fit_x, candidate.fits.fit_phi
                    ));
                },
            );
        }
    }
    commands
}

/// The fits a diagnosis step raised, in words (`fits_are`: which fits): the ledger's steps and
/// the glance.
fn raised(step: &SelectionStep, fits_are: &str) -> String {
    format!(
        "{fits_are} x {:.1} → {:.1} %, φ {:.1} → {:.1} %",
        step.before.fit_x, step.after.fit_x, step.before.fit_phi, step.after.fit_phi
    )
}

/// Height of each of the designed experiment's two plots, points.
const DESIGN_PLOT_HEIGHT: f32 = 90.0;

/// The experiment designed between two look-alike models: what to add to the command, how
/// much the models' runs then differ (and under the record's own excitation), the two runs'
/// x and φ overlaid where they differ, and the button that runs it in the simulator.
fn design_ui(
    ui: &mut egui::Ui,
    outcome: &DesignOutcome,
    busy: bool,
    shots: &Shots,
    commands: &mut Vec<MeasureCommand>,
) {
    let [first, second] = outcome.pair.effects;
    let best = &outcome.found.best;
    let e = &best.excitation;
    ui.strong(format!(
        "To tell {} from {}: add a random binary command of ±{:.3} V, each level held {:.2} s, from {:.1} s",
        first.label(),
        second.label(),
        e.amplitude_v,
        e.hold_secs,
        e.start_secs
    ));
    let own = outcome.found.own.as_ref().map_or(
        "under the record's own excitation one of them does not stay balanced".to_string(),
        |own| {
            format!(
                "under the record's own excitation {:.1} times",
                own.difference_in_noise
            )
        },
    );
    ui.label(format!(
        "The two fitted models' runs then differ by {:.1} times the sensors' noise ({own}); one fits the other at x {:.1} %, φ {:.1} %.",
        best.difference_in_noise, best.fit_between.fit_x, best.fit_between.fit_phi
    ));
    let [one, two] = &outcome.found.runs;
    let link = egui::Id::unique("design_time_axis");
    for (name, y_label, a, b) in [
        ("design_x", "x (m)", &one.position_m, &two.position_m),
        ("design_phi", "φ (rad)", &one.angle_rad, &two.angle_rad),
    ] {
        let figure = theme::small_y_axis(Plot::new(name), y_label)
            .height(DESIGN_PLOT_HEIGHT)
            .link_axis(link, [true, false])
            .legend(egui_plot::Legend::default())
            .show(ui, |plot| {
                lines::memory::signal(plot, first.label(), &one.time_secs, a)
                    .color(theme::TRUE)
                    .draw(plot);
                lines::memory::signal(plot, second.label(), &two.time_secs, b)
                    .color(theme::MEASURED)
                    .draw(plot);
            });
        snapshot::offer_png(&figure.response, shots, &format!("pendulab-{name}.png"));
    }
    if ui
        .add_enabled(!busy, egui::Button::new("Run it in the simulator"))
        .on_hover_text(format!(
            "the model with {} under this excitation and its controller",
            first.label()
        ))
        .clicked()
    {
        commands.push(MeasureCommand::DesignInSimulator);
    }
}

/// The diagnosis at a glance, for the top of the figures (visible at 1280 x 800 without
/// scrolling): what the record lacks for a fit, each effect found with the fits it raised,
/// the look-alikes a step could not tell apart, and what the model still leaves against the
/// sensors' floor ("something else is missing" or not). The ledger has the whole of it.
pub fn diagnosis_glance(ui: &mut egui::Ui, diagnosis: &Diagnosis) {
    let mut lines = Vec::new();
    for shortfall in &diagnosis.shortfalls {
        lines.push(format!("warning: {}", shortfall.words()));
    }
    if diagnosis.steps.is_empty() && diagnosis.shortfalls.is_empty() {
        lines.push("no missing effect the data show over the noise".to_string());
    }
    for step in &diagnosis.steps {
        let mut line = format!(
            "+ {}: {}",
            step.effect.label(),
            raised(step, &diagnosis.fits_are())
        );
        if let Some(strength) = diagnosis.strength(step.effect) {
            let by = if diagnosis.prediction_fit.is_some() {
                "by the prediction-error fit"
            } else {
                "by the segment fit"
            };
            line.push_str(&format!("; {:.3e} {} {by}", strength.value, strength.unit));
        }
        if !step.cannot_tell_from.is_empty() {
            let others: Vec<&str> = step.cannot_tell_from.iter().map(|e| e.label()).collect();
            line.push_str(&format!(
                "; cannot tell it from {} (the ledger designs the test)",
                others.join(", ")
            ));
        }
        lines.push(line);
    }
    if let Some(remaining) = &diagnosis.remaining {
        let verdict = if remaining.something_else {
            "something else is missing"
        } else {
            "within the sensors' reach"
        };
        lines.push(format!(
            "left: {:.1} (x), {:.1} (φ) times the sensors' floor: {verdict}",
            remaining.error_over_floor_x, remaining.error_over_floor_phi
        ));
    }
    egui::Frame::group(ui.style()).show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            ui.strong("Diagnosis");
            ui.label(lines.join("\n"));
        })
        .response
        .on_hover_text(&diagnosis.summary);
    });
}
