//! Real Argoverse 1 scenes against an independent calculation.
//!
//! Truth: `tests/fixtures/real_scene_counts.tsv`, written by `tools/reference_counts.py`, a
//! separate implementation of SPEC section 1 in the Python standard library; and, where
//! `../shared/data` is present, the data set's own `forecasting_stats.tsv` (its LaneGCN-style
//! crop), which differs only where the AOI stands still between steps 18 and 19 (SPEC decision:
//! the heading then comes from an earlier step).
//!
//! The fixture scenes (with cropped maps) always run; all 69 scenes run when `../shared` exists
//! (absent, the test says it skipped; under `CI=true` it fails: `common/shared_data.rs`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use graph_build::argoverse1::csv::read_scene;
use graph_build::scene::NOW_STEP;
use graph_build::{normalize, MapDir};

#[path = "common/shared_data.rs"]
mod shared_data;
use shared_data::{ci_flag, decide, Shared};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read_tsv(path: &Path, key: &str) -> HashMap<String, HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let k = header.iter().position(|h| *h == key).unwrap();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let row = header
                .iter()
                .zip(&f)
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect();
            (f[k].trim_end_matches(".csv").to_string(), row)
        })
        .collect()
}

/// (tracks, kept actors, lanes, lane nodes) per scene, printed as a table.
fn counts(scene_dir: &Path, map_dir: &Path) -> Vec<(String, [usize; 4], bool)> {
    let maps = MapDir::open(map_dir).unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(scene_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    println!("scene\ttracks\tactors\tlanes\tlane_nodes");
    files
        .iter()
        .map(|f| {
            let scene = read_scene(f).unwrap();
            let map = maps.get(&scene.city).unwrap();
            let norm = normalize(&scene).unwrap();
            let lanes = map.crop(&norm.frame);
            let nodes = lanes
                .iter()
                .map(|&l| map.centerline(l as usize).len() - 1)
                .sum();
            let c = [scene.num_tracks(), norm.actors.len(), lanes.len(), nodes];
            println!("{}\t{}\t{}\t{}\t{}", scene.name, c[0], c[1], c[2], c[3]);
            let (p18, p19) = (
                scene.position(0, NOW_STEP - 1).unwrap(),
                scene.position(0, NOW_STEP).unwrap(),
            );
            let stationary = (p19[0] - p18[0]).hypot(p19[1] - p18[1]) < 0.01;
            (scene.name, c, stationary)
        })
        .collect()
}

fn check_against_reference(rows: &[(String, [usize; 4], bool)]) {
    let reference = read_tsv(
        &root().join("tests/fixtures/real_scene_counts.tsv"),
        "scene",
    );
    for (name, c, _) in rows {
        let r = &reference[name];
        let want: Vec<usize> = ["tracks", "actors", "lanes", "lane_nodes"]
            .iter()
            .map(|k| r[*k].parse().unwrap())
            .collect();
        assert_eq!(c.as_slice(), want.as_slice(), "scene {name}");
    }
}

#[test]
fn fixture_scenes_match_the_independent_reference() {
    let dir = root().join("tests/fixtures/argoverse1");
    let rows = counts(&dir.join("forecasting"), &dir.join("map_files"));
    assert_eq!(rows.len(), 5);
    check_against_reference(&rows);
}

#[test]
fn all_shared_scenes_load_and_match() {
    let Some(shared) = shared_data::argoverse1(
        &root(),
        "skipping all_shared_scenes_load_and_match (the fixture scenes still run)",
    ) else {
        return;
    };
    let rows = counts(&shared.join("forecasting"), &shared.join("map_files"));
    assert_eq!(rows.len(), 69);
    check_against_reference(&rows);
    let stats = read_tsv(&shared.join("forecasting_stats.tsv"), "file");
    let mut differing = Vec::new();
    for (name, c, stationary) in &rows {
        let s = &stats[name];
        assert_eq!(c[0], s["tracks"].parse::<usize>().unwrap(), "scene {name}");
        let same = [c[2], c[3]]
            == [
                s["crop100_lanes"].parse::<usize>().unwrap(),
                s["crop100_nodes"].parse::<usize>().unwrap(),
            ];
        if !same {
            assert!(
                stationary,
                "scene {name} differs from forecasting_stats.tsv but its AOI moves"
            );
            differing.push(name.clone());
        }
    }
    assert_eq!(
        differing,
        ["35"],
        "only the stationary-AOI scene may differ"
    );
}

// The shared-data rule, with the CI flag as a parameter (not the real environment).

#[test]
fn shared_data_rule_ci_values() {
    for (v, want) in [
        (Some("true"), true),
        (Some("TRUE"), true),
        (Some("1"), true),
        (Some("false"), false),
        (Some("0"), false),
        (Some(""), false),
        (None, false),
    ] {
        assert_eq!(ci_flag(v), want, "{v:?}");
    }
}

#[test]
fn shared_data_rule_absent_skips_outside_ci_and_fails_in_ci() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("no-such-folder/argoverse1");
    let Shared::Skip(reason) = decide(&dir, false, "skipping t") else {
        panic!("absent outside CI must skip");
    };
    assert!(reason.contains(&*dir.to_string_lossy()) && reason.contains("skipping t"));
    let Shared::Fail(message) = decide(&dir, true, "skipping t") else {
        panic!("absent under CI must fail");
    };
    assert!(message.contains(&*dir.to_string_lossy()) && message.contains("not allowed in CI"));
}

#[test]
fn shared_data_rule_present_is_used_whatever_ci() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    for ci in [false, true] {
        assert_eq!(decide(dir, ci, "-"), Shared::Use(dir.to_path_buf()));
    }
}

#[test]
fn cli_summary_and_synth() {
    let exe = env!("CARGO_BIN_EXE_cooptraj");
    let dir = root().join("tests/fixtures/argoverse1");
    let out = Command::new(exe)
        .args([
            "summary",
            dir.join("forecasting/7.csv").to_str().unwrap(),
            "--maps",
        ])
        .arg(dir.join("map_files"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let line: Vec<&str> = text.lines().nth(1).unwrap().split('\t').collect();
    assert_eq!(
        &line[..9],
        ["7", "MIA", "50", "78", "1888", "41", "20", "148", "1332"]
    );

    // A missing map gives a clear error and a failing exit status, not a panic.
    let out = Command::new(exe)
        .args([
            "summary",
            dir.join("forecasting/7.csv").to_str().unwrap(),
            "--maps",
        ])
        .arg(root().join("tests/fixtures/hand/map_files"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("no map for city \"MIA\""), "{err}");

    let tmp = tempfile::tempdir().unwrap();
    let status = Command::new(exe)
        .args(["synth", "--scenes", "3", "--seed", "5", "--out"])
        .arg(tmp.path())
        .status()
        .unwrap();
    assert!(status.success());
    let out = Command::new(exe)
        .arg("summary")
        .arg(tmp.path().join("forecasting"))
        .arg("--maps")
        .arg(tmp.path().join("map_files"))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 4);

    // The leader-event family, and an unknown one refused by name.
    let out = Command::new(exe)
        .args([
            "synth",
            "--scenes",
            "2",
            "--family",
            "leader-event",
            "--out",
        ])
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout)
        .unwrap()
        .contains("2 leader-event scenes"));
    let out = Command::new(exe)
        .args(["synth", "--scenes", "2", "--family", "leader", "--out"])
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("--family") && err.contains("leader-event"),
        "{err}"
    );
}
