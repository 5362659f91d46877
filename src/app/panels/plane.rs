//! What the pole plots share: a plot of the complex plane, the unit circle of the z-plane,
//! a locus's branches and marked poles, and the data tip that reads a pole's damping, natural
//! frequency and parameter value.

use egui_plot::{Legend, Plot, PlotPoints, PlotTransform, Points};

use crate::analysis::damping::Damping;
use crate::analysis::poly::C64;

use crate::app::{lines, theme};

/// The unit circle of a z-plane plot.
pub fn unit_circle(at: &PlotTransform) -> lines::Drawn {
    let circle: Vec<[f64; 2]> = (0..=200)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 200.0;
            [a.cos(), a.sin()]
        })
        .collect();
    lines::line(UNIT_CIRCLE, &circle, at).color(theme::GRID)
}

/// The unit circle's name in a z-plane plot.
pub const UNIT_CIRCLE: &str = "unit circle";

/// A plot of the complex plane (Re, Im at one scale) in the analysis panel, `id` its name
/// (its memory under `egui::Id::unique(id)`: [`super::LOCUS_PLOT`], [`super::LQR_PLOT`]).
pub fn complex_plane<'a>(id: &str, ui: &egui::Ui) -> Plot<'a> {
    theme::narrow_x_axis(Plot::new(id).id(egui::Id::unique(id)), "Re")
        .height((ui.available_height() * 0.55).max(160.0))
        .data_aspect(1.0)
        .legend(Legend::default())
        .y_axis_label("Im")
}

/// A locus swept over a parameter, for the data tip.
pub struct Swept<'a> {
    /// The parameter as the tip writes it ("kp", "R").
    pub name: &'a str,
    pub points: SweptPoints<'a>,
    /// The configuration's own value, where the marked poles are.
    pub current: f64,
}

/// The points of a swept locus with their parameter values.
pub enum SweptPoints<'a> {
    /// `branches[b][k]` at `values[k]`: a root locus.
    Shared {
        values: &'a [f64],
        branches: &'a [Vec<C64>],
    },
    /// Each point with its value: the LQR poles, whose s-plane branches have gaps.
    Paired(&'a [Vec<(f64, C64)>]),
}

impl SweptPoints<'_> {
    /// The value of the point nearest `pole`, with its squared distance.
    fn nearest(&self, pole: C64) -> Option<(f64, f64)> {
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
pub fn pole_tip<'a>(
    sample_time_secs: Option<f64>,
    swept: Swept<'a>,
) -> impl Fn(&egui_plot::HoverPosition<'_>) -> Option<String> + 'a {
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
pub fn branch_line(
    name: &str,
    branch: impl IntoIterator<Item = C64>,
    at: &PlotTransform,
) -> lines::Drawn {
    let points: Vec<[f64; 2]> = branch.into_iter().map(|z| [z.re, z.im]).collect();
    lines::line(name, &points, at).color(theme::BRANCH)
}

/// Closed-loop poles marked on a locus plot.
pub fn pole_marks(name: &str, poles: &[C64]) -> Points<'static> {
    let points: Vec<[f64; 2]> = poles.iter().map(|z| [z.re, z.im]).collect();
    Points::new(name, PlotPoints::from(points))
        .radius(5.0)
        .color(theme::POLE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pole_tip_names_the_branch_points_value_and_else_the_current_one() {
        let branches = vec![vec![C64::new(-1.0, 0.0), C64::new(-2.0, 0.0)]];
        let values = [0.5, 1.0];
        let kp_locus = || Swept {
            name: "kp",
            points: SweptPoints::Shared {
                values: &values,
                branches: &branches,
            },
            current: 0.75,
        };
        let tip = pole_tip(None, kp_locus());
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
        let z_tip = pole_tip(Some(0.01), kp_locus());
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
