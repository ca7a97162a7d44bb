//! The whole network against PyTorch: `tests/fixtures/model_tiny.safetensors` holds scene graphs
//! and PyTorch's outputs on them, for `tests/fixtures/tiny/`, `tiny-baseline/`, `tiny-2fusion/`
//! and `tiny-2fusion-entry/` (written by `tools/infer_fixtures.py`; see its docs for the cases).

use std::collections::HashMap;

use graph_build::{Batch, SceneGraph};
use infer::{Model, Workspace};
use safetensors::{Dtype, SafeTensors};

mod common;
use common::{assert_close, case_graph, f32s, read_fixture, FIXTURES};

struct Fixture {
    bytes: Vec<u8>,
}

impl Fixture {
    fn load() -> Self {
        Fixture {
            bytes: read_fixture("model_tiny.safetensors"),
        }
    }
    fn parts(&self) -> (SafeTensors<'_>, HashMap<String, String>) {
        let (_, header) = SafeTensors::read_metadata(&self.bytes).unwrap();
        let meta = header.metadata().clone().unwrap_or_default();
        (SafeTensors::deserialize(&self.bytes).unwrap(), meta)
    }
}

/// Runs `case` through `model`, comparing every traced module PyTorch recorded and the final
/// outputs; returns how many modules were compared.
fn check_case(model: &Model, st: &SafeTensors<'_>, graph: &SceneGraph, case: &str) -> usize {
    let mut traced = Vec::new();
    let mut ws = Workspace::default();
    let pred = model
        .predict_traced(graph, &mut ws, &mut |name, values| {
            traced.push((name.to_string(), values.to_vec()))
        })
        .unwrap();
    let mut compared = 0;
    for (name, values) in &traced {
        if let Ok(view) = st.tensor(&format!("out.{case}.{name}")) {
            assert_eq!(view.dtype(), Dtype::F32);
            assert_close(
                values,
                &f32s(st, &format!("out.{case}.{name}")).1,
                &format!("{case}.{name}"),
            );
            compared += 1;
        }
    }
    assert_close(
        &pred.traj,
        &f32s(st, &format!("out.{case}.traj")).1,
        &format!("{case}.traj"),
    );
    assert_close(
        &pred.probs,
        &f32s(st, &format!("out.{case}.probs")).1,
        &format!("{case}.probs"),
    );
    // Computing only the lane rows the network reads gives the same predictions, and the same
    // workspace again the same bits.
    let pruned = model.predict_with(graph, &mut ws).unwrap();
    assert_close(&pruned.traj, &pred.traj, &format!("{case}.traj pruned"));
    assert_close(&pruned.probs, &pred.probs, &format!("{case}.probs pruned"));
    assert_eq!(model.predict_with(graph, &mut ws).unwrap(), pruned);
    compared
}

#[test]
fn every_module_and_the_predictions_match_pytorch_within_1e_4_relative() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let model = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    for case in meta["cases"].split(',') {
        let g = case_graph(&st, &meta, case);
        let compared = check_case(&model, &st, &g, case);
        match case {
            // tcn, lane_enc, mapnet, path_enc, the tiny network's 9 modules, head
            "mixed" | "nolanes" => assert_eq!(compared, 14, "{case}"),
            _ => assert_eq!(compared, 0, "{case}"),
        }
        let kinds = &g.actors.kind;
        match case {
            "nocoop" => {
                assert!(kinds.iter().all(|&k| k == 0));
                assert!(g.fusion.t2a.is_empty() && g.fusion.p2a.is_empty());
            }
            "allcoop" => assert!(kinds
                .iter()
                .zip(g.actors.gt_valid.chunks(30))
                .all(|(&k, v)| k > 0 || !v.iter().all(|&b| b))),
            "mixed" => assert!(kinds.contains(&0) && kinds.contains(&1) && kinds.contains(&2)),
            "nolanes" => assert!(g.lanes.ctr.is_empty() && !g.paths.pos.is_empty()),
            _ => {}
        }
    }
}

#[test]
fn pruning_skips_lanes_out_of_reach() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let model = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    let g = case_graph(&st, &meta, "mixed");
    let rows = model.lane_rows(&g).unwrap();
    let n = g.lanes.ctr.len();
    assert_eq!(rows.len(), 4, "2 MapNet + 2 L2L layers");
    assert!(
        rows.windows(2).all(|w| w[0] >= w[1]),
        "{rows:?} shrink towards L2A"
    );
    assert!(rows[3] < n / 2 && rows[0] <= n, "{rows:?} of {n}");
    // Exactly the lanes L2A reads are computed by the last layer.
    let mut sources: Vec<i64> = g.fusion.l2a.sources().to_vec();
    sources.sort();
    sources.dedup();
    assert_eq!(rows[3], sources.len());
}

#[test]
fn the_baseline_matches_pytorch() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let model = Model::load(format!("{FIXTURES}/tiny-baseline")).unwrap();
    assert!(model.architecture.baseline);
    let g = case_graph(&st, &meta, "mixed");
    check_case(&model, &st, &g, "baseline");
}

#[test]
fn two_layer_a2a_reads_the_actors_as_the_architecture_says() {
    // With two fusion layers, A2A's second layer reads the actors as its first left them
    // ("previous_layer") or as they entered the module ("module_entry", format version 1).
    // The two readings differ well beyond the tolerance, so a frozen copy fails the first.
    use infer::architecture::A2aReads;
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let g = case_graph(&st, &meta, "mixed");
    let updated = Model::load(format!("{FIXTURES}/tiny-2fusion")).unwrap();
    assert_eq!(updated.architecture.a2a_reads, A2aReads::PreviousLayer);
    assert_eq!(updated.architecture.fusion_layers, 2);
    // tcn, lane_enc, mapnet, path_enc, 9 modules, head
    assert_eq!(check_case(&updated, &st, &g, "twofusion"), 14);
    let entry = Model::load(format!("{FIXTURES}/tiny-2fusion-entry")).unwrap();
    assert_eq!(entry.architecture.a2a_reads, A2aReads::ModuleEntry);
    check_case(&entry, &st, &g, "twofusion_entry");
    let (a, b) = (
        f32s(&st, "out.twofusion.traj").1,
        f32s(&st, "out.twofusion_entry.traj").1,
    );
    // Some element differs by 100 times the parity tolerance (`common::assert_close`).
    let scale = b.iter().fold(0f32, |m, v| m.max(v.abs()));
    let apart = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| (*x - *y).abs() > 1e-2 * y.abs().max(1e-2 * scale));
    assert!(apart.count() > 0);
}

#[test]
fn a_mixed_batch_matches_pytorch_and_each_scene_alone_on_any_thread_count() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let graphs: Vec<SceneGraph> = meta["batch"]
        .split(',')
        .map(|c| case_graph(&st, &meta, c))
        .collect();
    let batch = Batch::collate(&graphs).unwrap();
    let one = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    let preds = one.predict_batch(&batch).unwrap();
    let traj: Vec<f32> = preds.iter().flat_map(|p| p.traj.clone()).collect();
    let probs: Vec<f32> = preds.iter().flat_map(|p| p.probs.clone()).collect();
    assert_close(&traj, &f32s(&st, "out.batch.traj").1, "batch.traj");
    assert_close(&probs, &f32s(&st, "out.batch.probs").1, "batch.probs");
    for (g, p) in graphs.iter().zip(&preds) {
        assert_eq!(&one.predict(g).unwrap(), p, "{}", g.name);
    }
    for threads in [2, 3] {
        let many = Model::load(format!("{FIXTURES}/tiny"))
            .unwrap()
            .with_threads(threads);
        assert_eq!(
            many.predict_batch(&batch).unwrap(),
            preds,
            "{threads} threads"
        );
    }
}

#[test]
fn predictions_are_normalised_and_the_city_frame_inverts_the_local_one() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let model = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    let g = case_graph(&st, &meta, "mixed");
    let p = model.predict(&g).unwrap();
    assert_eq!((p.actors, p.modes, p.steps), (g.actors.pos.len(), 6, 30));
    for a in 0..p.actors {
        let sum: f32 = p.actor_probs(a).iter().sum();
        assert!((sum - 1.0).abs() < 1e-5);
    }
    let r = g.rotation;
    for (local, city) in p.traj.chunks(2).zip(p.traj_city.chunks(2)) {
        // local = R (city - origin)
        let (dx, dy) = (city[0] - g.origin[0] as f64, city[1] - g.origin[1] as f64);
        let x = r[0][0] as f64 * dx + r[0][1] as f64 * dy;
        let y = r[1][0] as f64 * dx + r[1][1] as f64 * dy;
        assert!((x - local[0] as f64).abs() < 1e-3 && (y - local[1] as f64).abs() < 1e-3);
    }
}

#[test]
fn bad_graphs_are_named_errors() {
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let model = Model::load(format!("{FIXTURES}/tiny")).unwrap();
    let g = case_graph(&st, &meta, "mixed");
    let mut bad = g.clone();
    bad.fusion.a2l.index[0] = 1 << 40;
    let err = model.predict(&bad).unwrap_err().to_string();
    assert!(err.contains("edge_a2l"), "{err}");
    let mut bad = g.clone();
    bad.lanes.ctr[3][0] = f32::NAN;
    let err = model.predict(&bad).unwrap_err().to_string();
    assert!(err.contains("lane_ctr"), "{err}");
    let mut bad = g.clone();
    bad.lanes.pre.truncate(3);
    bad.lanes.suc.truncate(3);
    let err = model.predict(&bad).unwrap_err().to_string();
    assert!(err.contains("dilation levels"), "{err}");
}

#[test]
fn splitting_a_scenes_matmuls_over_threads_gives_the_same_bits() {
    use infer::architecture::Architecture;
    use infer::export::Export;
    use infer::write_export::{random_tensors, write_export};
    let fixture = Fixture::load();
    let (st, meta) = fixture.parts();
    let g = case_graph(&st, &meta, "mixed");
    // Wide enough that faer splits the products (d = 128, head 1024).
    let arch = Architecture {
        d: 128,
        heads: 4,
        head_dim: 32,
        head_width: 1024,
        ..Export::open(format!("{FIXTURES}/tiny"))
            .unwrap()
            .architecture
    };
    let tmp = tempfile::tempdir().unwrap();
    write_export(tmp.path(), &arch, &random_tensors(&arch, 5)).unwrap();
    let one = Model::load(tmp.path()).unwrap().predict(&g).unwrap();
    let two = Model::load(tmp.path())
        .unwrap()
        .with_threads(2)
        .predict(&g)
        .unwrap();
    assert_eq!(one, two);
}
