//! Generation of one synthetic scene on one thread, map already loaded: the real-roads family on
//! each city of the real maps (the shared set's full maps, else the fixture crops) beside the
//! grid family (`default`) on its own network, in one run. Issue 27's bound: a real-roads scene
//! at most 5 ms median, so the loader never makes the trainer wait.
//!
//! `cargo bench --bench synth_scene`

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::synth::{self, real_roads::RealRoads};
use std::hint::black_box;

mod support;

fn bench(c: &mut Criterion) {
    let (_, map_dir, label) = support::argoverse_dirs();
    let mut g = c.benchmark_group(format!("synth_scene_{label}"));
    g.sample_size(30);
    let net = synth::network(7);
    let mut index = 0usize;
    g.bench_function("grid_default", |b| {
        b.iter(|| {
            index += 1;
            black_box(synth::simulate_scene(&net, 7, index))
        })
    });
    let all = RealRoads::open(&map_dir, None).unwrap();
    for city in all.cities() {
        let one = RealRoads::open(&map_dir, Some(std::slice::from_ref(&city.0))).unwrap();
        let mut index = 0usize;
        g.bench_function(format!("real_roads_{}", city.0), |b| {
            b.iter(|| {
                index += 1;
                black_box(one.simulate(7, index).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
