//! Every preset's closed-loop trace, bit for bit, against the recorded reference
//! `tests/reference/preset_traces.json`: a change meant to leave the behaviour alone (a
//! refactoring, a faster formula that should give the same numbers) must leave every bit of
//! every sample as it was.
//!
//! Each preset runs 20 s from seed 3; every field of every sample goes into a 64-bit FNV-1a
//! hash of its bits, and the last sample is kept in full to show what moved.
//! `UPDATE_REFERENCE=1 cargo test --test preset_traces` records a new reference after an
//! intended change of the physics; review the diff before committing it.

#![cfg(not(target_arch = "wasm32"))]

use std::collections::BTreeMap;

use pendulab::sim::Sample;
use pendulab::{presets, Simulation};
use serde::{Deserialize, Serialize};

const REFERENCE: &str = "tests/reference/preset_traces.json";
const SECONDS: f64 = 20.0;
const SEED: u64 = 3;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Trace {
    samples: usize,
    /// FNV-1a over the bits of every field of every sample, as 16 hex digits.
    hash: String,
    last: Sample,
}

/// 64-bit FNV-1a, fed the little-endian bytes of each word.
struct Fnv(u64);

impl Fnv {
    fn word(&mut self, word: u64) {
        for byte in word.to_le_bytes() {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

fn hash(trace: &[Sample]) -> String {
    let mut fnv = Fnv(0xcbf2_9ce4_8422_2325);
    for s in trace {
        for value in [
            s.time_secs,
            s.control_v,
            s.measured_position_m,
            s.measured_angle_rad,
            s.position_m,
            s.velocity_m_per_s,
            s.angle_rad,
            s.angular_velocity_rad_per_s,
            s.wheel_travel_m,
            s.motor_current_a,
            s.peak_mesh_force_n,
            s.traction_force_n,
            s.angle_zero_rad,
        ] {
            fnv.word(value.to_bits());
        }
        fnv.word(
            u64::from(s.tire_slipping)
                | u64::from(s.mesh_free) << 1
                | u64::from(s.worm_locked) << 2,
        );
    }
    format!("{:016x}", fnv.0)
}

fn traces() -> BTreeMap<String, Trace> {
    presets::all()
        .into_iter()
        .map(|preset| {
            let mut simulation =
                Simulation::new((preset.build)(), SEED).expect("every preset is valid");
            let trace = simulation.run(SECONDS);
            let last = trace.last().cloned().expect("a non-empty trace");
            let entry = Trace {
                samples: trace.len(),
                hash: hash(&trace),
                last,
            };
            (preset.name.to_string(), entry)
        })
        .collect()
}

#[test]
fn every_preset_trace_is_bit_for_bit_the_recorded_one() {
    let traces = traces();
    if std::env::var_os("UPDATE_REFERENCE").is_some() {
        let text = serde_json::to_string_pretty(&traces).expect("serializes");
        std::fs::write(REFERENCE, text + "\n").expect("writes the reference");
    }
    let text = std::fs::read_to_string(REFERENCE).expect("reference file");
    let reference: BTreeMap<String, Trace> = serde_json::from_str(&text).expect("parses");
    assert_eq!(
        traces.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>(),
        "the presets changed"
    );
    let changed: Vec<String> = traces
        .iter()
        .filter(|(name, trace)| reference[*name] != **trace)
        .map(|(name, trace)| {
            format!(
                "{name}: {} samples, hash {}, last {:?}\n  recorded: {} samples, hash {}, last {:?}",
                trace.samples,
                trace.hash,
                trace.last,
                reference[name].samples,
                reference[name].hash,
                reference[name].last
            )
        })
        .collect();
    assert!(changed.is_empty(), "{}", changed.join("\n"));
}

#[test]
fn the_hash_sees_the_last_bit_of_any_sample() {
    let mut simulation =
        Simulation::new(presets::find("all-effects").expect("preset"), SEED).expect("valid");
    let trace = simulation.run(1.0);
    let mut changed = trace.clone();
    changed[50].angle_rad = f64::from_bits(changed[50].angle_rad.to_bits() ^ 1);
    assert_ne!(hash(&trace), hash(&changed));
    let mut flag = trace.clone();
    flag[10].worm_locked = !flag[10].worm_locked;
    assert_ne!(hash(&trace), hash(&flag));
}
