//! The teaching app (eframe, web and native). It draws the model's state and sends
//! [`AppCommand`]s; [`state::AppState`] applies them. The only module that imports egui.

pub mod cart_view;
pub mod drive_view;
pub mod files;
pub mod labs;
pub mod lines;
pub mod measure_state;
pub mod measure_view;
pub mod snapshot;
pub mod state;
pub mod theme;

use egui_plot::{Legend, Plot, PlotPoints, PlotTransform, Points};

use crate::analysis::rlocus::LocusParam;
use crate::control::ControllerMode;
use crate::effects::{EffectId, SPECS};
use crate::params::{Params, StickMaterial, StickParams};
use crate::presets;
pub use measure_state::{MeasureCommand, MeasureState};
pub use state::{AppCommand, AppState};
use theme::TimeAxis;

/// The app's two workspaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workspace {
    /// The simulated cart, its tuning, traces and root locus.
    Simulator,
    /// A measured run against the model.
    Measurement,
}

/// The ids (`egui::Id::unique` of these) of the simulator's three trace plots, top to bottom:
/// angle, position, and control voltage with motor current. egui_plot keeps each plot's
/// bounds and screen frame under its id (`egui_plot::PlotMemory`), where tests read them.
pub const TRACE_PLOTS: [&str; 3] = ["angle_trace", "position_trace", "drive_trace"];

/// The root-locus plot's name; egui_plot keeps its memory under `egui::Id::unique` of it.
pub const LOCUS_PLOT: &str = "root_locus";

/// The time between frames, s, while the simulation runs behind the measurement workspace and
/// nothing else changes: under the most a frame advances the simulation
/// ([`state::MAX_FRAME_SECS`], 0.1 s), so it keeps real time.
pub const BACKGROUND_FRAME_SECS: f64 = 0.08;
const _: () = assert!(BACKGROUND_FRAME_SECS < state::MAX_FRAME_SECS);

/// The LQR pole plot's name, as [`LOCUS_PLOT`].
pub const LQR_PLOT: &str = "lqr_locus";

/// The closed-loop response plot's name; its memory is under `egui::Id::unique` of it.
pub const RESPONSE_PLOT: &str = "closed_loop_response";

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

/// Keeps `params` in eframe's storage (see [`saved_params`]).
pub fn save_params(storage: &mut dyn eframe::Storage, params: &Params) {
    if let Ok(json) = serde_json::to_string(params) {
        storage.set_string(STORAGE_KEY, json);
    }
}

/// The app: its model and the few settings that are only about the view.
pub struct PendulabApp {
    pub state: AppState,
    pub workspace: Workspace,
    pub measure: MeasureState,
    /// The column mapping typed for dropped files (empty: the native `t,vc,x,phi`).
    pub mapping_text: String,
    pub inbox: measure_view::FileInbox,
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
    /// Whether the previous frame advanced pending work.
    previous_frame_worked: bool,
    /// The lab exercise in progress.
    pub lab: Option<labs::Lab>,
    /// The egui context, for asking for a frame from outside one (the web hooks).
    pub egui_ctx: Option<egui::Context>,
    pub lecture_mode: bool,
    pub show_help: bool,
    /// The time under the pointer on a paused trace (the previous frame's), whose cart and
    /// stick the cart view draws faded beside the live ones.
    recalled_time_secs: Option<f64>,
    last_frame_secs: Option<f64>,
    /// Whether the app's fonts ([`theme::fonts`]) are in the context.
    fonts_installed: bool,
}

impl PendulabApp {
    /// The app with a configuration.
    pub fn with_params(params: Params) -> Self {
        Self {
            state: AppState::new(params),
            workspace: Workspace::Simulator,
            measure: MeasureState::default(),
            mapping_text: String::new(),
            inbox: measure_view::FileInbox::default(),
            shots: snapshot::Shots::default(),
            save_target: files::SaveTarget::default(),
            last_update_secs: None,
            longest_working_update_secs: 0.0,
            previous_frame_worked: false,
            egui_ctx: None,
            lab: None,
            lecture_mode: false,
            show_help: false,
            recalled_time_secs: None,
            last_frame_secs: None,
            fonts_installed: false,
        }
    }

    /// The app as eframe creates it, restoring the saved configuration when there is one.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let params = cc.storage.and_then(saved_params).unwrap_or_default();
        let mut app = Self::with_params(params);
        app.egui_ctx = Some(cc.egui_ctx.clone());
        app
    }

    /// One frame: advance the simulation by the frame's time, handle keys, draw everything.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        if !self.fonts_installed {
            // Before any text of the first frame, so that they apply at once.
            ui.ctx().set_fonts(theme::fonts());
            self.fonts_installed = true;
        }
        let now = ui.input(|i| i.time);
        if let Some(last) = self.last_frame_secs {
            self.state.advance(now - last);
        }
        self.last_frame_secs = Some(now);
        self.keys(ui);
        theme::apply(ui.ctx(), self.lecture_mode);
        self.measurement_frame(ui);

        let side = theme::unfilled(egui::Frame::side_top_panel(ui.style()));
        egui::Panel::top("run_bar")
            .frame(side)
            .show(ui, |ui| self.run_bar_ui(ui));
        if self.workspace == Workspace::Measurement {
            egui::Panel::left("measure_controls")
                .frame(side)
                .resizable(true)
                .default_size(330.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        measure_view::controls_ui(
                            ui,
                            &mut self.measure,
                            &mut self.mapping_text,
                            &self.inbox,
                            &self.shots,
                        );
                    });
                });
            egui::CentralPanel::default()
                .frame(theme::unfilled(egui::Frame::central_panel(ui.style())))
                .show(ui, |ui| {
                    measure_view::figures_ui(ui, &self.measure, &self.shots)
                });
        } else if !self.lecture_mode {
            egui::Panel::left("tuning")
                .frame(side)
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| self.tuning_ui(ui));
                });
            egui::Panel::right("analysis")
                .frame(side)
                .resizable(true)
                .default_size(360.0)
                .show(ui, |ui| self.locus_ui(ui));
        }
        if self.workspace == Workspace::Simulator {
            self.simulator_central(ui);
        }
        self.help_window(ui);
        let simulating = self.state.playing && self.workspace == Workspace::Simulator;
        if simulating || self.measure.has_pending_work() {
            ui.ctx().request_repaint();
        } else if self.state.playing {
            // The measurement workspace is still: the simulation runs on behind it (and the
            // run bar's clock with it) at a few frames a second, not at the display's rate.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_secs_f64(BACKGROUND_FRAME_SECS));
        }
    }

    /// Files that arrived, and one step of a running fit or diagnosis, each frame.
    fn measurement_frame(&mut self, ui: &egui::Ui) {
        self.inbox.receive_dropped(ui);
        for arrived in self.inbox.take() {
            match arrived {
                // A configuration (as "Save configuration" writes it) goes to the simulator.
                Ok((name, text)) if name.to_ascii_lowercase().ends_with(".json") => {
                    match Params::from_json(&text) {
                        Ok(params) => {
                            self.state.apply(AppCommand::SetParams(Box::new(params)));
                            self.workspace = Workspace::Simulator;
                        }
                        Err(error) => {
                            self.state.message = Some(format!("{name} not loaded: {error}"));
                        }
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
                        Err(error) => {
                            self.measure.message =
                                Some(format!("{name} not loaded: columns: {error}"));
                        }
                    }
                    self.workspace = Workspace::Measurement;
                }
                Err(message) => self.measure.message = Some(message),
            }
        }
        // The previous frame's interval and the app's CPU time in it set this frame's budget.
        let interval_secs = f64::from(ui.input(|i| i.unstable_dt));
        let budget_secs =
            measure_state::frame_budget_secs(interval_secs, self.last_update_secs.map(f64::from));
        self.measure.tick(budget_secs);
        for file in self.shots.take_files() {
            let result = file.and_then(|(name, bytes)| {
                files::save_file(&self.save_target, &name, "image/png", &bytes)
            });
            self.state.message = Some(result.unwrap_or_else(|e| e));
        }
    }

    fn simulator_central(&mut self, ui: &mut egui::Ui) {
        let frame = theme::unfilled(egui::Frame::central_panel(ui.style()));
        egui::CentralPanel::default().frame(frame).show(ui, |ui| {
            if self.lecture_mode {
                // The lecture's full-screen canvas is wide: the cart beside the traces, each
                // the full height (under each other, the large type left the traces a few
                // rows each and the cart was as small as the height allowed).
                ui.columns(2, |columns| {
                    if let [cart, traces] = columns {
                        self.cart_ui(cart);
                        self.traces_ui(traces);
                    }
                });
            } else {
                let height = ui.available_height();
                ui.allocate_ui(egui::vec2(ui.available_width(), height * 0.45), |ui| {
                    self.cart_ui(ui);
                });
                self.traces_ui(ui);
            }
        });
    }

    fn cart_ui(&mut self, ui: &mut egui::Ui) {
        let recalled = self
            .recalled_time_secs
            .and_then(|t| state::sample_near(&self.state.trace, t));
        if let Some(command) = cart_view::cart_ui(ui, &self.state, recalled) {
            self.state.apply(command);
        }
    }

    fn help_window(&mut self, ui: &mut egui::Ui) {
        if self.show_help {
            egui::Window::new("Keyboard shortcuts")
                .collapsible(false)
                .show(ui.ctx(), |ui| {
                    // A grid, not padded text: the proportional font does not line up spaces.
                    egui::Grid::new("shortcuts")
                        .num_columns(2)
                        .spacing([24.0, 6.0])
                        .show(ui, |ui| {
                            for (key, what) in [
                                ("Space", "play / pause"),
                                ("S", "one sample"),
                                ("R", "reset"),
                                ("← →", "nudge the stick"),
                                ("L", "lecture mode"),
                                ("?", "this help"),
                            ] {
                                ui.label(egui::RichText::new(key).strong());
                                ui.label(what);
                                ui.end_row();
                            }
                        });
                });
        }
    }

    fn keys(&mut self, ui: &egui::Ui) {
        let pressed = |key| ui.input(|i| i.key_pressed(key));
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        if pressed(egui::Key::Space) {
            self.state.apply(AppCommand::TogglePlay);
        }
        if pressed(egui::Key::S) {
            self.state.apply(AppCommand::Step);
        }
        if pressed(egui::Key::R) {
            self.state.apply(AppCommand::Reset);
        }
        if pressed(egui::Key::ArrowRight) {
            self.state.apply(AppCommand::Nudge(0.15));
        }
        if pressed(egui::Key::ArrowLeft) {
            self.state.apply(AppCommand::Nudge(-0.15));
        }
        if pressed(egui::Key::L) {
            self.lecture_mode = !self.lecture_mode;
        }
        if ui.input(|i| {
            i.events
                .iter()
                .any(|e| matches!(e, egui::Event::Text(t) if t == "?"))
        }) {
            self.show_help = !self.show_help;
        }
    }

    fn run_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.selectable_value(&mut self.workspace, Workspace::Simulator, "Simulator");
            ui.selectable_value(
                &mut self.workspace,
                Workspace::Measurement,
                "Model vs measurement",
            );
            ui.separator();
            let play_label = if self.state.playing { "Pause" } else { "Play" };
            if ui.button(play_label).clicked() {
                self.state.apply(AppCommand::TogglePlay);
            }
            if ui.button("Step").clicked() {
                self.state.apply(AppCommand::Step);
            }
            if ui.button("Reset").clicked() {
                self.state.apply(AppCommand::Reset);
            }
            if ui.button("Nudge").clicked() {
                self.state.apply(AppCommand::Nudge(0.15));
            }
            let mut speed = self.state.speed;
            // The slider, its value and its label are one widget, which the wrapping row does
            // not break: where it would not fit (lecture mode's large type on a 1024-point
            // wide window), it starts the next row instead of losing its label at the edge.
            let label_pt = ui
                .painter()
                .layout_no_wrap(
                    "speed".to_owned(),
                    egui::TextStyle::Body.resolve(ui.style()),
                    egui::Color32::PLACEHOLDER,
                )
                .size()
                .x;
            let spacing = ui.spacing();
            let speed_pt = spacing.slider_width
                + spacing.interact_size.x
                + label_pt
                + 3.0 * spacing.item_spacing.x;
            if ui.available_size_before_wrap().x < speed_pt {
                ui.end_row();
            }
            if ui
                .add(
                    egui::Slider::new(&mut speed, 0.1..=10.0)
                        .logarithmic(true)
                        .text("speed"),
                )
                .changed()
            {
                self.state.apply(AppCommand::SetSpeed(speed));
            }
            let current = self.state.preset.clone().unwrap_or_else(|| "custom".into());
            egui::ComboBox::from_label("preset")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for preset in presets::all() {
                        if ui
                            .selectable_label(
                                self.state.preset.as_deref() == Some(preset.name),
                                preset.name,
                            )
                            .on_hover_text(preset.reproduces)
                            .clicked()
                        {
                            self.state.apply(AppCommand::LoadPreset(preset.name.into()));
                        }
                    }
                });
            self.files_ui(ui);
            ui.checkbox(&mut self.lecture_mode, "Lecture mode");
            if ui.button("?").clicked() {
                self.show_help = !self.show_help;
            }
            ui.separator();
            let status = self.state.simulation.status();
            let t = self.state.simulation.time_secs();
            // Whole, never broken over two rows ("left the track at 3.78" and "s").
            ui.add(egui::Label::new(format!("t = {t:.2} s")).extend());
            let status_text = egui::RichText::new(status.to_string());
            let status_text = if status.is_running() {
                status_text
            } else {
                status_text.strong().color(theme::WARNING)
            };
            ui.add(egui::Label::new(status_text).extend());
            if let Some(message) = &self.state.message {
                ui.colored_label(theme::WARNING, message);
            }
        });
    }

    /// Asks for a screenshot of the whole window, saved as `pendulab-window.png` when it
    /// arrives (File → Save window, and the browser test's hook).
    pub fn save_window_png(&self, ctx: &egui::Context) {
        self.shots
            .request(ctx, "pendulab-window.png", ctx.content_rect());
    }

    /// Keeping and sharing work: the configuration as JSON, a link, the trace as CSV.
    fn files_ui(&mut self, ui: &mut egui::Ui) {
        ui.menu_button("File", |ui| {
            if ui.button("Open…").clicked() {
                measure_view::pick_file(&self.inbox, ui.ctx());
            }
            ui.separator();
            if ui.button("Save configuration (JSON)").clicked() {
                let json = serde_json::to_string_pretty(self.state.params()).unwrap_or_default();
                let result = files::save_file(
                    &self.save_target,
                    "pendulab-config.json",
                    "application/json",
                    json.as_bytes(),
                );
                self.state.message = Some(result.unwrap_or_else(|e| e));
            }
            if ui.button("Save trace (CSV)").clicked() {
                let trace: Vec<_> = self.state.trace.iter().cloned().collect();
                let mut text = Vec::new();
                let result = crate::measurement::trace_csv(&mut text, self.state.params(), &trace)
                    .map_err(|e| e.to_string())
                    .and_then(|()| {
                        files::save_file(&self.save_target, "pendulab-trace.csv", "text/csv", &text)
                    });
                self.state.message = Some(result.unwrap_or_else(|e| e));
            }
            if ui
                .button("Save window (PNG)")
                .on_hover_text("right-click a plot to save only that plot")
                .clicked()
            {
                ui.close();
                self.save_window_png(ui.ctx());
            }
            if ui.button("Copy link to this configuration").clicked() {
                let query = files::share_query(self.state.params());
                let link = page_url().map_or(query.clone(), |base| format!("{base}{query}"));
                ui.ctx().copy_text(link);
                self.state.message = Some("link copied".into());
            }
        })
        .response
        .on_hover_text(
            "drop a measurement (.csv) or a saved configuration (.json) on the window to load it",
        );
    }

    fn labs_ui(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Labs")
            .default_open(self.lab.is_some())
            .show(ui, |ui| {
                for lab in labs::Lab::ALL {
                    if ui
                        .selectable_label(self.lab == Some(lab), lab.title())
                        .clicked()
                    {
                        self.lab = Some(lab);
                        self.state
                            .apply(AppCommand::LoadParams(Box::new(lab.setup())));
                    }
                }
                if let Some(lab) = self.lab {
                    ui.label(lab.instructions());
                    let progress = labs::check(lab, &self.state);
                    if progress.done {
                        ui.colored_label(
                            theme::CONTROL,
                            format!("Goal reached: {}", progress.status),
                        );
                    } else {
                        ui.label(format!("goal: {}", progress.status));
                    }
                    if ui.button("Leave the lab").clicked() {
                        self.lab = None;
                    }
                }
            });
    }

    fn tuning_ui(&mut self, ui: &mut egui::Ui) {
        self.labs_ui(ui);
        let mut params = self.state.params().clone();
        let before = params.clone();
        ui.heading("Controller");
        egui::ComboBox::from_label("mode")
            .selected_text(mode_label(params.controller.mode))
            .show_ui(ui, |ui| {
                for mode in [
                    ControllerMode::Pid,
                    ControllerMode::PidPosition,
                    ControllerMode::ZeroShift,
                    ControllerMode::Lqr,
                    ControllerMode::Off,
                ] {
                    ui.selectable_value(&mut params.controller.mode, mode, mode_label(mode));
                }
            });
        let c = &mut params.controller;
        // Only the gains the chosen law uses (control::Controller::output).
        if matches!(
            c.mode,
            ControllerMode::Pid | ControllerMode::PidPosition | ControllerMode::ZeroShift
        ) {
            ui.add(egui::Slider::new(&mut c.pid.kp_v_per_rad, 0.0..=80.0).text("kp (V/rad)"));
            ui.add(
                egui::Slider::new(&mut c.pid.ki_v_per_rad_secs, 0.0..=20.0).text("ki (V/(rad s))"),
            );
            ui.add(egui::Slider::new(&mut c.pid.kd_v_secs_per_rad, 0.0..=8.0).text("kd (V s/rad)"));
        }
        match c.mode {
            ControllerMode::PidPosition => {
                ui.add(egui::Slider::new(&mut c.position.kx_v_per_m, 0.0..=6.0).text("kx (V/m)"));
                ui.add(
                    egui::Slider::new(&mut c.position.kxd_v_secs_per_m, 0.0..=6.0)
                        .text("kxd (V s/m)"),
                );
            }
            ControllerMode::ZeroShift => {
                let z = &mut c.zero_shift;
                ui.add(
                    egui::Slider::new(&mut z.gain_rad_per_m, 0.0..=0.3).text("zero shift (rad/m)"),
                );
                ui.add(
                    egui::Slider::new(&mut z.velocity_gain_rad_secs_per_m, 0.0..=0.3)
                        .text("zero shift by velocity (rad s/m)"),
                );
                ui.add(
                    egui::Slider::new(&mut z.max_shift_rad, 0.0..=0.2).text("largest shift (rad)"),
                );
            }
            ControllerMode::Lqr => {
                // The cost weights span decades: logarithmic sliders.
                let l = &mut c.lqr;
                for (weight, range, text) in [
                    (
                        &mut l.position_weight_per_m2,
                        0.1..=1000.0,
                        "position weight (1/m²)",
                    ),
                    (
                        &mut l.angle_weight_per_rad2,
                        1.0..=10_000.0,
                        "angle weight (1/rad²)",
                    ),
                    (
                        &mut l.voltage_weight_per_v2,
                        0.01..=100.0,
                        "voltage weight (1/V²)",
                    ),
                ] {
                    let slider = egui::Slider::new(weight, range).logarithmic(true);
                    ui.add(slider.max_decimals(2).text(text));
                }
                // Zero by default, so linear.
                ui.add(
                    egui::Slider::new(&mut l.velocity_weight, 0.0..=50.0)
                        .text("velocity weight (s²/m²)"),
                );
                ui.add(
                    egui::Slider::new(&mut l.angular_velocity_weight, 0.0..=50.0)
                        .text("angular velocity weight (s²/rad²)"),
                );
                ui.add(
                    egui::Slider::new(&mut l.velocity_filter_secs, 0.0..=0.2)
                        .text("velocity filter (s)"),
                );
                if let Some(k) = self.state.simulation.controller().lqr_gain() {
                    ui.label(format!(
                        "gain K of u = -K (x, v, φ, ω):\n{:.2} V/m, {:.2} V s/m, {:.1} V/rad, {:.2} V s/rad",
                        k[0], k[1], k[2], k[3]
                    ));
                }
            }
            ControllerMode::Off => {
                ui.weak("no control: the voltage is the excitation alone");
            }
            ControllerMode::Pid => {}
        }
        ui.checkbox(
            &mut c.dead_zone_compensation.enabled,
            "dead-zone compensation",
        );
        ui.checkbox(&mut c.auto_zero.enabled, "automatic zero adjustment");

        ui.separator();
        ui.heading("Stick and cart");
        let mut length_m = params.stick.length_m;
        let per_m = params.stick.mass_kg / params.stick.length_m;
        let mut material = if (per_m - StickMaterial::Brass.mass_per_length_kg_per_m()).abs() < 1e-9
        {
            StickMaterial::Brass
        } else {
            StickMaterial::Aluminium
        };
        let length_changed = ui
            .add(egui::Slider::new(&mut length_m, 0.3..=1.5).text("stick length (m)"))
            .changed();
        let material_changed = ui
            .horizontal(|ui| {
                ui.radio_value(&mut material, StickMaterial::Aluminium, "aluminium")
                    .changed()
                    | ui.radio_value(&mut material, StickMaterial::Brass, "brass")
                        .changed()
            })
            .inner;
        if length_changed || material_changed {
            let fall = params.stick.fall_angle_rad;
            params.stick = StickParams::of(material, length_m);
            params.stick.fall_angle_rad = fall;
        }
        ui.add(egui::Slider::new(&mut params.cart.mass_kg, 0.2..=1.5).text("cart mass (kg)"));

        ui.separator();
        ui.heading("Effects");
        for effect in EffectId::ALL {
            let mut enabled = params.effects.is_enabled(effect);
            if ui
                .checkbox(&mut enabled, effect.label())
                .on_hover_text(effect.physics_with_id())
                .changed()
            {
                params.effects.set_enabled(effect, enabled);
            }
        }
        // Each effect's sliders as its specification gives them; a slider's write keeps the
        // effect valid (the sliding friction at most the static, say).
        let e = &mut params.effects;
        egui::CollapsingHeader::new("effect parameters").show(ui, |ui| {
            for slider in SPECS.iter().flat_map(|spec| spec.sliders) {
                let mut value = (slider.param.read)(e);
                if ui
                    .add(egui::Slider::new(&mut value, slider.range()).text(slider.label))
                    .changed()
                {
                    (slider.param.write)(e, value);
                }
            }
        });
        if params != before {
            self.state.apply(AppCommand::SetParams(Box::new(params)));
        }
    }

    fn traces_ui(&mut self, ui: &mut egui::Ui) {
        let trace = &self.state.trace;
        let width = theme::line_width(self.lecture_mode);
        // Each line with the samples that show at the plot's scale (`lines::line`).
        let series = |name: &str,
                      transform: &PlotTransform,
                      f: fn(&crate::sim::Sample) -> f64|
         -> lines::Drawn {
            let points: Vec<[f64; 2]> = trace.iter().map(|s| [s.time_secs, f(s)]).collect();
            lines::line(name, &points, transform).width(width)
        };
        // The time axis is labelled once, under the last trace. In a lecture, whose large type
        // leaves the traces little height, it is numbered only there too (the stack shares one
        // time axis); elsewhere each trace keeps its numbers, as its PNG does.
        let count = TRACE_PLOTS.len();
        let time_axes: [TimeAxis; TRACE_PLOTS.len()] = std::array::from_fn(|k| {
            if k + 1 == count {
                TimeAxis::Labelled
            } else if self.lecture_mode {
                TimeAxis::Hidden
            } else {
                TimeAxis::Numbered
            }
        });
        // Each trace's frame gets an equal share of the height its axes and the gaps leave.
        let axes_pt: f32 = time_axes.iter().map(|axis| axis.height_pt(ui)).sum();
        let gaps_pt = (count - 1) as f32 * ui.spacing().item_spacing.y;
        let frame_pt = ((ui.available_height() - axes_pt - gaps_pt) / count as f32).max(40.0);
        let stack = egui::Id::unique("simulator_traces");
        // The time of the sample the data tip reads, if it reads one.
        let tipped = std::cell::Cell::new(None);
        // A line of a trace: its name, the signal, its colour.
        type TraceLine = (&'static str, fn(&crate::sim::Sample) -> f64, egui::Color32);
        // Each plot: its y label, its lines in the order they are drawn (the true signal first,
        // the measured one over it; the control voltage over the motor current, which at the
        // driver's gain of 8 is several times larger and hid it), the PNG's file name.
        let plots: [(&str, [TraceLine; 2], &str); 3] = [
            (
                "angle (rad)",
                [
                    ("angle, true", |s| s.angle_rad, theme::TRUE),
                    ("angle, measured", |s| s.measured_angle_rad, theme::MEASURED),
                ],
                "pendulab-angle-trace.png",
            ),
            (
                "position (m)",
                [
                    ("position, true", |s| s.position_m, theme::TRUE),
                    (
                        "position, encoder",
                        |s| s.measured_position_m,
                        theme::MEASURED,
                    ),
                ],
                "pendulab-position-trace.png",
            ),
            (
                "V, A",
                [
                    ("motor current (A)", |s| s.motor_current_a, theme::CURRENT),
                    ("control voltage (V)", |s| s.control_v, theme::CONTROL),
                ],
                "pendulab-drive-trace.png",
            ),
        ];
        let mut hovered_time_secs = None;
        let traces = TRACE_PLOTS.iter().zip(plots).zip(time_axes);
        for ((name, (y_label, lines, png)), time_axis) in traces {
            let plot = theme::stacked_trace(name, ui, stack, y_label, time_axis, Some(&tipped))
                .height(frame_pt + time_axis.height_pt(ui))
                .legend(theme::trace_legend());
            let figure = plot.show(ui, |plot| {
                let at = *plot.transform();
                for (series_name, signal, color) in lines {
                    series(series_name, &at, signal).color(color).draw(plot);
                }
            });
            hovered_time_secs = hovered_time_secs.or(hovered_time(&figure));
            snapshot::offer_png(&figure.response, &self.shots, png);
        }
        // Only a paused run is recalled: a running one's trace moves under the pointer. The
        // moment is the data tip's, else the pointer's.
        self.recalled_time_secs = tipped
            .get()
            .or(hovered_time_secs)
            .filter(|_| !self.state.playing);
    }

    fn locus_ui(&mut self, ui: &mut egui::Ui) {
        if self.state.params().controller.mode == ControllerMode::Lqr {
            self.lqr_locus_ui(ui);
            self.response_ui(ui);
            return;
        }
        ui.heading("Root locus");
        let mut param = self.state.locus_param;
        let mut discrete = self.state.locus_discrete;
        let sample_time_secs = self.state.params().interface.sample_time_secs;
        ui.horizontal(|ui| {
            egui::ComboBox::from_label("in")
                .selected_text(param.name())
                .show_ui(ui, |ui| {
                    for p in LocusParam::ALL {
                        ui.selectable_value(&mut param, p, p.name());
                    }
                });
            ui.checkbox(
                &mut discrete,
                format!(
                    "z-plane ({}, 1 sample delay)",
                    theme::milliseconds(sample_time_secs)
                ),
            );
        });
        if param != self.state.locus_param || discrete != self.state.locus_discrete {
            self.state.apply(AppCommand::SetLocus { param, discrete });
        }
        match self.state.locus() {
            Err(message) => {
                ui.colored_label(theme::WARNING, message.clone());
            }
            Ok(locus) => {
                let mut dragged_to = None;
                let tip = pole_tip(
                    locus.plane_is_z.then_some(sample_time_secs),
                    Swept {
                        name: locus.param.name(),
                        points: SweptPoints::Shared {
                            values: &locus.values,
                            branches: &locus.branches,
                        },
                        current: locus.current_value,
                    },
                );
                let figure = complex_plane(LOCUS_PLOT, ui)
                    .label_formatter(tip)
                    // Dragging moves a pole along the locus (scroll and pinch still zoom).
                    .allow_drag(false)
                    .show(ui, |plot| {
                        if plot.response().dragged() {
                            dragged_to = plot.pointer_coordinate();
                        }
                        // One legend entry for all branches: egui_plot groups items by name.
                        let at = *plot.transform();
                        for branch in &locus.branches {
                            branch_line("locus", branch.iter().copied(), &at).draw(plot);
                        }
                        plot.points(pole_marks("closed-loop poles", &locus.current_poles));
                        if locus.plane_is_z {
                            unit_circle(&at).draw(plot);
                        }
                    });
                snapshot::offer_png(&figure.response, &self.shots, "pendulab-root-locus.png");
                ui.weak("drag along the locus to place a pole");
                // A complex pair crosses at one value: say it once. The two poles' crossing
                // values are interpolated separately and differ in the sixth digit or so.
                let mut said: Vec<(f64, bool)> = Vec::new();
                for crossing in &locus.crossings {
                    if said.iter().any(|(v, destabilizing)| {
                        *destabilizing == crossing.destabilizing
                            && (v - crossing.value).abs() <= 1e-4 * v.abs().max(1.0)
                    }) {
                        continue;
                    }
                    said.push((crossing.value, crossing.destabilizing));
                    ui.label(format!(
                        "{} at {} = {:.3}",
                        if crossing.destabilizing {
                            "unstable above"
                        } else {
                            "stable above"
                        },
                        locus.param.name(),
                        crossing.value
                    ));
                }
                if let Some(point) = dragged_to {
                    self.state.apply(AppCommand::PlacePole {
                        re: point.x,
                        im: point.y,
                    });
                }
            }
        }
        self.response_ui(ui);
    }

    /// Under LQR there is no gain to sweep: the design's poles as its voltage weight varies,
    /// in the z-plane or mapped to the s-plane (`AppState::lqr_plane`).
    fn lqr_locus_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("LQR design poles");
        let params = self.state.params();
        let (sample_time_secs, weight_per_v2) = (
            params.interface.sample_time_secs,
            params.controller.lqr.voltage_weight_per_v2,
        );
        let mut discrete = self.state.locus_discrete;
        ui.checkbox(
            &mut discrete,
            format!("z-plane ({})", theme::milliseconds(sample_time_secs)),
        );
        if discrete != self.state.locus_discrete {
            self.state.apply(AppCommand::SetLocus {
                param: self.state.locus_param,
                discrete,
            });
        }
        ui.weak("as the voltage weight goes from 1/1000 to 100 times its value");
        let plane = match self.state.lqr_plane() {
            Err(message) => {
                ui.colored_label(theme::WARNING, message.clone());
                return;
            }
            Ok(plane) => plane,
        };
        let tip = pole_tip(
            discrete.then_some(sample_time_secs),
            Swept {
                name: "voltage weight (1/V²)",
                points: SweptPoints::Paired(&plane.branches),
                current: weight_per_v2,
            },
        );
        let figure = complex_plane(LQR_PLOT, ui)
            .label_formatter(tip)
            .show(ui, |plot| {
                let at = *plot.transform();
                for branch in &plane.branches {
                    branch_line("as the weight varies", branch.iter().map(|p| p.1), &at).draw(plot);
                }
                plot.points(pole_marks("design poles", &plane.current_poles));
                plot.points(
                    pole_marks("running loop's poles", &plane.running_poles)
                        .radius(3.0)
                        .color(theme::MEASURED),
                );
                if discrete {
                    unit_circle(&at).draw(plot);
                }
            });
        if plane.left_out > 0 {
            ui.weak(format!(
                "{} poles faster than π/T = {:.0} 1/s (|z| < e^-π, gone within a sample) are \
                 not shown",
                plane.left_out,
                std::f64::consts::PI / sample_time_secs
            ));
        }
        snapshot::offer_png(&figure.response, &self.shots, "pendulab-lqr-poles.png");
        ui.weak(
            "design: full state feedback on the rigid model; the running loop estimates the \
             velocities by filtered differences (quantization left out)",
        );
    }

    fn response_ui(&mut self, ui: &mut egui::Ui) {
        use crate::analysis::response::Input;
        ui.separator();
        ui.horizontal(|ui| {
            ui.strong("Closed-loop response to a 1 V");
            ui.selectable_value(&mut self.state.response_input, Input::Step, "step");
            ui.selectable_value(&mut self.state.response_input, Input::Impulse, "impulse");
        });
        match self.state.response() {
            Err(message) => {
                ui.colored_label(theme::WARNING, message.clone());
            }
            Ok(response) => {
                let series = |name: &str, transform: &PlotTransform, y: &[f64]| -> lines::Drawn {
                    let points: Vec<[f64; 2]> = response
                        .time_secs
                        .iter()
                        .zip(y)
                        .map(|(t, y)| [*t, *y])
                        .collect();
                    lines::line(name, &points, transform)
                };
                let plot = Plot::new(RESPONSE_PLOT).id(egui::Id::unique(RESPONSE_PLOT));
                let plot = theme::narrow_x_axis(plot, "t (s)")
                    .height(160.0)
                    .legend(Legend::default())
                    .label_formatter(theme::trace_hover(None, None));
                let figure = theme::small_y_axis(plot, "").show(ui, |plot| {
                    let at = *plot.transform();
                    series("angle (rad)", &at, &response.angle_rad)
                        .color(theme::TRUE)
                        .draw(plot);
                    series("position (m)", &at, &response.position_m)
                        .color(theme::CONTROL)
                        .draw(plot);
                });
                snapshot::offer_png(
                    &figure.response,
                    &self.shots,
                    "pendulab-closed-loop-response.png",
                );
            }
        }
    }
}

/// The unit circle of a z-plane plot.
fn unit_circle(at: &PlotTransform) -> lines::Drawn {
    let circle: Vec<[f64; 2]> = (0..=200)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 200.0;
            [a.cos(), a.sin()]
        })
        .collect();
    lines::line(UNIT_CIRCLE, &circle, at).color(theme::GRID)
}

/// The unit circle's name in a z-plane plot.
const UNIT_CIRCLE: &str = "unit circle";

/// A plot of the complex plane (Re, Im at one scale) in the analysis panel, `id` its name
/// (its memory under `egui::Id::unique(id)`: [`LOCUS_PLOT`], "lqr_locus").
fn complex_plane<'a>(id: &str, ui: &egui::Ui) -> Plot<'a> {
    theme::narrow_x_axis(Plot::new(id).id(egui::Id::unique(id)), "Re")
        .height((ui.available_height() * 0.55).max(160.0))
        .data_aspect(1.0)
        .legend(Legend::default())
        .y_axis_label("Im")
}

/// The time under the pointer on a plot whose x axis is time, if it is hovered.
fn hovered_time<R>(figure: &egui_plot::PlotResponse<R>) -> Option<f64> {
    let pointer = figure.response.hover_pos()?;
    Some(figure.transform.value_from_position(pointer).x)
}

/// A locus swept over a parameter, for the data tip.
struct Swept<'a> {
    /// The parameter as the tip writes it ("kp", "R").
    name: &'a str,
    points: SweptPoints<'a>,
    /// The configuration's own value, where the marked poles are.
    current: f64,
}

/// The points of a swept locus with their parameter values.
enum SweptPoints<'a> {
    /// `branches[b][k]` at `values[k]`: a root locus.
    Shared {
        values: &'a [f64],
        branches: &'a [Vec<crate::analysis::poly::C64>],
    },
    /// Each point with its value: the LQR poles, whose s-plane branches have gaps.
    Paired(&'a [Vec<(f64, crate::analysis::poly::C64)>]),
}

impl SweptPoints<'_> {
    /// The value of the point nearest `pole`, with its squared distance.
    fn nearest(&self, pole: crate::analysis::poly::C64) -> Option<(f64, f64)> {
        let closer = |a: &(f64, f64), b: &(f64, f64)| a.0.total_cmp(&b.0);
        match self {
            Self::Shared { values, branches } => branches
                .iter()
                .flat_map(|branch| branch.iter().zip(values.iter()))
                .map(|(z, value)| ((z - pole).norm_sqr(), *value))
                .min_by(closer),
            Self::Paired(branches) => branches
                .iter()
                .flatten()
                .map(|(value, z)| ((z - pole).norm_sqr(), *value))
                .min_by(closer),
        }
    }
}

/// The data tip of a pole plot: the hovered pole, its damping ratio and natural frequency
/// (`analysis::damping`; in the z-plane those of s = ln(z)/T at `sample_time_secs`), and the
/// parameter value it belongs to (a branch point's own, the marked poles' the current one).
/// Nothing on the unit circle or away from the poles.
fn pole_tip<'a>(
    sample_time_secs: Option<f64>,
    swept: Swept<'a>,
) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> + 'a {
    use crate::analysis::damping::Damping;
    use crate::analysis::poly::C64;
    move |hover| {
        let egui_plot::HoverPosition::NearDataPoint {
            plot_name,
            position,
            ..
        } = *hover
        else {
            return None;
        };
        if plot_name == UNIT_CIRCLE {
            return None;
        }
        let pole = C64::new(position.x, position.y);
        let (symbol, damping) = match sample_time_secs {
            Some(t) => ("z", Damping::of_z(pole, t)),
            None => ("s", Damping::of_s(pole)),
        };
        let number = |x: f64| theme::significant(x, 4);
        let mut tip = if pole.im == 0.0 {
            format!("{plot_name}\n{symbol} = {}", number(pole.re))
        } else {
            format!(
                "{plot_name}\n{symbol} = {} ± {}j",
                number(pole.re),
                number(pole.im.abs())
            )
        };
        match damping {
            Some(d) => {
                tip += &format!(
                    "\nζ = {:.3}, ωn = {} rad/s",
                    d.ratio,
                    number(d.natural_freq_rad_per_s)
                )
            }
            None if sample_time_secs.is_some() && pole.norm() == 0.0 => {
                tip += "\na sample of delay";
            }
            None => {}
        }
        // The nearest branch point names its value; the marked poles are at the current one.
        let value = swept
            .points
            .nearest(pole)
            .filter(|(distance_sq, _)| *distance_sq == 0.0)
            .map_or(swept.current, |(_, value)| value);
        tip += &format!("\n{} = {}", swept.name, number(value));
        Some(tip)
    }
}

/// One branch of a locus, a line through its poles.
fn branch_line(
    name: &str,
    branch: impl IntoIterator<Item = crate::analysis::poly::C64>,
    at: &PlotTransform,
) -> lines::Drawn {
    let points: Vec<[f64; 2]> = branch.into_iter().map(|z| [z.re, z.im]).collect();
    lines::line(name, &points, at).color(theme::BRANCH)
}

/// Closed-loop poles marked on a locus plot.
fn pole_marks(name: &str, poles: &[crate::analysis::poly::C64]) -> Points<'static> {
    let points: Vec<[f64; 2]> = poles.iter().map(|z| [z.re, z.im]).collect();
    Points::new(name, PlotPoints::from(points))
        .radius(5.0)
        .color(theme::POLE)
}

/// A controller mode as the tuning panel names it.
fn mode_label(mode: ControllerMode) -> &'static str {
    match mode {
        ControllerMode::Pid => "PID on the angle",
        ControllerMode::PidPosition => "PID + position",
        ControllerMode::ZeroShift => "angle-zero shifting",
        ControllerMode::Lqr => "LQR",
        ControllerMode::Off => "off",
    }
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

impl eframe::App for PendulabApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.last_update_secs = frame.info().cpu_usage;
        if let (true, Some(secs)) = (self.previous_frame_worked, self.last_update_secs) {
            self.longest_working_update_secs = self.longest_working_update_secs.max(secs);
        }
        self.previous_frame_worked = self.measure.has_pending_work();
        self.show(ui);
    }

    /// The panels' fill: the panels themselves paint none (`theme::unfilled`).
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        save_params(storage, self.state.params());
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
    use crate::analysis::poly::C64;

    #[test]
    fn a_pole_tip_names_the_branch_points_value_and_else_the_current_one() {
        let branches = vec![vec![C64::new(-1.0, 0.0), C64::new(-2.0, 0.0)]];
        let values = [0.5, 1.0];
        let tip = pole_tip(
            None,
            Swept {
                name: "kp",
                points: SweptPoints::Shared {
                    values: &values,
                    branches: &branches,
                },
                current: 0.75,
            },
        );
        let at = |name, re, im| egui_plot::HoverPosition::NearDataPoint {
            plot_name: name,
            position: egui_plot::PlotPoint::new(re, im),
            index: 0,
        };
        assert_eq!(
            tip(&at("locus", -2.0, 0.0)).as_deref(),
            Some("locus\ns = -2.000\nζ = 1.000, ωn = 2.000 rad/s\nkp = 1.000")
        );
        assert_eq!(
            tip(&at("closed-loop poles", -1.5, 0.0)).as_deref(),
            Some("closed-loop poles\ns = -1.500\nζ = 1.000, ωn = 1.500 rad/s\nkp = 0.7500")
        );
        assert_eq!(tip(&at(UNIT_CIRCLE, 1.0, 0.0)), None);

        // In the z-plane: a pole at the origin is a sample of delay.
        let z_tip = pole_tip(
            Some(0.01),
            Swept {
                name: "kp",
                points: SweptPoints::Shared {
                    values: &values,
                    branches: &branches,
                },
                current: 0.75,
            },
        );
        assert_eq!(
            z_tip(&at("closed-loop poles", 0.0, 0.0)).as_deref(),
            Some("closed-loop poles\nz = 0\na sample of delay\nkp = 0.7500")
        );

        // Points with their own values (a branch with a gap): the nearest one's.
        let paired = [vec![(0.5, C64::new(-1.0, 0.0)), (2.0, C64::new(-3.0, 0.0))]];
        let paired_tip = pole_tip(
            None,
            Swept {
                name: "R",
                points: SweptPoints::Paired(&paired),
                current: 1.0,
            },
        );
        assert!(paired_tip(&at("locus", -3.0, 0.0))
            .expect("a tip")
            .ends_with("\nR = 2.000"));
        assert!(paired_tip(&at("design poles", -2.0, 0.0))
            .expect("a tip")
            .ends_with("\nR = 1.000"));
    }
}
