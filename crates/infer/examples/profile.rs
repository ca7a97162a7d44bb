//! Per-module FLOPs and time of the paper network (random weights) on the real scene with the
//! most lane nodes (`../shared/data/argoverse1`, else the bundled fixtures), one thread.
//!
//!     cargo run --release -p cooptraj-infer --example profile [-- RUNS]

use std::path::Path;

use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::{Dataset, Sampling};
use infer::architecture::Architecture;
use infer::profile::profile;
use infer::write_export::{random_tensors, write_export};
use infer::{Model, Workspace};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(5, |r| r.parse().expect("RUNS"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let shared = root.join("../shared/data/argoverse1");
    let dir = if shared.is_dir() {
        shared
    } else {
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
    let graph = (0..ds.len())
        .map(|i| ds.get(i, &sampling).unwrap())
        .max_by_key(|g| g.lanes.ctr.len())
        .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let arch = Architecture::paper(false);
    write_export(tmp.path(), &arch, &random_tensors(&arch, 0)).unwrap();
    let model = Model::load(tmp.path()).unwrap();
    let costs = profile(&model, &graph, &mut Workspace::default(), runs).unwrap();
    println!(
        "scene {}: {} lane nodes, {} actors; lane rows per LaneConv layer {:?}",
        graph.name,
        graph.lanes.ctr.len(),
        graph.actors.pos.len(),
        model.lane_rows(&graph).unwrap()
    );
    let total: f64 = costs.iter().map(|c| c.seconds).sum();
    for c in &costs {
        println!(
            "{:<10} {:8.3} GFLOP {:8.2} ms {:7.1} GFLOP/s {:5.1}%",
            c.name,
            c.flops as f64 / 1e9,
            c.seconds * 1e3,
            c.flops as f64 / c.seconds / 1e9,
            100.0 * c.seconds / total
        );
    }
    let flops: u64 = costs.iter().map(|c| c.flops).sum();
    println!(
        "total {:.3} GFLOP in {:.2} ms: {:.1} GFLOP/s",
        flops as f64 / 1e9,
        total * 1e3,
        flops as f64 / total / 1e9
    );
}
