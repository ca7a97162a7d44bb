//! Plots of a real fixture scene: the drawn histories are the scene's observed positions, both
//! formats are written (PNG by signature and size), and bad input is a named error.

use std::path::Path;

use graph_build::argoverse1::csv::read_scene;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::dataset::build_file;
use graph_build::{normalize, MapDir, Sampling, SceneGraph};
use scene_plot::svg::{history, render_svg};
use scene_plot::{write_plot, Modes, ScenePlot};

fn fixture() -> (std::path::PathBuf, SceneGraph) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/argoverse1");
    let scene = dir.join("forecasting/2645.csv");
    let sampling = Sampling {
        config: CoopConfig {
            mode: Mode::Eval,
            theta_gt: Some(1.0),
            theta_type: Some(0.5),
            ..CoopConfig::default()
        },
        seed: 0,
        epoch: 0,
    };
    let g = build_file(
        &scene,
        &MapDir::open(&dir.join("map_files")).unwrap(),
        &sampling,
    )
    .unwrap();
    (scene, g)
}

#[test]
fn histories_are_the_observed_positions() {
    let (path, g) = fixture();
    let scene = read_scene(&path).unwrap();
    let norm = normalize(&scene).unwrap();
    for a in 0..g.actors.pos.len() {
        let track = norm.actors.track[a] as usize;
        let start = norm.actors.history_start[a] as usize;
        let drawn = history(&g, a);
        assert_eq!(drawn.len(), 20 - start, "actor {a}");
        for (p, step) in drawn.iter().zip(start..20) {
            let want = norm
                .frame
                .to_local_f64(scene.position(track, step).unwrap());
            assert!((p[0] - want[0]).abs() < 1e-3 && (p[1] - want[1]).abs() < 1e-3);
        }
    }
}

#[test]
fn writes_svg_and_png_and_names_bad_input() {
    let (_, g) = fixture();
    // Two modes: the ground truth and a copy shifted 2 m sideways.
    let gt: Vec<f32> = g.actors.gt_future[..30]
        .iter()
        .flat_map(|p| [p[0], p[1]])
        .collect();
    let shifted: Vec<f32> = gt.chunks(2).flat_map(|p| [p[0], p[1] + 2.0]).collect();
    let traj = [gt.clone(), shifted].concat();
    let plot = ScenePlot {
        graph: &g,
        modes: Modes {
            traj: &traj,
            probs: &[0.75, 0.25],
            label: "modes",
        },
        compare: None,
        title: "scene <2645> & co".into(),
        subtitle: "test".into(),
    };
    let svg = render_svg(&plot);
    assert!(svg.contains("scene &lt;2645&gt; &amp; co"));
    assert!(svg.contains(">0.75<") && svg.contains(">0.25<"));
    // one polyline per mode, per actor history, per path owner, and the ground truth
    let owners = {
        let mut o = g.paths.owner.clone();
        o.dedup();
        o.len()
    };
    assert_eq!(
        svg.matches("<polyline").count(),
        2 + g.actors.pos.len() + owners + 1
    );
    let tmp = tempfile::tempdir().unwrap();
    write_plot(&tmp.path().join("a.svg"), &plot).unwrap();
    let png = std::fs::read({
        let p = tmp.path().join("a.png");
        write_plot(&p, &plot).unwrap();
        p
    })
    .unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 1000);
    let err = write_plot(&tmp.path().join("a.pdf"), &plot)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("a.pdf") && err.contains(".svg or .png"),
        "{err}"
    );
    let bad = ScenePlot {
        modes: Modes {
            traj: &traj[..7],
            probs: &[1.0, 0.0],
            label: "",
        },
        ..plot.clone()
    };
    assert!(write_plot(&tmp.path().join("b.svg"), &bad)
        .unwrap_err()
        .to_string()
        .contains("modes"));
}
