//! Plots as PNG: a right click on a figure (or Save → Window) asks eframe for a screenshot,
//! the pixels of the figure's rectangle are cut out and written as a PNG file.
//!
//! eframe delivers the screenshot to a callback after the frame is painted (natively and in
//! the browser, glow backend); the callback may run outside the app's `update`, so it only
//! parks the image in [`Shots`], and the next frame crops, encodes and saves it.

use std::sync::Arc;

use egui::mutex::Mutex;
use egui::{ColorImage, Rect};

/// A figure to save: where it was on the screen and under which name.
#[derive(Clone, Debug, PartialEq)]
pub struct ShotRequest {
    pub file_name: String,
    /// In points, as egui laid it out.
    pub rect: Rect,
    pub pixels_per_point: f32,
}

#[derive(Default)]
struct Inner {
    next_id: u64,
    pending: Vec<(u64, ShotRequest)>,
    arrived: Vec<(ShotRequest, Arc<ColorImage>)>,
}

/// Screenshots asked for and not yet saved. Clones share the same queue.
#[derive(Clone, Default)]
pub struct Shots(Arc<Mutex<Inner>>);

impl Shots {
    /// Asks eframe for a screenshot of the viewport; the figure in `rect` is saved when it
    /// arrives (see [`Self::take_files`]).
    pub fn request(&self, ctx: &egui::Context, file_name: &str, rect: Rect) {
        let id = self.enqueue(ShotRequest {
            file_name: file_name.to_owned(),
            rect,
            pixels_per_point: ctx.pixels_per_point(),
        });
        let shots = self.clone();
        let repaint = ctx.clone();
        ctx.request_screenshot(move |image| {
            shots.arrive(id, image);
            repaint.request_repaint();
        });
    }

    /// Records a request; returns its id for [`Self::arrive`].
    pub fn enqueue(&self, request: ShotRequest) -> u64 {
        let mut inner = self.0.lock();
        let id = inner.next_id;
        inner.next_id += 1;
        inner.pending.push((id, request));
        id
    }

    /// The screenshot for request `id` (what eframe's callback calls). An unknown id, or one
    /// already served, is ignored.
    pub fn arrive(&self, id: u64, image: Arc<ColorImage>) {
        let mut inner = self.0.lock();
        if let Some(index) = inner.pending.iter().position(|(i, _)| *i == id) {
            let (_, request) = inner.pending.remove(index);
            inner.arrived.push((request, image));
        }
    }

    /// Requests still waiting for their screenshot.
    pub fn pending(&self) -> usize {
        self.0.lock().pending.len()
    }

    /// The arrived screenshots, cropped and encoded: (file name, PNG bytes), or why a figure
    /// could not be made.
    pub fn take_files(&self) -> Vec<Result<(String, Vec<u8>), String>> {
        let arrived = std::mem::take(&mut self.0.lock().arrived);
        arrived
            .into_iter()
            .map(|(request, image)| {
                let figure =
                    crop(&image, request.rect, request.pixels_per_point).ok_or_else(|| {
                        format!("{}: the figure is not on the screen", request.file_name)
                    })?;
                let bytes = encode_png(&figure)
                    .map_err(|e| format!("{}: PNG encoding failed: {e}", request.file_name))?;
                Ok((request.file_name, bytes))
            })
            .collect()
    }
}

/// The pixels of `rect` (points) in a screenshot taken at `pixels_per_point`, clamped to the
/// image; `None` when nothing of it is on the image.
pub fn crop(image: &ColorImage, rect: Rect, pixels_per_point: f32) -> Option<ColorImage> {
    let [width, height] = image.size;
    let scale = if pixels_per_point.is_finite() && pixels_per_point > 0.0 {
        pixels_per_point
    } else {
        1.0
    };
    let to_pixel = |v: f32, limit: usize| -> usize {
        if v.is_finite() {
            ((v * scale).round().max(0.0) as usize).min(limit)
        } else {
            0
        }
    };
    let (x0, x1) = (to_pixel(rect.min.x, width), to_pixel(rect.max.x, width));
    let (y0, y1) = (to_pixel(rect.min.y, height), to_pixel(rect.max.y, height));
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    Some(image.region_by_pixels([x0, y0], [x1 - x0, y1 - y0]))
}

/// An 8-bit RGBA PNG of `image` (the `png` crate).
pub fn encode_png(image: &ColorImage) -> Result<Vec<u8>, png::EncodingError> {
    let [width, height] = image.size;
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(image.as_raw())?;
    }
    Ok(bytes)
}

/// A right-click menu on a figure with "Save as PNG".
pub fn offer_png(response: &egui::Response, shots: &Shots, file_name: &str) {
    response.context_menu(|ui| {
        if ui.button("Save as PNG").clicked() {
            shots.request(ui.ctx(), file_name, response.rect);
            ui.close();
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui::{pos2, Color32};

    fn gradient(width: usize, height: usize) -> ColorImage {
        let pixels = (0..width * height)
            .map(|k| Color32::from_rgb((k % width) as u8, (k / width) as u8, 7))
            .collect();
        ColorImage::new([width, height], pixels)
    }

    #[test]
    fn a_crop_takes_the_figure_at_the_screen_scale() {
        let image = gradient(40, 30);
        let figure = crop(
            &image,
            Rect::from_min_max(pos2(5.0, 2.0), pos2(10.0, 6.0)),
            2.0,
        )
        .expect("on the image");
        assert_eq!(figure.size, [10, 8]);
        assert_eq!(figure.pixels[0], Color32::from_rgb(10, 4, 7));
    }

    #[test]
    fn a_crop_is_clamped_to_the_image_or_refused() {
        let image = gradient(40, 30);
        let partly = Rect::from_min_max(pos2(30.0, 20.0), pos2(80.0, 90.0));
        assert_eq!(crop(&image, partly, 1.0).expect("a part").size, [10, 10]);
        let outside = Rect::from_min_max(pos2(50.0, 50.0), pos2(60.0, 60.0));
        assert!(crop(&image, outside, 1.0).is_none());
        assert!(crop(&image, Rect::NOTHING, 1.0).is_none());
        let nan = Rect::from_min_max(pos2(f32::NAN, 0.0), pos2(5.0, 5.0));
        assert_eq!(crop(&image, nan, f32::NAN).expect("clamped").size, [5, 5]);
    }

    #[test]
    fn the_png_decodes_to_the_same_pixels() {
        let image = gradient(17, 9);
        let bytes = encode_png(&image).expect("encodes");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("a PNG");
        let mut buffer = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buffer).expect("a frame");
        assert_eq!((info.width, info.height), (17, 9));
        assert_eq!(&buffer[..info.buffer_size()], image.as_raw());
    }

    #[test]
    fn screenshots_are_saved_once_and_unknown_ones_ignored() {
        let shots = Shots::default();
        let id = shots.enqueue(ShotRequest {
            file_name: "plot.png".into(),
            rect: Rect::from_min_max(pos2(0.0, 0.0), pos2(4.0, 4.0)),
            pixels_per_point: 1.0,
        });
        assert_eq!(shots.pending(), 1);
        shots.arrive(id + 1, Arc::new(gradient(8, 8)));
        assert_eq!(shots.pending(), 1);
        shots.arrive(id, Arc::new(gradient(8, 8)));
        shots.arrive(id, Arc::new(gradient(8, 8)));
        assert_eq!(shots.pending(), 0);
        let files = shots.take_files();
        assert_eq!(files.len(), 1);
        let (name, bytes) = files[0].as_ref().expect("a file");
        assert_eq!(name, "plot.png");
        assert!(bytes.starts_with(b"\x89PNG"));
        assert!(shots.take_files().is_empty());
    }
}
