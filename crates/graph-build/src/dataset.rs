//! A data set of scene files with their maps, built into graphs on the fly.
//!
//! Each sample's randomness comes from `hash(base_seed, epoch, scene_key)`
//! ([`crate::seeding::sample_rng`]). The scene key is the scene's Argoverse sequence number (the
//! file stem, e.g. `2645.csv` → 2645) or, for a stem that is not a number, its FNV-1a 64 hash. So
//! a scene draws the same cooperative information whether it is built alone by the CLI, from a
//! folder, or by the Python loader, whatever the worker count or order.

use std::path::{Path, PathBuf};

use crate::argoverse1::csv::read_scene;
use crate::argoverse1::map_dir::MapDir;
use crate::coop::sample::CoopConfig;
use crate::error::{Error, Result};
use crate::graph::{build_scene_graph, SceneGraph};
use crate::seeding::sample_rng;

/// How samples draw their cooperative information.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sampling {
    /// Theta/beta rules and fixed values.
    pub config: CoopConfig,
    /// Base seed.
    pub seed: u64,
    /// Epoch: another epoch gives other draws.
    pub epoch: u64,
}

/// The key of a scene file in the seed hash: its numeric stem, else FNV-1a 64 of the stem.
pub fn scene_key(path: &Path) -> u64 {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    stem.parse::<u64>()
        .unwrap_or_else(|_| fnv1a64(stem.as_bytes()))
}

/// FNV-1a 64 of `bytes`.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The `.csv` files of a folder, sorted by name. Fails if there is none.
pub fn list_scenes(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv") && p.is_file())
        .collect();
    if files.is_empty() {
        return Err(Error::NoScenes {
            dir: dir.to_path_buf(),
        });
    }
    files.sort();
    Ok(files)
}

/// The generator of scene `path`'s cooperative draws under `sampling` (what [`build_file`]
/// draws from).
pub fn scene_rng(path: &Path, sampling: &Sampling) -> rand_chacha::ChaCha8Rng {
    sample_rng(sampling.seed, sampling.epoch, scene_key(path))
}

/// Reads one scene file and builds its graph (map from `maps`, loaded on first use).
pub fn build_file(path: &Path, maps: &MapDir, sampling: &Sampling) -> Result<SceneGraph> {
    let scene = read_scene(path)?;
    let map = maps.get(&scene.city)?;
    build_scene_graph(
        &scene,
        &map,
        &sampling.config,
        &mut scene_rng(path, sampling),
    )
}

/// Scene files and the folder of their maps.
#[derive(Debug)]
pub struct Dataset {
    /// The scene files, in index order.
    pub scenes: Vec<PathBuf>,
    /// Their maps.
    pub maps: MapDir,
}

impl Dataset {
    /// The `.csv` files of `scene_dir` (sorted) with the maps of `map_dir`.
    pub fn open(scene_dir: &Path, map_dir: &Path) -> Result<Self> {
        Ok(Dataset {
            scenes: list_scenes(scene_dir)?,
            maps: MapDir::open(map_dir)?,
        })
    }

    /// Number of scenes.
    pub fn len(&self) -> usize {
        self.scenes.len()
    }

    /// Whether there is no scene.
    pub fn is_empty(&self) -> bool {
        self.scenes.is_empty()
    }

    /// The graph of scene `index`.
    pub fn get(&self, index: usize, sampling: &Sampling) -> Result<SceneGraph> {
        let path = self
            .scenes
            .get(index)
            .ok_or_else(|| Error::InvalidArgument {
                name: "index",
                detail: format!("{index} is out of range for {} scenes", self.scenes.len()),
            })?;
        build_file(path, &self.maps, sampling)
    }
}
