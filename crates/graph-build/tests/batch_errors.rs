//! Batches on the edges of their domain, each checked against a hand-stated expectation: graphs
//! with different dilation levels, the empty batch, several failing scenes (the lowest position
//! is reported, whatever the thread count), and non-finite values that `validate` must name.

use std::path::{Path, PathBuf};

use graph_build::batch::build_batch;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::graph::arrays::Data;
use graph_build::{Batch, Dataset, Error, Sampling, SceneGraph};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/argoverse1")
}

fn train() -> Sampling {
    Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed: 3,
        epoch: 0,
    }
}

fn two_graphs() -> (SceneGraph, SceneGraph) {
    let ds = Dataset::open(
        &fixtures().join("forecasting"),
        &fixtures().join("map_files"),
    )
    .unwrap();
    (ds.get(0, &train()).unwrap(), ds.get(1, &train()).unwrap())
}

#[test]
fn graphs_with_other_dilation_levels_do_not_collate() {
    let (a, b) = two_graphs();
    for (family, cut) in [
        (
            "lane_pre*",
            (|g: &mut SceneGraph| drop(g.lanes.pre.pop())) as fn(&mut SceneGraph),
        ),
        ("lane_suc*", |g| drop(g.lanes.suc.pop())),
        ("path_pre*", |g| drop(g.paths.pre.pop())),
        ("path_suc*", |g| drop(g.paths.suc.pop())),
    ] {
        let mut short = b.clone();
        cut(&mut short);
        let e = Batch::collate(&[a.clone(), short]).unwrap_err();
        match &e {
            Error::InvalidGraph { scene, array, .. } => {
                assert_eq!(
                    (scene.as_str(), array.as_str()),
                    (b.name.as_str(), family),
                    "{e}"
                );
            }
            _ => panic!("{e}"),
        }
        assert!(
            e.to_string().contains(&a.name),
            "names the first graph too: {e}"
        );
    }
    // Same levels: fine.
    Batch::collate(&[a, b]).unwrap().validate().unwrap();
}

#[test]
fn the_empty_batch_is_valid_and_has_every_array() {
    let empty = Batch::collate(&[]).unwrap();
    empty.validate().unwrap();
    assert!(empty.is_empty());
    let (a, _) = two_graphs();
    let one = Batch::collate(&[a]).unwrap().into_arrays();
    let none = empty.into_arrays();
    let names = |v: &[graph_build::graph::arrays::Array]| {
        v.iter().map(|a| a.name.clone()).collect::<Vec<_>>()
    };
    assert_eq!(
        names(&none),
        names(&one),
        "the same arrays, in the same order"
    );
    for (e, o) in none.iter().zip(&one) {
        assert_eq!(e.shape.len(), o.shape.len(), "{}", e.name);
        // Every dim is the non-empty batch's, or 0 where that one counts nodes, edges or graphs.
        let dims_ok = e
            .shape
            .iter()
            .zip(&o.shape)
            .all(|(&x, &y)| x == y || x == 0);
        assert!(
            dims_ok || e.name.ends_with("_ptr"),
            "{}: {:?} vs {:?}",
            e.name,
            e.shape,
            o.shape
        );
        assert_eq!(
            std::mem::discriminant(&e.data),
            std::mem::discriminant(&o.data)
        );
        if e.name.ends_with("_ptr") {
            assert_eq!(e.shape, [1], "{}", e.name);
            assert!(matches!(&e.data, Data::I64(v) if v == &[0]));
        } else if e.name.starts_with("edge_") && e.name.ends_with("_attr") {
            assert_eq!(e.shape[0], 0, "{}", e.name);
        }
    }
    // Fusion features keep their width: [0, 3] and [0, 4] for trajectory sources.
    let width = |n: &str| none.iter().find(|a| a.name == n).unwrap().shape.clone();
    assert_eq!(width("edge_a2a_attr"), [0, 3]);
    assert_eq!(width("edge_t2a_attr"), [0, 4]);
    // And the dataset path gives the same.
    let ds = Dataset::open(
        &fixtures().join("forecasting"),
        &fixtures().join("map_files"),
    )
    .unwrap();
    for threads in [1, 2] {
        assert_eq!(
            build_batch(&ds, &[], &train(), threads).unwrap(),
            Batch::collate(&[]).unwrap()
        );
    }
}

#[test]
fn of_several_failing_scenes_the_lowest_position_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let src = fixtures().join("forecasting/2645.csv");
    let text = std::fs::read_to_string(&src).unwrap();
    // Scenes 10..=15; 11 has an out-of-range X on line 5, 14 a ragged row on line 3.
    for i in 10..=15 {
        let body = match i {
            11 => {
                let mut lines: Vec<String> = text.lines().map(String::from).collect();
                let mut f: Vec<String> = lines[4].split(',').map(String::from).collect();
                f[3] = "1e39".into();
                lines[4] = f.join(",");
                lines.join("\n")
            }
            14 => {
                let mut lines: Vec<&str> = text.lines().collect();
                lines[2] = "1,2,3";
                lines.join("\n")
            }
            _ => text.clone(),
        };
        std::fs::write(dir.path().join(format!("{i}.csv")), body).unwrap();
    }
    let ds = Dataset::open(dir.path(), &fixtures().join("map_files")).unwrap();
    let culprit = |indices: &[usize], threads: usize| {
        let e = build_batch(&ds, indices, &train(), threads).unwrap_err();
        e.to_string()
    };
    for _ in 0..20 {
        for threads in [1, 2] {
            let e = culprit(&[0, 1, 2, 3, 4, 5], threads);
            assert!(
                e.starts_with(&format!("{}:5:", ds.scenes[1].display())),
                "{e}"
            );
            // Order of the request, not of the files: 14 comes first here.
            let e = culprit(&[5, 4, 3, 2, 1, 0], threads);
            assert!(
                e.starts_with(&format!("{}:3:", ds.scenes[4].display())),
                "{e}"
            );
        }
    }
}

#[test]
fn validate_names_non_finite_values_in_every_float_array() {
    let (g, _) = two_graphs();
    type Poison = fn(&mut SceneGraph);
    let cases: [(&str, Poison); 6] = [
        ("lane_control", |g| g.lanes.control[0] = f32::NAN),
        ("lane_intersect", |g| g.lanes.intersect[0] = f32::INFINITY),
        ("lane_turn", |g| g.lanes.turn[0][1] = f32::NAN),
        ("actor_seq", |g| g.actors.seq[5] = f32::NEG_INFINITY),
        ("gt_future", |g| g.actors.gt_future[0][0] = f32::NAN),
        ("origin", |g| g.origin[1] = f32::INFINITY),
    ];
    for (array, poison) in cases {
        let mut bad = g.clone();
        poison(&mut bad);
        let e = bad.validate().unwrap_err();
        assert!(
            matches!(&e, Error::InvalidGraph { array: a, .. } if a == array),
            "{array}: {e}"
        );
    }
    // traj_t, on a graph that has trajectory nodes.
    let ds = Dataset::open(
        &fixtures().join("forecasting"),
        &fixtures().join("map_files"),
    )
    .unwrap();
    let all_traj = Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            theta_gt: Some(1.0),
            theta_type: Some(1.0),
            ..CoopConfig::default()
        },
        ..train()
    };
    let mut t = ds.get(0, &all_traj).unwrap();
    assert!(!t.trajs.t.is_empty());
    t.trajs.t[0] = f32::NAN;
    let e = t.validate().unwrap_err();
    assert!(
        matches!(&e, Error::InvalidGraph { array, .. } if array == "traj_t"),
        "{e}"
    );
    // A batch's frames.
    let mut b = Batch::collate(&[g]).unwrap();
    b.rotation[0][0][0] = f32::NAN;
    assert!(matches!(b.validate(), Err(Error::InvalidGraph { array, .. }) if array == "origin"));
}
