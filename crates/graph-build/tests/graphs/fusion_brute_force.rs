//! Fusion edges (brute force).

use super::*;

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
