//! The synthetic generator: determinism (byte-identical output for a seed), read-back through the
//! Argoverse readers, and that the cooperative information it implies carries signal (turn
//! choices, braking) — each checked on the files it writes.

use graph_build::argoverse1::csv::read_scene;
use graph_build::scene::{NOW_STEP, TOTAL_STEPS};
use graph_build::{normalize, synth, MapDir, ObjectType};

fn generate(dir: &std::path::Path, scenes: usize, seed: u64) -> synth::SynthReport {
    synth::generate(dir, (scenes, seed, synth::Family::Default), |_| {}).unwrap()
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["forecasting", "map_files"] {
        let mut names: Vec<_> = std::fs::read_dir(dir.join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        for p in names {
            out.push((
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            ));
        }
    }
    out
}

#[test]
fn same_seed_same_bytes_other_seed_other_data() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    generate(a.path(), 6, 42);
    generate(b.path(), 6, 42);
    generate(c.path(), 6, 43);
    assert_eq!(files(a.path()), files(b.path()));
    let (fa, fc) = (files(a.path()), files(c.path()));
    assert_ne!(
        fa.last().unwrap().0,
        fc.last().unwrap().0,
        "map id follows the seed"
    );
    assert_ne!(fa[0].1, fc[0].1);
}

#[test]
fn regenerating_replaces_the_data_set() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path(), 5, 1);
    generate(dir.path(), 3, 2);
    let names: Vec<String> = files(dir.path()).into_iter().map(|f| f.0).collect();
    assert_eq!(
        names,
        [
            "00000.csv",
            "00001.csv",
            "00002.csv",
            "pruned_argoverse_SYN_2_vector_map.xml"
        ]
    );
}

#[test]
fn output_reads_back_with_the_argoverse_readers() {
    let dir = tempfile::tempdir().unwrap();
    let report = generate(dir.path(), 10, 7);
    let maps = MapDir::open(&dir.path().join("map_files")).unwrap();
    let map = maps.get(&graph_build::City("SYN".into())).unwrap();
    assert_eq!(map.num_lanes(), report.lanes);
    // Every lane segment has 10 points; every road lane leads somewhere (the grid is closed).
    assert!((0..map.num_lanes()).all(|i| map.centerline(i).len() == 10));
    assert!((0..map.num_lanes()).all(|i| !map.successors_of(i).is_empty()));
    assert!(
        map.left.iter().any(|&l| l != graph_build::map::NO_LANE),
        "multi-lane roads"
    );
    assert!(map.turn.contains(&graph_build::TurnDirection::Left));
    assert!(map.turn.contains(&graph_build::TurnDirection::Right));
    for i in 0..10 {
        let scene = read_scene(&report.scene_dir.join(format!("{i:05}.csv"))).unwrap();
        assert_eq!(scene.num_steps(), TOTAL_STEPS);
        assert_eq!(scene.object_types[0], ObjectType::Agent);
        assert_eq!(scene.object_types[1], ObjectType::Av);
        // Steps are 0.1 s apart.
        for w in scene.timestamps_s.windows(2) {
            assert!((w[1] - w[0] - 0.1).abs() < 1e-6);
        }
        let norm = normalize(&scene).unwrap();
        assert!(norm.actors.len() >= 2, "AGENT and AV are kept");
        assert!(
            !map.crop(&norm.frame).is_empty(),
            "the AGENT drives on the map"
        );
    }
}

/// Heading change of the AGENT over its future, radians.
fn future_turn(scene: &graph_build::Scene) -> f64 {
    let p = |s: usize| scene.position(0, s).unwrap();
    let heading = |a: [f64; 2], b: [f64; 2]| (b[1] - a[1]).atan2(b[0] - a[0]);
    let (h0, h1) = (
        heading(p(NOW_STEP - 1), p(NOW_STEP)),
        heading(p(TOTAL_STEPS - 2), p(TOTAL_STEPS - 1)),
    );
    let d = h1 - h0;
    (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// Whether another track is ahead of the AGENT in its lane at the present (0 < along <= 35 m
/// on the AGENT's heading, |across| <= 2.5 m), by geometry alone.
fn agent_has_a_leader(scene: &graph_build::Scene) -> bool {
    let (a, b) = (
        scene.position(0, NOW_STEP - 1).unwrap(),
        scene.position(0, NOW_STEP).unwrap(),
    );
    let (hx, hy) = (b[0] - a[0], b[1] - a[1]);
    let norm = hx.hypot(hy);
    if norm < 0.05 {
        return false;
    }
    let (hx, hy) = (hx / norm, hy / norm);
    (1..scene.num_tracks()).any(|t| {
        scene.position(t, NOW_STEP).is_some_and(|q| {
            let (dx, dy) = (q[0] - b[0], q[1] - b[1]);
            let along = dx * hx + dy * hy;
            let across = dx * hy - dy * hx;
            along > 0.0 && along <= 35.0 && across.abs() <= 2.5
        })
    })
}

#[test]
fn cooperative_information_carries_signal() {
    let dir = tempfile::tempdir().unwrap();
    let report = generate(dir.path(), 60, 3);
    let (mut turns, mut straight, mut future_braking, mut steady_history_then_brake) = (0, 0, 0, 0);
    let mut led = 0;
    for i in 0..60 {
        let scene = read_scene(&report.scene_dir.join(format!("{i:05}.csv"))).unwrap();
        led += agent_has_a_leader(&scene) as usize;
        let turn = future_turn(&scene).abs();
        // Only scenes where the AGENT moves give a heading.
        let moving = {
            let (a, b) = (
                scene.position(0, NOW_STEP - 1).unwrap(),
                scene.position(0, NOW_STEP).unwrap(),
            );
            (b[0] - a[0]).hypot(b[1] - a[1]) > 0.2
        };
        if moving && turn > std::f64::consts::FRAC_PI_4 {
            turns += 1;
        } else if moving && turn < 0.1 {
            straight += 1;
        }
        // Braking: some track decelerates harder than 2.5 m/s^2 in the future after a history
        // with no deceleration beyond 1 m/s^2: only its future (a transmitted trajectory) shows it.
        for t in 0..scene.num_tracks() {
            let speed: Vec<Option<f64>> = (1..TOTAL_STEPS)
                .map(|s| {
                    let (a, b) = (scene.position(t, s - 1)?, scene.position(t, s)?);
                    Some((b[0] - a[0]).hypot(b[1] - a[1]) / 0.1)
                })
                .collect();
            let accel: Vec<Option<f64>> = speed
                .windows(2)
                .map(|w| Some((w[1]? - w[0]?) / 0.1))
                .collect();
            let hist_calm = accel[..NOW_STEP - 1]
                .iter()
                .all(|a| a.is_some_and(|a| a > -1.0));
            let fut_brake = accel[NOW_STEP..]
                .iter()
                .any(|a| a.is_some_and(|a| a < -2.5));
            future_braking += fut_brake as usize;
            steady_history_then_brake += (hist_calm && fut_brake) as usize;
        }
    }
    assert!(turns >= 12, "AGENTs turning in their future: {turns} of 60");
    // Others' trajectories matter to an AGENT behind a leader: more than a quarter of them (the
    // AGENT is chosen among followers on purpose; the earlier choice, mostly among turning
    // vehicles, gave 13 of these 60).
    assert!(led >= 17, "AGENTs with a leader close ahead: {led} of 60");
    assert!(straight >= 6, "AGENTs going straight: {straight} of 60");
    assert!(
        future_braking >= 30,
        "tracks braking in their future: {future_braking}"
    );
    assert!(
        steady_history_then_brake >= 10,
        "{steady_history_then_brake}"
    );
}
