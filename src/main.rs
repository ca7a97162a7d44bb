//! `cooptraj`: the command-line tool. Each subcommand parses its arguments, calls the libraries
//! and prints or writes the result; no logic lives here.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use graph_build::argoverse1::csv::read_scene;
use graph_build::{normalize, synth, MapDir};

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

#[derive(Subcommand)]
enum Command {
    /// Read scenes with their city maps and print one summary line per scene.
    Summary {
        /// Scene CSV files, or folders of them.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Folder holding pruned_argoverse_<CITY>_<ID>_vector_map.xml files.
        #[arg(long)]
        maps: PathBuf,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Summary { scenes, maps } => summary(&scenes, &maps),
        Command::Synth { out, scenes, seed } => run_synth(&out, scenes, seed),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(graph_build::Error::Io { source, .. })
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
            let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                .map_err(|e| graph_build::Error::io(input, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "csv"))
                .collect();
            found.sort();
            files.extend(found);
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
        let norm = normalize(&scene);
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
    let bar = indicatif::ProgressBar::new(scenes as u64).with_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} scenes ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message("synth");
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
