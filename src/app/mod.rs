//! The teaching app (eframe, web and native). Its panels ([`panels`], [`cart_view`],
//! [`measure_view`]) read the model's state and return what the user asked for; this shell
//! lays them out, carries out their actions ([`AppState::apply`], [`MeasureState::apply`], the
//! files) and keeps the frame's clock. The only module that imports egui.

pub mod cart_view;
pub mod cross_validation_view;
pub mod drive_view;
pub mod files;
pub mod frame_budget;
pub mod labs;
pub mod ledger_view;
pub mod lines;
pub mod measure_state;
pub mod measure_view;
pub mod panels;
pub mod replay_view;
pub mod rig_state;
pub mod snapshot;
pub mod state;
pub mod theme;
pub mod workers;

use crate::params::Params;
pub use measure_state::{MeasureCommand, MeasureState};
use panels::{Action, FileAction};
pub use panels::{LOCUS_PLOT, LQR_PLOT, RESPONSE_PLOT, TRACE_PLOTS};
pub use state::{AppCommand, AppState, Workspace};

/// The time between frames, s, while the simulation runs behind the measurement workspace and
/// nothing else changes: under the most a frame advances the simulation
/// ([`state::MAX_FRAME_SECS`], 0.1 s), so it keeps real time.
pub const BACKGROUND_FRAME_SECS: f64 = 0.08;
const _: () = assert!(BACKGROUND_FRAME_SECS < state::MAX_FRAME_SECS);

/// The time between frames, s, while the only work is a diagnosis's in its helpers and
/// nothing else moves: the progress sentence's pace. A helper that answers is handed its next
/// job at once, and the helpers ask for a frame when the diagnosis can go on (every job
/// answered) or work came back to be done here (`workers`). At the display's rate the frames
/// would take the cores the helpers work on (in headless Chromium, which rasterises in
/// software, a frame of the workspace costs about 70 ms of a core: BENCHMARKS.md).
pub const HELPERS_FRAME_SECS: f64 = 0.5;

/// Storage key of the saved configuration.
const STORAGE_KEY: &str = "pendulab-params";

/// The configuration eframe's storage keeps (local storage in the browser, a file natively),
/// as the same JSON a configuration file holds: fields missing from an older save take their
/// defaults, and a save that no longer parses or validates is ignored. JSON rather than
/// `eframe::get_value`'s RON, so that the web build does not carry a second serializer for
/// the parameters (about 180 KB of wasm; BENCHMARKS.md, "The web build").
pub fn saved_params(storage: &dyn eframe::Storage) -> Option<Params> {
    Params::from_json(&storage.get_string(STORAGE_KEY)?).ok()
}

/// Keeps `params` in eframe's storage (see [`saved_params`]); an error in words when they do
/// not serialize, and nothing is written then.
pub fn save_params(storage: &mut dyn eframe::Storage, params: &Params) -> Result<(), String> {
    let json = serde_json::to_string(params).map_err(|e| format!("configuration not kept: {e}"))?;
    storage.set_string(STORAGE_KEY, json);
    Ok(())
}

/// The app: its model, the measurement workspace's, and what only the window has (the file
/// inbox, the screenshots under way, the frame's clock).
pub struct PendulabApp {
    pub state: AppState,
    pub measure: MeasureState,
    /// The column mapping typed for dropped files (empty: the native `t,vc,x,phi`): the text
    /// field's own buffer.
    pub mapping_text: String,
    pub inbox: files::FileInbox,
    /// Figures waiting for their screenshot, to be saved as PNG.
    pub shots: snapshot::Shots,
    /// Where the desktop app saves files (the browser downloads them).
    pub save_target: files::SaveTarget,
    /// The CPU time of the previous frame's update (eframe's measure), s: what the app itself
    /// costs per frame, apart from the painting.
    pub last_update_secs: Option<f32>,
    /// The longest such time of a frame that advanced the workspace's pending work (a fit, a
    /// diagnosis, the fit-by-horizon curve), s: what the frame budget holds to.
    pub longest_working_update_secs: f32,
    /// The [`SLOWEST_KEPT`] frames with the longest of those times, longest first: where a
    /// slow frame comes from.
    pub slowest_working_updates: Vec<SlowFrame>,
    /// What the previous frame's pending work was doing, when it had any, and the time its
    /// steps took, s (replaced after each frame's drawing, so the frame budget reads the
    /// previous frame's).
    previous_frame_work: Option<(String, f32)>,
    /// The time the workspace's pending work took in this frame ([`MeasureState::tick`]), s.
    work_secs: f32,
    /// The egui context, for asking for a frame from outside one (the web hooks).
    pub egui_ctx: Option<egui::Context>,
    last_frame_secs: Option<f64>,
    /// Whether the app's fonts ([`theme::fonts`]) are in the context.
    fonts_installed: bool,
}

impl PendulabApp {
    /// The app with a configuration.
    pub fn with_params(params: Params) -> Self {
        Self {
            state: AppState::new(params),
            measure: MeasureState::default(),
            mapping_text: String::new(),
            inbox: files::FileInbox::default(),
            shots: snapshot::Shots::default(),
            save_target: files::SaveTarget::default(),
            last_update_secs: None,
            longest_working_update_secs: 0.0,
            slowest_working_updates: Vec::new(),
            previous_frame_work: None,
            work_secs: 0.0,
            egui_ctx: None,
            last_frame_secs: None,
            fonts_installed: false,
        }
    }

    /// The app as eframe creates it, restoring the saved configuration when there is one.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let params = cc.storage.and_then(saved_params).unwrap_or_default();
        let mut app = Self::with_params(params);
        app.egui_ctx = Some(cc.egui_ctx.clone());
        let ctx = cc.egui_ctx.clone();
        app.measure.set_wake(move || ctx.request_repaint());
        app
    }

    /// Carries out the actions a panel returned, in order.
    pub fn act(&mut self, ctx: &egui::Context, actions: impl IntoIterator<Item = Action>) {
        for action in actions {
            match action {
                Action::App(command) => self.state.apply(command),
                Action::File(file) => self.file(ctx, file),
            }
        }
    }

    /// One frame: advance the simulation by the frame's time, handle keys, draw everything.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        if !self.fonts_installed {
            // Before any text of the first frame, so that they apply at once.
            ui.ctx().set_fonts(theme::fonts());
            self.fonts_installed = true;
        }
        let ctx = ui.ctx().clone();
        let now = ui.input(|i| i.time);
        if let Some(last) = self.last_frame_secs {
            self.state.advance(now - last);
        }
        self.last_frame_secs = Some(now);
        self.act(&ctx, panels::help::keys(ui));
        theme::apply(&ctx, self.state.lecture_mode());
        self.measurement_frame(ui);
        if self.state.workspace() == Workspace::Measurement {
            self.measure.ready_helpers();
        }

        let side = theme::unfilled(egui::Frame::side_top_panel(ui.style()));
        let mut actions = Vec::new();
        egui::Panel::top("run_bar").frame(side).show(ui, |ui| {
            actions = panels::run_bar::run_bar_ui(ui, &self.state)
        });
        self.act(&ctx, actions);
        if self.state.workspace() == Workspace::Measurement {
            let mut commands = Vec::new();
            side_panel(egui::Panel::left("measure_controls"), side, 330.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    commands = measure_view::controls_ui(
                        ui,
                        &self.measure,
                        &mut self.mapping_text,
                        &self.inbox,
                        &self.shots,
                    );
                });
            });
            for command in commands {
                self.measure.apply(command);
            }
            if let Some(model) = self.measure.take_for_simulator() {
                let choice = rig_state::RigChoice {
                    name: model.name,
                    rig: model.rig,
                };
                self.state.apply(AppCommand::UseModel {
                    choice: Box::new(choice),
                    params: Box::new(model.params),
                    keep_controller: !model.with_record_controller,
                });
                self.state
                    .apply(AppCommand::SetWorkspace(Workspace::Simulator));
            }
            if let Some((name, json)) = self.measure.take_model_file() {
                let outcome = files::save_file(
                    &self.save_target,
                    &name,
                    "application/json",
                    json.as_bytes(),
                );
                self.state
                    .apply(AppCommand::Report(outcome.unwrap_or_else(|e| e)));
            }
            egui::CentralPanel::default()
                .frame(theme::unfilled(egui::Frame::central_panel(ui.style())))
                .show(ui, |ui| {
                    measure_view::figures_ui(ui, &self.measure, &self.shots)
                });
        } else if !self.state.lecture_mode() {
            let mut actions = Vec::new();
            side_panel(egui::Panel::left("tuning"), side, 300.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    actions = panels::tuning::tuning_ui(ui, &self.state)
                });
            });
            self.act(&ctx, actions);
            self.state.prepare_analysis();
            let mut actions = Vec::new();
            side_panel(egui::Panel::right("analysis"), side, 360.0).show(ui, |ui| {
                actions = panels::locus::analysis_ui(ui, &self.state, &self.shots)
            });
            self.act(&ctx, actions);
        }
        if self.state.workspace() == Workspace::Simulator {
            let actions = panels::lecture::simulator_ui(ui, &self.state, &self.shots);
            self.act(&ctx, actions);
        }
        panels::help::help_window(ui, &self.state);
        let actions = panels::rig::rig_window(ui, &self.state);
        self.act(&ctx, actions);
        let playing = self.state.is_playing();
        let simulating = playing && self.state.workspace() == Workspace::Simulator;
        let only_helpers_work = self.measure.waits_only_for_helpers();
        if simulating || (self.measure.has_pending_work() && !only_helpers_work) {
            ctx.request_repaint();
        } else if only_helpers_work {
            // Only often enough to take in what the helpers send back, leaving them the cores
            // (input still draws a frame at once).
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(HELPERS_FRAME_SECS));
        } else if playing {
            // The measurement workspace is still: the simulation runs on behind it (and the
            // run bar's clock with it) at a few frames a second, not at the display's rate.
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(BACKGROUND_FRAME_SECS));
        }
    }

    /// Files that arrived, and one step of a running fit or diagnosis, each frame.
    fn measurement_frame(&mut self, ui: &egui::Ui) {
        self.inbox.receive_dropped(ui);
        for arrived in self.inbox.take() {
            match arrived {
                // The bundled real run, fetched (`files::fetch_real_run`), on its rig.
                Ok((name, text)) if name == files::REAL_RUN_FILE => {
                    self.measure.apply(MeasureCommand::LoadRealRun(text));
                    self.state
                        .apply(AppCommand::SetWorkspace(Workspace::Measurement));
                }
                // A saved model (as "Save model" and `pendulab fit --save` write it) is
                // judged on the workspace's record.
                Ok((name, text))
                    if name.to_ascii_lowercase().ends_with(".json")
                        && crate::identify::saved::SavedModel::is_saved_model(&text) =>
                {
                    self.measure.apply(MeasureCommand::LoadModel { name, text });
                    self.state
                        .apply(AppCommand::SetWorkspace(Workspace::Measurement));
                }
                // A configuration (as "Save configuration" writes it) goes to the simulator.
                Ok((name, text)) if name.to_ascii_lowercase().ends_with(".json") => {
                    match Params::from_json(&text) {
                        Ok(params) => {
                            self.state.apply(AppCommand::SetParams(Box::new(params)));
                            self.state
                                .apply(AppCommand::SetWorkspace(Workspace::Simulator));
                        }
                        Err(error) => self
                            .state
                            .apply(AppCommand::Report(format!("{name} not loaded: {error}"))),
                    }
                }
                // A rig file runs the simulator on its cart, and the measurement files opened
                // next are read on it; the workspace shown stays.
                Ok((name, text)) if name.to_ascii_lowercase().ends_with(".rig") => {
                    match crate::rig::Rig::parse(&text, crate::rig::Origin::RigFile) {
                        Ok(rig) => {
                            self.measure.apply(MeasureCommand::UseRig {
                                name: name.clone(),
                                rig: Box::new(rig.clone()),
                            });
                            let choice = rig_state::RigChoice { name, rig };
                            self.state.apply(AppCommand::UseRig(Box::new(choice)));
                        }
                        Err(error) => self
                            .state
                            .apply(AppCommand::Report(format!("{name} not loaded: {error}"))),
                    }
                }
                // A measurement, read with the column mapping typed (parsed only when a file
                // arrives); a mapping that does not parse refuses the file and keeps the
                // record that was loaded.
                Ok((name, text)) => {
                    match crate::measurement::ColumnMapping::parse(&self.mapping_text) {
                        Ok(mapping) => self.measure.apply(MeasureCommand::LoadCsv {
                            name,
                            text,
                            mapping,
                        }),
                        Err(error) => self.measure.apply(MeasureCommand::Report(format!(
                            "{name} not loaded: columns: {error}"
                        ))),
                    }
                    self.state
                        .apply(AppCommand::SetWorkspace(Workspace::Measurement));
                }
                Err(message) => self.measure.apply(MeasureCommand::Report(message)),
            }
        }
        // The previous frame's interval and the app's CPU time in it set this frame's budget.
        let interval_secs = f64::from(ui.input(|i| i.unstable_dt));
        let budget_secs = frame_budget::frame_budget_secs(
            interval_secs,
            self.last_update_secs.map(f64::from),
            self.previous_frame_work
                .as_ref()
                .map(|(_, work_secs)| f64::from(*work_secs)),
        );
        let work_started = web_time::Instant::now();
        self.measure.tick(budget_secs);
        self.work_secs = work_started.elapsed().as_secs_f32();
        for file in self.shots.take_files() {
            let result = file.and_then(|(name, bytes)| {
                files::save_file(&self.save_target, &name, "image/png", &bytes)
            });
            self.state
                .apply(AppCommand::Report(result.unwrap_or_else(|e| e)));
        }
    }

    /// Asks for a screenshot of the whole window, saved as `pendulab-window.png` when it
    /// arrives (File → Save window, and the browser test's hook).
    pub fn save_window_png(&self, ctx: &egui::Context) {
        self.shots
            .request(ctx, "pendulab-window.png", ctx.content_rect());
    }

    /// Does what the file menu asked: opens the picker, saves, or copies the link, and says
    /// how it went on the status line. A configuration or trace that cannot be serialized is
    /// an error there, and no empty file is written.
    fn file(&mut self, ctx: &egui::Context, action: FileAction) {
        let params = self.state.params();
        let outcome = match action {
            FileAction::Open => {
                files::pick_file(&self.inbox, ctx);
                return;
            }
            FileAction::SaveWindow => {
                self.save_window_png(ctx);
                return;
            }
            FileAction::SaveConfiguration => serde_json::to_string_pretty(params)
                .map_err(|e| format!("configuration not saved: {e}"))
                .and_then(|json| {
                    files::save_file(
                        &self.save_target,
                        "pendulab-config.json",
                        "application/json",
                        json.as_bytes(),
                    )
                }),
            FileAction::SaveTrace => {
                let trace: Vec<_> = self.state.trace().iter().cloned().collect();
                let mut text = Vec::new();
                crate::measurement::trace_csv(&mut text, params, &trace)
                    .map_err(|e| format!("trace not saved: {e}"))
                    .and_then(|()| {
                        files::save_file(&self.save_target, "pendulab-trace.csv", "text/csv", &text)
                    })
            }
            FileAction::SaveRig => files::save_file(
                &self.save_target,
                &format!("{}.rig", self.state.rig().name.trim_end_matches(".rig")),
                "text/plain",
                self.state.rig().rig.to_text().as_bytes(),
            ),
            FileAction::CopyLink => files::share_query(params).map(|query| {
                let link = page_url().map_or(query.clone(), |base| format!("{base}{query}"));
                ctx.copy_text(link);
                "link copied".to_string()
            }),
        };
        self.state
            .apply(AppCommand::Report(outcome.unwrap_or_else(|e| e)));
    }
}

/// A resizable side panel of `default_size` points with the sides' frame.
fn side_panel(panel: egui::Panel, frame: egui::Frame, default_size: f32) -> egui::Panel {
    panel
        .frame(frame)
        .resizable(true)
        .default_size(default_size)
}

/// The page's address without its query, in the browser.
fn page_url() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        let location = web_sys::window()?.location();
        Some(format!(
            "{}{}",
            location.origin().ok()?,
            location.pathname().ok()?
        ))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        None
    }
}

/// How many of the slowest working frames the app keeps.
pub const SLOWEST_KEPT: usize = 5;

/// A frame that advanced the workspace's pending work, as the app keeps its slowest.
#[derive(Clone, Debug, PartialEq)]
pub struct SlowFrame {
    /// The app's CPU time in the frame (eframe's `cpu_usage`), s.
    pub update_secs: f32,
    /// Of that, the time the pending work's steps took ([`MeasureState::tick`]), s; the rest
    /// is the frame's drawing (layout, tessellation and, in the browser, painting).
    pub work_secs: f32,
    /// What the work was doing when the frame began (the job's progress in words).
    pub work: String,
}

/// Puts `frame` into `slowest`, longest update first, keeping [`SLOWEST_KEPT`].
fn keep_slowest(slowest: &mut Vec<SlowFrame>, frame: SlowFrame) {
    let at = slowest.partition_point(|kept| kept.update_secs >= frame.update_secs);
    if at < SLOWEST_KEPT {
        slowest.insert(at, frame);
        slowest.truncate(SLOWEST_KEPT);
    }
}

impl eframe::App for PendulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.last_update_secs = frame.info().cpu_usage;
        if let (Some((work, work_secs)), Some(update_secs)) =
            (&self.previous_frame_work, self.last_update_secs)
        {
            self.longest_working_update_secs = self.longest_working_update_secs.max(update_secs);
            let frame = SlowFrame {
                update_secs,
                work_secs: *work_secs,
                work: work.clone(),
            };
            keep_slowest(&mut self.slowest_working_updates, frame);
        }
        let work = self.measure.has_pending_work().then(|| {
            self.measure.progress().map_or_else(
                || "the fit-by-horizon curve".to_string(),
                |(words, _)| words,
            )
        });
        self.work_secs = 0.0;
        self.show(ui);
        self.previous_frame_work = work.map(|work| (work, self.work_secs));
    }

    /// The panels' fill: the panels themselves paint none (`theme::unfilled`).
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if let Err(message) = save_params(storage, self.state.params()) {
            self.state.apply(AppCommand::Report(message));
        }
    }

    /// Lets the web hooks of `pendulab-app` read the app (`WebRunner::app_mut`).
    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slowest_working_frames_are_kept_longest_first() {
        let mut slowest = Vec::new();
        for (i, secs) in [0.010_f32, 0.030, 0.005, 0.050, 0.020, 0.040, 0.001, 0.030]
            .into_iter()
            .enumerate()
        {
            let frame = SlowFrame {
                update_secs: secs,
                work_secs: secs / 2.0,
                work: format!("frame {i}"),
            };
            keep_slowest(&mut slowest, frame);
        }
        let kept: Vec<(f32, &str)> = slowest
            .iter()
            .map(|f| (f.update_secs, f.work.as_str()))
            .collect();
        assert_eq!(
            kept,
            [
                (0.050, "frame 3"),
                (0.040, "frame 5"),
                (0.030, "frame 1"),
                (0.030, "frame 7"),
                (0.020, "frame 4"),
            ]
        );
    }
}
