//! Root locus of 1000 parameter values, the work the app redoes every frame while a slider
//! moves. Goal: at most 2 ms natively. Figures and machine in BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use pendulab::analysis::rlocus::{root_locus, LocusParam, LocusRequest};
use pendulab::control::ControllerMode;
use pendulab::params::Params;

fn request(param: LocusParam, params: &Params, discrete: bool) -> LocusRequest {
    let mut request = LocusRequest::default_for(param, params, discrete);
    request.steps = 1000;
    request
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("root_locus_1000");
    let full = Params::default();
    let mut pid_only = Params::default();
    pid_only.controller.mode = ControllerMode::Pid;
    let cases = [
        ("pid_angle_loop_gain_s", &pid_only, LocusParam::Gain, false),
        ("full_loop_kp_s", &full, LocusParam::Kp, false),
        ("full_loop_kp_z", &full, LocusParam::Kp, true),
        (
            "full_loop_stick_length_s",
            &full,
            LocusParam::StickLength,
            false,
        ),
    ];
    for (name, params, param, discrete) in cases {
        let request = request(param, params, discrete);
        root_locus(params, &request).expect("computes");
        group.bench_function(name, |b| b.iter(|| root_locus(params, &request)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
