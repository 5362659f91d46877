//! One frame of the teaching app with the simulation running, traces of 60 s and the root locus
//! live: the app's layout (`PendulabApp::show`) and egui's tessellation of what it drew, the CPU
//! work eframe does each frame besides handing the triangles to WebGL. The browser's frame rate
//! (BENCHMARKS.md) is this plus the renderer's time. Figures and machine in BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::app::{files, AppCommand, MeasureCommand, PendulabApp, Workspace};
use pendulab::params::Params;

/// A context and the app after a few frames (fonts installed, layout settled) and 60 s run.
fn running_app(width_px: f32, height_px: f32) -> (egui::Context, PendulabApp, f64, egui::Rect) {
    let ctx = egui::Context::default();
    let mut app = PendulabApp::with_params(Params::default());
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(width_px, height_px));
    let mut time_secs = 0.0;
    for _ in 0..5 {
        frame(&ctx, &mut app, &mut time_secs, screen);
    }
    app.state.run_for(60.0);
    (ctx, app, time_secs, screen)
}

/// One frame at 60 Hz: the app's update and the tessellation of its shapes; returns the
/// number of triangles' vertices, so that nothing is optimized away.
fn frame(
    ctx: &egui::Context,
    app: &mut PendulabApp,
    time_secs: &mut f64,
    screen: egui::Rect,
) -> usize {
    frame_with(ctx, app, time_secs, screen, Vec::new())
}

/// [`frame`] with the pointer's `events` in its input.
fn frame_with(
    ctx: &egui::Context,
    app: &mut PendulabApp,
    time_secs: &mut f64,
    screen: egui::Rect,
    events: Vec<egui::Event>,
) -> usize {
    *time_secs += 1.0 / 60.0;
    let input = egui::RawInput {
        screen_rect: Some(screen),
        time: Some(*time_secs),
        predicted_dt: 1.0 / 60.0,
        events,
        ..Default::default()
    };
    let output = ctx.run_ui(input, |ui| app.show(ui));
    let meshes = ctx.tessellate(output.shapes, output.pixels_per_point);
    meshes
        .iter()
        .map(|m| match &m.primitive {
            egui::epaint::Primitive::Mesh(mesh) => mesh.vertices.len(),
            egui::epaint::Primitive::Callback(_) => 0,
        })
        .sum()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("app_frame");
    for (name, width_px, height_px) in [("1280x800", 1280.0, 800.0), ("640x400", 640.0, 400.0)] {
        let (ctx, mut app, mut time_secs, screen) = running_app(width_px, height_px);
        group.bench_function(name, |b| {
            b.iter(|| frame(&ctx, &mut app, &mut time_secs, screen))
        });
        assert!(
            app.state.simulation().status().is_running(),
            "the cart fell during the bench"
        );
    }
    group.finish();
}

/// The workspace with the real 1 kHz run (24 589 samples): opening it (parse, the white box's
/// prediction and segment fit), replaying its experiment, a frame of the workspace with the
/// run and its replay drawn, and a frame while its plots are dragged or zoomed.
fn real_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("real_run_workspace");
    group.sample_size(10);
    let mut app = PendulabApp::with_params(Params::default());
    app.state
        .apply(AppCommand::SetWorkspace(Workspace::Measurement));
    group.bench_function("open", |b| {
        b.iter(|| {
            app.measure
                .apply(MeasureCommand::LoadRealRun(files::REAL_RUN_CSV.into()))
        })
    });
    group.bench_function("replay", |b| {
        b.iter(|| app.measure.apply(MeasureCommand::Replay))
    });
    // The frame's set-up does not depend on the benches above having run (a filter may skip
    // them).
    app.measure
        .apply(MeasureCommand::LoadRealRun(files::REAL_RUN_CSV.into()));
    app.measure.apply(MeasureCommand::Replay);
    assert!(
        app.measure.replay().is_some(),
        "{:?}",
        app.measure.message()
    );
    let ctx = egui::Context::default();
    let screen = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1280.0, 800.0));
    let mut time_secs = 0.0;
    for _ in 0..5 {
        frame(&ctx, &mut app, &mut time_secs, screen);
    }
    group.bench_function("frame 1280x800", |b| {
        b.iter(|| frame(&ctx, &mut app, &mut time_secs, screen))
    });
    // Panning: the pointer pressed on the x plot (where the browser test drags it) and moved
    // 2 points a frame, 100 frames one way and 100 back, so the record stays in view.
    let press = egui::pos2(950.0, 170.0);
    let pointer = |pos: egui::Pos2, pressed: Option<bool>| {
        let moved = egui::Event::PointerMoved(pos);
        let button = pressed.map(|pressed| egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        std::iter::once(moved).chain(button).collect::<Vec<_>>()
    };
    frame_with(
        &ctx,
        &mut app,
        &mut time_secs,
        screen,
        pointer(press, Some(true)),
    );
    let mut step = 0_u32;
    group.bench_function("pan 1280x800", |b| {
        b.iter(|| {
            step += 1;
            let along = f32::from((step % 200) as u16);
            let offset = if along < 100.0 { along } else { 200.0 - along };
            let at = press - egui::vec2(2.0 * offset, 0.0);
            frame_with(&ctx, &mut app, &mut time_secs, screen, pointer(at, None))
        })
    });
    frame_with(
        &ctx,
        &mut app,
        &mut time_secs,
        screen,
        pointer(press, Some(false)),
    );
    // Zooming with the pointer on the x plot: a zoom event a frame, 10 in and 10 out. Each
    // frame is a new scale, so every line in view is simplified anew (`app::lines::memory`
    // keeps a line only while its scale stays).
    group.bench_function("zoom 1280x800", |b| {
        b.iter(|| {
            step += 1;
            let factor = if step % 20 < 10 { 1.05 } else { 1.0 / 1.05 };
            let events = vec![egui::Event::PointerMoved(press), egui::Event::Zoom(factor)];
            frame_with(&ctx, &mut app, &mut time_secs, screen, events)
        })
    });
    group.finish();
}

criterion_group!(benches, bench, real_run);
criterion_main!(benches);
