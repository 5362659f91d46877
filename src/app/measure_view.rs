//! The "Model vs measurement" workspace: load a run, see model and data overlaid with the fit,
//! the residual with its failing segments, the signatures, the effect ledger with its Fit
//! button and history, the diagnosis, and the mystery-cart lab. Draws [`MeasureState`] and
//! sends [`MeasureCommand`]s.

use egui_plot::{Bar, BarChart, HLine, Legend, Line, Plot, Points, Span};

use crate::effects::MYSTERY_SECRETS;
use crate::identify::generate::{mystery_hidden, MYSTERY_SEEDS};

use super::files::{pick_file, FileInbox};
use super::ledger_view;
use super::lines;
use super::measure_state::{MeasureCommand, MeasureState};
use super::snapshot::{self, Shots};
use super::theme::{self, TimeAxis};

/// The workspace's controls (left panel): loading, the ledger, the jobs, the lab.
pub fn controls_ui(
    ui: &mut egui::Ui,
    state: &MeasureState,
    mapping_text: &mut String,
    inbox: &FileInbox,
    shots: &Shots,
) -> Vec<MeasureCommand> {
    let mut commands = Vec::new();
    ui.heading("Measurement");
    if ui.button("Open a file…").clicked() {
        pick_file(inbox, ui.ctx());
    }
    ui.label(if state.record().is_some() {
        format!("loaded: {}", state.source())
    } else {
        "Drop a CSV file (t,vc,x,phi) on the window, or open a mystery cart.".into()
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("mystery carts:");
        for seed in MYSTERY_SEEDS {
            if ui
                .button(format!("#{seed}"))
                .on_hover_text("a simulated cart with a secret effect (or none)")
                .clicked()
            {
                commands.push(MeasureCommand::LoadMystery {
                    hidden: mystery_hidden(seed),
                    seed,
                });
            }
        }
        if ui
            .button("ENME403 lab cart")
            .on_hover_text(format!(
                "a real run: {}",
                super::measure_state::REAL_RUN_SOURCE
            ))
            .clicked()
        {
            super::files::fetch_real_run(inbox, ui.ctx());
        }
    });
    ui.horizontal(|ui| {
        ui.label("columns");
        ui.add(egui::TextEdit::singleline(mapping_text).hint_text("t,vc,x,phi in s, V, m, rad"))
            .on_hover_text(
                "for files with other column names or units, before opening them: \
             t=time:ms,vc=u,x=pos:mm,phi=angle:deg",
            );
        let mut rig = state.rig_name().to_string();
        egui::ComboBox::from_label("rig")
            .selected_text(rig.clone())
            .show_ui(ui, |ui| {
                for name in crate::rig::Rig::built_in_names() {
                    ui.selectable_value(&mut rig, name.to_string(), name);
                }
                let current = state.rig_name();
                if !crate::rig::Rig::built_in_names().contains(&current) {
                    ui.selectable_value(&mut rig, current.to_string(), current);
                }
            })
            .response
            .on_hover_text(
                "the rig files opened from now on are read on (a dropped .rig file is added)",
            );
        if rig != state.rig_name() {
            commands.push(MeasureCommand::SetRig(rig));
        }
    });
    if let Some(message) = state.message() {
        ui.horizontal_wrapped(|ui| {
            ui.colored_label(theme::WARNING, message);
            if ui.small_button("×").on_hover_text("dismiss").clicked() {
                commands.push(MeasureCommand::DismissMessage);
            }
        });
    }
    let Some(record) = state.record() else {
        return commands;
    };
    ui.label(format!(
        "{} samples, {:.1} s at {:.0} ms, stick {:.2} m",
        record.len(),
        record.duration_secs(),
        record.sample_time_secs * 1e3,
        record.stick_length_m
    ));
    let mut horizon = state.horizon_secs();
    if ui
        .add(egui::Slider::new(&mut horizon, 0.05..=2.0).text("horizon (s)"))
        .changed()
    {
        commands.push(MeasureCommand::SetHorizon(horizon));
    }
    if !state.curve().by_horizon.is_empty() {
        let figure = theme::small_y_axis(Plot::new("fit_by_horizon"), "fit (%)")
            .height(90.0)
            .x_axis_label("horizon (s)")
            .legend(Legend::default())
            .show(ui, |plot| {
                // Below -50 % (a free-running unstable stick) the curve is cut off.
                let line = |f: fn(&crate::identify::predict::Fits) -> f64| -> Vec<[f64; 2]> {
                    state
                        .curve()
                        .by_horizon
                        .iter()
                        .map(|(h, fits)| [*h, f(fits).max(-50.0)])
                        .collect()
                };
                plot.line(Line::new("x", line(|f| f.fit_x)).color(theme::TRUE));
                plot.line(Line::new("φ", line(|f| f.fit_phi)).color(theme::MEASURED));
            });
        snapshot::offer_png(&figure.response, shots, "pendulab-fit-by-horizon.png");
    }
    commands.extend(ledger_view::ledger_ui(ui, state, shots));
    commands.extend(super::replay_view::replay_ui(ui, state, shots));
    if state.mystery().is_some() {
        ui.separator();
        ui.heading("Mystery-cart lab");
        ui.label("Which effect does this cart have that the white box lacks?");
        ui.horizontal_wrapped(|ui| {
            if ui.button("answer: none").clicked() {
                commands.push(MeasureCommand::Guess(None));
            }
            // The effects a bundled mystery cart may hide.
            for effect in MYSTERY_SECRETS {
                if ui.button(format!("answer: {}", effect.label())).clicked() {
                    commands.push(MeasureCommand::Guess(Some(effect)));
                }
            }
        });
        if let Some(verdict) = state.lab_verdict() {
            ui.strong(verdict);
        }
    }
    ui.separator();
    commands.extend(super::cross_validation_view::cross_validation_ui(
        ui, state, inbox,
    ));
    ui.collapsing("Black boxes (chapter 5)", |ui| {
        ui.label(
            "Models of V_c to x and φ with no physics: ARX by least squares, output error \
             fitted for the horizon. They predict, but say nothing of which effect is missing.",
        );
        if ui.button("Fit ARX and OE (4, 4, 1) at 20 ms").clicked() {
            commands.push(MeasureCommand::FitBlackBox);
        }
        if let Some(black) = state.black_box() {
            ui.label(format!(
                "{:.2} s ahead: ARX x {:.1} %, φ {:.1} %; OE x {:.1} %, φ {:.1} %",
                black.horizon_secs, black.arx_fit_x, black.arx_fit_phi, black.fit_x, black.fit_phi
            ));
            if let Some(fits) = state.fits() {
                ui.weak(format!(
                    "the physical model here: x {:.1} %, φ {:.1} %",
                    fits.fit_x, fits.fit_phi
                ));
            }
        }
    });
    commands
}

/// The workspace's figures (central panel).
pub fn figures_ui(ui: &mut egui::Ui, state: &MeasureState, shots: &Shots) {
    let (Some(record), Some(prediction)) = (state.record(), state.prediction()) else {
        ui.centered_and_justified(|ui| {
            ui.heading("Model vs measurement: drop a measured run here, or open a mystery cart.");
        });
        return;
    };
    if let Some(fits) = state.fits() {
        ui.heading(format!(
            "prediction up to {:.2} s ahead:  x {:.1} %   φ {:.1} %",
            state.horizon_secs(),
            fits.fit_x,
            fits.fit_phi
        ))
        .on_hover_text(
            "each restart starts from the model's estimate with the data before it, as a real prediction",
        );
    }
    if let Some(fits) = state.segment_fits() {
        ui.label(format!(
            "segment fit over {:.2} s:  x {:.1} %   φ {:.1} %",
            state.horizon_secs(),
            fits.fit_x,
            fits.fit_phi
        ))
        .on_hover_text(
            "each segment's start fitted to its own data: how well the dynamics follow the data, not a prediction; what Fit and Diagnose minimise",
        );
    }
    if let Some(driven) = state.curve().driven_fit_phi {
        ui.label(format!(
            "angle from the measured cart over {:.2} s:  φ {driven:.1} %",
            state.horizon_secs()
        ))
        .on_hover_text(
            "the pendulum's own equation from the prediction's start states, driven by the cart's measured motion instead of the model's: not a prediction. Well above the prediction's φ: the cart's model (drive, friction, command path) is what fails; near it: the pendulum's facts, its pivot or the start state",
        );
    }
    if let Some(words) = super::cross_validation_view::judged_line(state) {
        ui.label(egui::RichText::new(words).strong());
    }
    if let Some(diagnosis) = state.diagnosis() {
        super::ledger_view::diagnosis_glance(ui, diagnosis);
    }
    let t = &record.time_secs;
    let height = (ui.available_height() / 4.2).max(70.0);
    let link = egui::Id::unique("measure_time_axis");
    // The measured and the model's position, then angle, each with the PNG's file name.
    let plots = [
        (
            "measure_x",
            "x (m)",
            [
                ("x measured", &record.position_m, theme::MEASURED),
                ("x model", &prediction.position_m, theme::TRUE),
            ],
            "pendulab-measure-x.png",
        ),
        (
            "measure_phi",
            "φ (rad)",
            [
                ("φ measured", &record.angle_rad, theme::MEASURED),
                ("φ model", &prediction.angle_rad, theme::TRUE),
            ],
            "pendulab-measure-phi.png",
        ),
    ];
    for (name, y_label, lines, png) in plots {
        let figure = theme::stacked_trace(name, ui, link, y_label, TimeAxis::Numbered, None)
            .height(height)
            .legend(Legend::default())
            .show(ui, |plot| {
                for (line_name, y, color) in lines {
                    lines::memory::signal(plot, line_name, t, y)
                        .color(color)
                        .draw(plot);
                }
            });
        snapshot::offer_png(&figure.response, shots, png);
    }
    let Some(analysis) = state.analysis() else {
        return;
    };
    let figure = theme::stacked_trace(
        "measure_residual",
        ui,
        link,
        "φ residual (rad)",
        TimeAxis::Labelled,
        None,
    )
    .height(height)
    .legend(Legend::default())
    .show(ui, |plot| {
        for segment in &analysis.phi.failing {
            plot.span(
                Span::new(
                    "outside the 99 % band",
                    segment.start_secs..=segment.end_secs,
                )
                .fill(theme::WARNING.gamma_multiply(0.25)),
            );
        }
        // The residual before the last change of the model, behind the present one, on the
        // scale of the record's first analysis: the error's fall shows at a glance.
        if let Some(ghost) = state.ghost_residual() {
            lines::memory::signal(plot, "before the last change", t, ghost)
                .color(theme::GRID)
                .draw(plot);
        }
        lines::memory::signal(plot, "φ residual", t, &analysis.phi.residual)
            .color(theme::CONTROL)
            .draw(plot);
        if let Some(scale) = state.residual_scale_rad() {
            plot.set_plot_bounds_y(-scale..=scale);
        }
        plot.hline(HLine::new("99 % band", analysis.phi.band).color(theme::GRID));
        plot.hline(HLine::new("99 % band", -analysis.phi.band).color(theme::GRID));
    });
    snapshot::offer_png(&figure.response, shots, "pendulab-measure-residual.png");
    ui.columns(4, |columns| {
        let small = (height * 0.9).max(70.0);
        let residual = &analysis.x.residual;
        scatter_ui(
            &mut columns[0],
            "signature_vc",
            "V_c (V)",
            &record.control_v,
            residual,
            small,
            shots,
        );
        scatter_ui(
            &mut columns[1],
            "signature_velocity",
            "cart velocity (m/s)",
            &analysis.cart_velocity_m_per_s,
            residual,
            small,
            shots,
        );
        let band = analysis.x.correlation_band;
        correlation_ui(
            &mut columns[2],
            "signature_autocorrelation",
            "ρ of x residual",
            Correlogram {
                values: &analysis.x.autocorrelation,
                first_lag: 0.0,
                band,
            },
            small,
            shots,
        );
        let lags = (analysis.x.input_correlation.len() / 2) as f64;
        correlation_ui(
            &mut columns[3],
            "signature_input",
            "x residual vs V_c",
            Correlogram {
                values: &analysis.x.input_correlation,
                first_lag: -lags,
                band,
            },
            small,
            shots,
        );
    });
}

/// The scatter's cell, points: about a disc's radius (`radius(1.5)`), see
/// [`lines::thin_scatter`] (kept across frames by [`lines::memory::scatter`]).
const SCATTER_CELL_POINTS: f32 = 2.0;

/// The x residual against a signal, its points thinned to those that show.
fn scatter_ui(
    ui: &mut egui::Ui,
    id: &str,
    x_label: &str,
    x: &[f64],
    residual: &[f64],
    height: f32,
    shots: &Shots,
) {
    let figure = Plot::new(id)
        .height(height)
        .x_axis_label(x_label)
        .y_axis_label("x residual (m)")
        .show(ui, |plot| {
            let size = plot.transform().frame().size() / SCATTER_CELL_POINTS;
            let cells = (size.x as usize, size.y as usize);
            let points = lines::memory::scatter(plot, x_label, x, residual, cells);
            plot.points(
                Points::new(x_label, points)
                    .radius(1.5)
                    .color(theme::CURRENT),
            );
        });
    snapshot::offer_png(&figure.response, shots, &format!("pendulab-{id}.png"));
}

/// A correlation sequence to draw: `values[k]` at lag `first_lag + k`, and the 99 % band of
/// white noise.
struct Correlogram<'a> {
    values: &'a [f64],
    first_lag: f64,
    band: f64,
}

/// Correlations as bars, with the band.
fn correlation_ui(
    ui: &mut egui::Ui,
    id: &str,
    y_label: &str,
    correlogram: Correlogram<'_>,
    height: f32,
    shots: &Shots,
) {
    let Correlogram {
        values,
        first_lag,
        band,
    } = correlogram;
    let plot = theme::narrow_x_axis(Plot::new(id), "lag (samples)").height(height);
    let figure = theme::small_y_axis(plot, y_label).show(ui, |plot| {
        let bars = values
            .iter()
            .enumerate()
            .map(|(k, r)| Bar::new(first_lag + k as f64, *r))
            .collect();
        plot.bar_chart(BarChart::new(y_label, bars).color(theme::BRANCH));
        plot.hline(HLine::new("99 %", band).color(theme::WARNING));
        plot.hline(HLine::new("99 %", -band).color(theme::WARNING));
    });
    snapshot::offer_png(&figure.response, shots, &format!("pendulab-{id}.png"));
}
