//! A pole's damping ratio and natural frequency: what a root-locus data tip gives beside the
//! pole (as python-control's and MATLAB's `damp` compute them).

use super::poly::C64;

/// The damping ratio and natural frequency of a pole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping {
    /// ζ = -Re(s) / |s|: 1 on the negative real axis, 0 on the imaginary axis, negative for
    /// an unstable pole; dimensionless.
    pub ratio: f64,
    /// ω_n = |s|, rad/s.
    pub natural_freq_rad_per_s: f64,
}

impl Damping {
    /// Of a pole `s` of a continuous system: the second-order pole written
    /// s = -ζ ω_n ± j ω_n √(1 - ζ²) (Franklin, Powell and Emami-Naeini, *Feedback Control of
    /// Dynamic Systems*, the second-order response), so ω_n = |s| and ζ = -Re(s) / ω_n.
    /// None at s = 0, where ζ is undefined.
    pub fn of_s(s: C64) -> Option<Self> {
        let natural_freq_rad_per_s = s.norm();
        (natural_freq_rad_per_s > 0.0 && natural_freq_rad_per_s.is_finite()).then(|| Self {
            ratio: -s.re / natural_freq_rad_per_s,
            natural_freq_rad_per_s,
        })
    }

    /// Of a pole `z` of a system sampled every `sample_time_secs`: that of its continuous
    /// pole, [`s_of_z`]. None at z = 0 (a pure delay, s → -∞) and at z = 1 (s = 0), and for
    /// a sample time that is not positive.
    pub fn of_z(z: C64, sample_time_secs: f64) -> Option<Self> {
        Self::of_s(s_of_z(z, sample_time_secs)?)
    }
}

/// The continuous pole `s`, 1/s, whose samples every `sample_time_secs` a pole `z` of the
/// sampled system gives: z = e^(s T), s = ln(z) / T on the principal branch (|Im s| ≤ π / T;
/// Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, the mapping from s to
/// z). None at z = 0 (a pure delay, s → -∞) and for a sample time that is not positive.
pub fn s_of_z(z: C64, sample_time_secs: f64) -> Option<C64> {
    if z.norm() == 0.0 || sample_time_secs.is_nan() || sample_time_secs <= 0.0 {
        return None;
    }
    Some(z.ln() / sample_time_secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn a_3_4_5_pole_has_damping_0_6_at_5_rad_per_s() {
        let d = Damping::of_s(C64::new(-3.0, 4.0)).expect("defined");
        assert!(
            close(d.ratio, 0.6) && close(d.natural_freq_rad_per_s, 5.0),
            "{d:?}"
        );
        // The conjugate is the same pole shape; a pole on the right has negative damping.
        assert_eq!(Damping::of_s(C64::new(-3.0, -4.0)), Some(d));
        let unstable = Damping::of_s(C64::new(2.0, 0.0)).expect("defined");
        assert!(close(unstable.ratio, -1.0) && close(unstable.natural_freq_rad_per_s, 2.0));
        assert_eq!(Damping::of_s(C64::new(0.0, 0.0)), None);
    }

    #[test]
    fn a_sampled_pole_maps_back_to_its_continuous_one() {
        let t = 0.01;
        let s = C64::new(-3.0, 4.0);
        let d = Damping::of_z((s * t).exp(), t).expect("defined");
        assert!(
            close(d.ratio, 0.6) && close(d.natural_freq_rad_per_s, 5.0),
            "{d:?}"
        );
        // z = 0 is a sample of delay; z = 1 an integrator.
        assert_eq!(Damping::of_z(C64::new(0.0, 0.0), t), None);
        assert_eq!(Damping::of_z(C64::new(1.0, 0.0), t), None);
        assert_eq!(Damping::of_z(C64::new(0.5, 0.0), 0.0), None);
    }
}
