//! Fusion edges between the four graphs (SPEC section 3): L2P, P2A, A2L, T2L, L2A, A2A, T2A.
//!
//! Radius thresholds are inclusive on the f32 Euclidean distance of [`spatial::offset`]. Features
//! are `[dx, dy, dist]` with `(dx, dy) = pos_target - pos_source`; T2L and T2A append the source's
//! t/H. Every edge set is ordered by target, then source.

use super::edges::Edges;
use super::fusion_kinds::Fusion;
use super::scene_graph::{Actors, Lanes, Paths, Trajs};
use super::spatial::{self, Method, PointIndex};

/// Lane-to-path, actor-to-lane, trajectory-to-lane and lane-to-actor radius, metres.
pub const LANE_FUSION_RADIUS_M: f32 = 7.0;
/// Actor-to-actor and trajectory-to-actor radius, metres.
pub const ACTOR_FUSION_RADIUS_M: f32 = 100.0;

/// The index each query kind uses, chosen by `benches/spatial.rs` (see `BENCHMARKS.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Methods {
    /// Index over lane nodes (L2P, A2L, T2L, L2A).
    pub lanes: Method,
    /// Index over actors (A2A, T2A).
    pub actors: Method,
}

/// The measured choice.
pub const METHODS: Methods = Methods {
    lanes: Method::Grid,
    actors: Method::BruteForce,
};

/// Builds every fusion edge set with the measured index choice.
pub fn fusion_edges(actors: &Actors, lanes: &Lanes, paths: &Paths, trajs: &Trajs) -> Fusion {
    fusion_edges_with(actors, lanes, paths, trajs, METHODS)
}

/// Builds every fusion edge set with the given indexes (the result does not depend on them).
pub fn fusion_edges_with(
    actors: &Actors,
    lanes: &Lanes,
    paths: &Paths,
    trajs: &Trajs,
    methods: Methods,
) -> Fusion {
    let lane_index = PointIndex::new(&lanes.ctr, methods.lanes, LANE_FUSION_RADIUS_M);
    let actor_index = PointIndex::new(&actors.pos, methods.actors, ACTOR_FUSION_RADIUS_M);
    let r = LANE_FUSION_RADIUS_M;

    let l2a_pairs = pairs_to(&lane_index, &actors.pos, r, |_, _| true);
    let a2l_pairs = transpose(&l2a_pairs);
    let p2a_pairs: Vec<(u32, u32)> = {
        let mut v: Vec<(u32, u32)> = paths
            .owner
            .iter()
            .enumerate()
            .map(|(p, &a)| (p as u32, a as u32))
            .collect();
        v.sort_unstable_by_key(|&(s, t)| (t, s));
        v
    };
    Fusion {
        l2p: with_attr(
            &pairs_to(&lane_index, &paths.pos, r, |_, _| true),
            &lanes.ctr,
            &paths.pos,
            None,
        ),
        p2a: with_attr(&p2a_pairs, &paths.pos, &actors.pos, None),
        a2l: with_attr(&a2l_pairs, &actors.pos, &lanes.ctr, None),
        t2l: with_attr(
            &transpose(&pairs_to(&lane_index, &trajs.pos, r, |_, _| true)),
            &trajs.pos,
            &lanes.ctr,
            Some(&trajs.t),
        ),
        l2a: with_attr(&l2a_pairs, &lanes.ctr, &actors.pos, None),
        a2a: with_attr(
            &pairs_to(&actor_index, &actors.pos, ACTOR_FUSION_RADIUS_M, |s, t| {
                s != t
            }),
            &actors.pos,
            &actors.pos,
            None,
        ),
        t2a: with_attr(
            &transpose(&pairs_to(
                &actor_index,
                &trajs.pos,
                ACTOR_FUSION_RADIUS_M,
                |_, _| true,
            )),
            &trajs.pos,
            &actors.pos,
            Some(&trajs.t),
        ),
    }
}

/// `(source, target)` pairs with the indexed points as sources: for each target in order, the
/// sources within `r` ascending, kept where `keep(source, target)`.
fn pairs_to(
    index: &PointIndex,
    targets: &[[f32; 2]],
    r: f32,
    keep: impl Fn(u32, u32) -> bool,
) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let mut hits = Vec::new();
    for (t, &q) in targets.iter().enumerate() {
        hits.clear();
        index.within(q, r, &mut hits);
        out.extend(
            hits.iter()
                .filter(|&&s| keep(s, t as u32))
                .map(|&s| (s, t as u32)),
        );
    }
    out
}

/// Swaps source and target of every pair, then orders by the new target and source.
fn transpose(pairs: &[(u32, u32)]) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = pairs.iter().map(|&(s, t)| (t, s)).collect();
    out.sort_unstable_by_key(|&(s, t)| (t, s));
    out
}

/// Edges with features `[dx, dy, dist]` (+ the source's t/H when `time` is given).
fn with_attr(
    pairs: &[(u32, u32)],
    sources: &[[f32; 2]],
    targets: &[[f32; 2]],
    time: Option<&[f32]>,
) -> Edges {
    let mut e = Edges::from_pairs(pairs);
    e.attr_dim = 3 + time.is_some() as usize;
    e.attr.reserve(pairs.len() * e.attr_dim);
    for &(s, t) in pairs {
        let (dx, dy, d) = spatial::offset(sources[s as usize], targets[t as usize]);
        e.attr.extend_from_slice(&[dx, dy, d]);
        if let Some(time) = time {
            e.attr.push(time[s as usize]);
        }
    }
    e
}
