//! Per-module FLOPs and time of the paper network (random weights) on the real scene with the
//! most lane nodes (`../shared/data/argoverse1`, else the bundled fixtures), one thread.
//!
//!     cargo run --release -p cooptraj-infer --example profile [-- RUNS]

use infer::profile::profile;
use infer::Workspace;

#[path = "../benches/paper_scenes.rs"]
mod paper_scenes;
use paper_scenes::{paper_model, scenes};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .map_or(5, |r| r.parse().expect("RUNS"));
    let graph = scenes().pop().expect("at least one scene");
    let tmp = tempfile::tempdir().unwrap();
    let model = paper_model(tmp.path());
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
