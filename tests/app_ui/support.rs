//! What the UI tests share: the harness, the painted shapes and texts, plot memories, drags
//! and waits.

pub use egui_kittest::kittest::Queryable;
pub use egui_kittest::Harness;
pub use pendulab::app::PendulabApp;
pub use pendulab::effects::EffectId;
pub use pendulab::params::Params;

pub fn harness() -> Harness<'static, PendulabApp> {
    harness_of_size(egui::vec2(1400.0, 900.0))
}

/// The app in a test harness. A character that none of the app's fonts has is an error in
/// every UI test (the app itself draws a box for it): the fonts are cut down to the scripts
/// the app writes in (`theme::fonts`), and this checks every text the tests show.
pub fn harness_of_size(size: egui::Vec2) -> Harness<'static, PendulabApp> {
    let mut harness = Harness::builder().with_size(size).build_ui_state(
        |ui, app: &mut PendulabApp| app.show(ui),
        PendulabApp::with_params(Params::default()),
    );
    harness
        .ctx
        .set_missing_glyph_policy(egui::MissingGlyphPolicy::Panic);
    harness.run_steps(3);
    harness
}

/// Every drawn shape, nested ones included, in the order they are painted.
pub fn all_shapes(shapes: &[egui::epaint::ClippedShape]) -> Vec<&egui::Shape> {
    fn flatten<'a>(shape: &'a egui::Shape, out: &mut Vec<&'a egui::Shape>) {
        match shape {
            egui::Shape::Vec(inner) => inner.iter().for_each(|shape| flatten(shape, out)),
            shape => out.push(shape),
        }
    }
    let mut out = Vec::new();
    for clipped in shapes {
        flatten(&clipped.shape, &mut out);
    }
    out
}

/// The texts drawn with the painter (not widgets, so not in the accessibility tree).
pub fn painted_texts(harness: &Harness<'static, PendulabApp>) -> Vec<String> {
    all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) => Some(text.galley.text().to_owned()),
            _ => None,
        })
        .collect()
}

/// Where the painted texts that `wanted` accepts are drawn, in paint order.
pub fn painted_text_rects(
    harness: &Harness<'static, PendulabApp>,
    wanted: impl Fn(&str) -> bool,
) -> Vec<egui::Rect> {
    all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) if wanted(text.galley.text()) => {
                Some(text.visual_bounding_rect())
            }
            _ => None,
        })
        .collect()
}

/// Frames until the workspace's fit or diagnosis and its fit-by-horizon curve have finished
/// (at most `limit`).
pub fn run_until_idle(harness: &mut Harness<'static, PendulabApp>, limit: usize) {
    for _ in 0..limit {
        if !harness.state().measure.has_pending_work() {
            return;
        }
        harness.step();
    }
    panic!("the job did not finish in {limit} frames");
}

/// How soon the app asked for its next frame, s (egui's root viewport's repaint delay).
pub fn repaint_delay_secs(harness: &Harness<'static, PendulabApp>) -> f64 {
    harness.output().viewport_output[&egui::ViewportId::ROOT]
        .repaint_delay
        .as_secs_f64()
}

/// Drags with the primary button from `start` by `by`, moving in `steps` frames.
pub fn drag(
    harness: &mut Harness<'static, PendulabApp>,
    start: egui::Pos2,
    by: egui::Vec2,
    steps: u32,
) {
    harness.hover_at(start);
    harness.drag_at(start);
    harness.run_steps(1);
    for step in 1..=steps {
        harness.hover_at(start + by * (step as f32 / steps as f32));
        harness.run_steps(1);
    }
    harness.drop_at(start + by);
    harness.run_steps(1);
}

/// What egui_plot keeps of the plot `name` (its bounds and screen frame), which is shown.
pub fn plot_transform(
    harness: &Harness<'static, PendulabApp>,
    name: &str,
) -> egui_plot::PlotTransform {
    egui_plot::PlotMemory::load(&harness.ctx, egui::Id::unique(name))
        .unwrap_or_else(|| panic!("the {name} plot is shown"))
        .transform()
}

/// What egui_plot keeps of each of the simulator's three traces.
pub fn trace_transforms(harness: &Harness<'static, PendulabApp>) -> Vec<egui_plot::PlotTransform> {
    pendulab::app::TRACE_PLOTS
        .iter()
        .map(|name| plot_transform(harness, name))
        .collect()
}

/// The app run for `secs` of simulated time and then paused with its button.
pub fn paused_after(secs: f64) -> Harness<'static, PendulabApp> {
    let mut harness = harness();
    harness.state_mut().state.run_for(secs);
    harness.get_by_label("Pause").click();
    harness.run_steps(2);
    harness
}

/// The traces' frames are equally tall, whatever axes are under them (the last one's
/// frame was shorter by its "t (s)").
pub fn same_heights(shown: &[egui_plot::PlotTransform]) {
    let heights: Vec<f32> = shown.iter().map(|t| t.frame().height()).collect();
    assert!(
        heights.iter().all(|h| (h - heights[0]).abs() < 0.5),
        "{heights:?}"
    );
}

/// The traces' time ranges `[min, max]`, to compare them.
pub fn time_ranges(transforms: &[egui_plot::PlotTransform]) -> Vec<[f64; 2]> {
    transforms
        .iter()
        .map(|t| [t.bounds().min()[0], t.bounds().max()[0]])
        .collect()
}

/// The numbers written in `area`, ordered along x or (`along_y`) along y.
pub fn numbers_in(
    harness: &Harness<'static, PendulabApp>,
    area: egui::Rect,
    along_y: bool,
) -> Vec<f64> {
    let mut labels: Vec<(f32, f64)> = all_shapes(&harness.output().shapes)
        .iter()
        .filter_map(|shape| match shape {
            egui::Shape::Text(text) if area.contains(text.pos) => {
                let at = if along_y { text.pos.y } else { text.pos.x };
                Some((at, text.galley.text().parse().ok()?))
            }
            _ => None,
        })
        .collect();
    labels.sort_by(|a, b| a.0.total_cmp(&b.0));
    labels.into_iter().map(|(_, value)| value).collect()
}

/// The numbers written just below `frame`: a plot's time-axis tick labels, left to right.
pub fn tick_labels_below(harness: &Harness<'static, PendulabApp>, frame: egui::Rect) -> Vec<f64> {
    let below = egui::Rect::from_x_y_ranges(
        frame.x_range(),
        frame.bottom() - 1.0..=frame.bottom() + 30.0,
    );
    numbers_in(harness, below, false)
}

/// A scratch folder for files the app saves, emptied first.
pub fn scratch_folder(name: &str) -> std::path::PathBuf {
    let folder = std::env::temp_dir().join(format!("pendulab-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("scratch folder");
    folder
}

/// eframe's storage, in memory.
#[derive(Default)]
pub struct MemoryStorage(pub std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_string(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// The texts painted above the traces (in the cart view), exactly `text`.
pub fn cart_view_texts_equal(harness: &Harness<'static, PendulabApp>, text: &str) -> usize {
    let traces_top = trace_transforms(harness)[0].frame().top();
    all_shapes(&harness.output().shapes)
        .iter()
        .filter(|shape| {
            matches!(shape, egui::Shape::Text(t) if t.galley.text() == text && t.pos.y < traces_top)
        })
        .count()
}

/// Picks the controller mode `label` from the tuning panel's list.
pub fn choose_mode(harness: &mut Harness<'static, PendulabApp>, label: &str) {
    harness.get_by_label("mode").click();
    harness.run_steps(2);
    // The open list's entry (the label alone would also find the combo box).
    harness
        .get_all_by_label(label)
        .last()
        .expect("the entry")
        .click();
    harness.run_steps(3);
}
