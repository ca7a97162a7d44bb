//! `cooptraj synth`: a synthetic data set in Argoverse 1 format, with a progress bar.

use std::path::Path;

use graph_build::synth;

use crate::inputs::progress_bar;

/// Writes `scenes` scenes of the scenario family named `family` generated from `seed` into
/// `out` and prints what was written.
pub fn run(out: &Path, scenes: usize, seed: u64, family: &str) -> graph_build::Result<()> {
    let family = synth::Family::parse(family)?;
    let bar = progress_bar(scenes, "synth");
    let report = synth::generate(out, (scenes, seed, family), |_| bar.inc(1))?;
    bar.finish_and_clear();
    println!(
        "wrote {} {} scenes to {} and map {} ({} lanes)",
        report.scenes,
        family.name(),
        report.scene_dir.display(),
        report.map_path.display(),
        report.lanes
    );
    Ok(())
}
