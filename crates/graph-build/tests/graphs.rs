//! Graph construction against independent truth:
//! - hand-computed left/right edges on a crafted map;
//! - brute-force O(N*M) references for every fusion edge set, on random point sets (proptest)
//!   and on the real fixture scenes (plus all 69 shared scenes when `../shared` exists);
//! - the cooperative arrays against the ground truth they come from (beta = 1 re-timing is the
//!   identity; path points lie 2 m apart);
//! - batch offsets against the separate graphs, determinism across thread counts and epochs;
//! - a scene whose crop holds no lane.

use std::path::{Path, PathBuf};

use graph_build::argoverse1::csv::read_scene;
use graph_build::batch::build_graphs;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::frame::Frame;
use graph_build::graph::fusion::{fusion_edges_with, Methods};
use graph_build::graph::fusion_kinds::Fusion;
use graph_build::graph::lanes::build_lane_graph;
use graph_build::graph::scene_graph::{Actors, Lanes, Paths, Trajs};
use graph_build::graph::spatial::Method;
use graph_build::graph::{build_scene_graph, Batch, Edges, SceneGraph};
use graph_build::map::{LaneMap, LaneRecord, TurnDirection};
use graph_build::seeding::sample_rng;
use graph_build::{City, Dataset, Sampling};
use proptest::prelude::*;

#[path = "../../../tests/common/shared_data.rs"]
mod shared_data;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

fn fixture_dataset() -> Dataset {
    let dir = fixtures().join("argoverse1");
    Dataset::open(&dir.join("forecasting"), &dir.join("map_files")).unwrap()
}

/// The shared data set, when this checkout sits next to `../shared` (absent: printed, and a
/// failure under `CI=true`).
fn shared_dataset(instead: &str) -> Option<Dataset> {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = shared_data::argoverse1(&workspace, instead)?;
    Some(Dataset::open(&dir.join("forecasting"), &dir.join("map_files")).unwrap())
}

fn train() -> Sampling {
    Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed: 7,
        epoch: 0,
    }
}

// ------------------------------------------------------------------ left/right (hand-computed)

fn lane(
    id: u64,
    pts: &[[f64; 2]],
    left: Option<u64>,
    right: Option<u64>,
    pre: &[u64],
    suc: &[u64],
) -> LaneRecord {
    LaneRecord {
        id,
        centerline_m: pts.to_vec(),
        turn: TurnDirection::None,
        has_traffic_control: false,
        is_intersection: false,
        left,
        right,
        predecessors: pre.to_vec(),
        successors: suc.to_vec(),
    }
}

/// A crafted map, local frame = city frame (origin 0, theta 0). Node numbers in comments.
fn crafted_map() -> LaneMap {
    let t44 = 44f64.to_radians().tan() * 4.0;
    let t46 = 46f64.to_radians().tan() * 4.0;
    let lanes = [
        // 1: nodes 0 (5, 0), 1 (15, 0). Left: lane 2 and its successor 3. Right: lane 4,
        // which runs the other way.
        lane(
            1,
            &[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]],
            Some(2),
            Some(4),
            &[],
            &[],
        ),
        // 2: node 2 (5, 3.5). Its right neighbour is lane 1.
        lane(2, &[[0.0, 3.5], [10.0, 3.5]], None, Some(1), &[], &[3]),
        // 3: node 3 (15, 3.5).
        lane(3, &[[10.0, 3.5], [20.0, 3.5]], None, None, &[2], &[]),
        // 4: nodes 4 (15, -3.5), 5 (5, -3.5), heading pi.
        lane(
            4,
            &[[20.0, -3.5], [10.0, -3.5], [0.0, -3.5]],
            None,
            None,
            &[],
            &[],
        ),
        // 6: node 6 (5, 10); left lane 7 turns 44 degrees: kept.
        lane(6, &[[0.0, 10.0], [10.0, 10.0]], Some(7), None, &[], &[]),
        // 7: node 7 (2, 12 + t44 / 2).
        lane(7, &[[0.0, 12.0], [4.0, 12.0 + t44]], None, None, &[], &[]),
        // 8: node 8 (5, 20); left lane 9 turns 46 degrees: rejected.
        lane(8, &[[0.0, 20.0], [10.0, 20.0]], Some(9), None, &[], &[]),
        // 9: node 9.
        lane(9, &[[0.0, 22.0], [4.0, 22.0 + t46]], None, None, &[], &[]),
        // 10: node 10 (105, 0); left lane 11 (node 11 at (105, 3)) and 11's successor 12 (node
        // 12 at (105, -3)) tie at 3 m: the lower node index wins.
        lane(10, &[[100.0, 0.0], [110.0, 0.0]], Some(11), None, &[], &[]),
        lane(11, &[[100.0, 3.0], [110.0, 3.0]], None, None, &[], &[12]),
        lane(12, &[[100.0, -3.0], [110.0, -3.0]], None, None, &[11], &[]),
        // 13: node 13 (5, 40); left lane 14 at 6 m exactly: not below 6 m, rejected.
        lane(13, &[[0.0, 40.0], [10.0, 40.0]], Some(14), None, &[], &[]),
        lane(14, &[[0.0, 46.0], [10.0, 46.0]], None, None, &[], &[]),
    ];
    LaneMap::from_lanes(City("CRF".into()), PathBuf::from("crafted.xml"), &lanes)
}

#[test]
fn left_right_rule_on_a_crafted_map() {
    let map = crafted_map();
    let frame = Frame::new([0.0, 0.0], 0.0);
    let crop: Vec<u32> = (0..map.num_lanes() as u32).collect();
    let g = build_lane_graph(&map, &frame, &crop);
    assert_eq!(g.num_nodes(), 15);
    let left: Vec<(u32, u32)> = g.left.pairs().collect();
    // 0 <- 2 (3.5 m); 1 <- 3 through lane 2's successor (lane 2's own node is 10.6 m away);
    // 6 <- 7 (44 deg); 10 <- 11 (tie with 12, lower index).
    assert_eq!(left, [(0, 2), (1, 3), (6, 7), (10, 11)]);
    let right: Vec<(u32, u32)> = g.right.pairs().collect();
    // Lane 1's right neighbour runs the other way: nothing. Lane 2's right: node 0.
    assert_eq!(right, [(2, 0)]);

    // Without lane 3 in the crop, node 1 has no candidate within 6 m.
    let crop: Vec<u32> = crop.into_iter().filter(|&l| l != 2).collect();
    let g = build_lane_graph(&map, &frame, &crop);
    let left: Vec<(u32, u32)> = g.left.pairs().collect();
    assert_eq!(left[..1], [(0, 2)]);
    assert!(!left.contains(&(1, 2)), "lane 2's own node is 10.6 m away");
}

// ------------------------------------------------------------------ fusion edges (brute force)

/// The brute-force reference: every (source, target) pair, f32 offsets, inclusive radius,
/// ordered by target then source.
fn brute(
    sources: &[[f32; 2]],
    targets: &[[f32; 2]],
    r: f32,
    time: Option<&[f32]>,
    skip_self: bool,
) -> Edges {
    let mut pairs = Vec::new();
    let mut attr = Vec::new();
    for (t, q) in targets.iter().enumerate() {
        for (s, p) in sources.iter().enumerate() {
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let d = (dx * dx + dy * dy).sqrt();
            if d <= r && !(skip_self && s == t) {
                pairs.push((s as u32, t as u32));
                attr.extend_from_slice(&[dx, dy, d]);
                if let Some(time) = time {
                    attr.push(time[s]);
                }
            }
        }
    }
    let mut e = Edges::from_pairs(&pairs);
    e.attr = attr;
    e.attr_dim = 3 + time.is_some() as usize;
    e
}

fn brute_fusion(a: &Actors, l: &Lanes, p: &Paths, t: &Trajs) -> Fusion {
    let mut p2a = Edges::empty(3);
    let mut owned: Vec<(u32, u32)> = p
        .owner
        .iter()
        .enumerate()
        .map(|(i, &o)| (i as u32, o as u32))
        .collect();
    owned.sort_by_key(|&(s, t)| (t, s));
    for &(s, o) in &owned {
        let (src, dst) = (p.pos[s as usize], a.pos[o as usize]);
        let (dx, dy) = (dst[0] - src[0], dst[1] - src[1]);
        p2a.attr
            .extend_from_slice(&[dx, dy, (dx * dx + dy * dy).sqrt()]);
    }
    p2a.index = Edges::from_pairs(&owned).index;
    Fusion {
        l2p: brute(&l.ctr, &p.pos, 7.0, None, false),
        p2a,
        a2l: brute(&a.pos, &l.ctr, 7.0, None, false),
        t2l: brute(&t.pos, &l.ctr, 7.0, Some(&t.t), false),
        l2a: brute(&l.ctr, &a.pos, 7.0, None, false),
        a2a: brute(&a.pos, &a.pos, 100.0, None, true),
        t2a: brute(&t.pos, &a.pos, 100.0, Some(&t.t), false),
    }
}

const ALL_METHODS: [Method; 3] = [Method::BruteForce, Method::Grid, Method::Bvh];

fn check_fusion_against_brute_force(g: &SceneGraph) {
    let want = brute_fusion(&g.actors, &g.lanes, &g.paths, &g.trajs);
    assert_eq!(g.fusion, want, "scene {}: built fusion edges", g.name);
    for lanes in ALL_METHODS {
        for actors in ALL_METHODS {
            let got = fusion_edges_with(
                &g.actors,
                &g.lanes,
                &g.paths,
                &g.trajs,
                Methods { lanes, actors },
            );
            assert_eq!(
                got, want,
                "scene {}: lanes {lanes:?}, actors {actors:?}",
                g.name
            );
        }
    }
}

#[test]
fn fusion_edges_match_brute_force_on_real_scenes() {
    let fixtures = fixture_dataset();
    let mut checked = 0;
    let mut edges = [0usize; 7];
    let shared = shared_dataset(
        "checking the fixture scenes only in fusion_edges_match_brute_force_on_real_scenes",
    );
    for ds in [Some(fixtures), shared].into_iter().flatten() {
        for i in 0..ds.len() {
            for epoch in 0..2 {
                let g = ds.get(i, &Sampling { epoch, ..train() }).unwrap();
                g.validate().unwrap();
                check_fusion_against_brute_force(&g);
                for (k, (_, e, _, _)) in g.fusion.named().iter().enumerate() {
                    edges[k] += e.len();
                }
                checked += 1;
            }
        }
    }
    println!("{checked} graphs; l2p p2a a2l t2l l2a a2a t2a edges: {edges:?}");
    assert!(
        edges.iter().all(|&n| n > 0),
        "every edge kind is exercised: {edges:?}"
    );
}

/// Points on a 0.5 m lattice, so that distances of exactly 7 m and 100 m occur (inclusive
/// thresholds are tested at the boundary).
fn lattice_points(max: usize) -> impl Strategy<Value = Vec<[f32; 2]>> {
    prop::collection::vec(
        (-60i32..60, -60i32..60).prop_map(|(x, y)| [x as f32 * 0.5, y as f32 * 0.5]),
        0..max,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn fusion_edges_match_brute_force_on_random_points(
        actors in lattice_points(12).prop_filter("at least one actor", |v| !v.is_empty()),
        lanes in lattice_points(200),
        paths in lattice_points(40),
        trajs in lattice_points(30),
        spread in prop::sample::select(vec![1.0f32, 4.0, 10.0]),
    ) {
        let scale = |v: &[[f32; 2]]| v.iter().map(|p| [p[0] * spread, p[1] * spread]).collect::<Vec<_>>();
        let na = actors.len() as i64;
        let a = Actors { pos: scale(&actors), ..Actors::default() };
        let l = Lanes { ctr: scale(&lanes), ..Lanes::default() };
        let p = Paths { owner: (0..paths.len() as i64).map(|i| i % na).collect(), pos: scale(&paths), ..Paths::default() };
        let t = Trajs { owner: (0..trajs.len() as i64).map(|i| (i / 10) % na).collect(), t: (0..trajs.len()).map(|i| ((i % 10) * 3 + 3) as f32 / 30.0).collect(), pos: scale(&trajs) };
        let want = brute_fusion(&a, &l, &p, &t);
        for lanes in ALL_METHODS {
            for actors in ALL_METHODS {
                let got = fusion_edges_with(&a, &l, &p, &t, Methods { lanes, actors });
                prop_assert_eq!(&got, &want);
            }
        }
    }
}

// ------------------------------------------------------------------ cooperative arrays

/// Evaluation with theta_gt = theta_type = 1 and beta = 1: every non-AOI candidate sends its
/// trajectory, and q = p (beta = 1 re-timing is exact), so the TCN future, the trajectory nodes
/// and the ground truth must agree value for value.
#[test]
fn trajectory_actors_carry_their_future() {
    let ds = fixture_dataset();
    let sampling = Sampling {
        config: CoopConfig {
            theta_gt: Some(1.0),
            theta_type: Some(1.0),
            ..CoopConfig::default()
        },
        ..Sampling::default()
    };
    let mut traj_actors = 0;
    for i in 0..ds.len() {
        let g = ds.get(i, &sampling).unwrap();
        g.validate().unwrap();
        let a = &g.actors;
        assert_eq!(a.kind[0], 0, "evaluation never draws the AOI");
        let mut owners = Vec::new();
        for k in 0..a.pos.len() {
            let valid = &a.gt_valid[k * 30..(k + 1) * 30];
            let seq = &a.seq[k * 150..(k + 1) * 150];
            let complete = valid.iter().all(|&v| v);
            assert_eq!(
                a.kind[k] == 2,
                complete && k != 0,
                "actor {k} of {}",
                g.name
            );
            // History: valid up to step 19 and dx consistent with positions' differences.
            assert_eq!(seq[100 + 19], 1.0);
            if a.kind[k] != 2 {
                assert!(seq[20..50]
                    .iter()
                    .chain(&seq[70..100])
                    .chain(&seq[120..150])
                    .all(|&x| x == 0.0));
                continue;
            }
            traj_actors += 1;
            owners.push(k as i64);
            let gt = &a.gt_future[k * 30..(k + 1) * 30];
            let mut prev = a.pos[k];
            for t in 0..30 {
                assert_eq!(
                    [seq[20 + t], seq[70 + t], seq[120 + t]],
                    [gt[t][0] - prev[0], gt[t][1] - prev[1], 1.0]
                );
                prev = gt[t];
            }
            let nodes: Vec<usize> = (0..g.trajs.owner.len())
                .filter(|&n| g.trajs.owner[n] == k as i64)
                .collect();
            assert_eq!(nodes.len(), 10);
            for (j, &n) in nodes.iter().enumerate() {
                assert_eq!(g.trajs.pos[n], gt[3 * j + 2], "q(t) at t = {}", 3 * (j + 1));
                assert_eq!(g.trajs.t[n], (3 * (j + 1)) as f32 / 30.0);
            }
        }
        let mut traj_owners = g.trajs.owner.clone();
        traj_owners.dedup();
        assert_eq!(traj_owners, owners);
        assert!(g.paths.pos.is_empty());
    }
    assert!(traj_actors >= 10, "{traj_actors}");
}

/// theta_type = 0 and theta_AOI: paths only; the AOI sends one. Consecutive path points of an
/// actor are 2 m apart along the path, so their chord is at most 2 m, and exactly 2 m on straight
/// stretches; the TCN future of path actors stays zero.
#[test]
fn path_actors_send_2m_paths_and_no_time() {
    let ds = fixture_dataset();
    for beta in [0.5, 1.0, 2.0] {
        let sampling = Sampling {
            config: CoopConfig {
                theta_gt: Some(1.0),
                theta_aoi: true,
                beta: Some(beta),
                ..CoopConfig::default()
            },
            ..Sampling::default()
        };
        let mut exact = 0;
        for i in 0..ds.len() {
            let g = ds.get(i, &sampling).unwrap();
            g.validate().unwrap();
            assert_eq!(g.actors.kind[0], 1, "theta_AOI gives the AOI a path");
            assert!(g.trajs.pos.is_empty());
            let p = &g.paths;
            for k in 0..g.actors.pos.len() {
                if g.actors.kind[k] == 1 {
                    assert!(g.actors.seq[k * 150 + 120..k * 150 + 150]
                        .iter()
                        .all(|&v| v == 0.0));
                }
            }
            for n in 0..p.pos.len() {
                if n + 1 < p.pos.len() && p.owner[n + 1] == p.owner[n] {
                    let (dx, dy) = (p.pos[n + 1][0] - p.pos[n][0], p.pos[n + 1][1] - p.pos[n][1]);
                    let chord = (dx * dx + dy * dy).sqrt();
                    assert!(chord <= 2.0 + 1e-4, "{}: chord {chord}", g.name);
                    exact += ((chord - 2.0).abs() < 1e-4) as usize;
                    let err = (p.vec[n][0] - dx).abs().max((p.vec[n][1] - dy).abs());
                    assert!(err < 1e-4, "vec = next point - point: {err}");
                }
            }
            // Path edges: pre0 links consecutive points of one owner, source = previous point.
            for (&s, &t) in p.pre[0].sources().iter().zip(p.pre[0].targets()) {
                assert_eq!(t, s + 1);
                assert_eq!(p.owner[s as usize], p.owner[t as usize]);
            }
            for (k, e) in p.pre.iter().enumerate() {
                for (&s, &t) in e.sources().iter().zip(e.targets()) {
                    assert_eq!(
                        t - s,
                        1 << k,
                        "dilation {} is a shift along the path",
                        1 << k
                    );
                    assert_eq!(
                        p.owner[s as usize], p.owner[t as usize],
                        "paths never connect"
                    );
                }
            }
        }
        assert!(exact > 20, "beta {beta}: {exact} exact 2 m chords");
    }
}

// ------------------------------------------------------------------ batches and determinism

#[test]
fn batch_offsets_match_the_separate_graphs() {
    let ds = fixture_dataset();
    let indices: Vec<usize> = (0..ds.len()).chain([1, 0]).collect();
    let graphs = build_graphs(&ds, &indices, &train(), 1).unwrap();
    let b = Batch::collate(&graphs).unwrap();
    b.validate().unwrap();
    assert_eq!(b.len(), indices.len());
    for (i, g) in graphs.iter().enumerate() {
        let (a0, l0, p0, t0) = (b.actor_ptr[i], b.lane_ptr[i], b.path_ptr[i], b.traj_ptr[i]);
        assert_eq!(b.actor_ptr[i + 1] - a0, g.actors.pos.len() as i64);
        assert_eq!(
            &b.lanes.ctr[l0 as usize..b.lane_ptr[i + 1] as usize],
            &g.lanes.ctr[..]
        );
        // Each edge set of graph i, shifted, is the batch's slice of edges whose target lies in
        // graph i (edges are appended graph by graph).
        let slice = |e: &Edges, dst0: i64, dst1: i64| -> Vec<(i64, i64)> {
            e.sources()
                .iter()
                .zip(e.targets())
                .filter(|(_, &t)| t >= dst0 && t < dst1)
                .map(|(&s, &t)| (s, t))
                .collect()
        };
        let shifted = |e: &Edges, so: i64, to: i64| -> Vec<(i64, i64)> {
            e.sources()
                .iter()
                .zip(e.targets())
                .map(|(&s, &t)| (s + so, t + to))
                .collect()
        };
        let next = |ptr: &[i64]| ptr[i + 1];
        assert_eq!(
            slice(&b.lanes.pre[3], l0, next(&b.lane_ptr)),
            shifted(&g.lanes.pre[3], l0, l0)
        );
        assert_eq!(
            slice(&b.lanes.left, l0, next(&b.lane_ptr)),
            shifted(&g.lanes.left, l0, l0)
        );
        assert_eq!(
            slice(&b.paths.suc[1], p0, next(&b.path_ptr)),
            shifted(&g.paths.suc[1], p0, p0)
        );
        let (f, gf) = (&b.fusion, &g.fusion);
        assert_eq!(
            slice(&f.l2p, p0, next(&b.path_ptr)),
            shifted(&gf.l2p, l0, p0)
        );
        assert_eq!(
            slice(&f.p2a, a0, next(&b.actor_ptr)),
            shifted(&gf.p2a, p0, a0)
        );
        assert_eq!(
            slice(&f.a2l, l0, next(&b.lane_ptr)),
            shifted(&gf.a2l, a0, l0)
        );
        assert_eq!(
            slice(&f.t2l, l0, next(&b.lane_ptr)),
            shifted(&gf.t2l, t0, l0)
        );
        assert_eq!(
            slice(&f.l2a, a0, next(&b.actor_ptr)),
            shifted(&gf.l2a, l0, a0)
        );
        assert_eq!(
            slice(&f.a2a, a0, next(&b.actor_ptr)),
            shifted(&gf.a2a, a0, a0)
        );
        assert_eq!(
            slice(&f.t2a, a0, next(&b.actor_ptr)),
            shifted(&gf.t2a, t0, a0)
        );
        let owners: Vec<i64> = g.trajs.owner.iter().map(|o| o + a0).collect();
        assert_eq!(
            &b.trajs.owner[t0 as usize..b.traj_ptr[i + 1] as usize],
            &owners[..]
        );
    }
    // A corrupted batch is caught, naming the array.
    let mut bad = b.clone();
    let e = bad.fusion.a2a.len();
    bad.fusion.a2a.index[e] = b.actor_ptr[1]; // first edge's target moved into graph 1
    let msg = bad.validate().unwrap_err().to_string();
    assert!(msg.contains("edge_a2a"), "{msg}");
}

#[test]
fn same_seed_same_graphs_on_one_or_two_threads() {
    let ds = fixture_dataset();
    let indices: Vec<usize> = (0..ds.len()).rev().chain(0..ds.len()).collect();
    let one = build_graphs(&ds, &indices, &train(), 1).unwrap();
    let two = build_graphs(&ds, &indices, &train(), 2).unwrap();
    assert_eq!(one, two);
    let bytes = |g: &SceneGraph| graph_build::npz::npz_bytes(&g.arrays());
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(bytes(a), bytes(b), "bit-identical arrays");
    }
    // The order of the requests does not matter either.
    let n = ds.len();
    assert_eq!(
        one[..n].iter().rev().collect::<Vec<_>>(),
        one[n..].iter().collect::<Vec<_>>()
    );
    // Another epoch draws differently (for at least one scene), and the lane graph stays.
    let other = build_graphs(
        &ds,
        &indices,
        &Sampling {
            epoch: 1,
            ..train()
        },
        2,
    )
    .unwrap();
    assert!(one
        .iter()
        .zip(&other)
        .any(|(a, b)| a.actors.kind != b.actors.kind || a.paths != b.paths));
    assert!(one.iter().zip(&other).all(|(a, b)| a.lanes == b.lanes));
}

// ------------------------------------------------------------------ errors and edge cases

#[test]
fn a_scene_with_no_lane_in_its_crop_still_builds() {
    // The hand scene moved 10 km away from every lane of the hand map.
    let hand = fixtures().join("hand");
    let mut scene = read_scene(&hand.join("forecasting/hand.csv")).unwrap();
    for p in &mut scene.xy_m {
        p[0] += 10_000.0;
    }
    let map = graph_build::argoverse1::map_xml::read_map(
        &hand.join("map_files/pruned_argoverse_HND_1_vector_map.xml"),
    )
    .unwrap();
    let config = CoopConfig {
        theta_gt: Some(1.0),
        theta_aoi: true,
        ..CoopConfig::default()
    };
    let g = build_scene_graph(&scene, &map, &config, &mut sample_rng(0, 0, 0)).unwrap();
    g.validate().unwrap();
    assert_eq!(g.lanes.ctr.len(), 0);
    assert!(g.lanes.pre.iter().chain(&g.lanes.suc).all(|e| e.is_empty()));
    assert!(g.fusion.l2p.is_empty() && g.fusion.a2l.is_empty() && g.fusion.l2a.is_empty());
    assert!(!g.actors.pos.is_empty());
    // Batching an empty-lane graph with a normal one keeps the offsets right.
    let normal = fixture_dataset().get(0, &train()).unwrap();
    let b = Batch::collate(&[g, normal.clone()]).unwrap();
    b.validate().unwrap();
    assert_eq!(b.lane_ptr, [0, 0, normal.lanes.ctr.len() as i64]);
}

#[test]
fn wrong_city_and_bad_settings_are_errors() {
    let ds = fixture_dataset();
    let scene = read_scene(&ds.scenes[0]).unwrap();
    let other_city = ds
        .maps
        .cities()
        .find(|c| **c != scene.city)
        .unwrap()
        .clone();
    let map = ds.maps.get(&other_city).unwrap();
    let err = build_scene_graph(
        &scene,
        &map,
        &CoopConfig::default(),
        &mut sample_rng(0, 0, 0),
    )
    .unwrap_err();
    assert!(err.to_string().contains(&scene.name), "{err}");
    let bad = Sampling {
        config: CoopConfig {
            theta_gt: Some(1.5),
            ..CoopConfig::default()
        },
        ..Sampling::default()
    };
    let err = ds.get(0, &bad).unwrap_err().to_string();
    assert!(err.contains("theta_gt"), "{err}");
    let err = ds.get(99, &train()).unwrap_err().to_string();
    assert!(err.contains("99"), "{err}");
}

#[test]
fn validate_names_the_broken_array() {
    let g = fixture_dataset().get(0, &train()).unwrap();
    let mut bad = g.clone();
    bad.lanes.pre[2].index[0] = bad.lanes.ctr.len() as i64;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("lane_pre2"));
    let mut bad = g.clone();
    bad.actors.pos[1][0] = f32::NAN;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("actor_pos"));
    let mut bad = g;
    bad.actors.kind.pop();
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("actor_kind"));
}

// ------------------------------------------------------------------ named arrays round trip

#[test]
fn arrays_round_trip_and_name_what_is_wrong() {
    use graph_build::graph::arrays::Data;
    let ds = fixture_dataset();
    for i in 0..ds.len() {
        let g = ds.get(i, &train()).unwrap();
        assert_eq!(SceneGraph::from_arrays(g.clone().into_arrays()).unwrap(), g);
    }
    let g = ds.get(0, &train()).unwrap();
    let without = |name: &str| {
        g.arrays()
            .into_iter()
            .filter(|a| a.name != name)
            .collect::<Vec<_>>()
    };
    let err = SceneGraph::from_arrays(without("edge_t2l_attr"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("edge_t2l_attr") && err.contains("missing"),
        "{err}"
    );
    let mut wrong = g.arrays();
    let a = wrong.iter_mut().find(|a| a.name == "actor_kind").unwrap();
    a.data = Data::I64(vec![0; a.data.len()]);
    let err = SceneGraph::from_arrays(wrong).unwrap_err().to_string();
    assert!(err.contains("actor_kind") && err.contains("int64"), "{err}");
    let mut shape = g.arrays();
    shape
        .iter_mut()
        .find(|a| a.name == "lane_ctr")
        .unwrap()
        .shape = vec![2, 0];
    let err = SceneGraph::from_arrays(shape).unwrap_err().to_string();
    assert!(err.contains("lane_ctr") && err.contains("shape"), "{err}");
    let mut oob = g.arrays();
    if let Data::I64(v) = &mut oob.iter_mut().find(|a| a.name == "edge_l2a").unwrap().data {
        v[0] = 1_000_000;
    }
    let err = SceneGraph::from_arrays(oob).unwrap_err().to_string();
    assert!(err.contains("edge_l2a"), "{err}");
}

#[test]
fn split_inverts_collate_and_batch_arrays_round_trip() {
    use graph_build::graph::arrays::Data;
    let ds = fixture_dataset();
    let indices: Vec<usize> = (0..ds.len()).chain([1]).collect();
    let graphs = build_graphs(&ds, &indices, &train(), 1).unwrap();
    let b = Batch::collate(&graphs).unwrap();
    assert_eq!(b.split().unwrap(), graphs);
    assert_eq!(Batch::collate(&[]).unwrap().split().unwrap(), vec![]);
    assert_eq!(Batch::from_arrays(b.clone().into_arrays()).unwrap(), b);

    // Edges out of graph order still go to the graph of their target.
    let mut shuffled = b.clone();
    let e = &mut shuffled.fusion.a2a;
    let n = e.len();
    e.index[..n].reverse();
    e.index[n..].reverse();
    let rows: Vec<Vec<f32>> = e
        .attr
        .chunks(e.attr_dim)
        .rev()
        .map(|c| c.to_vec())
        .collect();
    e.attr = rows.concat();
    let split = shuffled.split().unwrap();
    for (g, want) in split.iter().zip(&graphs) {
        let (got, want) = (&g.fusion.a2a, &want.fusion.a2a);
        assert_eq!(got.len(), want.len());
        let mut pairs: Vec<_> = got.sources().iter().zip(got.targets()).collect();
        let mut wpairs: Vec<_> = want.sources().iter().zip(want.targets()).collect();
        pairs.sort();
        wpairs.sort();
        assert_eq!(pairs, wpairs);
    }

    // An edge joining two graphs, or a bad ptr, is named.
    let mut joined = b.clone();
    let n = joined.fusion.l2a.len();
    joined.fusion.l2a.index[n] = joined.actor_ptr[1]; // target in graph 1, source in graph 0
    let err = joined.split().unwrap_err().to_string();
    assert!(err.contains("edge_l2a") && err.contains("joins"), "{err}");
    let mut arrays = b.clone().into_arrays();
    let a = arrays.iter_mut().find(|a| a.name == "lane_ptr").unwrap();
    a.data = Data::I64(vec![0; indices.len() + 1]);
    let err = Batch::from_arrays(arrays).unwrap_err().to_string();
    assert!(err.contains("lane_ptr"), "{err}");
}

// ------------------------------------------------------------------ given cooperative messages

/// Messages that transmit each given actor's true future (city frame): as a path (30 points) or
/// as a trajectory at t = 0.1, ..., 3.0 s.
fn future_messages(scene: &graph_build::Scene, g: &SceneGraph, path: bool) -> String {
    use graph_build::scene::NOW_STEP;
    let mut messages = Vec::new();
    for (a, id) in g.actors.ids.iter().enumerate() {
        if g.actors.kind[a] == 0 {
            continue;
        }
        let track = scene.track_ids.iter().position(|t| t.0 == *id).unwrap();
        let points: Vec<String> = (1..=30)
            .map(|k| {
                let p = scene.position(track, NOW_STEP + k).unwrap();
                if path {
                    format!("[{:?}, {:?}]", p[0], p[1])
                } else {
                    format!("[{:?}, {:?}, {:?}]", k as f64 * 0.1, p[0], p[1])
                }
            })
            .collect();
        let kind = if path { "path" } else { "trajectory" };
        messages.push(format!(
            r#"{{"track_id": "{id}", "kind": "{kind}", "points": [{}]}}"#,
            points.join(", ")
        ));
    }
    format!(
        r#"{{"format": "cooptraj-coop", "version": 1, "messages": [{}]}}"#,
        messages.join(",\n")
    )
}

#[test]
fn given_messages_of_the_true_future_equal_the_simulation_at_beta_1() {
    use graph_build::coop::messages::CoopMessages;
    use graph_build::graph::build::build_scene_graph_given;
    let ds = fixture_dataset();
    for theta_type in [0.0, 1.0] {
        let sampling = Sampling {
            config: CoopConfig {
                mode: Mode::Eval,
                theta_gt: Some(1.0),
                theta_type: Some(theta_type),
                theta_aoi: false,
                beta: Some(1.0),
            },
            seed: 0,
            epoch: 0,
        };
        for (i, path) in ds.scenes.iter().enumerate() {
            let simulated = ds.get(i, &sampling).unwrap();
            assert!(simulated.actors.kind.iter().any(|&k| k > 0));
            let scene = read_scene(path).unwrap();
            let map = ds.maps.get(&scene.city).unwrap();
            let text = future_messages(&scene, &simulated, theta_type == 0.0);
            let messages = CoopMessages::parse(&text, "test.json").unwrap();
            let given = build_scene_graph_given(&scene, &map, &messages).unwrap();
            assert_eq!(given, simulated, "scene {i}, theta_type {theta_type}");
        }
    }
}

#[test]
fn a_message_for_an_unknown_or_dropped_track_is_named() {
    use graph_build::coop::messages::CoopMessages;
    use graph_build::graph::build::build_scene_graph_given;
    let ds = fixture_dataset();
    let scene = read_scene(&ds.scenes[0]).unwrap();
    let map = ds.maps.get(&scene.city).unwrap();
    let text = r#"{"format": "cooptraj-coop", "version": 1, "messages": [
        {"track_id": "no-such-track", "kind": "path", "points": [[0, 0]]}]}"#;
    let messages = CoopMessages::parse(text, "c.json").unwrap();
    let err = build_scene_graph_given(&scene, &map, &messages)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("c.json: message 0 (track no-such-track)") && err.contains("no track"),
        "{err}"
    );
}

#[test]
fn simulated_messages_rebuild_the_simulated_graph() {
    use graph_build::dataset::scene_rng;
    use graph_build::graph::build::{build_scene_graph_given, simulated_messages};
    let ds = fixture_dataset();
    let sampling = Sampling {
        config: CoopConfig {
            mode: Mode::Eval,
            theta_gt: Some(1.0),
            theta_type: Some(0.5),
            theta_aoi: true,
            beta: Some(0.7),
        },
        seed: 3,
        epoch: 0,
    };
    for (i, path) in ds.scenes.iter().enumerate() {
        let simulated = ds.get(i, &sampling).unwrap();
        let scene = read_scene(path).unwrap();
        let map = ds.maps.get(&scene.city).unwrap();
        let messages =
            simulated_messages(&scene, &sampling.config, &mut scene_rng(path, &sampling)).unwrap();
        let given = build_scene_graph_given(&scene, &map, &messages).unwrap();
        assert_eq!(given.actors.kind, simulated.actors.kind, "scene {i}");
        assert_eq!(given.paths.owner, simulated.paths.owner, "scene {i}");
        assert_eq!(given.trajs.owner, simulated.trajs.owner, "scene {i}");
        let close = |a: &[[f32; 2]], b: &[[f32; 2]]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(p, q)| (p[0] - q[0]).abs() < 1e-4 && (p[1] - q[1]).abs() < 1e-4)
        };
        assert!(
            close(&given.paths.pos, &simulated.paths.pos),
            "scene {i} paths"
        );
        assert!(
            close(&given.trajs.pos, &simulated.trajs.pos),
            "scene {i} trajs"
        );
        assert!(given
            .actors
            .seq
            .iter()
            .zip(&simulated.actors.seq)
            .all(|(a, b)| (a - b).abs() < 1e-4));
    }
}
