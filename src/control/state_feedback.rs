//! State feedback with the user's gains, the law lab carts commonly run:
//! V_c = k_x x + k_φ φ + k_xd ẋ + k_φd φ̇, the velocities estimated from the sampled
//! measurements by filtered differences (v_k = (1 - α) v_{k-1} + α (y_k - y_{k-1}) / T_s,
//! α = T_s / (τ + T_s)), as a real-time program estimates them. An LQR design is one choice of
//! the gains (k = -K); here they are stated, as a rig's controller facts give them.

use serde::{Deserialize, Serialize};

/// The gains and the velocity estimator of the state-feedback law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StateFeedbackParams {
    /// Position gain k_x, V/m. Default 0.9.
    pub kx_v_per_m: f64,
    /// Angle gain k_φ, V/rad. Default 12.
    pub kphi_v_per_rad: f64,
    /// Velocity gain k_xd, V s/m. Default 2.4.
    pub kxd_v_secs_per_m: f64,
    /// Angular velocity gain k_φd, V s/rad. Default 2.3.
    pub kphid_v_secs_per_rad: f64,
    /// Time constant of the low-pass filter on the differenced position and angle, s.
    /// Default 0.03 s, the LQR's.
    pub velocity_filter_secs: f64,
}

impl Default for StateFeedbackParams {
    /// The thesis cart's LQR gain at the default weights (`pendulab simulate --preset lqr`:
    /// K = (-0.93, -2.44, -12.1, -2.28)), negated and rounded: a law known to balance it.
    fn default() -> Self {
        Self {
            kx_v_per_m: 0.9,
            kphi_v_per_rad: 12.0,
            kxd_v_secs_per_m: 2.4,
            kphid_v_secs_per_rad: 2.3,
            velocity_filter_secs: 0.03,
        }
    }
}

impl StateFeedbackParams {
    /// The gain as the LQR's K of u = -K (x, ẋ, φ, φ̇).
    pub fn as_lqr_gain(&self) -> [f64; 4] {
        [
            -self.kx_v_per_m,
            -self.kxd_v_secs_per_m,
            -self.kphi_v_per_rad,
            -self.kphid_v_secs_per_rad,
        ]
    }
}

/// The fact key of a measured run's controller: `# state_feedback: from_s=0 kx=17 ...`.
pub const STATE_FEEDBACK_FACT: &str = "state_feedback";

/// The keys of a gains line: `from_s` (optional, 0), the four gains (required) and
/// `filter_s`, the velocity filter's time constant (optional: unstated, a replay estimates it).
const GAIN_KEYS: [&str; 6] = ["from_s", "kx", "kphi", "kxd", "kphid", "filter_s"];

/// The state-feedback gains a measured run states to be in force from a time on: one
/// `state_feedback` fact line, `from_s=1.112 kx=15.8 kphi=57.1 kxd=17.3 kphid=10.7`, in the
/// law's units (V/m, V/rad, V s/m, V s/rad), with `filter_s=0.066` when the velocity filter
/// is known.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatedGains {
    /// From when the gains are in force, s on the record's clock.
    pub from_secs: f64,
    pub kx_v_per_m: f64,
    pub kphi_v_per_rad: f64,
    pub kxd_v_secs_per_m: f64,
    pub kphid_v_secs_per_rad: f64,
    /// The velocity filter's time constant when the file states it, s.
    pub velocity_filter_secs: Option<f64>,
    /// The file's line the gains were read from (0 when made in code).
    pub line: usize,
}

impl StatedGains {
    /// Reads a line's value (what follows `state_feedback:`); the error says what is wrong
    /// in words, for the caller to put the line number to.
    pub fn parse(text: &str, line: usize) -> Result<Self, String> {
        let mut values = [None; 6];
        // Pairs apart by spaces, commas or semicolons; `kx = 17` as `kx=17`.
        let mut normal = text.replace([',', ';'], " ");
        while normal.contains(" =") || normal.contains("= ") {
            normal = normal.replace(" =", "=").replace("= ", "=");
        }
        for pair in normal.split_whitespace() {
            let (key, value_text) = pair
                .split_once('=')
                .ok_or_else(|| format!("`{pair}` is not key=value"))?;
            let index = GAIN_KEYS.iter().position(|k| *k == key).ok_or_else(|| {
                format!(
                    "unknown key `{key}` (the keys are: {})",
                    GAIN_KEYS.join(", ")
                )
            })?;
            if values[index].is_some() {
                return Err(format!("`{key}` given twice"));
            }
            let value: f64 = value_text
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| format!("`{value_text}` for `{key}` is not a finite number"))?;
            values[index] = Some(value);
        }
        let gain = |index: usize| {
            values[index].ok_or_else(|| {
                format!(
                    "`{}` is missing (a gains line states kx, kphi, kxd and kphid)",
                    GAIN_KEYS[index]
                )
            })
        };
        let velocity_filter_secs = values[5];
        if velocity_filter_secs.is_some_and(|secs| secs < 0.0) {
            return Err("`filter_s` must not be negative".into());
        }
        Ok(Self {
            from_secs: values[0].unwrap_or(0.0),
            kx_v_per_m: gain(1)?,
            kphi_v_per_rad: gain(2)?,
            kxd_v_secs_per_m: gain(3)?,
            kphid_v_secs_per_rad: gain(4)?,
            velocity_filter_secs,
            line,
        })
    }

    /// The line's value as a file writes it.
    pub fn to_fact_text(&self) -> String {
        let mut text = format!(
            "from_s={} kx={} kphi={} kxd={} kphid={}",
            self.from_secs,
            self.kx_v_per_m,
            self.kphi_v_per_rad,
            self.kxd_v_secs_per_m,
            self.kphid_v_secs_per_rad
        );
        if let Some(secs) = self.velocity_filter_secs {
            text.push_str(&format!(" filter_s={secs}"));
        }
        text
    }

    /// The law's settings: these gains, the stated filter or else `filter_secs`.
    pub fn params(&self, filter_secs: f64) -> StateFeedbackParams {
        StateFeedbackParams {
            kx_v_per_m: self.kx_v_per_m,
            kphi_v_per_rad: self.kphi_v_per_rad,
            kxd_v_secs_per_m: self.kxd_v_secs_per_m,
            kphid_v_secs_per_rad: self.kphid_v_secs_per_rad,
            velocity_filter_secs: self.velocity_filter_secs.unwrap_or(filter_secs),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gains_line_reads_back_as_written() {
        let gains = StatedGains::parse("from_s=1.112 kx=15.8 kphi=57.1 kxd=17.3 kphid=10.7", 9)
            .expect("valid");
        assert_eq!(gains.from_secs, 1.112);
        assert_eq!(gains.params(0.05).kphid_v_secs_per_rad, 10.7);
        assert_eq!(gains.params(0.05).velocity_filter_secs, 0.05);
        assert_eq!(StatedGains::parse(&gains.to_fact_text(), 9), Ok(gains));
        let filtered = StatedGains::parse("kx=1 kphi=2 kxd=3 kphid=4 filter_s=0.02", 1);
        assert_eq!(
            filtered.map(|g| g.params(0.05).velocity_filter_secs),
            Ok(0.02)
        );
    }

    #[test]
    fn a_bad_gains_line_says_what_is_wrong() {
        for (text, says) in [
            ("kx=1 kphi=2 kxd=3", "`kphid` is missing"),
            ("kx=1 kphi=2 kxd=3 kphid=x", "`x` for `kphid`"),
            ("kx=1 kphi=2 kxd=3 kphid=4 kp=2", "unknown key `kp`"),
            ("kx=1 kx=2", "given twice"),
            ("kx 1", "not key=value"),
            ("kx=1 kphi=2 kxd=3 kphid=4 filter_s=-1", "negative"),
            ("kx=inf kphi=2 kxd=3 kphid=4", "not a finite number"),
        ] {
            let error = StatedGains::parse(text, 3).expect_err(text);
            assert!(error.contains(says), "{text}: {error}");
        }
    }
}
