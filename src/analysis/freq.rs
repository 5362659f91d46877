//! Bode data and stability margins of the open loop broken at the plant input,
//! L = -(C_φ φ/u + C_x x/u) ([`super::loops::open_loop`]), continuous (s = jω) or sampled
//! (z = e^{jωT}).

use serde::Serialize;

use super::model::TransferFunction;
use super::poly::C64;

/// Frequency response on a log grid.
#[derive(Clone, Debug, Serialize)]
pub struct Bode {
    pub omega_rad_per_s: Vec<f64>,
    pub magnitude_db: Vec<f64>,
    /// Unwrapped phase, degrees.
    pub phase_deg: Vec<f64>,
}

/// Gain and phase margins; `None` when there is no crossover on the grid.
#[derive(Clone, Debug, Serialize)]
pub struct Margins {
    /// Gain margin, dB: how much more (positive) gain the loop takes at the phase crossover.
    pub gain_margin_db: Option<f64>,
    pub phase_crossover_rad_per_s: Option<f64>,
    /// Phase margin, degrees, at the gain crossover.
    pub phase_margin_deg: Option<f64>,
    pub gain_crossover_rad_per_s: Option<f64>,
}

/// The open loop's Bode data from `low` to `high` rad/s (at most the Nyquist frequency when
/// sampled), `points` values.
pub fn bode(
    open_loop: &TransferFunction,
    sample_time_secs: Option<f64>,
    low_rad_per_s: f64,
    high_rad_per_s: f64,
    points: usize,
) -> Bode {
    let high = match sample_time_secs {
        Some(ts) => high_rad_per_s.min(std::f64::consts::PI / ts),
        None => high_rad_per_s,
    };
    let points = points.max(2);
    let omega: Vec<f64> = (0..points)
        .map(|k| {
            let f = k as f64 / (points - 1) as f64;
            (low_rad_per_s.ln() + f * (high.ln() - low_rad_per_s.ln())).exp()
        })
        .collect();
    let mut magnitude_db = Vec::with_capacity(points);
    let mut phase_deg: Vec<f64> = Vec::with_capacity(points);
    for &w in &omega {
        let point = match sample_time_secs {
            None => C64::new(0.0, w),
            Some(ts) => C64::from_polar(1.0, w * ts),
        };
        let value = open_loop.eval(point);
        magnitude_db.push(20.0 * value.norm().log10());
        let mut phase = value.arg().to_degrees();
        if let Some(&last) = phase_deg.last() {
            while phase - last > 180.0 {
                phase -= 360.0;
            }
            while phase - last < -180.0 {
                phase += 360.0;
            }
        }
        phase_deg.push(phase);
    }
    Bode {
        omega_rad_per_s: omega,
        magnitude_db,
        phase_deg,
    }
}

/// Margins read off Bode data: the first gain crossover (0 dB) and the first phase crossover
/// (-180° modulo 360°), interpolated in log frequency.
pub fn margins(bode: &Bode) -> Margins {
    let w = &bode.omega_rad_per_s;
    let interpolate = |k: usize, f: f64| (w[k - 1].ln() + f * (w[k].ln() - w[k - 1].ln())).exp();
    let mut out = Margins {
        gain_margin_db: None,
        phase_crossover_rad_per_s: None,
        phase_margin_deg: None,
        gain_crossover_rad_per_s: None,
    };
    for k in 1..w.len() {
        let (m0, m1) = (bode.magnitude_db[k - 1], bode.magnitude_db[k]);
        if out.gain_crossover_rad_per_s.is_none() && (m0 >= 0.0) != (m1 >= 0.0) {
            let f = m0 / (m0 - m1);
            let phase = bode.phase_deg[k - 1] + f * (bode.phase_deg[k] - bode.phase_deg[k - 1]);
            out.gain_crossover_rad_per_s = Some(interpolate(k, f));
            out.phase_margin_deg = Some(wrap_deg(phase + 180.0));
        }
        // Distance to the nearest odd multiple of 180°.
        let to_crossing = |p: f64| wrap_deg(p + 180.0);
        let (p0, p1) = (
            to_crossing(bode.phase_deg[k - 1]),
            to_crossing(bode.phase_deg[k]),
        );
        if out.phase_crossover_rad_per_s.is_none()
            && (p0 >= 0.0) != (p1 >= 0.0)
            && (p0 - p1).abs() < 180.0
        {
            let f = p0 / (p0 - p1);
            let magnitude = m0 + f * (m1 - m0);
            out.phase_crossover_rad_per_s = Some(interpolate(k, f));
            out.gain_margin_db = Some(-magnitude);
        }
    }
    out
}

/// An angle wrapped into [-180°, 180°).
fn wrap_deg(angle_deg: f64) -> f64 {
    (angle_deg + 180.0).rem_euclid(360.0) - 180.0
}
