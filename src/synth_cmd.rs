//! `cooptraj synth`: a synthetic data set in Argoverse 1 format, with a progress bar.

use std::path::Path;

use graph_build::synth::{self, real_roads::RealRoads, Family};
use graph_build::Error;

use crate::inputs::progress_bar;

/// Writes `scenes` scenes of the scenario family named `family` generated from `seed` into
/// `out` and prints what was written. `maps` (and `cities`) are the real-roads family's map
/// folder and cities; the grid families refuse them.
pub fn run(
    out: &Path,
    (scenes, seed, family): (usize, u64, &str),
    maps: Option<&Path>,
    cities: &[String],
) -> graph_build::Result<()> {
    let family = Family::parse(family)?;
    if family != Family::RealRoads && (maps.is_some() || !cities.is_empty()) {
        return Err(Error::InvalidArgument {
            name: "maps",
            detail: format!(
                "--maps and --city are for --family real-roads; {:?} makes its own map",
                family.name()
            ),
        });
    }
    if family == Family::RealRoads {
        let maps = maps.ok_or_else(|| Error::InvalidArgument {
            name: "maps",
            detail: "--family real-roads needs --maps DIR, an Argoverse 1 map folder such as \
                     ../shared/data/argoverse1/map_files"
                .into(),
        })?;
        let roads = RealRoads::open(maps, Some(cities))?;
        let bar = progress_bar(scenes, "synth");
        let dir = synth::generate_real_roads(out, &roads, (scenes, seed), |_| bar.inc(1))?;
        bar.finish_and_clear();
        let names: Vec<&str> = roads.cities().iter().map(|c| c.0.as_str()).collect();
        println!(
            "wrote {scenes} real-roads scenes to {} on the maps of {} ({}); evaluate or train \
             them with --maps {}",
            dir.display(),
            maps.display(),
            names.join(", "),
            maps.display()
        );
        return Ok(());
    }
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
