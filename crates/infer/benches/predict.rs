//! Inference latency of the paper network (random weights, PyTorch's initialisation) on real
//! Argoverse 1 scenes in training mode (seed 0): the scene with the most lane nodes and the one at
//! the median, batch 1 on one thread; and 16 scenes around the median on 2 threads. Scenes come
//! from `../shared/data/argoverse1` next to the checkout, else from the 5 bundled fixtures.
//!
//!     cargo bench -p cooptraj-infer --bench predict

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::{Batch, Dataset, Sampling, SceneGraph};
use infer::architecture::Architecture;
use infer::write_export::{random_tensors, write_export};
use infer::{Model, Workspace};

fn scenes() -> Vec<SceneGraph> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let shared = root.join("../shared/data/argoverse1");
    let dir: PathBuf = if shared.is_dir() {
        shared
    } else {
        eprintln!(
            "{} absent: using the bundled fixture scenes",
            shared.display()
        );
        root.join("tests/fixtures/argoverse1")
    };
    let ds = Dataset::open(&dir.join("forecasting"), &dir.join("map_files")).unwrap();
    let sampling = Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed: 0,
        epoch: 0,
    };
    let mut graphs: Vec<SceneGraph> = (0..ds.len())
        .map(|i| ds.get(i, &sampling).unwrap())
        .collect();
    graphs.sort_by_key(|g| g.lanes.ctr.len());
    graphs
}

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let arch = Architecture::paper(false);
    write_export(tmp.path(), &arch, &random_tensors(&arch, 0)).unwrap();
    let model = Model::load(tmp.path()).unwrap();
    let graphs = scenes();
    let n = graphs.len();
    let mut group = c.benchmark_group("predict_paper");
    group.sample_size(10);
    for (name, g) in [("largest", &graphs[n - 1]), ("median", &graphs[n / 2])] {
        let mut ws = Workspace::default();
        let id = format!("{name}_{}_lanes_batch1_1thread", g.lanes.ctr.len());
        group.bench_function(id, |b| b.iter(|| model.predict_with(g, &mut ws).unwrap()));
    }
    let mid = &graphs[n.saturating_sub(16) / 2..][..16.min(n)];
    let batch = Batch::collate(mid).unwrap();
    let two = Model::load(tmp.path()).unwrap().with_threads(2);
    group.bench_function(format!("batch{}_2threads", mid.len()), |b| {
        b.iter(|| two.predict_batch(&batch).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
