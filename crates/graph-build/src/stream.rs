//! [`SceneStream`]: a fresh generated scene for every sample, built into its graph on the fly
//! with no file in between. Sample `index` of epoch `epoch` is scene `index` of the generator's
//! data set `mix(generator_seed, epoch)`: for real-roads the scene `cooptraj synth --seed` of that
//! seed would write; for a grid family the same scene, simulated on the network of
//! `generator_seed` (not of the epoch's seed). Its cooperative draws are those of a scene file
//! `index.csv` under the same [`Sampling`]. So a sample depends only on (generator seed, sampling seed, epoch, index), never
//! on worker count or order, and a resumed run sees the very samples it would have seen.

use std::path::Path;
use std::sync::Arc;

use crate::argoverse1::{csv, map_xml};
use crate::dataset::Sampling;
use crate::error::Result;
use crate::graph::{build_scene_graph, SceneGraph};
use crate::map::LaneMap;
use crate::scene::{City, Scene};
use crate::seeding::{mix, sample_rng};
use crate::synth::real_roads::RealRoads;
use crate::synth::road_network::RoadNetwork;
use crate::synth::{self, Family, SYNTH_CITY};

/// Where a stream's scenes come from.
#[derive(Debug)]
enum Source {
    /// The real-roads family on a map folder.
    RealRoads(RealRoads),
    /// A grid family on the road network of the generator seed, and that network's map.
    Grid(Family, Box<RoadNetwork>, Arc<LaneMap>),
}

/// An endless stream of generated scenes, `len` per epoch.
#[derive(Debug)]
pub struct SceneStream {
    source: Source,
    generator_seed: u64,
    len: usize,
}

impl SceneStream {
    /// `len` real-roads scenes per epoch on the maps of `maps_dir` (restricted to `cities` when
    /// not empty). Errors: as [`RealRoads::open`], or `len` 0.
    pub fn real_roads(
        maps_dir: &Path,
        cities: &[String],
        generator_seed: u64,
        len: usize,
    ) -> Result<Self> {
        check_len(len)?;
        let roads = RealRoads::open(maps_dir, Some(cities))?;
        Ok(SceneStream {
            source: Source::RealRoads(roads),
            generator_seed,
            len,
        })
    }

    /// `len` scenes per epoch of a grid `family` on the network of `generator_seed`.
    pub fn grid(family: Family, generator_seed: u64, len: usize) -> Result<Self> {
        check_len(len)?;
        if family == Family::RealRoads {
            return Err(crate::Error::InvalidArgument {
                name: "family",
                detail: "real-roads streams need a map folder (SceneStream::real_roads)".into(),
            });
        }
        let net = synth::network(generator_seed);
        // Through the map file's text, so that the map is the one `cooptraj synth` writes.
        let text = map_xml::write_map(&net.lanes);
        let map = map_xml::parse_map(
            text.as_bytes(),
            Path::new("generated"),
            City(SYNTH_CITY.into()),
        )?;
        Ok(SceneStream {
            source: Source::Grid(family, Box::new(net), Arc::new(map)),
            generator_seed,
            len,
        })
    }

    /// Samples per epoch.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether an epoch is empty (never: the constructors refuse 0).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The generator's data-set seed of `epoch`.
    pub fn epoch_seed(&self, epoch: u64) -> u64 {
        mix(&[self.generator_seed, epoch])
    }

    /// Scene `index` of `epoch`, as read back from the CSV text `cooptraj synth` writes of it
    /// (so a streamed sample equals the sample of that written file, bit for bit).
    pub fn scene(&self, epoch: u64, index: usize) -> Result<Scene> {
        let seed = self.epoch_seed(epoch);
        let scene = match &self.source {
            Source::RealRoads(roads) => roads.simulate(seed, index)?,
            Source::Grid(family, net, _) => family.simulate(net, seed, index)?,
        };
        let name = scene.name.clone();
        csv::parse_scene(&csv::write_scene(&scene), Path::new(&name), name.clone())
    }

    /// The graph of sample `index` under `sampling` (its epoch picks the scene and the draws).
    /// An index at or beyond [`SceneStream::len`] is an error.
    pub fn get(&self, index: usize, sampling: &Sampling) -> Result<SceneGraph> {
        if index >= self.len {
            return Err(crate::Error::InvalidArgument {
                name: "index",
                detail: format!("{index} is out of range for {} samples per epoch", self.len),
            });
        }
        let scene = self.scene(sampling.epoch, index)?;
        let map = match &self.source {
            Source::RealRoads(roads) => roads.map(&scene.city)?,
            Source::Grid(_, _, map) => map.clone(),
        };
        let key = scene.name.parse::<u64>().unwrap_or(index as u64);
        let mut rng = sample_rng(sampling.seed, sampling.epoch, key);
        build_scene_graph(&scene, &map, &sampling.config, &mut rng)
    }
}

fn check_len(len: usize) -> Result<()> {
    if len == 0 {
        return Err(crate::Error::InvalidArgument {
            name: "samples_per_epoch",
            detail: "at least one sample per epoch is needed".into(),
        });
    }
    Ok(())
}
