//! Radius-query indexes for the fusion edges on real scene sizes: brute force, a uniform grid
//! and parry's BVH, per query kind (index build included, as each scene builds its own).
//!
//! `cargo bench --bench spatial`. The fastest per kind is what `graph::fusion::METHODS` uses;
//! `BENCHMARKS.md` records the figures.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::graph::fusion::{ACTOR_FUSION_RADIUS_M, LANE_FUSION_RADIUS_M};
use graph_build::graph::spatial::{Method, PointIndex};
use graph_build::{Dataset, Sampling};

mod support;

fn bench(c: &mut Criterion) {
    let (scene_dir, map_dir, label) = support::argoverse_dirs();
    let ds = Dataset::open(&scene_dir, &map_dir).unwrap();
    let sampling = Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        ..Sampling::default()
    };
    let graphs: Vec<_> = (0..ds.len())
        .map(|i| ds.get(i, &sampling).unwrap())
        .collect();
    let n = graphs.len();
    let mut g = c.benchmark_group(format!("spatial_{label}_all_{n}_scenes"));
    g.sample_size(20);
    type Points<'a> = fn(&'a graph_build::SceneGraph) -> &'a [[f32; 2]];
    let kinds: [(&str, Points, Points, f32); 5] = [
        (
            "l2p",
            |g| &g.lanes.ctr,
            |g| &g.paths.pos,
            LANE_FUSION_RADIUS_M,
        ),
        (
            "a2l_l2a",
            |g| &g.lanes.ctr,
            |g| &g.actors.pos,
            LANE_FUSION_RADIUS_M,
        ),
        (
            "t2l",
            |g| &g.lanes.ctr,
            |g| &g.trajs.pos,
            LANE_FUSION_RADIUS_M,
        ),
        (
            "a2a",
            |g| &g.actors.pos,
            |g| &g.actors.pos,
            ACTOR_FUSION_RADIUS_M,
        ),
        (
            "t2a",
            |g| &g.actors.pos,
            |g| &g.trajs.pos,
            ACTOR_FUSION_RADIUS_M,
        ),
    ];
    for (kind, indexed, queries, r) in kinds {
        let sizes: (usize, usize) = graphs.iter().fold((0, 0), |(a, b), g| {
            (a + indexed(g).len(), b + queries(g).len())
        });
        println!(
            "{kind}: {} indexed points, {} queries over {n} scenes",
            sizes.0, sizes.1
        );
        for method in [Method::BruteForce, Method::Grid, Method::Bvh] {
            g.bench_function(format!("{kind}_{method:?}"), |b| {
                let mut out = Vec::new();
                b.iter(|| {
                    for graph in &graphs {
                        out.clear();
                        let index = PointIndex::new(indexed(graph), method, r);
                        for &q in queries(graph) {
                            index.within(q, r, &mut out);
                        }
                        black_box(out.len());
                    }
                })
            });
        }
    }
    // What the builder does: one lane index per scene serves L2P, A2L/L2A and T2L.
    for method in [Method::BruteForce, Method::Grid, Method::Bvh] {
        g.bench_function(format!("lane_index_build_{method:?}"), |b| {
            b.iter(|| {
                for graph in &graphs {
                    black_box(PointIndex::new(
                        &graph.lanes.ctr,
                        method,
                        LANE_FUSION_RADIUS_M,
                    ));
                }
            })
        });
        g.bench_function(format!("all_lane_kinds_one_index_{method:?}"), |b| {
            let mut out = Vec::new();
            b.iter(|| {
                for graph in &graphs {
                    out.clear();
                    let index = PointIndex::new(&graph.lanes.ctr, method, LANE_FUSION_RADIUS_M);
                    let queries = graph
                        .paths
                        .pos
                        .iter()
                        .chain(&graph.actors.pos)
                        .chain(&graph.trajs.pos);
                    for &q in queries {
                        index.within(q, LANE_FUSION_RADIUS_M, &mut out);
                    }
                    black_box(out.len());
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
