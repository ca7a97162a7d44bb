//! `cooptraj predict`: scenes through the Rust engine with the bundled (or given) weights; prints
//! the AOI's errors with and without the cooperative information, writes JSON and `.npz`
//! predictions and, on request, a plot.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use graph_build::argoverse1::csv::read_scene;
use graph_build::atomic_write::write_atomic;
use graph_build::coop::sample::CoopConfig;
use graph_build::coop::source::CoopSource;
use graph_build::dataset::build_file;
use graph_build::graph::arrays::{Array, Data};
use graph_build::graph::build::build_scene_graph_given;
use graph_build::npz::write_npz;
use graph_build::{MapDir, Sampling, SceneGraph};
use infer::metrics::{aoi_errors, AoiErrors};
use infer::{Model, Prediction};
use scene_plot::{write_plot, Modes, ScenePlot};

use crate::CliError;

/// The weights `predict` uses without `--weights`: the `small` network trained on the synthetic
/// data set (docs/results.md), bundled in the repository.
pub const DEFAULT_WEIGHTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/small-synth-v2");

/// The options of `cooptraj predict`.
pub struct PredictArgs {
    pub files: Vec<PathBuf>,
    pub maps: PathBuf,
    pub weights: PathBuf,
    pub coop: CoopSource,
    pub out: PathBuf,
    pub plot: Option<PathBuf>,
    pub threads: usize,
}

/// One scene's graphs and predictions: with the cooperative information, and without it when
/// the scene has any.
struct Scene {
    graph: SceneGraph,
    pred: Prediction,
    without: Option<(SceneGraph, Prediction)>,
}

pub fn run(args: &PredictArgs) -> Result<(), CliError> {
    let maps = MapDir::open(&args.maps)?;
    if let CoopSource::Given(_) = args.coop {
        if args.files.len() != 1 {
            return Err(CliError::Usage(format!(
                "--coop gives the messages of one scene; {} scenes were given",
                args.files.len()
            )));
        }
    }
    let model = Model::load(&args.weights)
        .map_err(|source| CliError::Weights {
            path: args.weights.clone(),
            source,
        })?
        .with_threads(args.threads);
    let arch = &model.architecture;
    eprintln!(
        "weights {} ({} parameters, d = {}{})",
        args.weights.display(),
        arch.parameter_count(),
        arch.d,
        if arch.baseline { ", Baseline" } else { "" }
    );
    let no_coop = Sampling {
        config: CoopConfig {
            theta_gt: Some(0.0),
            theta_aoi: false,
            ..CoopConfig::default()
        },
        seed: 0,
        epoch: 0,
    };
    let bar = crate::progress_bar(args.files.len(), "predict");
    let scenes = graph_build::batch::run_indexed(args.files.len(), args.threads, |i| {
        let file = &args.files[i];
        let result = (|| -> Result<Scene, CliError> {
            let graph = match &args.coop {
                CoopSource::Simulated(sampling) => build_file(file, &maps, sampling)?,
                CoopSource::Given(messages) => {
                    let scene = read_scene(file)?;
                    let map = maps.get(&scene.city)?;
                    build_scene_graph_given(&scene, &map, messages)?
                }
            };
            let pred = model.predict(&graph)?;
            let without = if graph.actors.kind.iter().any(|&k| k > 0) {
                let g = build_file(file, &maps, &no_coop)?;
                let p = model.predict(&g)?;
                Some((g, p))
            } else {
                None
            };
            Ok(Scene {
                graph,
                pred,
                without,
            })
        })();
        bar.inc(1);
        Ok(result)
    })?;
    bar.finish_and_clear();
    let scenes = scenes.into_iter().collect::<Result<Vec<_>, _>>()?;

    std::fs::create_dir_all(&args.out).map_err(|e| graph_build::Error::io(&args.out, e))?;
    for s in &scenes {
        let stem = args.out.join(&s.graph.name);
        write_npz(&stem.with_extension("npz"), &prediction_arrays(s))?;
        let json = prediction_json(s, &args.weights);
        write_atomic(&stem.with_extension("json"), json.as_bytes())?;
    }
    print_errors(&scenes);
    println!(
        "wrote {} predictions (.json, .npz) to {}",
        scenes.len(),
        args.out.display()
    );
    if let Some(plot) = &args.plot {
        plot_scenes(&scenes, plot, &args.weights)?;
    }
    Ok(())
}

fn errors_at(g: &SceneGraph, p: &Prediction) -> Option<[AoiErrors; 2]> {
    Some([aoi_errors(p, g, 1)?, aoi_errors(p, g, p.modes.min(6))?])
}

/// One table row per scene with a ground-truth future, and the means.
fn print_errors(scenes: &[Scene]) {
    let rows: Vec<_> = scenes
        .iter()
        .filter_map(|s| {
            let with = errors_at(&s.graph, &s.pred)?;
            let without = s.without.as_ref().and_then(|(g, p)| errors_at(g, p));
            Some((
                s.graph.name.as_str(),
                with,
                without.unwrap_or(with),
                s.without.is_some(),
            ))
        })
        .collect();
    if rows.is_empty() {
        println!("no scene has a ground-truth future: no errors to print");
        return;
    }
    println!("AOI errors, metres (minADE / minFDE over the K most probable modes)");
    println!(
        "{:<24}   {:<28}   {:<28}",
        "", "with the cooperative info", "without it"
    );
    println!(
        "{:<24}   {:<28}   {:<28}",
        "scene", "K=1            K=6", "K=1            K=6"
    );
    let cell = |e: &[AoiErrors; 2]| {
        format!(
            "{:5.2} / {:5.2}  {:5.2} / {:5.2}",
            e[0].ade, e[0].fde, e[1].ade, e[1].fde
        )
    };
    let mut sums = [[0.0f64; 4]; 2];
    for (name, with, without, has_coop) in &rows {
        let note = if *has_coop {
            ""
        } else {
            "  (no cooperative actor)"
        };
        println!("{name:<24}   {}   {}{note}", cell(with), cell(without));
        for (k, e) in [with, without].into_iter().enumerate() {
            for (j, v) in [e[0].ade, e[0].fde, e[1].ade, e[1].fde]
                .into_iter()
                .enumerate()
            {
                sums[k][j] += v / rows.len() as f64;
            }
        }
    }
    if rows.len() > 1 {
        let fmt = |m: [f64; 4]| format!("{:5.2} / {:5.2}  {:5.2} / {:5.2}", m[0], m[1], m[2], m[3]);
        println!(
            "{:<24}   {}   {}",
            format!("mean of {}", rows.len()),
            fmt(sums[0]),
            fmt(sums[1])
        );
    }
}

/// The `.npz` of one scene: `traj` [A, M, H, 2] local frame, `traj_city` (float64), `probs`,
/// `logits` [A, M], `actor_ids`, `actor_kind`, and the frame `origin`, `rotation`.
fn prediction_arrays(s: &Scene) -> Vec<Array> {
    let (p, g) = (&s.pred, &s.graph);
    let shape = vec![p.actors, p.modes, p.steps, 2];
    let arr = |name: &str, shape: Vec<usize>, data: Data| Array {
        name: name.to_string(),
        shape,
        data,
    };
    vec![
        arr("traj", shape.clone(), Data::F32(p.traj.clone())),
        arr("traj_city", shape, Data::F64(p.traj_city.clone())),
        arr("probs", vec![p.actors, p.modes], Data::F32(p.probs.clone())),
        arr(
            "logits",
            vec![p.actors, p.modes],
            Data::F32(p.logits.clone()),
        ),
        arr("actor_ids", vec![p.actors], Data::Str(g.actors.ids.clone())),
        arr(
            "actor_kind",
            vec![p.actors],
            Data::U8(g.actors.kind.clone()),
        ),
        arr("origin", vec![2], Data::F32(g.origin.to_vec())),
        arr(
            "rotation",
            vec![2, 2],
            Data::F32(g.rotation.as_flattened().to_vec()),
        ),
    ]
}

/// The JSON of one scene (city frame): per actor its id, role, what it transmitted, and its modes
/// with probabilities; the AOI's errors when the scene has a future.
fn prediction_json(s: &Scene, weights: &Path) -> String {
    use serde_json::{json, Value};
    let (p, g) = (&s.pred, &s.graph);
    let kinds = ["none", "path", "trajectory"];
    let n = p.steps * 2;
    let actors: Vec<Value> = (0..p.actors)
        .map(|a| {
            let modes: Vec<Value> = (0..p.modes)
                .map(|m| {
                    let city = &p.traj_city[(a * p.modes + m) * n..][..n];
                    let traj: Vec<[f64; 2]> = city
                        .chunks_exact(2)
                        .map(|q| [(q[0] * 1e3).round() / 1e3, (q[1] * 1e3).round() / 1e3])
                        .collect();
                    json!({"prob": p.probs[a * p.modes + m], "traj": traj})
                })
                .collect();
            json!({
                "track_id": g.actors.ids[a],
                "aoi": a == 0,
                "transmits": kinds[g.actors.kind[a].min(2) as usize],
                "modes": modes,
            })
        })
        .collect();
    let metric = |e: Option<[AoiErrors; 2]>| match e {
        Some([k1, k6]) => json!({
            "k1": {"minADE": k1.ade, "minFDE": k1.fde},
            "k6": {"minADE": k6.ade, "minFDE": k6.fde, "miss": k6.miss,
                   "brier_minFDE": k6.brier_fde},
        }),
        None => Value::Null,
    };
    let without = s.without.as_ref().and_then(|(g, p)| errors_at(g, p));
    let doc = json!({
        "format": "cooptraj-predictions",
        "version": 1,
        "scene": g.name,
        "city": g.city,
        "weights": weights.display().to_string(),
        "frame": "city",
        "steps": p.steps,
        "step_s": 0.1,
        "actors": actors,
        "aoi_errors": metric(errors_at(g, p)),
        "aoi_errors_without_coop": metric(without),
    });
    let mut text = serde_json::to_string(&doc).expect("JSON values serialise");
    text.push('\n');
    text
}

/// One plot for one scene at `path`; for several scenes, `path` is a folder receiving
/// `<scene>.png`.
fn plot_scenes(scenes: &[Scene], path: &Path, weights: &Path) -> Result<(), CliError> {
    let has_ext = path.extension().is_some();
    if scenes.len() > 1 && has_ext {
        return Err(CliError::Usage(format!(
            "--plot {}: with several scenes --plot names a folder (one <scene>.png each)",
            path.display()
        )));
    }
    if !has_ext {
        std::fs::create_dir_all(path).map_err(|e| graph_build::Error::io(path, e))?;
    }
    let weights_name = weights.file_name().map_or_else(
        || weights.display().to_string(),
        |n| n.to_string_lossy().into(),
    );
    for s in scenes {
        let target = if has_ext {
            path.to_path_buf()
        } else {
            path.join(format!("{}.png", s.graph.name))
        };
        let n = s.pred.modes * s.pred.steps * 2;
        let kinds = &s.graph.actors.kind;
        let (paths, trajs) = (
            kinds.iter().filter(|&&k| k == 1).count(),
            kinds.iter().filter(|&&k| k == 2).count(),
        );
        let errors = |g: &SceneGraph, p: &Prediction| {
            errors_at(g, p).map_or("no ground truth".to_string(), |[_, k6]| {
                format!("minADE {:.2} m, minFDE {:.2} m", k6.ade, k6.fde)
            })
        };
        let mut subtitle = format!(
            "{paths} path and {trajs} trajectory senders; K=6 with: {}",
            errors(&s.graph, &s.pred)
        );
        if let Some((g, p)) = &s.without {
            let _ = write!(subtitle, "; without: {}", errors(g, p));
        }
        let compare = s.without.as_ref().map(|(_, p)| Modes {
            traj: &p.traj[..n],
            probs: &p.probs[..p.modes],
            label: "predicted, no cooperative info",
        });
        let plot = ScenePlot {
            graph: &s.graph,
            modes: Modes {
                traj: &s.pred.traj[..n],
                probs: &s.pred.probs[..s.pred.modes],
                label: "predicted modes (opacity = p)",
            },
            compare,
            title: format!(
                "scene {} ({}), weights {weights_name}",
                s.graph.name, s.graph.city
            ),
            subtitle,
        };
        write_plot(&target, &plot)?;
        println!("wrote plot {}", target.display());
    }
    Ok(())
}
