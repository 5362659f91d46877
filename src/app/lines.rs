//! Plot lines with only the points that show at the plot's scale.
//!
//! A 60 s trace has 6000 samples and its plot about 550 pixels; egui tessellates every segment
//! (a feathered line is several triangles), and in a software renderer such as headless
//! Chromium's SwiftShader the frame time grows with the triangles. [`simplify`] keeps the
//! points the Ramer-Douglas-Peucker algorithm (Ramer 1972; Douglas and Peucker 1973) needs for
//! the drawn line to stay within a tolerance of the full one, measured in screen pixels
//! through the plot's transform of the previous frame (`egui_plot::PlotUi::transform`; on the
//! first frame, before the plot knows its bounds, lines are drawn in full). A time series (x
//! never decreasing) is first reduced to the first, lowest, highest and last sample of each
//! pixel column, which draw the same pixels (M4: Jugel et al., "M4: a visualization-oriented
//! time series data aggregation", VLDB 2014), so the search is bounded by the plot's width.
//! [`line()`] then draws the runs whose points fill every pixel column (a noisy trace) as a band
//! from each column's lowest to its highest point, and the rest as a polyline ([`pieces`]).
//! A recorded signal that does not change from frame to frame is simplified once per scale and
//! kept across frames ([`memory`]): panning does not change the scale, so a pan frame draws
//! from memory what a 1 kHz record's 24 589 samples gave.

pub mod memory;

use egui_plot::{Line, PlotPoints, PlotTransform};

/// Largest distance, in points (logical pixels), of a dropped sample from the drawn line: a
/// quarter of a 1-point line's width, under what the eye can see.
pub const TOLERANCE_PX: f32 = 0.25;

/// A plot line named `name` through the points of `points` that show at `transform`
/// ([`simplify`]), as the pieces that draw it ([`pieces`]): where the kept points crowd into
/// every pixel column (a noisy trace), a filled band from each column's lowest to its highest
/// point; elsewhere a polyline.
///
/// egui_plot 0.38 can draw any line as such a band (`Line::allow_band`, its default): it
/// merges the points within each pixel column and joins neighbouring columns with straight
/// edges. Across a gap, where `simplify` has dropped the flat run of a quantized signal, that
/// fills the space between one step and the next (an encoder trace became a wide filled
/// parallelogram), so only the runs without gaps are banded. There it draws the pixels the
/// polyline draws, to within a pixel, with one quad a column instead of three feathered
/// segments over each other: in a software renderer that fills every pixel on the CPU, the
/// polyline of a noisy 60 s trace covered its plot several times over.
pub fn line(name: &str, points: &[[f64; 2]], transform: &PlotTransform) -> Drawn {
    drawn(name, &simplify(points, transform, TOLERANCE_PX))
}

/// The pieces of `simplified` ([`pieces`]) as the lines that draw them, named `name`.
pub fn drawn(name: &str, simplified: &Simplified) -> Drawn {
    Drawn(
        pieces(simplified)
            .into_iter()
            .map(|(piece, band)| Line::new(name, PlotPoints::from(piece)).allow_band(band))
            .collect(),
    )
}

/// The pieces of one line, all named alike (egui_plot gives them one legend entry and
/// hides and shows them together).
pub struct Drawn(Vec<Line<'static>>);

impl Drawn {
    pub fn color(self, color: impl Into<egui::Color32>) -> Self {
        let color = color.into();
        Self(self.0.into_iter().map(|line| line.color(color)).collect())
    }

    pub fn width(self, width: f32) -> Self {
        Self(self.0.into_iter().map(|line| line.width(width)).collect())
    }

    /// Adds the pieces to the plot.
    pub fn draw(self, plot: &mut egui_plot::PlotUi<'_>) {
        for line in self.0 {
            plot.line(line);
        }
    }
}

/// Fewest points of a run that is drawn as a band: shorter runs gain nothing.
const MIN_BAND_POINTS: usize = 8;

/// The line's points split into consecutive pieces, each with whether it may be drawn as a
/// band: a run whose neighbouring points are at most a pixel column apart on the screen and
/// that has more points than columns, in a line whose x never decreases on the screen.
/// Neighbouring pieces share their end point, so the line stays joined. A line that goes back
/// in x (a root-locus branch), or that was not mapped to the screen, is one polyline.
pub fn pieces(line: &Simplified) -> Vec<(Vec<[f64; 2]>, bool)> {
    let points = &line.points;
    let n = points.len();
    let Some(screen_x) = line
        .screen_x
        .as_deref()
        .filter(|x| n >= MIN_BAND_POINTS && x.windows(2).all(|w| w[0] <= w[1]))
    else {
        return vec![(points.clone(), false)];
    };
    // Runs without a gap of more than a column.
    let mut runs = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k == n || screen_x[k] - screen_x[k - 1] > 1.0 {
            let (first, last) = (start, k - 1);
            let columns = (screen_x[last] - screen_x[first]).floor() as usize + 1;
            if last + 1 - first >= MIN_BAND_POINTS && last + 1 - first > columns {
                runs.push((first, last));
            }
            start = k;
        }
    }
    let mut out = Vec::new();
    let mut done = 0;
    for (first, last) in runs {
        if first > done {
            out.push((points[done..=first].to_vec(), false));
        }
        out.push((points[first..=last].to_vec(), true));
        done = last;
    }
    if done < n - 1 || out.is_empty() {
        out.push((points[done..n].to_vec(), false));
    }
    out
}

/// A line's points after [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    pub points: Vec<[f64; 2]>,
    /// Each point's x on the screen, points (logical pixels) from the first point's; `None`
    /// where the line was not mapped to the screen and is drawn in full.
    pub screen_x: Option<Vec<f32>>,
}

/// The points of `points` that draw the same line, within `tolerance_px`, at `transform`.
/// Returns every point, unmapped, when the transform is not yet usable, a point is not
/// finite, or there are fewer than three.
pub fn simplify(points: &[[f64; 2]], transform: &PlotTransform, tolerance_px: f32) -> Simplified {
    let [dx, dy] = transform.dpos_dvalue();
    let usable = dx.is_finite() && dy.is_finite() && dx != 0.0 && dy != 0.0;
    if points.len() < 3 || !usable || points.iter().flatten().any(|v| !v.is_finite()) {
        return Simplified {
            points: points.to_vec(),
            screen_x: None,
        };
    }
    // The plot's transform is affine: screen = screen of the first point + (value - first
    // value) * dpos/dvalue. The points are placed relative to the first one, and the pixel
    // columns counted from it, so the result depends on the scale alone: a pan, which moves
    // the plot's bounds and keeps the scale, leaves it as it is ([`memory`] keeps it). The
    // columns are then off the screen's by a fraction of a pixel, so a column's extreme can be
    // drawn in its neighbour: within a pixel. Small f32 coordinates however long the run.
    let [x0, y0] = points[0];
    let all: Vec<egui::Pos2> = points
        .iter()
        .map(|p| egui::pos2(((p[0] - x0) * dx) as f32, ((p[1] - y0) * dy) as f32))
        .collect();
    let chosen = if points.windows(2).all(|w| w[0][0] <= w[1][0]) {
        column_extremes(&all)
    } else {
        (0..points.len()).collect()
    };
    let points: Vec<[f64; 2]> = chosen.iter().map(|&k| points[k]).collect();
    let screen: Vec<egui::Pos2> = chosen.iter().map(|&k| all[k]).collect();
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    // Each range (first, last) has both ends kept; split at its farthest point while that
    // point is farther than the tolerance from the chord.
    // Squared distances: the comparison is the same and needs no square root per point.
    let tolerance_sq = tolerance_px * tolerance_px;
    let mut ranges = vec![(0, points.len() - 1)];
    while let Some((first, last)) = ranges.pop() {
        if last <= first + 1 {
            continue;
        }
        let chord = Segment::new(screen[first], screen[last]);
        let (mut farthest, mut distance_sq) = (first, 0.0);
        for (k, p) in screen.iter().enumerate().take(last).skip(first + 1) {
            let d_sq = chord.distance_sq(*p);
            if d_sq > distance_sq {
                (farthest, distance_sq) = (k, d_sq);
            }
        }
        if distance_sq > tolerance_sq {
            keep[farthest] = true;
            ranges.push((first, farthest));
            ranges.push((farthest, last));
        }
    }
    let (points, screen_x) = (points.iter().zip(&screen).zip(keep))
        .filter_map(|((p, on_screen), kept)| kept.then_some((*p, on_screen.x)))
        .unzip();
    Simplified {
        points,
        screen_x: Some(screen_x),
    }
}

/// Indices of the first, lowest, highest and last point of each pixel column of `screen`
/// (x not decreasing), in order, each once.
fn column_extremes(screen: &[egui::Pos2]) -> Vec<usize> {
    let mut chosen = Vec::new();
    let mut start = 0;
    while start < screen.len() {
        let column = screen[start].x.floor();
        let mut end = start;
        let (mut low, mut high) = (start, start);
        while end + 1 < screen.len() && screen[end + 1].x.floor() == column {
            end += 1;
            if screen[end].y < screen[low].y {
                low = end;
            }
            if screen[end].y > screen[high].y {
                high = end;
            }
        }
        let mut four = [start, low, high, end];
        four.sort_unstable();
        for k in four {
            if chosen.last() != Some(&k) {
                chosen.push(k);
            }
        }
        start = end + 1;
    }
    chosen
}

/// A segment on the screen, prepared for many distance queries: its direction and the inverse
/// of its squared length are computed once (the search for the farthest point asks for every
/// point of a range).
struct Segment {
    start: egui::Pos2,
    direction: egui::Vec2,
    /// 1 / |direction|²; 0 for a segment of zero length, whose distance is then from `start`.
    inverse_length_sq: f32,
}

impl Segment {
    fn new(start: egui::Pos2, end: egui::Pos2) -> Self {
        let direction = end - start;
        let length_sq = direction.length_sq();
        let inverse_length_sq = if length_sq > 0.0 {
            1.0 / length_sq
        } else {
            0.0
        };
        Self {
            start,
            direction,
            inverse_length_sq,
        }
    }

    /// Squared distance of `p` from the segment, screen points squared.
    fn distance_sq(&self, p: egui::Pos2) -> f32 {
        let from_start = p - self.start;
        let t = (from_start.dot(self.direction) * self.inverse_length_sq).clamp(0.0, 1.0);
        (from_start - t * self.direction).length_sq()
    }
}

/// The points of a scatter plot that show in a plot of `cells` (columns, rows) over their
/// bounding box: the first point of each cell, in order. A plot draws each point as a small
/// disc of many triangles; a 1 kHz record's 12 000 points in a plot 170 pixels wide land on
/// far fewer distinct pixels, and a cell of about the disc's radius keeps the cloud's look (an
/// occupancy grid, as a scatter plot's binning in datashader does). Points that are not
/// finite are dropped.
pub fn thin_scatter(points: &[[f64; 2]], cells: (usize, usize)) -> Vec<[f64; 2]> {
    let finite = || {
        points
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in finite() {
        for axis in 0..2 {
            lo[axis] = lo[axis].min(p[axis]);
            hi[axis] = hi[axis].max(p[axis]);
        }
    }
    let (columns, rows) = (cells.0.max(1), cells.1.max(1));
    let cell_of = |value: f64, axis: usize, count: usize| {
        let span = hi[axis] - lo[axis];
        if span > 0.0 {
            (((value - lo[axis]) / span) * count as f64).min(count as f64 - 1.0) as usize
        } else {
            0
        }
    };
    let mut taken = vec![false; columns * rows];
    finite()
        .filter(|p| {
            let cell = cell_of(p[1], 1, rows) * columns + cell_of(p[0], 0, columns);
            !std::mem::replace(&mut taken[cell], true)
        })
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_plot::{PlotBounds, PlotPoint};

    fn transform() -> PlotTransform {
        // 0..60 s across 600 points, -1..1 across 200 points.
        let frame = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(600.0, 200.0));
        PlotTransform::new(
            frame,
            PlotBounds::from_min_max([0.0, -1.0], [60.0, 1.0]),
            egui::Vec2b::FALSE,
        )
    }

    #[test]
    fn a_smooth_trace_keeps_few_points_and_stays_within_the_tolerance() {
        let full: Vec<[f64; 2]> = (0..6000)
            .map(|k| {
                let t = k as f64 * 0.01;
                [t, (t * 0.7).sin() * 0.8]
            })
            .collect();
        let transform = transform();
        let kept = simplify(&full, &transform, TOLERANCE_PX).points;
        assert!(kept.len() < 300, "{} points kept", kept.len());
        assert_eq!(kept.first(), full.first());
        assert_eq!(kept.last(), full.last());
        // Every dropped sample is within a pixel of the drawn line (M4 keeps a column's pixels,
        // not its exact geometry; measured here: 0.255 px at most).
        let screen = |p: &[f64; 2]| transform.position_from_point(&PlotPoint::new(p[0], p[1]));
        let mut segment = 0;
        for p in &full {
            while kept[segment + 1][0] < p[0] {
                segment += 1;
            }
            let d = Segment::new(screen(&kept[segment]), screen(&kept[segment + 1]))
                .distance_sq(screen(p))
                .sqrt();
            assert!(d <= 1.0, "{d} px off at t = {}", p[0]);
        }
    }

    #[test]
    fn a_quantized_trace_keeps_its_steps() {
        // A staircase: 8-bit steps of 2/256 held for 50 samples each.
        let full: Vec<[f64; 2]> = (0..6000)
            .map(|k| [k as f64 * 0.01, ((k / 50) % 7) as f64 * 2.0 / 256.0])
            .collect();
        let kept = simplify(&full, &transform(), TOLERANCE_PX).points;
        // Two points per step edge at most, and every level still drawn.
        assert!(kept.len() <= 2 * 120 + 2, "{}", kept.len());
        for level in 0..7 {
            let y = level as f64 * 2.0 / 256.0;
            assert!(kept.iter().any(|p| p[1] == y), "level {level}");
        }
    }

    #[test]
    fn a_noisy_dense_trace_keeps_at_most_four_points_a_pixel_column() {
        // 6000 samples toggling between two levels 10 points apart, over 600 columns.
        let full: Vec<[f64; 2]> = (0..6000)
            .map(|k| [k as f64 * 0.01, if (k * 7919) % 3 == 0 { 0.1 } else { 0.0 }])
            .collect();
        let kept = simplify(&full, &transform(), TOLERANCE_PX).points;
        assert!(kept.len() <= 4 * 601, "{}", kept.len());
        // Both levels still drawn in every column.
        for column in 0..600 {
            let t = column as f64 * 0.1;
            let here: Vec<f64> = kept
                .iter()
                .filter(|p| p[0] >= t && p[0] < t + 0.1)
                .map(|p| p[1])
                .collect();
            assert!(
                here.contains(&0.1) && here.contains(&0.0),
                "column {column}: {here:?}"
            );
        }
    }

    #[test]
    fn without_a_usable_transform_or_with_gaps_nothing_is_dropped() {
        let degenerate = PlotTransform::new(
            egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(0.0, 0.0)),
            PlotBounds::from_min_max([0.0, 0.0], [0.0, 0.0]),
            egui::Vec2b::FALSE,
        );
        let line: Vec<[f64; 2]> = (0..100).map(|k| [k as f64, 0.0]).collect();
        let unmapped = |points: &[[f64; 2]]| Simplified {
            points: points.to_vec(),
            screen_x: None,
        };
        assert_eq!(simplify(&line, &degenerate, TOLERANCE_PX), unmapped(&line));
        let mut gap = line.clone();
        gap[50][1] = f64::NAN;
        let kept = simplify(&gap, &transform(), TOLERANCE_PX);
        assert_eq!(kept.points.len(), 100);
        assert_eq!(kept.screen_x, None);
    }

    /// `points` as mapped to the screen at `px_per_x` points per unit of x, none dropped.
    fn mapped(points: &[[f64; 2]], px_per_x: f64) -> Simplified {
        Simplified {
            points: points.to_vec(),
            screen_x: Some(points.iter().map(|p| (p[0] * px_per_x) as f32).collect()),
        }
    }

    /// The pieces joined again: each shares its first point with the previous one's last.
    fn joined(pieces: &[(Vec<[f64; 2]>, bool)]) -> Vec<[f64; 2]> {
        let mut all: Vec<[f64; 2]> = Vec::new();
        for (k, (piece, _)) in pieces.iter().enumerate() {
            if k > 0 {
                assert_eq!(
                    all.last(),
                    piece.first(),
                    "piece {k} starts where the last ended"
                );
            }
            all.extend(&piece[usize::from(k > 0)..]);
        }
        all
    }

    #[test]
    fn a_noisy_trace_is_banded_where_its_points_fill_every_column() {
        let transform = transform();
        let px_per_s = transform.dpos_dvalue()[0];
        // Noise for the first 30 s, then a slow sine: the noise is banded, the sine is not.
        let full: Vec<[f64; 2]> = (0..6000)
            .map(|k| {
                let t = k as f64 * 0.01;
                let y = if t < 30.0 {
                    if (k * 7919) % 3 == 0 {
                        0.1
                    } else {
                        0.0
                    }
                } else {
                    (t * 0.7).sin() * 0.8
                };
                [t, y]
            })
            .collect();
        let simplified = simplify(&full, &transform, TOLERANCE_PX);
        let pieces = pieces(&simplified);
        let kept = simplified.points;
        assert_eq!(
            joined(&pieces),
            kept,
            "the pieces draw every kept point, in order"
        );
        let banded: Vec<&Vec<[f64; 2]>> = pieces
            .iter()
            .filter(|(_, band)| *band)
            .map(|(p, _)| p)
            .collect();
        assert!(!banded.is_empty());
        for piece in &banded {
            // No gap of more than a column inside a band: there the band is the polyline's
            // pixels, to within a column.
            assert!(piece
                .windows(2)
                .all(|w| (w[1][0] - w[0][0]) * px_per_s <= 1.0));
            assert!(
                piece.last().expect("points")[0] <= 30.0 + 0.1,
                "the sine is not banded"
            );
        }
        let in_bands: usize = banded.iter().map(|p| p.len()).sum();
        let noisy = kept.iter().filter(|p| p[0] < 30.0).count();
        assert!(
            in_bands * 10 >= noisy * 9,
            "{in_bands} of {noisy} noisy points banded"
        );
    }

    #[test]
    fn a_staircase_a_short_line_and_a_curve_back_in_x_are_polylines() {
        let staircase: Vec<[f64; 2]> = (0..6000)
            .map(|k| [k as f64 * 0.01, ((k / 50) % 7) as f64 * 2.0 / 256.0])
            .collect();
        let transform = transform();
        let kept = simplify(&staircase, &transform, TOLERANCE_PX);
        let px_per_s = transform.dpos_dvalue()[0];
        let split = pieces(&kept);
        assert!(
            split.iter().all(|(_, band)| !band),
            "{} pieces",
            split.len()
        );
        assert_eq!(joined(&split), kept.points);
        let short: Vec<[f64; 2]> = (0..5).map(|k| [k as f64 * 0.01, 0.0]).collect();
        assert_eq!(
            pieces(&mapped(&short, px_per_s)),
            vec![(short.clone(), false)]
        );
        // A noisy line drawn in full (the first frame) is not banded either.
        let noisy: Vec<[f64; 2]> = (0..100)
            .map(|k| [k as f64 * 0.01, (k % 2) as f64])
            .collect();
        assert!(pieces(&mapped(&noisy, px_per_s)).iter().any(|p| p.1));
        let unmapped = Simplified {
            points: noisy.clone(),
            screen_x: None,
        };
        assert_eq!(pieces(&unmapped), vec![(noisy, false)]);
        let circle: Vec<[f64; 2]> = (0..=200)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 200.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(
            pieces(&mapped(&circle, 300.0)),
            vec![(circle.clone(), false)]
        );
        assert_eq!(pieces(&mapped(&circle, f64::NAN)), vec![(circle, false)]);
    }

    #[test]
    fn any_time_series_is_split_into_joined_pieces_with_bands_only_where_gapless() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..500 {
            let n = rng.random_range(0..300);
            let px_per_x = 10f64.powf(rng.random_range(-1.0..2.0));
            // Steps from none (equal times) to several columns, in bursts.
            let mut x = 0.0;
            let points: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    x += match rng.random_range(0..4) {
                        0 => 0.0,
                        1 | 2 => rng.random_range(0.0..1.0) / px_per_x,
                        _ => rng.random_range(1.0..20.0) / px_per_x,
                    };
                    [x, rng.random_range(-1.0..1.0)]
                })
                .collect();
            let split = pieces(&mapped(&points, px_per_x));
            assert_eq!(joined(&split), points, "case {case}");
            for (piece, band) in &split {
                // An empty line is one empty piece (it keeps its legend entry).
                assert!(!piece.is_empty() || points.is_empty(), "case {case}");
                if *band {
                    assert!(piece.len() >= MIN_BAND_POINTS, "case {case}");
                    assert!(
                        piece
                            .windows(2)
                            .all(|w| ((w[1][0] - w[0][0]) * px_per_x) as f32 <= 1.0 + 1e-4),
                        "case {case}: a band across a gap"
                    );
                }
            }
        }
    }

    #[test]
    fn a_thinned_scatter_keeps_one_point_a_cell_and_the_clouds_extent() {
        // 12 000 points on a circle: a cloud drawn over a 100 x 50 grid.
        let points: Vec<[f64; 2]> = (0..12_000)
            .map(|k| {
                let a = f64::from(k) * 0.001;
                [a.cos(), 0.5 * a.sin()]
            })
            .chain([[f64::NAN, 0.0]])
            .collect();
        let thinned = super::thin_scatter(&points, (100, 50));
        assert!(thinned.len() < 400, "{} points", thinned.len());
        assert!(thinned.len() > 100, "{} points", thinned.len());
        let extent = |axis: usize, pick: fn(f64, f64) -> f64| {
            thinned.iter().map(|p| p[axis]).fold(thinned[0][axis], pick)
        };
        assert!(extent(0, f64::max) > 0.99 && extent(0, f64::min) < -0.99);
        assert!(extent(1, f64::max) > 0.49 && extent(1, f64::min) < -0.49);
        assert!(thinned.iter().all(|p| p[0].is_finite()));
        assert!(super::thin_scatter(&[], (10, 10)).is_empty());
    }
}
