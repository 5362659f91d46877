//! Closed-loop simulation speed with every effect on (the `all-effects` preset): simulated
//! seconds per wall second. Criterion reports throughput in samples per second; one sample is
//! T_s = 10 ms of simulated time, so divide by 100 for simulated seconds per wall second.
//!
//! Measured on the 2-core Xeon of BENCHMARKS.md (2026-12-14): all-effects 1.95 to 2.10 ms per
//! 10 s simulated (4 760 to 5 130 times real time), thesis-1m 1.52 to 1.62 ms (6 170 to 6 560).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pendulab::{presets, Simulation};

const SIMULATED_SECS: f64 = 10.0;

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    for name in ["all-effects", "thesis-1m"] {
        let params = presets::find(name).expect("preset exists");
        let samples = (SIMULATED_SECS / params.interface.sample_time_secs).round() as u64;
        // The run must last the whole time, or the figure would flatter.
        let mut check = Simulation::new(params.clone(), 1).expect("valid preset");
        assert_eq!(
            check.run(SIMULATED_SECS).len() as u64,
            samples,
            "{name} ended early"
        );
        group.throughput(Throughput::Elements(samples));
        group.bench_function(format!("{name}_10s"), |b| {
            b.iter(|| {
                let mut simulation = Simulation::new(params.clone(), 1).expect("valid preset");
                simulation.run(SIMULATED_SECS)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
