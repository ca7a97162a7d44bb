//! A folder of Argoverse 1 city maps: [`MapDir`] finds a city's map by its official file name
//! ([`super::map_name`]) and reads it once.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use super::map_name::parse_map_file_name;
use super::map_xml::read_map;
use crate::error::{Error, Result};
use crate::map::LaneMap;
use crate::scene::City;

/// A folder of city maps, found by the official naming pattern; each map is read on first use
/// and then shared (safe to use from several threads).
#[derive(Debug)]
pub struct MapDir {
    dir: PathBuf,
    entries: Vec<(City, PathBuf, OnceLock<Arc<LaneMap>>)>,
}

impl MapDir {
    /// Lists the maps in `dir`. Fails if the folder cannot be read or holds two maps for a city.
    pub fn open(dir: &Path) -> Result<Self> {
        let read = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
        let mut entries: Vec<(City, PathBuf, OnceLock<Arc<LaneMap>>)> = Vec::new();
        for entry in read {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let name = entry.file_name();
            let Some((city, _id)) = name.to_str().and_then(parse_map_file_name) else {
                continue;
            };
            if let Some((_, first, _)) = entries.iter().find(|(c, _, _)| c.0 == city) {
                return Err(Error::AmbiguousCity {
                    dir: dir.to_path_buf(),
                    city: city.to_string(),
                    first: first.file_name().unwrap().to_string_lossy().into_owned(),
                    second: name.to_string_lossy().into_owned(),
                });
            }
            entries.push((City(city.to_string()), entry.path(), OnceLock::new()));
        }
        entries.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(MapDir {
            dir: dir.to_path_buf(),
            entries,
        })
    }

    /// The cities that have a map here, sorted.
    pub fn cities(&self) -> impl Iterator<Item = &City> {
        self.entries.iter().map(|(c, _, _)| c)
    }

    /// The map file of a city.
    pub fn path_of(&self, city: &City) -> Result<&Path> {
        self.entry(city).map(|(_, p, _)| p.as_path())
    }

    /// The map of a city, read on first use.
    pub fn get(&self, city: &City) -> Result<Arc<LaneMap>> {
        let (_, path, cell) = self.entry(city)?;
        if let Some(map) = cell.get() {
            return Ok(map.clone());
        }
        let map = Arc::new(read_map(path)?);
        Ok(cell.get_or_init(|| map).clone())
    }

    fn entry(&self, city: &City) -> Result<&(City, PathBuf, OnceLock<Arc<LaneMap>>)> {
        self.entries
            .iter()
            .find(|(c, _, _)| c == city)
            .ok_or_else(|| Error::UnknownCity {
                city: city.0.clone(),
                dir: self.dir.clone(),
                available: self
                    .cities()
                    .map(|c| c.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}
