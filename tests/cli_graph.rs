//! `cooptraj graph` end to end: the .npz it writes is read back by an independent .npy parser
//! and compared with the library's graph, with `docs/graph-format.md` (every array listed with its
//! dtype and shape), and across thread counts; folder mode, `--time` and the error paths.

use std::collections::BTreeMap;

use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::dataset::build_file;
use graph_build::{MapDir, Sampling};

#[path = "common/cli.rs"]
mod cli;
use cli::{cooptraj, fixture_dirs, folder_files, npy_bytes, read_npz, root};

/// The documented (dtype, shape) of every array: `docs/graph-format.md` table rows.
fn documented() -> BTreeMap<String, (String, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/graph-format.md")).unwrap();
    text.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = cells[1].trim_matches('`').to_string();
            let dims = cells[3]
                .trim_matches(['[', ']'])
                .split(',')
                .map(|d| d.trim().to_string())
                .filter(|d| !d.is_empty())
                .collect();
            (name, (cells[2].to_string(), dims))
        })
        .collect()
}

fn doc_name(name: &str) -> String {
    // lane_pre3 -> lane_pre{k}
    let stem = name.trim_end_matches(|c: char| c.is_ascii_digit());
    if stem.len() < name.len() && (stem.ends_with("_pre") || stem.ends_with("_suc")) {
        format!("{stem}{{k}}")
    } else {
        name.to_string()
    }
}

fn dtype_name(descr: &str) -> &'static str {
    match descr {
        "<f4" => "float32",
        "<i8" => "int64",
        "|u1" => "uint8",
        "|b1" => "bool",
        d if d.starts_with("<U") => "unicode (`<U`)",
        d => panic!("unexpected dtype {d}"),
    }
}

fn train(seed: u64) -> Sampling {
    Sampling {
        config: CoopConfig {
            mode: Mode::Train,
            ..CoopConfig::default()
        },
        seed,
        epoch: 0,
    }
}

#[test]
fn npz_matches_the_library_graph_and_the_docs() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("2645.npz");
    let scene = scenes.join("2645.csv");
    let o = cooptraj(&[
        "graph",
        scene.to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
        "--mode",
        "train",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let npz = read_npz(&out);
    let graph = build_file(&scene, &MapDir::open(&maps).unwrap(), &train(3)).unwrap();
    graph.validate().unwrap();
    let arrays = graph.arrays();
    assert_eq!(npz.len(), arrays.len());
    assert_eq!(
        npz.len(),
        5 + 4 + 5 + 12 + 2 + 3 + 8 + 3 + 14 + 2,
        "every array of the issue's list"
    );
    let docs = documented();
    for a in &arrays {
        let npy = &npz[&a.name];
        assert_eq!(npy.shape, a.shape, "{}", a.name);
        let le = npy_bytes(&a.data, &npy.descr);
        assert!(npy.data == le, "{}: data", a.name);
        let (dtype, dims) = docs
            .get(&doc_name(&a.name))
            .unwrap_or_else(|| panic!("{} is not in docs/graph-format.md", a.name));
        assert_eq!(
            dtype,
            dtype_name(&npy.descr),
            "{}: documented dtype",
            a.name
        );
        assert_eq!(dims.len(), npy.shape.len(), "{}: documented rank", a.name);
        for (d, &n) in dims.iter().zip(&npy.shape) {
            if let Ok(fixed) = d.parse::<usize>() {
                assert_eq!(fixed, n, "{}: documented shape {dims:?}", a.name);
            }
        }
    }
    // Spot values decoded by the independent parser.
    let origin = &npz["origin"].data;
    let x = f32::from_le_bytes(origin[..4].try_into().unwrap());
    assert_eq!(x, graph.origin[0]);
    assert_eq!(npz["actor_is_aoi"].data[0], 1);
}

#[test]
fn folder_mode_is_the_same_on_one_or_two_threads() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = tmp.path().join(threads);
        let o = cooptraj(&[
            "graph",
            scenes.to_str().unwrap(),
            "--maps",
            maps.to_str().unwrap(),
            "--mode",
            "train",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains("wrote 5 graphs"));
        outputs.push(folder_files(&out));
    }
    assert_eq!(outputs[0].len(), 5);
    assert!(outputs[0] == outputs[1], "byte-identical files");
    // A single scene written alone equals the folder's file: the seed depends on the scene only.
    let alone = tmp.path().join("alone.npz");
    let o = cooptraj(&[
        "graph",
        scenes.join("35.csv").to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
        "--mode",
        "train",
        "--out",
        alone.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let folder = &outputs[0].iter().find(|(n, _)| n == "35.npz").unwrap().1;
    assert!(&std::fs::read(&alone).unwrap() == folder);
}

#[test]
fn time_prints_the_documented_line() {
    let (scenes, maps) = fixture_dirs();
    let o = cooptraj(&[
        "graph",
        scenes.to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
        "--time",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = String::from_utf8(o.stdout).unwrap();
    let fields: Vec<&str> = line.trim().split(' ').collect();
    assert_eq!(fields[0], "build_ms");
    let value = |key: &str| -> f64 {
        let f = fields.iter().find_map(|f| f.strip_prefix(key)).unwrap();
        f.parse().unwrap()
    };
    let (median, p95) = (value("median="), value("p95="));
    assert!(median > 0.0 && p95 >= median, "{line}");
    assert_eq!(value("scenes="), 5.0);
}

#[test]
fn errors_name_the_culprit_and_exit_1() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x.npz");
    let (s, m, o) = (
        scenes.join("1.csv"),
        maps.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let s = s.to_str().unwrap();
    let txt = tmp.path().join("x.txt");
    let cases: [(Vec<&str>, &str); 7] = [
        (
            vec!["graph", "/nonexistent/9.csv", "--maps", m, "--out", o],
            "/nonexistent/9.csv",
        ),
        (
            vec!["graph", s, "--maps", "/nonexistent/maps", "--out", o],
            "/nonexistent/maps",
        ),
        (
            vec!["graph", s, "--maps", m, "--theta-gt", "1.5", "--out", o],
            "theta_gt",
        ),
        (
            vec![
                "graph",
                s,
                "--maps",
                m,
                "--mode",
                "train",
                "--theta-aoi",
                "--out",
                o,
            ],
            "theta_aoi",
        ),
        (
            vec!["graph", s, "--maps", m, "--out", txt.to_str().unwrap()],
            ".npz",
        ),
        // The reproduction: this used to run forever; beta lies in [0, 4].
        (
            vec![
                "graph",
                s,
                "--maps",
                m,
                "--theta-gt",
                "1",
                "--beta",
                "1e9",
                "--out",
                o,
            ],
            "invalid argument beta: 1000000000 is outside [0, 4]",
        ),
        (
            vec!["graph", s, "--maps", m, "--beta", "4.01", "--out", o],
            "beta",
        ),
    ];
    for (args, needle) in cases {
        let r = cooptraj(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!out.exists(), "nothing written on error");
    // A file output that is no .npz is refused before any work: before the maps are read and
    // before the sampling settings are checked, so neither error shows.
    let r = cooptraj(&[
        "graph",
        s,
        "--maps",
        "/nonexistent/maps",
        "--beta",
        "9",
        "--out",
        txt.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "--out {}: one scene's graph is written as .npz",
            txt.display()
        )),
        "{err}"
    );
    assert!(
        !err.contains("/nonexistent/maps") && !err.contains("beta"),
        "{err}"
    );
    assert!(!txt.exists());
    // An empty folder is an error that names it.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let r = cooptraj(&["graph", empty.to_str().unwrap(), "--maps", m, "--time"]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no .csv"));
}
