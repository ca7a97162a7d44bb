//! The scene stream: a streamed sample equals the sample of the scene file `cooptraj synth`
//! writes for that epoch's seed, for the real-roads family and a grid family; other epochs give
//! other scenes; batches do not depend on the thread count.

use std::path::{Path, PathBuf};

use graph_build::batch::build_batch;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::stream::SceneStream;
use graph_build::synth::{self, real_roads::RealRoads, Family};
use graph_build::{Dataset, Sampling};

fn fixture_maps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/argoverse1/map_files")
}

fn training(epoch: u64) -> Sampling {
    Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed: 4,
        epoch,
    }
}

#[test]
fn a_streamed_real_roads_sample_is_the_written_file_s_sample() {
    let stream = SceneStream::real_roads(&fixture_maps(), &[], 11, 6).unwrap();
    let roads = RealRoads::open(&fixture_maps(), None).unwrap();
    for epoch in [0u64, 3] {
        let dir = tempfile::tempdir().unwrap();
        let scenes =
            synth::generate_real_roads(dir.path(), &roads, (6, stream.epoch_seed(epoch)), |_| {})
                .unwrap();
        let files = Dataset::open(&scenes, &fixture_maps()).unwrap();
        for i in 0..6 {
            let sampling = training(epoch);
            assert_eq!(
                stream.get(i, &sampling).unwrap(),
                files.get(i, &sampling).unwrap(),
                "epoch {epoch} sample {i}"
            );
        }
    }
    assert_ne!(
        stream.scene(0, 2).unwrap(),
        stream.scene(1, 2).unwrap(),
        "a new epoch, new scenes"
    );
}

#[test]
fn a_streamed_grid_sample_is_the_written_file_s_sample() {
    let stream = SceneStream::grid(Family::Default, 5, 4).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // The grid's network is that of the stream's generator seed, the scenes those of the epoch's
    // seed: the network's map file beside the epoch's scene files.
    let net_dir = tempfile::tempdir().unwrap();
    let net_report = synth::generate(net_dir.path(), (1, 5, Family::Default), |_| {}).unwrap();
    let maps = dir.path().join("maps-of-5");
    std::fs::create_dir(&maps).unwrap();
    std::fs::copy(
        &net_report.map_path,
        maps.join(net_report.map_path.file_name().unwrap()),
    )
    .unwrap();
    let scenes_on_net: Vec<_> = (0..4)
        .map(|i| {
            let net = synth::network(5);
            synth::Family::Default
                .simulate(&net, stream.epoch_seed(2), i)
                .unwrap()
        })
        .collect();
    let out = dir.path().join("on-net");
    std::fs::create_dir(&out).unwrap();
    for s in &scenes_on_net {
        std::fs::write(
            out.join(format!("{}.csv", s.name)),
            graph_build::argoverse1::csv::write_scene(s),
        )
        .unwrap();
    }
    let files = Dataset::open(&out, &maps).unwrap();
    for i in 0..4 {
        assert_eq!(
            stream.get(i, &training(2)).unwrap(),
            files.get(i, &training(2)).unwrap()
        );
    }
}

#[test]
fn stream_batches_do_not_depend_on_the_thread_count() {
    let stream = SceneStream::real_roads(&fixture_maps(), &[], 1, 8).unwrap();
    let one = build_batch(&stream, &[0, 5, 2, 7], &training(1), 1).unwrap();
    let two = build_batch(&stream, &[0, 5, 2, 7], &training(1), 2).unwrap();
    assert_eq!(one.into_arrays(), two.into_arrays());
}

#[test]
fn streams_refuse_bad_arguments() {
    assert!(SceneStream::real_roads(&fixture_maps(), &[], 1, 0).is_err());
    assert!(SceneStream::grid(Family::RealRoads, 1, 3).is_err());
    let e = SceneStream::real_roads(Path::new("/no/maps"), &[], 1, 3).unwrap_err();
    assert!(e.to_string().contains("/no/maps"), "{e}");
}
