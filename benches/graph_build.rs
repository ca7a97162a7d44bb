//! Scene CSV text → complete graph (all fusion edges, training-mode random theta/beta), single
//! thread, maps preloaded; the split by stage; and batch throughput on 1 and 2 threads.
//!
//! `cargo bench --bench graph_build`; then `python3 tools/bench_quantiles.py` prints the median
//! and p95 over the per-scene benches.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::argoverse1::csv::parse_scene;
use graph_build::batch::{build_batch, build_graphs};
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::dataset::scene_key;
use graph_build::graph::build::{cooperative_parts, lane_arrays};
use graph_build::graph::build_scene_graph;
use graph_build::graph::fusion::fusion_edges;
use graph_build::graph::lanes::build_lane_graph;
use graph_build::seeding::sample_rng;
use graph_build::{normalize, Batch, Dataset, MapDir, Sampling};

mod support;

fn train() -> CoopConfig {
    CoopConfig {
        mode: Mode::Train,
        ..CoopConfig::default()
    }
}

fn bench(c: &mut Criterion) {
    let (scene_dir, map_dir, label) = support::argoverse_dirs();
    let files = graph_build::dataset::list_scenes(&scene_dir).unwrap();
    let texts: Vec<(PathBuf, String)> = files
        .iter()
        .map(|p| (p.clone(), std::fs::read_to_string(p).unwrap()))
        .collect();
    let maps = MapDir::open(&map_dir).unwrap();
    let config = train();
    let build = |path: &PathBuf, text: &str| {
        let scene = parse_scene(text, path, String::new()).unwrap();
        let map = maps.get(&scene.city).unwrap();
        let mut rng = sample_rng(0, 0, scene_key(path));
        build_scene_graph(&scene, &map, &config, &mut rng).unwrap()
    };
    for (path, text) in &texts {
        build(path, text); // loads both maps before any timing
    }
    let n = texts.len();

    let mut g = c.benchmark_group(format!("graph_build_{label}"));
    g.sample_size(20);
    g.bench_function(format!("csv_to_graph_all_{n}_scenes"), |b| {
        b.iter(|| {
            for (path, text) in &texts {
                black_box(build(path, text));
            }
        })
    });

    // Stages, each over every scene with the earlier stages' outputs precomputed.
    let scenes: Vec<_> = texts
        .iter()
        .map(|(p, t)| parse_scene(t, p, String::new()).unwrap())
        .collect();
    let ctx: Vec<_> = scenes
        .iter()
        .map(|s| {
            let norm = normalize(s).unwrap();
            let map = maps.get(&s.city).unwrap();
            let crop = map.crop(&norm.frame);
            (map, norm, crop)
        })
        .collect();
    g.bench_function(format!("stage_parse_all_{n}_scenes"), |b| {
        b.iter(|| {
            for (path, text) in &texts {
                black_box(parse_scene(text, path, String::new()).unwrap());
            }
        })
    });
    g.bench_function(format!("stage_normalize_crop_all_{n}_scenes"), |b| {
        b.iter(|| {
            for (s, (map, _, _)) in scenes.iter().zip(&ctx) {
                black_box(map.crop(&normalize(s).unwrap().frame));
            }
        })
    });
    g.bench_function(format!("stage_lane_graph_all_{n}_scenes"), |b| {
        b.iter(|| {
            for (map, norm, crop) in &ctx {
                black_box(lane_arrays(build_lane_graph(map, &norm.frame, crop)));
            }
        })
    });
    let coop = |i: usize| {
        let mut rng = sample_rng(0, 0, scene_key(&texts[i].0));
        cooperative_parts(&scenes[i], &ctx[i].1, &config, &mut rng).unwrap()
    };
    g.bench_function(format!("stage_coop_sampling_all_{n}_scenes"), |b| {
        b.iter(|| {
            for i in 0..n {
                black_box(coop(i));
            }
        })
    });
    let parts: Vec<_> = (0..n)
        .map(|i| {
            let (map, norm, crop) = &ctx[i];
            let lanes = lane_arrays(build_lane_graph(map, &norm.frame, crop));
            let (a, p, t) = coop(i);
            (a, lanes, p, t)
        })
        .collect();
    g.bench_function(format!("stage_fusion_edges_all_{n}_scenes"), |b| {
        b.iter(|| {
            for (a, l, p, t) in &parts {
                black_box(fusion_edges(a, l, p, t));
            }
        })
    });
    // SceneGraph::validate, which build_scene_graph runs on every graph (kept on in release
    // because this is well under 3 % of csv_to_graph).
    let graphs: Vec<_> = texts.iter().map(|(path, text)| build(path, text)).collect();
    g.bench_function(format!("stage_validate_all_{n}_scenes"), |b| {
        b.iter(|| {
            for graph in &graphs {
                graph.validate().unwrap();
                black_box(graph);
            }
        })
    });
    g.finish();

    // One bench per scene, for the median and p95 (tools/bench_quantiles.py).
    let mut g = c.benchmark_group(format!("graph_build_{label}_per_scene"));
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_millis(300));
    for (path, text) in &texts {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        g.bench_function(name, |b| b.iter(|| black_box(build(path, text))));
    }
    g.finish();

    // Batch of 64 (files read from disk, as the loader does) on 1 and 2 threads.
    let ds = Dataset::open(&scene_dir, &map_dir).unwrap();
    let indices: Vec<usize> = (0..64).map(|i| i % ds.len()).collect();
    let sampling = Sampling {
        config,
        ..Sampling::default()
    };
    build_batch(&ds, &indices, &sampling, 1).unwrap(); // loads the maps
    let mut g = c.benchmark_group(format!("batch_{label}"));
    g.sample_size(20);
    for threads in [1, 2] {
        g.bench_function(format!("batch64_threads{threads}"), |b| {
            b.iter(|| black_box(build_batch(&ds, &indices, &sampling, threads).unwrap()))
        });
        g.bench_function(format!("graphs64_threads{threads}"), |b| {
            b.iter(|| black_box(build_graphs(&ds, &indices, &sampling, threads).unwrap()))
        });
    }
    let graphs = build_graphs(&ds, &indices, &sampling, 1).unwrap();
    g.bench_function("collate64", |b| {
        b.iter(|| black_box(Batch::collate(&graphs).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
