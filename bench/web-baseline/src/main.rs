//! A bare eframe + egui_plot app: a label and one plotted line, repainted every frame as a
//! running simulation is (so that its frame rate is the floor of any live egui app here).

struct Hello;

impl eframe::App for Hello {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        egui::CentralPanel::default().show(ui, |ui| {
            ui.label("Hello");
            egui_plot::Plot::new("plot").show(ui, |plot| {
                plot.line(egui_plot::Line::new("line", vec![[0.0, 0.0], [1.0, 1.0]]));
            });
        });
        ui.ctx().request_repaint();
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    eframe::run_native(
        "hello",
        eframe::NativeOptions::default(),
        Box::new(|_| Ok(Box::new(Hello))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use wasm_bindgen::JsCast as _;
    wasm_bindgen_futures::spawn_local(async {
        let Some(canvas) = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.get_element_by_id("canvas"))
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            return;
        };
        let _ = eframe::WebRunner::new()
            .start(canvas, eframe::WebOptions::default(), Box::new(|_| Ok(Box::new(Hello))))
            .await;
    });
}
