//! The Pendulab app: native window, or the browser through Trunk (web/index.html).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("Pendulab"),
        ..Default::default()
    };
    eframe::run_native(
        "Pendulab",
        options,
        Box::new(|cc| Ok(Box::new(pendulab::app::PendulabApp::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    web::start();
}

#[cfg(target_arch = "wasm32")]
mod web {
    use std::cell::RefCell;

    use eframe::wasm_bindgen::{self, prelude::wasm_bindgen, JsCast as _};
    use pendulab::app::PendulabApp;

    thread_local! {
        static RUNNER: RefCell<Option<eframe::WebRunner>> = const { RefCell::new(None) };
    }

    /// Applies what the page's URL asks for: `?preset=NAME`, or `?params=JSON` (URL-encoded
    /// configuration). A bad link is refused with a message; the saved state stays.
    fn apply_url(app: &mut PendulabApp) {
        let Some(search) = web_sys::window().and_then(|w| w.location().search().ok()) else {
            return;
        };
        let Ok(query) = web_sys::UrlSearchParams::new_with_str(&search) else {
            return;
        };
        if let Some(name) = query.get("preset") {
            app.state.apply(pendulab::app::AppCommand::LoadPreset(name));
        } else if let Some(json) = query.get("params") {
            match pendulab::Params::from_json(&json) {
                Ok(params) => *app = PendulabApp::with_params(params),
                Err(error) => app.state.apply(pendulab::app::AppCommand::Report(format!(
                    "link refused: {error}"
                ))),
            }
        }
    }

    /// Creates the canvas's WebGL context before eframe asks for it, with the browser's
    /// multisampling off: a canvas has one context, and the attributes of the first request
    /// stay. egui antialiases its shapes itself (feathered edges), so the default 4x MSAA
    /// framebuffer only costs its resolve at every frame; in headless Chromium's software
    /// renderer that took half of the frame time (BENCHMARKS.md, "The web build").
    fn claim_context_without_msaa(canvas: &web_sys::HtmlCanvasElement) {
        let attributes = web_sys::WebGlContextAttributes::new();
        attributes.set_antialias(false);
        let webgl2 = canvas.get_context_with_context_options("webgl2", &attributes);
        if !matches!(webgl2, Ok(Some(_))) {
            // No WebGL2: eframe falls back to WebGL1 on the same canvas.
            let _ = canvas.get_context_with_context_options("webgl", &attributes);
        }
    }

    pub fn start() {
        wasm_bindgen_futures::spawn_local(async {
            let Some(document) = web_sys::window().and_then(|w| w.document()) else {
                return;
            };
            let Some(canvas) = document
                .get_element_by_id("the_canvas_id")
                .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
            else {
                return;
            };
            claim_context_without_msaa(&canvas);
            let runner = eframe::WebRunner::new();
            let result = runner
                .start(
                    canvas,
                    eframe::WebOptions::default(),
                    Box::new(|cc| {
                        let mut app = PendulabApp::new(cc);
                        apply_url(&mut app);
                        Ok(Box::new(app))
                    }),
                )
                .await;
            RUNNER.with(|r| *r.borrow_mut() = Some(runner));
            if let Some(loading) = document.get_element_by_id("loading") {
                match result {
                    Ok(()) => loading.remove(),
                    Err(error) => loading
                        .set_inner_html(&format!("<p>Pendulab could not start: {error:?}</p>")),
                }
            }
        });
    }

    /// The app's state as JSON, for browser tests (window.wasmBindings.pendulab_state()).
    #[wasm_bindgen]
    pub fn pendulab_state() -> String {
        RUNNER.with(|r| {
            let runner = r.borrow();
            let Some(app) = runner.as_ref().and_then(|r| r.app_mut::<PendulabApp>()) else {
                return "null".into();
            };
            let sim = app.state.simulation();
            serde_json::json!({
                "time_secs": sim.time_secs(),
                "angle_rad": sim.state().angle_rad,
                "angular_velocity_rad_per_s": sim.state().angular_velocity_rad_per_s,
                "status": sim.status().to_string(),
                "stick_length_m": sim.params().stick.length_m,
                "preset": app.state.preset(),
                "playing": app.state.is_playing(),
                "message": app.state.message(),
                "workspace": format!("{:?}", app.state.workspace()),
                "measure_source": app.measure.source(),
                "measure_busy": app.measure.is_busy(),
                "measure_pending": app.measure.has_pending_work(),
                "diagnosis_helpers": app.measure.helper_count(),
                "diagnosis_helpers_ready": app.measure.helpers_ready(),
                "measure_progress": app.measure.progress().map(|(words, _)| words),
                "measure_fits": app.measure.fits(),
                "update_ms": app.last_update_secs.map(|s| f64::from(s) * 1e3),
                "frames_drawn": app.egui_ctx.as_ref().map(|ctx| ctx.cumulative_frame_nr()),
                "longest_working_update_ms": f64::from(app.longest_working_update_secs) * 1e3,
                "slowest_working_updates": app
                    .slowest_working_updates
                    .iter()
                    .map(|f| serde_json::json!({
                        "ms": f64::from(f.update_secs) * 1e3,
                        "work_ms": f64::from(f.work_secs) * 1e3,
                        "work": f.work,
                    }))
                    .collect::<Vec<_>>(),
                "verdict": app.measure.diagnosis().map(|d| d.verdict.map(|e| e.id())),
                // The first step's candidates best first, with their fits, percent.
                "diagnosis_candidates": app.measure.diagnosis().map(|d| d
                    .candidates
                    .iter()
                    .map(|c| (c.effect.id(), [c.fits.fit_x, c.fits.fit_phi]))
                    .collect::<Vec<_>>()),
                "rig": app.state.rig().name,
                "drive": sim.params().motor.drive.id(),
                "measure_samples": app.measure.record().map(|r| r.len()),
                "measure_stretch": format!("{:?}", app.measure.stretch()),
                "measure_segment_fits": app.measure.segment_fits(),
                "measure_loaded_model": app.measure.loaded_model().map(|m| m.name.clone()),
                "measure_has_fitted": app.measure.has_fitted(),
                "measure_message": app.measure.message(),
                "replay_fits": app.measure.replay().map(|(r, _)| [r.fit_x, r.fit_phi, r.fit_vc]),
            })
            .to_string()
        })
    }

    /// The app's CPU time in the last frame it drew, ms (its update and painting, as eframe
    /// measures it; NaN before the first): read in each animation frame by the browser test
    /// while it pans a plot, where the whole state's JSON would cost a frame's time itself.
    #[wasm_bindgen]
    pub fn pendulab_update_ms() -> f64 {
        RUNNER.with(|r| {
            let runner = r.borrow();
            runner
                .as_ref()
                .and_then(|r| r.app_mut::<PendulabApp>())
                .and_then(|app| app.last_update_secs)
                .map_or(f64::NAN, |secs| f64::from(secs) * 1e3)
        })
    }

    /// Runs the simulation on by `secs` of simulated time at once, for the frame-rate
    /// measurement with full traces (60 s) in the browser test and the web bench.
    #[wasm_bindgen]
    pub fn pendulab_run_secs(secs: f64) {
        RUNNER.with(|r| {
            let runner = r.borrow();
            if let Some(mut app) = runner.as_ref().and_then(|r| r.app_mut::<PendulabApp>()) {
                app.state.run_for(secs);
            };
        });
    }

    /// Opens the measurement workspace on bundled mystery cart `seed`, for the browser test
    /// of the diagnosis (`pendulab_measure("diagnose")` then starts it).
    #[wasm_bindgen]
    pub fn pendulab_load_mystery(seed: u32) {
        with_app(|app| {
            let seed = u64::from(seed);
            app.state.apply(pendulab::app::AppCommand::SetWorkspace(
                pendulab::app::Workspace::Measurement,
            ));
            app.measure
                .apply(pendulab::app::MeasureCommand::LoadMystery {
                    hidden: pendulab::identify::generate::mystery_hidden(seed),
                    seed,
                });
        });
    }

    /// Runs `f` on the app and asks for a frame; `None` before the app has started.
    fn with_app<T>(f: impl FnOnce(&mut PendulabApp) -> T) -> Option<T> {
        RUNNER.with(|r| {
            let runner = r.borrow();
            let mut app = runner.as_ref().and_then(|r| r.app_mut::<PendulabApp>())?;
            let out = f(&mut app);
            if let Some(ctx) = &app.egui_ctx {
                ctx.request_repaint();
            }
            Some(out)
        })
    }

    /// Runs the simulator on built-in rig `name` with its facts' window open, as the Rig
    /// panel's choice does; the message when it is refused.
    #[wasm_bindgen]
    pub fn pendulab_use_rig(name: String) -> String {
        use pendulab::app::{rig_state::RigChoice, AppCommand, Workspace};
        with_app(|app| match pendulab::rig::Rig::built_in(&name) {
            Ok(rig) => {
                app.state
                    .apply(AppCommand::SetWorkspace(Workspace::Simulator));
                app.state
                    .apply(AppCommand::UseRig(Box::new(RigChoice { name, rig })));
                if !app.state.show_rig() {
                    app.state.apply(AppCommand::ToggleRigPanel);
                }
                app.state.message().unwrap_or("ok").to_string()
            }
            Err(error) => error.to_string(),
        })
        .unwrap_or_else(|| "no app".into())
    }

    /// Opens the bundled real run (24.6 s at 1 kHz) in the measurement workspace, as its
    /// button does: the page fetches it, and the app reads it on its rig when it arrives.
    #[wasm_bindgen]
    pub fn pendulab_open_real_run() {
        use pendulab::app::AppCommand;
        with_app(|app| {
            if app.state.show_rig() {
                app.state.apply(AppCommand::ToggleRigPanel);
            }
            if let Some(ctx) = &app.egui_ctx {
                pendulab::app::files::fetch_real_run(&app.inbox, ctx);
            }
        });
    }

    /// One of the workspace's buttons, by name: `fit`, `diagnose`, `whole`, `first_half`, `second_half`,
    /// `white_box`, `save_model`, `replay`, or `add:ID` to tick the effect `ID` in the ledger;
    /// `open` opens the workspace (its tab).
    #[wasm_bindgen]
    pub fn pendulab_measure(what: String) -> String {
        use pendulab::app::measure_state::Stretch;
        use pendulab::app::MeasureCommand;
        if what == "open" {
            return with_app(|app| {
                app.state.apply(pendulab::app::AppCommand::SetWorkspace(
                    pendulab::app::Workspace::Measurement,
                ));
                "ok".to_string()
            })
            .unwrap_or_else(|| "no app".into());
        }
        let command = match what.as_str() {
            "fit" => MeasureCommand::Fit,
            "diagnose" => MeasureCommand::Diagnose,
            "whole" => MeasureCommand::UseStretch(Stretch::Whole),
            "first_half" => MeasureCommand::UseStretch(Stretch::FirstHalf),
            "second_half" => MeasureCommand::UseStretch(Stretch::SecondHalf),
            "white_box" => MeasureCommand::ResetModel,
            "save_model" => MeasureCommand::SaveModel,
            "replay" => MeasureCommand::Replay,
            other => match other
                .strip_prefix("add:")
                .map(pendulab::effects::EffectId::from_id)
            {
                Some(Ok(effect)) => MeasureCommand::SetEffect(effect, true),
                Some(Err(error)) => return error.to_string(),
                None => return format!("no workspace button `{other}`"),
            },
        };
        with_app(|app| {
            app.measure.apply(command);
            app.measure.message().unwrap_or("ok").to_string()
        })
        .unwrap_or_else(|| "no app".into())
    }

    /// A file arriving as a dropped one does (its name and text).
    #[wasm_bindgen]
    pub fn pendulab_drop_file(name: String, text: String) {
        with_app(|app| app.inbox.push(name, Ok(text.into_bytes())));
    }

    /// Milliseconds per run of the closed-loop bench's workload (10 s of `all-effects`),
    /// best of `repeats`, measured here in wasm for the ratio to native (BENCHMARKS.md).
    #[wasm_bindgen]
    pub fn pendulab_bench_closed_loop(repeats: u32) -> f64 {
        let Ok(params) = pendulab::presets::find("all-effects") else {
            return f64::NAN;
        };
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            let started = web_time::Instant::now();
            if let Ok(mut simulation) = pendulab::sim::Simulation::new(params.clone(), 1) {
                let _ = simulation.run(10.0);
            }
            best = best.min(started.elapsed().as_secs_f64() * 1e3);
        }
        best
    }

    /// Milliseconds for the diagnose bench's workload (a 20 s backlash cart, all candidates),
    /// run at once (not spread over frames), for the ratio to native.
    #[wasm_bindgen]
    pub fn pendulab_bench_diagnose() -> f64 {
        use pendulab::identify;
        let Ok((_, record)) =
            identify::generate::generate(Some(pendulab::effects::EffectId::Backlash), 1, 20.0)
        else {
            return f64::NAN;
        };
        let model = identify::white_box_model(&record);
        let started = web_time::Instant::now();
        let result = identify::diagnose::diagnose(&model, &record, &Default::default());
        if result.is_err() {
            return f64::NAN;
        }
        started.elapsed().as_secs_f64() * 1e3
    }

    /// Saves the window as PNG, as File → Save window (PNG) does: the browser test checks the
    /// download that follows.
    #[wasm_bindgen]
    pub fn pendulab_save_window_png() {
        RUNNER.with(|r| {
            let runner = r.borrow();
            if let Some(app) = runner.as_ref().and_then(|r| r.app_mut::<PendulabApp>()) {
                if let Some(ctx) = &app.egui_ctx {
                    app.save_window_png(ctx);
                }
            };
        });
    }

    /// Whether the app has panicked (the page then shows the message instead of a dead canvas).
    #[wasm_bindgen]
    pub fn pendulab_has_panicked() -> bool {
        RUNNER.with(|r| r.borrow().as_ref().is_some_and(|r| r.has_panicked()))
    }
}
