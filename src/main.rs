//! `cooptraj`: the command-line tool. Each subcommand parses its arguments, calls the libraries
//! and prints or writes the result; no logic lives here (`predict` in [`predict`]).

mod bundled_weights;
mod mcap_cmd;
mod output_check;
mod predict;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use graph_build::argoverse1::csv::read_scene;
use graph_build::batch::resolve_threads;
use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::dataset::{build_file, list_scenes};
use graph_build::npz::write_npz;
use graph_build::{normalize, synth, MapDir, Sampling};

#[derive(Parser)]
#[command(
    name = "cooptraj",
    version,
    about = "Graph-based trajectory prediction with cooperative information"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    Eval,
    Train,
}

/// Given cooperative messages, or how to simulate them (evaluation rules: the AOI only by
/// --theta-aoi).
#[derive(clap::Args)]
struct CoopChoice {
    /// Cooperative messages of one scene (docs/coop-format.md) instead of simulating them.
    #[arg(long, conflicts_with_all = ["theta_gt", "theta_type", "theta_aoi", "beta"])]
    coop: Option<PathBuf>,
    #[command(flatten)]
    simulated: CoopArgs,
    /// Seed of the simulated draws.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// How cooperative information is simulated from a scene's future (SPEC section 2).
#[derive(clap::Args)]
struct CoopArgs {
    /// Share of candidate actors that transmit, in [0, 1] (eval default 0; train: drawn).
    #[arg(long)]
    theta_gt: Option<f64>,
    /// Share of transmitters that send a trajectory rather than a path, in [0, 1] (eval default
    /// 0; train: drawn).
    #[arg(long)]
    theta_type: Option<f64>,
    /// Evaluation: the AOI transmits its path.
    #[arg(long)]
    theta_aoi: bool,
    /// Re-timing factor of every cooperative actor, in [0, 4] (eval default 1; train: U[0, 2)
    /// per actor).
    #[arg(long)]
    beta: Option<f64>,
}

impl CoopArgs {
    fn config(&self, mode: Mode) -> CoopConfig {
        CoopConfig {
            mode,
            theta_gt: self.theta_gt,
            theta_type: self.theta_type,
            theta_aoi: self.theta_aoi,
            beta: self.beta,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Read scenes with their city maps and print one summary line per scene.
    Summary {
        /// Scene CSV files, or folders of them.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Folder holding `pruned_argoverse_<CITY>_<ID>_vector_map.xml` files.
        #[arg(long)]
        maps: PathBuf,
    },
    /// Build the graph of a scene (or of every scene in a folder) and write it as NumPy .npz.
    Graph {
        /// A scene CSV file, or a folder of them.
        input: PathBuf,
        /// Folder holding `pruned_argoverse_<CITY>_<ID>_vector_map.xml` files.
        #[arg(long)]
        maps: PathBuf,
        /// Output: FILE.npz for one scene, a folder (one `<scene>.npz` each) for a folder.
        #[arg(long, required_unless_present = "time")]
        out: Option<PathBuf>,
        /// Sampling rules: eval never draws the AOI and defaults theta to 0 and beta to 1;
        /// train draws every value not given. A transmitted path keeps at most its first 256
        /// points (512 m); CSV and map coordinates must lie in [-1e7, 1e7] m.
        #[arg(long, value_enum, default_value_t = ModeArg::Eval)]
        mode: ModeArg,
        /// Base seed of the per-scene generators.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Epoch (another epoch, another draw).
        #[arg(long, default_value_t = 0)]
        epoch: u64,
        #[command(flatten)]
        coop: CoopArgs,
        /// Build every scene without writing, then print
        /// `build_ms median=<x> p95=<y> scenes=<n>` (one thread, after an untimed pass that
        /// loads the maps).
        #[arg(long)]
        time: bool,
        /// Worker threads for a folder, 0..=1024 (0: all cores; capped at the cores).
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: i64,
    },
    /// Predict every actor of a scene (or of every scene in a folder) with the Rust engine; print
    /// the AOI's minADE / minFDE at K=1 and K=6 with and without the cooperative information,
    /// write `<scene>.json` and `<scene>.npz` predictions, and optionally a plot.
    Predict {
        /// A scene CSV file, or a folder of them.
        input: PathBuf,
        /// Folder holding `pruned_argoverse_<CITY>_<ID>_vector_map.xml` files.
        #[arg(long)]
        maps: PathBuf,
        /// Export folder (model.json + model.safetensors); default: $COOPTRAJ_WEIGHTS, else the
        /// bundled small network trained on synthetic scenes only (models/small-synth-v2,
        /// compiled into this binary).
        #[arg(long)]
        weights: Option<PathBuf>,
        #[command(flatten)]
        coop: CoopChoice,
        /// Output folder for `<scene>.json` and `<scene>.npz`.
        #[arg(long, default_value = "predictions")]
        out: PathBuf,
        /// Plot: FILE.png or FILE.svg for one scene; a folder (one `<scene>.png` each) for several.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Threads, 0..=1024 (0: all cores; capped at the cores).
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        threads: i64,
    },
    /// Drive logs as MCAP (docs/mcap.md): convert Argoverse scenes, or predict a log.
    Mcap {
        #[command(subcommand)]
        command: McapCommand,
    },
    /// Generate a synthetic data set in Argoverse 1 format (CSVs + a vector map).
    Synth {
        /// Output folder; receives forecasting/*.csv and map_files/.
        #[arg(long)]
        out: PathBuf,
        /// Number of scenes.
        #[arg(long, default_value_t = 100)]
        scenes: usize,
        /// Random seed: the same seed gives byte-identical files.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

#[derive(Subcommand)]
enum McapCommand {
    /// Turn Argoverse scenes into a drive log: the map reference, the tracked objects of every
    /// step, and the cooperative messages at each scene's step 19 (simulated as `predict` does,
    /// or given with --coop).
    Convert {
        /// A scene CSV file, or a folder of them (one log, the scenes 10 s apart).
        input: PathBuf,
        /// Folder holding `pruned_argoverse_<CITY>_<ID>_vector_map.xml` files.
        #[arg(long)]
        maps: PathBuf,
        #[command(flatten)]
        coop: CoopChoice,
        /// The log to write (.mcap).
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Stream over a drive log: at every step with 2 s of history, predict every actor; write
    /// the input topics, /cooptraj/predictions and a foxglove.SceneUpdate on /cooptraj/scene.
    Predict {
        /// The input log (.mcap).
        input: PathBuf,
        /// Export folder; default: $COOPTRAJ_WEIGHTS, else the bundled small network trained on
        /// synthetic scenes only (models/small-synth-v2, compiled into this binary).
        #[arg(long)]
        weights: Option<PathBuf>,
        /// Folder of the Argoverse map files the log's map messages name.
        #[arg(long, default_value = ".")]
        maps: PathBuf,
        /// The log to write (.mcap).
        #[arg(short, long)]
        out: PathBuf,
    },
}

/// The cooperative information `--coop FILE` or the simulation options describe.
fn coop_source(choice: CoopChoice) -> Result<graph_build::coop::source::CoopSource, CliError> {
    use graph_build::coop::source::CoopSource;
    let CoopChoice {
        coop,
        simulated,
        seed,
    } = choice;
    Ok(match coop {
        Some(file) => CoopSource::Given(graph_build::coop::messages::CoopMessages::read(&file)?),
        None => {
            let config = simulated.config(Mode::Eval);
            config.validate()?;
            CoopSource::Simulated(Sampling {
                config,
                seed,
                epoch: 0,
            })
        }
    })
}

/// The errors of the tool: those of the libraries, and usage errors clap cannot see.
#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Build(#[from] graph_build::Error),
    #[error(transparent)]
    Infer(#[from] infer::Error),
    #[error("--weights {}: {source}", path.display())]
    Weights { path: PathBuf, source: infer::Error },
    #[error(transparent)]
    Plot(#[from] scene_plot::Error),
    #[error(transparent)]
    Mcap(#[from] mcap_io::Error),
    #[error("{0}")]
    Usage(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match cli.command {
        Command::Summary { scenes, maps } => summary(&scenes, &maps).map_err(Into::into),
        Command::Synth { out, scenes, seed } => run_synth(&out, scenes, seed).map_err(Into::into),
        Command::Mcap { command } => match command {
            McapCommand::Convert {
                input,
                maps,
                coop,
                out,
            } => (|| {
                let files = scene_files(std::slice::from_ref(&input))?;
                output_check::check_mcap_convert(&files, &maps, coop.coop.as_deref(), &out)?;
                let coop = coop_source(coop)?;
                mcap_cmd::convert(&files, &maps, &coop, &out)
            })(),
            McapCommand::Predict {
                input,
                weights,
                maps,
                out,
            } => mcap_cmd::predict(&input, weights.as_deref(), &maps, &out),
        },
        Command::Predict {
            input,
            maps,
            weights,
            coop,
            out,
            plot,
            threads,
        } => (|| {
            let threads = resolve_threads(threads)?;
            let files = scene_files(std::slice::from_ref(&input))?;
            output_check::check_predict(
                &files,
                &maps,
                bundled_weights::chosen_folder(weights.as_deref()).as_deref(),
                coop.coop.as_deref(),
                &out,
                plot.as_deref(),
            )?;
            let coop = coop_source(coop)?;
            predict::run(&predict::PredictArgs {
                files,
                maps,
                weights,
                coop,
                out,
                plot,
                threads,
            })
        })(),
        Command::Graph {
            input,
            maps,
            out,
            mode,
            seed,
            epoch,
            coop,
            time,
            threads,
        } => {
            let sampling = Sampling {
                config: coop.config(match mode {
                    ModeArg::Eval => Mode::Eval,
                    ModeArg::Train => Mode::Train,
                }),
                seed,
                epoch,
            };
            let threads = match resolve_threads(threads) {
                Ok(t) => t,
                Err(e) => return report(Err(e.into())),
            };
            (|| {
                let files = scene_files(std::slice::from_ref(&input))?;
                let folder = input.is_dir();
                if let Some(out) = out.as_deref().filter(|_| !time) {
                    output_check::check_graph(&files, folder, &maps, out)?;
                }
                run_graph(
                    &files,
                    folder,
                    &maps,
                    out.as_deref(),
                    &sampling,
                    time,
                    threads,
                )
                .map_err(Into::into)
            })()
        }
    };
    report(result)
}

/// The exit status of a command's result, its error printed.
fn report(result: Result<(), CliError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Build(graph_build::Error::Io { source, .. }))
            if source.kind() == std::io::ErrorKind::BrokenPipe =>
        {
            ExitCode::SUCCESS // the reader (e.g. `head`) closed the pipe
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Expands folders into their `.csv` files, sorted by name.
fn scene_files(inputs: &[PathBuf]) -> graph_build::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            files.extend(list_scenes(input)?);
        } else {
            files.push(input.clone());
        }
    }
    Ok(files)
}

fn summary(inputs: &[PathBuf], maps: &Path) -> graph_build::Result<()> {
    use std::io::Write;
    let maps = MapDir::open(maps)?;
    let mut out = std::io::stdout().lock();
    let stdout_error = |e| graph_build::Error::io("<stdout>", e);
    writeln!(
        out,
        "scene\tcity\tsteps\ttracks\trows\tactors\taoi_history\tlanes\tlane_nodes\tread_ms"
    )
    .map_err(stdout_error)?;
    for file in scene_files(inputs)? {
        let t0 = Instant::now();
        let scene = read_scene(&file)?;
        let read_s = t0.elapsed().as_secs_f64();
        let map = maps.get(&scene.city)?; // a city's first scene loads its map: not timed
        let t1 = Instant::now();
        let norm = normalize(&scene)?;
        let lanes = map.crop(&norm.frame);
        let ms = (read_s + t1.elapsed().as_secs_f64()) * 1e3;
        let nodes: usize = lanes
            .iter()
            .map(|&l| map.centerline(l as usize).len() - 1)
            .sum();
        writeln!(
            out,
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.3}",
            scene.name,
            scene.city,
            scene.num_steps(),
            scene.num_tracks(),
            scene.num_rows(),
            norm.actors.len(),
            graph_build::scene::NOW_STEP + 1 - norm.actors.history_start[0] as usize,
            lanes.len(),
            nodes,
            ms
        )
        .map_err(stdout_error)?;
    }
    Ok(())
}

fn run_synth(out: &Path, scenes: usize, seed: u64) -> graph_build::Result<()> {
    let bar = progress_bar(scenes, "synth");
    let report = synth::generate(out, scenes, seed, |_| bar.inc(1))?;
    bar.finish_and_clear();
    println!(
        "wrote {} scenes to {} and map {} ({} lanes)",
        report.scenes,
        report.scene_dir.display(),
        report.map_path.display(),
        report.lanes
    );
    Ok(())
}

/// `cooptraj graph` of the scene files `files`: one `.npz` at `out`, or one per scene in the
/// folder `out` when the input was a folder (`folder`).
fn run_graph(
    files: &[PathBuf],
    folder: bool,
    maps: &Path,
    out: Option<&Path>,
    sampling: &Sampling,
    time: bool,
    threads: usize,
) -> graph_build::Result<()> {
    sampling.config.validate()?;
    let maps = MapDir::open(maps)?;
    if time {
        return time_graphs(files, &maps, sampling);
    }
    let out = out.expect("clap requires --out without --time");
    if !folder {
        return write_npz(out, &build_file(&files[0], &maps, sampling)?.into_arrays());
    }
    std::fs::create_dir_all(out).map_err(|e| graph_build::Error::io(out, e))?;
    let bar = progress_bar(files.len(), "graph");
    let results = graph_build::batch::run_indexed(files.len(), threads, |i| {
        let file = &files[i];
        let stem = file.file_stem().unwrap_or_default().to_string_lossy();
        let result = build_file(file, &maps, sampling)
            .and_then(|g| write_npz(&out.join(format!("{stem}.npz")), &g.into_arrays()));
        bar.inc(1);
        Ok(result.err())
    })?;
    bar.finish_and_clear();
    let failed: Vec<_> = results.into_iter().flatten().collect();
    for e in &failed {
        eprintln!("error: {e}");
    }
    println!(
        "wrote {} graphs to {}",
        files.len() - failed.len(),
        out.display()
    );
    match failed.len() {
        0 => Ok(()),
        n => Err(graph_build::Error::InvalidArgument {
            name: "input",
            detail: format!("{n} of {} scenes failed (listed above)", files.len()),
        }),
    }
}

/// Builds every scene on this thread and prints the median and p95 build time (ms): CSV read
/// to finished graph. A first, untimed pass loads the city maps and warms the caches, so the
/// figures are the steady state of a loader that builds samples continuously.
fn time_graphs(files: &[PathBuf], maps: &MapDir, sampling: &Sampling) -> graph_build::Result<()> {
    for file in files {
        std::hint::black_box(build_file(file, maps, sampling)?);
    }
    let mut ms = Vec::with_capacity(files.len());
    for file in files {
        let t0 = Instant::now();
        let graph = build_file(file, maps, sampling)?;
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(graph);
    }
    ms.sort_by(f64::total_cmp);
    println!(
        "build_ms median={:.3} p95={:.3} scenes={}",
        quantile(&ms, 0.5),
        quantile(&ms, 0.95),
        ms.len()
    );
    Ok(())
}

/// Quantile of sorted values, linear interpolation between closest ranks (NumPy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

fn progress_bar(len: usize, message: &'static str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:30}] {pos}/{len} scenes ({elapsed}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}
