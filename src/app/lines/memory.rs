//! A recorded signal's line, simplified once per scale and kept across frames.
//!
//! [`super::simplify`] maps every sample to the screen each time it runs: for a 1 kHz record
//! (24 589 samples a signal, seven signals in the workspace) that was most of a frame's work,
//! while nothing about the lines had changed. Its result depends only on the samples and the
//! plot's scale (screen points per unit of x and of y), not on where the plot's bounds are, so
//! it is kept in egui's temporary memory under the plot's id and the line's name, with a
//! fingerprint of the samples and the scale, and made again only when one of them changes: a
//! new record or model, a zoom, a resized plot. Each frame clips the kept line to the plot's
//! visible x range, so a zoomed-in plot hands egui only what it shows. A scatter's thinned
//! points ([`scatter`]) are kept alike.

use std::sync::Arc;

use egui_plot::{PlotTransform, PlotUi};

use super::{drawn, simplify, thin_scatter, Drawn, Simplified, TOLERANCE_PX};

/// `y` against `t` (x not decreasing) as it shows in `plot`, named `name`: [`super::line`],
/// remembered across frames.
pub fn signal(plot: &PlotUi<'_>, name: &str, t: &[f64], y: &[f64]) -> Drawn {
    let id = plot.response().id.with(name);
    let transform = plot.transform();
    let previous = plot.ctx().data(|d| d.get_temp::<Kept>(id));
    let kept = remember(previous, t, y, transform);
    let shown = clip(&kept.line, transform.bounds().range_x());
    plot.ctx().data_mut(|d| d.insert_temp(id, kept));
    drawn(name, &shown)
}

/// The points of `y` against `x` that show in a scatter plot of `cells` (columns, rows)
/// ([`super::thin_scatter`]), remembered across frames under `plot`'s id and `name`: they
/// depend on the samples and the cells only, not on the plot's bounds.
pub fn scatter(
    plot: &PlotUi<'_>,
    name: &str,
    x: &[f64],
    y: &[f64],
    cells: (usize, usize),
) -> Vec<[f64; 2]> {
    let id = plot.response().id.with(name);
    let previous = plot.ctx().data(|d| d.get_temp::<KeptScatter>(id));
    let kept = remember_scatter(previous, x, y, cells);
    let points = kept.points.to_vec();
    plot.ctx().data_mut(|d| d.insert_temp(id, kept));
    points
}

/// The thinned scatter of `x`, `y` in `cells`: `previous` where it was made from the same
/// samples in the same cells, else thinned anew.
fn remember_scatter(
    previous: Option<KeptScatter>,
    x: &[f64],
    y: &[f64],
    cells: (usize, usize),
) -> KeptScatter {
    let samples = fingerprint(x, y);
    match previous {
        Some(kept) if kept.samples == samples && kept.cells == cells => kept,
        _ => {
            let points: Vec<[f64; 2]> = x.iter().zip(y).map(|(x, y)| [*x, *y]).collect();
            KeptScatter {
                samples,
                cells,
                points: Arc::new(thin_scatter(&points, cells)),
            }
        }
    }
}

/// A thinned scatter and what it was made from.
#[derive(Clone, Debug)]
struct KeptScatter {
    samples: u64,
    cells: (usize, usize),
    points: Arc<Vec<[f64; 2]>>,
}

/// A simplified line and what it was made from.
#[derive(Clone, Debug)]
struct Kept {
    /// [`fingerprint`] of the samples.
    samples: u64,
    /// The scale it was simplified at, screen points per unit of x and of y.
    px_per_unit: [f64; 2],
    line: Arc<Simplified>,
}

/// The line of `t`, `y` at `transform`: `previous` where it was made from the same samples at
/// the same scale, else simplified anew.
fn remember(previous: Option<Kept>, t: &[f64], y: &[f64], transform: &PlotTransform) -> Kept {
    let samples = fingerprint(t, y);
    let px_per_unit = transform.dpos_dvalue();
    match previous {
        Some(kept) if kept.samples == samples && same_scale(kept.px_per_unit, px_per_unit) => kept,
        _ => {
            let points: Vec<[f64; 2]> = t.iter().zip(y).map(|(t, y)| [*t, *y]).collect();
            Kept {
                samples,
                px_per_unit,
                line: Arc::new(simplify(&points, transform, TOLERANCE_PX)),
            }
        }
    }
}

/// Whether two scales are the same to 1 part in 10^9: panning moves both of a plot's bounds
/// by the same amount, and their difference, which sets the scale, by rounding only. A scale
/// that is zero or not finite (a plot before its first layout, whose lines are drawn in full)
/// is never the same.
fn same_scale(a: [f64; 2], b: [f64; 2]) -> bool {
    (0..2).all(|axis| {
        let usable = a[axis].is_finite() && a[axis] != 0.0;
        usable && (a[axis] - b[axis]).abs() <= 1e-9 * a[axis].abs()
    })
}

/// A fingerprint of the samples, their count and every bit of each: FxHash's multiply-rotate
/// fold (as in rustc's `FxHasher`) in four interleaved lanes, so that a processor works on four
/// samples at once: a few operations a sample, where a cryptographic hash would cost more than
/// the simplification it saves. Different records or models that agree in every fingerprint
/// bit are not a case to guard against: they are not chosen by an adversary.
fn fingerprint(t: &[f64], y: &[f64]) -> u64 {
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;
    let add = |hash: u64, word: u64| (hash.rotate_left(5) ^ word).wrapping_mul(SEED);
    let mut lanes = [t.len() as u64, y.len() as u64, 1, 2];
    for values in [t, y] {
        let mut chunks = values.chunks_exact(4);
        for chunk in &mut chunks {
            for (lane, value) in lanes.iter_mut().zip(chunk) {
                *lane = add(*lane, value.to_bits());
            }
        }
        for (lane, value) in lanes.iter_mut().zip(chunks.remainder()) {
            *lane = add(*lane, value.to_bits());
        }
    }
    lanes.into_iter().fold(0, add)
}

/// The part of `line` that shows between `x_range`'s ends: the points inside and one on either
/// side, so the line runs on to the plot's edges. A line whose x goes back is kept whole.
fn clip(line: &Simplified, x_range: std::ops::RangeInclusive<f64>) -> Simplified {
    let points = &line.points;
    if !points.windows(2).all(|w| w[0][0] <= w[1][0]) {
        return line.clone();
    }
    let first = points
        .partition_point(|p| p[0] < *x_range.start())
        .saturating_sub(1);
    let end = (points.partition_point(|p| p[0] <= *x_range.end()) + 1).min(points.len());
    let end = end.max(first);
    Simplified {
        points: points[first..end].to_vec(),
        screen_x: line.screen_x.as_ref().map(|x| x[first..end].to_vec()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_plot::PlotBounds;

    /// `x_range` (s) across 600 points and -1..1 across 200.
    fn at(x_range: [f64; 2]) -> PlotTransform {
        PlotTransform::new(
            egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(600.0, 200.0)),
            PlotBounds::from_min_max([x_range[0], -1.0], [x_range[1], 1.0]),
            egui::Vec2b::FALSE,
        )
    }

    /// 24 s of a noisy, drifting signal at 1 kHz.
    fn record() -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..24_000).map(|k| k as f64 * 1e-3).collect();
        let y = t
            .iter()
            .enumerate()
            .map(|(k, t)| (0.4 * t).sin() * 0.8 + 0.01 * ((k * 7919 % 13) as f64 - 6.0))
            .collect();
        (t, y)
    }

    #[test]
    fn a_pan_keeps_the_line_and_a_zoom_or_new_samples_make_it_again() {
        let (t, y) = record();
        let first = remember(None, &t, &y, &at([0.0, 30.0]));
        // Panned by 7.3 s, the scale the same but for rounding: the line is the one kept, and
        // it is the line that simplifying at the panned transform gives.
        let panned = at([7.3, 37.3]);
        let again = remember(Some(first.clone()), &t, &y, &panned);
        assert!(Arc::ptr_eq(&first.line, &again.line));
        let points: Vec<[f64; 2]> = t.iter().zip(&y).map(|(t, y)| [*t, *y]).collect();
        assert_eq!(*again.line, simplify(&points, &panned, TOLERANCE_PX));
        // Zoomed in twofold: made again, with more points.
        let zoomed = remember(Some(first.clone()), &t, &y, &at([0.0, 15.0]));
        assert!(!Arc::ptr_eq(&first.line, &zoomed.line));
        assert!(zoomed.line.points.len() > first.line.points.len());
        // One sample changed (a model refitted): made again, and the change is drawn.
        let mut changed = y.clone();
        changed[12_000] += 0.5;
        let refitted = remember(Some(first.clone()), &t, &changed, &at([0.0, 30.0]));
        assert!(!Arc::ptr_eq(&first.line, &refitted.line));
        assert!(refitted.line.points.contains(&[t[12_000], changed[12_000]]));
        // Before the plot's first layout the scale is not usable: never kept.
        let unlaid = PlotTransform::new(
            egui::Rect::from_min_size(egui::Pos2::ZERO, egui::Vec2::ZERO),
            PlotBounds::from_min_max([0.0, 0.0], [0.0, 0.0]),
            egui::Vec2b::FALSE,
        );
        let drawn_in_full = remember(None, &t, &y, &unlaid);
        assert_eq!(drawn_in_full.line.points.len(), t.len());
        let next = remember(Some(drawn_in_full.clone()), &t, &y, &unlaid);
        assert!(!Arc::ptr_eq(&drawn_in_full.line, &next.line));
    }

    #[test]
    fn a_scatter_is_thinned_again_only_for_new_samples_or_cells() {
        let (t, y) = record();
        let first = remember_scatter(None, &t, &y, (80, 40));
        assert_eq!(*first.points, {
            let points: Vec<[f64; 2]> = t.iter().zip(&y).map(|(t, y)| [*t, *y]).collect();
            thin_scatter(&points, (80, 40))
        });
        let again = remember_scatter(Some(first.clone()), &t, &y, (80, 40));
        assert!(Arc::ptr_eq(&first.points, &again.points));
        let resized = remember_scatter(Some(first.clone()), &t, &y, (160, 40));
        assert!(!Arc::ptr_eq(&first.points, &resized.points));
        // The last sample moved far out: a new cloud, with it in.
        let mut moved = y.clone();
        *moved.last_mut().expect("samples") = 9.0;
        let refitted = remember_scatter(Some(first.clone()), &t, &moved, (80, 40));
        assert!(refitted.points.iter().any(|p| p[1] == 9.0));
    }

    #[test]
    fn the_clipped_line_holds_what_shows_and_runs_on_to_the_edges() {
        let (t, y) = record();
        let kept = remember(None, &t, &y, &at([0.0, 5.0]));
        let line = &kept.line;
        let shown = clip(line, 2.0..=3.0);
        let inside = line.points.iter().filter(|p| (2.0..=3.0).contains(&p[0]));
        assert_eq!(shown.points.len(), inside.count() + 2);
        assert!(shown.points[0][0] < 2.0 && shown.points[shown.points.len() - 1][0] > 3.0);
        assert_eq!(
            shown.screen_x.as_ref().map(Vec::len),
            Some(shown.points.len())
        );
        // A view past either end keeps the end point; a view over all keeps all.
        assert_eq!(
            clip(line, 30.0..=40.0).points,
            [line.points[line.points.len() - 1]]
        );
        assert_eq!(clip(line, -9.0..=-1.0).points, [line.points[0]]);
        assert_eq!(clip(line, -1.0..=30.0), **line);
        // A curve that goes back in x is kept whole.
        let back = Simplified {
            points: vec![[0.0, 0.0], [1.0, 1.0], [0.5, 2.0]],
            screen_x: None,
        };
        assert_eq!(clip(&back, 0.9..=1.0), back);
    }
}
