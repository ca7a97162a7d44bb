//! Cooperative arrays.

use super::*;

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
