//! Inference latency of the paper network (random weights, PyTorch's initialisation) on real
//! Argoverse 1 scenes in training mode (seed 0): the scene with the most lane nodes and the one at
//! the median, batch 1 on one thread and on 2 (matmuls split); and 16 scenes around the median on
//! 2 threads (a scene per thread). Scenes come
//! from `../shared/data/argoverse1` next to the checkout, else from the 5 bundled fixtures.
//!
//!     cargo bench -p cooptraj-infer --bench predict

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::Batch;
use infer::Workspace;

mod paper_scenes;
use paper_scenes::{paper_model, scenes};

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let model = paper_model(tmp.path());
    let graphs = scenes();
    let n = graphs.len();
    let mut group = c.benchmark_group("predict_paper");
    group.sample_size(10);
    for (name, g) in [("largest", &graphs[n - 1]), ("median", &graphs[n / 2])] {
        let mut ws = Workspace::default();
        let id = format!("{name}_{}_lanes_batch1_1thread", g.lanes.ctr.len());
        group.bench_function(id, |b| b.iter(|| model.predict_with(g, &mut ws).unwrap()));
    }
    let two = infer::Model::load(tmp.path()).unwrap().with_threads(2);
    for (name, g) in [("largest", &graphs[n - 1]), ("median", &graphs[n / 2])] {
        let id = format!("{name}_{}_lanes_batch1_2threads", g.lanes.ctr.len());
        group.bench_function(id, |b| b.iter(|| two.predict(g).unwrap()));
    }
    let mid = &graphs[n.saturating_sub(16) / 2..][..16.min(n)];
    let batch = Batch::collate(mid).unwrap();
    group.bench_function(format!("batch{}_2threads", mid.len()), |b| {
        b.iter(|| two.predict_batch(&batch).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
