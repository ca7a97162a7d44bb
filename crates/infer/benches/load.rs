//! Loading an export, with the sha256 check `model.json` records: the bundled `small` export
//! (1.8 MB) and a paper-size one (random weights, 71 MB), and the sha256 of the paper weights
//! alone, so that the check's share of a load is known.
//!
//!     cargo bench --workspace --bench load

use criterion::{criterion_group, criterion_main, Criterion};
use infer::architecture::Architecture;
use infer::export::{sha256_hex, Export};
use infer::write_export::{random_tensors, write_export};

fn bench(c: &mut Criterion) {
    let tmp = tempfile::tempdir().unwrap();
    let paper = Architecture::paper(false);
    write_export(tmp.path(), &paper, &random_tensors(&paper, 0)).unwrap();
    let small = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/small-synth-v2");
    let paper_bytes = std::fs::read(tmp.path().join("model.safetensors")).unwrap();
    let mut group = c.benchmark_group("load");
    group.sample_size(10);
    group.bench_function("open_small_1.8MB", |b| {
        b.iter(|| Export::open(small).unwrap())
    });
    group.bench_function("open_paper_71MB", |b| {
        b.iter(|| Export::open(tmp.path()).unwrap())
    });
    group.bench_function("sha256_paper_71MB", |b| b.iter(|| sha256_hex(&paper_bytes)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
