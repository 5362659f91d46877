//! The sensors and the 8-bit interface between the cart and the computer (sections 2.2, 2.4):
//! what the controller reads and what the motor driver receives.
//!
//! The angle sensor reads φ + φ_0 + r t + noise (effects `angle_offset`, `sensor_noise`) into
//! an ADC over ±0.349 rad; the position is the wheel encoder's count (the wheel's travel, not the
//! cart's: they differ while the tires slip) over ±1 m; the control voltage leaves through a DAC
//! over ±1.5 V. With `quantization` off the values pass exactly, still clamped to the ranges.
//! A rig may state its own steps instead (an incremental encoder's count, a 16-bit DAC):
//! `interface.*_step_*`, a zero step passing the signal exactly.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::Measurement;
use crate::params::Params;
use crate::plant::PlantState;

/// Rounds `value` to the nearest level of a signed `bits`-bit converter spanning ±`range`
/// (two's-complement codes -2^(b-1) .. 2^(b-1) - 1, step 2 range / 2^b).
pub fn quantize(value: f64, range: f64, bits: u32) -> f64 {
    let levels = f64::from(2_u32.pow(bits.min(30)));
    let step = 2.0 * range / levels;
    let code = (value / step)
        .round()
        .clamp(-levels / 2.0, levels / 2.0 - 1.0);
    code * step
}

/// Rounds `value` to the nearest multiple of `step` (an encoder's count, a DAC's level); a
/// zero step passes it exactly.
pub fn quantize_step(value: f64, step: f64) -> f64 {
    if step > 0.0 {
        (value / step).round() * step
    } else {
        value
    }
}

/// Quantizes a reading by the stated step, or else by `bits` over ±`range`.
fn converter(value: f64, step: Option<f64>, range: f64, bits: u32) -> f64 {
    match step {
        Some(step) => quantize_step(value, step),
        None => quantize(value, range, bits),
    }
}

/// Converts the plant's state into the controller's measurement at time `time_secs`.
pub fn measure(
    params: &Params,
    state: &PlantState,
    time_secs: f64,
    rng: &mut ChaCha8Rng,
) -> Measurement {
    let effects = &params.effects;
    let interface = &params.interface;
    let mut angle_rad = state.angle_rad;
    if effects.angle_offset.enabled {
        angle_rad +=
            effects.angle_offset.offset_rad + effects.angle_offset.drift_rad_per_s * time_secs;
    }
    if effects.sensor_noise.enabled {
        let standard: f64 = StandardNormal.sample(rng);
        angle_rad += effects.sensor_noise.angle_std_rad * standard;
    }
    let mut position_m = state.wheel_travel_m;
    if effects.quantization.enabled {
        angle_rad = converter(
            angle_rad,
            interface.angle_step_rad,
            interface.angle_range_rad,
            effects.quantization.angle_bits,
        );
        position_m = converter(
            position_m,
            interface.position_step_m,
            interface.position_range_m,
            effects.quantization.position_bits,
        );
    }
    Measurement {
        time_secs,
        position_m: position_m.clamp(-interface.position_range_m, interface.position_range_m),
        angle_rad: angle_rad.clamp(-interface.angle_range_rad, interface.angle_range_rad),
    }
}

/// The voltage the DAC puts out for a requested control voltage, V.
pub fn dac_v(params: &Params, requested_v: f64) -> f64 {
    let range_v = params.interface.control_range_v;
    let clamped_v = requested_v.clamp(-range_v, range_v);
    if params.effects.quantization.enabled {
        let step = params.interface.control_step_v;
        converter(
            clamped_v,
            step,
            range_v,
            params.effects.quantization.dac_bits,
        )
        .clamp(-range_v, range_v)
    } else {
        clamped_v
    }
}

/// A uniform draw in [-1, 1), for random excitations.
pub fn uniform_unit(rng: &mut ChaCha8Rng) -> f64 {
    rng.random_range(-1.0..1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_bit_steps_match_section_2_4() {
        // ±0.349 rad on 8 bits: 2.73e-3 rad; ±1 m: 7.8 mm; ±1.5 V: 11.7 mV.
        assert!((quantize(1e-3, 0.349, 8) - 0.0).abs() < 1e-15);
        assert!((quantize(2.0e-3, 0.349, 8) - 2.7266e-3).abs() < 1e-6);
        assert!((quantize(0.006, 1.0, 8) - 0.0078125).abs() < 1e-12);
        assert!((quantize(0.01, 1.5, 8) - 0.01171875).abs() < 1e-12);
        assert!((quantize(5.0, 1.5, 8) - 1.48828125).abs() < 1e-12);
        assert!((quantize(-5.0, 1.5, 8) + 1.5).abs() < 1e-12);
    }
}
