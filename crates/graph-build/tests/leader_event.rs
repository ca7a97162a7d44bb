//! The leader-event family (`graph_build::synth::leader_event`): its defining properties on the
//! scenes it writes, against the same scenes simulated without the event; and that the default
//! family is still the generator of before, byte for byte.

use std::collections::HashSet;

use graph_build::argoverse1::csv::read_scene;
use graph_build::map::LaneRecord;
use graph_build::scene::{ObjectType, NOW_STEP, TOTAL_STEPS};
use graph_build::synth::leader_event::{self, EventKind, LAST_EVENT_STEP, LEADER_GAP_M};
use graph_build::synth::{generate, network, Family};

const SEED: u64 = 3;

fn at(scene: &graph_build::Scene, track: usize, step: usize) -> [f64; 2] {
    scene.xy_m[track * TOTAL_STEPS + step]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Distance from `p` to the polyline `line`, metres.
fn to_polyline(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
    line.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
            let len2 = (ab[0] * ab[0] + ab[1] * ab[1]).max(1e-12);
            let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0);
            dist(p, [a[0] + t * ab[0], a[1] + t * ab[1]])
        })
        .fold(f64::INFINITY, f64::min)
}

/// The index of the map lane whose centreline is nearest to `p`.
fn nearest_lane(lanes: &[LaneRecord], p: [f64; 2]) -> usize {
    let d = |k: usize| to_polyline(p, &lanes[k].centerline_m);
    (0..lanes.len())
        .min_by(|&a, &b| d(a).total_cmp(&d(b)))
        .unwrap()
}

/// Whether lane `to` is `from` or follows it through at most `depth` successors (the map splits
/// a road's lane into segments of at most 30 m): the same lane of travel, no neighbour taken.
fn same_lane_ahead(lanes: &[LaneRecord], from: usize, to: usize, depth: usize) -> bool {
    from == to
        || depth > 0
            && lanes[from].successors.iter().any(|id| {
                let next = lanes.iter().position(|l| l.id == *id).unwrap();
                same_lane_ahead(lanes, next, to, depth - 1)
            })
}

#[test]
fn the_agent_follows_a_leader_in_its_lane_whose_event_lies_in_the_future() {
    let net = network(SEED);
    let mut kinds = HashSet::new();
    let mut moved = Vec::new();
    for index in 0..40 {
        let (scene, e) = leader_event::simulate(&net, SEED, index, true).unwrap();
        let (plain, e0) = leader_event::simulate(&net, SEED, index, false).unwrap();
        let l = e.leader_track;
        assert_eq!(
            (e.agent, e.leader, l),
            (e0.agent, e0.leader, e0.leader_track)
        );
        assert_eq!(scene.object_types[0], ObjectType::Agent);
        assert!(l >= 2 && scene.object_types[l] == ObjectType::Others);
        // The leader is seen throughout, 10-40 m ahead at the present, in the AGENT's lane: the
        // map lane nearest to it is the AGENT's, or follows it without a change of lane.
        assert!((0..TOTAL_STEPS).all(|s| scene.observed[l * TOTAL_STEPS + s]));
        assert!(
            (LEADER_GAP_M.0..=LEADER_GAP_M.1).contains(&e.gap_m),
            "{index}: {e:?}"
        );
        let (a_now, lead) = (at(&scene, 0, NOW_STEP), at(&scene, l, NOW_STEP));
        let euclid = dist(a_now, lead);
        assert!(
            euclid <= e.gap_m + 1e-6 && euclid >= LEADER_GAP_M.0 - 1.0,
            "{index}: {euclid} m"
        );
        let (from, to) = (
            nearest_lane(&net.lanes, a_now),
            nearest_lane(&net.lanes, lead),
        );
        assert!(
            same_lane_ahead(&net.lanes, from, to, 3),
            "{index}: lanes {from} -> {to}"
        );
        // The event starts within the first 2.5 s of the future.
        assert!(
            e.start_step > NOW_STEP && e.start_step <= LAST_EVENT_STEP,
            "{e:?}"
        );
        // Up to the step before it, the AGENT and the leader move exactly as without it; then
        // the leader's future departs from the counterfactual.
        for track in [0, l] {
            for s in 0..e.start_step {
                assert_eq!(
                    at(&scene, track, s),
                    at(&plain, track, s),
                    "{index}: step {s}"
                );
            }
        }
        let apart = (e.start_step..TOTAL_STEPS)
            .map(|s| dist(at(&scene, l, s), at(&plain, l, s)))
            .fold(0.0, f64::max);
        assert!(apart > 0.0, "{index}: {e:?} did not move the leader");
        moved.push(apart);
        kinds.insert(format!("{:?}", e.kind));
    }
    // Late events have little time to act within the horizon; half of them move the leader
    // by more than 1 m from where it would otherwise be.
    moved.sort_by(f64::total_cmp);
    let median = moved[moved.len() / 2];
    assert!(median > 1.0, "median departure {median} m");
    for kind in [
        EventKind::Brake,
        EventKind::Accelerate,
        EventKind::LaneChange,
    ] {
        assert!(
            kinds.contains(&format!("{kind:?}")),
            "no {kind:?} in 40 scenes: {kinds:?}"
        );
    }
}

#[test]
fn generate_writes_the_family_and_it_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let report = generate(dir.path(), (5, SEED, Family::LeaderEvent), |_| {}).unwrap();
    assert_eq!(report.scenes, 5);
    let net = network(SEED);
    for index in 0..5 {
        let path = report.scene_dir.join(format!("{index:05}.csv"));
        let read = read_scene(&path).unwrap();
        let (scene, _) = leader_event::simulate(&net, SEED, index, true).unwrap();
        assert_eq!(read.track_ids, scene.track_ids);
        assert_eq!(read.object_types, scene.object_types);
    }
    assert_eq!(Family::parse("leader-event").unwrap(), Family::LeaderEvent);
    assert_eq!(Family::parse("default").unwrap().name(), "default");
    let err = Family::parse("leader").unwrap_err().to_string();
    assert!(
        err.contains("family") && err.contains("leader-event"),
        "{err}"
    );
}

#[test]
fn effects_name_the_written_leader_and_measure_the_counterfactual_shift() {
    // Against the written scene (the leader's row holds its track id) and the two simulations
    // compared by hand; the same list on one thread and on the pool.
    let dir = tempfile::tempdir().unwrap();
    let report = generate(dir.path(), (6, SEED, Family::LeaderEvent), |_| {}).unwrap();
    let net = network(SEED);
    let effects = leader_event::effects(&net, SEED, 6).unwrap();
    assert_eq!(effects.len(), 6);
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert_eq!(
        one_thread.install(|| leader_event::effects(&net, SEED, 6).unwrap()),
        effects
    );
    for (index, e) in effects.iter().enumerate() {
        let read = read_scene(&report.scene_dir.join(format!("{index:05}.csv"))).unwrap();
        assert_eq!(read.track_ids[e.event.leader_track], e.leader_id);
        let (with, event) = leader_event::simulate(&net, SEED, index, true).unwrap();
        let (without, _) = leader_event::simulate(&net, SEED, index, false).unwrap();
        assert_eq!(event, e.event);
        let last = TOTAL_STEPS - 1;
        let shift = dist(at(&with, 0, last), at(&without, 0, last));
        assert!((e.agent_shift_m - shift).abs() <= 1e-12 * shift.max(1.0));
    }
    assert!(effects.iter().any(|e| e.agent_shift_m > 0.1));
}

#[test]
fn effects_refuse_a_scene_count_outside_their_range() {
    let net = network(SEED);
    for scenes in [0, leader_event::MAX_EFFECT_SCENES + 1, usize::MAX] {
        let err = leader_event::effects(&net, SEED, scenes).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("scenes") && text.contains("100000"), "{text}");
    }
}

/// FNV-1a, 64 bits.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[test]
fn the_default_family_writes_the_bytes_of_the_generator_before_families() {
    // FNV-1a of files written by the generator at a3e681d (before the families existed):
    // `cooptraj synth --scenes 40 --seed 5`.
    let dir = tempfile::tempdir().unwrap();
    let report = generate(dir.path(), (40, 5, Family::Default), |_| {}).unwrap();
    for (name, want) in [
        ("00000.csv", 0xd249_04ae_00cb_59c5u64),
        ("00001.csv", 0x6277_e417_5084_e3fb),
        ("00039.csv", 0x6dbf_fe46_9753_f2dd),
    ] {
        let bytes = std::fs::read(report.scene_dir.join(name)).unwrap();
        assert_eq!(fnv(&bytes), want, "{name}");
    }
    assert_eq!(
        fnv(&std::fs::read(&report.map_path).unwrap()),
        0x25d0_7d19_fa09_d454
    );
}
