//! CSV parse + normalisation per scene (text already in memory), and the lane crop.
//!
//! `cargo bench --bench scene_read`

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::argoverse1::csv::parse_scene;
use graph_build::{normalize, MapDir};
use std::hint::black_box;

mod support;

fn bench(c: &mut Criterion) {
    let (scene_dir, map_dir, label) = support::argoverse_dirs();
    let files = graph_build::dataset::list_scenes(&scene_dir).unwrap();
    let texts: Vec<(std::path::PathBuf, String)> = files
        .iter()
        .map(|p| (p.clone(), std::fs::read_to_string(p).unwrap()))
        .collect();
    let mut g = c.benchmark_group(format!("scene_read_{label}"));
    g.sample_size(30);
    // One iteration = every scene once; the per-scene figure is the time / scene count.
    g.bench_function(format!("parse_normalize_all_{}_scenes", texts.len()), |b| {
        b.iter(|| {
            for (path, text) in &texts {
                let scene = parse_scene(text, path, String::new()).unwrap();
                black_box(normalize(&scene).unwrap());
            }
        })
    });
    for name in ["7.csv", "3861.csv"] {
        if let Some((path, text)) = texts.iter().find(|(p, _)| p.ends_with(name)) {
            g.bench_function(format!("parse_normalize_{name}"), |b| {
                b.iter(|| {
                    normalize(&parse_scene(black_box(text), path, String::new()).unwrap()).unwrap()
                })
            });
        }
    }
    let maps = MapDir::open(&map_dir).unwrap();
    let frames: Vec<_> = texts
        .iter()
        .map(|(path, text)| {
            let scene = parse_scene(text, path, String::new()).unwrap();
            (
                maps.get(&scene.city).unwrap(),
                normalize(&scene).unwrap().frame,
            )
        })
        .collect();
    g.bench_function(format!("lane_crop_all_{}_scenes", frames.len()), |b| {
        b.iter(|| {
            for (map, frame) in &frames {
                black_box(map.crop(frame));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
