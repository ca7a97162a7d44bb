//! Batches and determinism.

use super::*;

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
