//! The lane graph against LaneGCN's own preprocessing.
//!
//! Truth: `tests/fixtures/lanegcn_lane_graphs.tsv`, written by `tools/lanegcn_parity.py`, which
//! runs uber-research/LaneGCN's real `get_lane_graph`, `dilated_nbrs` and left/right
//! `preprocess` (with argoverse-api's map queries) on the 69 real scenes and hashes the results.
//! Every node array and every edge set at every dilation must match bit for bit.
//!
//! Two documented differences are handled here, not hidden:
//! - scene 35: the AOI stands still between steps 18 and 19, so LaneGCN's heading is f32 rounding
//!   noise and the SPEC decision takes another one. The test builds that scene's lane graph in
//!   LaneGCN's frame (theta from step 18 whatever the displacement), which is what parity means
//!   for the lane-graph code.
//! - scene 36: LaneGCN's centerline rotation goes through the BLAS dgemm kernel; with an FMA kernel
//!   (OpenBLAS's default here) one f32 value of `feats` differs from the plain `a*x + b*y` that
//!   cooptraj evaluates. `tests/fixtures/lanegcn_lane_graphs_nonfma.tsv` is the same tool run on
//!   that scene with a non-FMA kernel (its first line gives the command); where it has a row, that
//!   row is the truth (see the tool's docstring).
//!
//! The fixture scenes run from a plain clone (their cropped maps keep every lane these scenes
//! crop); all 69 run when `../shared/data` exists (absent, the test says it skipped; under
//! `CI=true` it fails: `common/shared_data.rs`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use graph_build::argoverse1::csv::read_scene;
use graph_build::dataset::{fnv1a64, list_scenes};
use graph_build::frame::Frame;
use graph_build::graph::dilate::Csr;
use graph_build::graph::lanes::build_lane_graph;
use graph_build::scene::NOW_STEP;
use graph_build::{normalize, MapDir, Scene};

#[path = "common/shared_data.rs"]
mod shared_data;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One TSV written by `tools/lanegcn_parity.py`: scene -> column -> value.
fn reference(fixture: &str) -> HashMap<String, HashMap<String, String>> {
    let text = std::fs::read_to_string(root().join("tests/fixtures").join(fixture)).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), header.len());
            let row = header
                .iter()
                .zip(&f)
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect();
            (f[0].to_string(), row)
        })
        .collect()
}

fn hex(h: u64) -> String {
    format!("{h:016x}")
}

fn f32_digest(values: &[f32]) -> String {
    hex(fnv1a64(
        &values
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    ))
}

fn edge_digest(csr: &Csr) -> String {
    let bytes: Vec<u8> = csr
        .pairs()
        .flat_map(|(u, v)| {
            (u as u64)
                .to_le_bytes()
                .into_iter()
                .chain((v as u64).to_le_bytes())
        })
        .collect();
    format!("{}:{}", csr.pairs().count(), hex(fnv1a64(&bytes)))
}

/// LaneGCN's frame: theta from step 18 whatever the displacement.
fn lanegcn_frame(scene: &Scene) -> Frame {
    let now = scene.position(0, NOW_STEP).unwrap();
    let o = [now[0] as f32, now[1] as f32];
    let p = scene.position(0, NOW_STEP - 1).unwrap();
    let (dx, dy) = (p[0] - o[0] as f64, p[1] - o[1] as f64);
    Frame::new(o, std::f64::consts::PI - dy.atan2(dx))
}

/// Compares every scene of `scene_dir`; returns how many matched.
fn check(scene_dir: &Path, map_dir: &Path) -> usize {
    let mut truth = reference("lanegcn_lane_graphs.tsv");
    // LaneGCN with a non-FMA BLAS kernel: cooptraj's arithmetic, for the scenes where it differs.
    truth.extend(reference("lanegcn_lane_graphs_nonfma.tsv"));
    let maps = MapDir::open(map_dir).unwrap();
    let mut failures = Vec::new();
    let mut checked = 0;
    for file in list_scenes(scene_dir).unwrap() {
        let scene = read_scene(&file).unwrap();
        let want = &truth[&scene.name];
        let map = maps.get(&scene.city).unwrap();
        let frame = lanegcn_frame(&scene);
        if scene.name != "35" {
            assert_eq!(
                frame,
                normalize(&scene).unwrap().frame,
                "scene {}: the SPEC frame is LaneGCN's",
                scene.name
            );
        }
        let crop = map.crop(&frame);
        let g = build_lane_graph(&map, &frame, &crop);
        let ids: Vec<u8> = crop
            .iter()
            .flat_map(|&l| map.lane_ids[l as usize].to_le_bytes())
            .collect();
        let mut got: Vec<(String, String)> = vec![
            ("num_lanes".into(), crop.len().to_string()),
            ("num_nodes".into(), g.num_nodes().to_string()),
            ("lane_ids".into(), hex(fnv1a64(&ids))),
            ("ctrs".into(), f32_digest(g.ctr.as_flattened())),
            ("feats".into(), f32_digest(g.vec.as_flattened())),
            ("turn".into(), f32_digest(g.turn.as_flattened())),
            ("control".into(), f32_digest(&g.control)),
            ("intersect".into(), f32_digest(&g.intersect)),
            ("left".into(), edge_digest(&g.left)),
            ("right".into(), edge_digest(&g.right)),
        ];
        for k in 0..6 {
            got.push((format!("pre{k}"), edge_digest(&g.pre[k])));
            got.push((format!("suc{k}"), edge_digest(&g.suc[k])));
        }
        for (column, value) in got {
            if want[&column] != value {
                failures.push(format!(
                    "scene {} {column}: got {value}, LaneGCN {}",
                    scene.name, want[&column]
                ));
            }
        }
        checked += 1;
    }
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
    checked
}

#[test]
fn non_fma_reference_differs_only_where_documented() {
    let fma = reference("lanegcn_lane_graphs.tsv");
    let mut differ: Vec<String> = reference("lanegcn_lane_graphs_nonfma.tsv")
        .iter()
        .flat_map(|(scene, row)| {
            let fma = &fma[scene];
            row.iter()
                .filter(|&(column, value)| fma[column] != *value)
                .map(move |(column, _)| format!("{scene} {column}"))
        })
        .collect();
    differ.sort();
    assert_eq!(differ, ["36 feats"]);
}

#[test]
fn fixture_scenes_match_lanegcn() {
    let f = root().join("tests/fixtures/argoverse1");
    assert_eq!(check(&f.join("forecasting"), &f.join("map_files")), 5);
}

#[test]
fn all_shared_scenes_match_lanegcn() {
    let Some(shared) = shared_data::argoverse1(
        &root(),
        "skipping all_shared_scenes_match_lanegcn (the fixture scenes still run)",
    ) else {
        return;
    };
    assert_eq!(
        check(&shared.join("forecasting"), &shared.join("map_files")),
        69
    );
}
