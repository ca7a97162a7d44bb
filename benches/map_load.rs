//! Map load per city: XML text from disk → LaneMap with its BVH.
//!
//! `cargo bench --bench map_load`

use criterion::{criterion_group, criterion_main, Criterion};
use graph_build::argoverse1::map_xml::read_map;
use std::hint::black_box;
use std::path::{Path, PathBuf};

mod support;

fn bench(c: &mut Criterion) {
    let (_, map_dir, label) = support::argoverse_dirs();
    let mut g = c.benchmark_group(format!("map_load_{label}"));
    g.sample_size(10);
    let paths = map_files(&map_dir);
    for path in paths {
        let map = read_map(&path).unwrap();
        let city = map.city.0.clone();
        eprintln!(
            "{city}: {} lanes, {} points, {:.1} MiB of arrays",
            map.num_lanes(),
            map.centerline_m.len(),
            map.heap_bytes() as f64 / (1 << 20) as f64
        );
        g.bench_function(&city, |b| b.iter(|| black_box(read_map(&path).unwrap())));
    }
    g.finish();
}

/// The map files of a folder, sorted.
fn map_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    files.sort();
    files
}

criterion_group!(benches, bench);
criterion_main!(benches);
