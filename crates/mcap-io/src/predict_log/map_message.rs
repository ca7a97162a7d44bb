//! The lane map of a map message: a file of the maps folder, or lanes given inline.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use graph_build::map::{LaneRecord, TurnDirection};
use graph_build::{City, LaneMap, MapDir};

use crate::messages::LaneMapJson;

/// The lane map of a map message: the named file of `maps`, or the inline lanes.
pub(super) fn load_map(
    m: &LaneMapJson,
    maps: &Path,
    map_dir: &mut Option<MapDir>,
) -> std::result::Result<Arc<LaneMap>, String> {
    let city = City(m.city.clone());
    match (&m.map_file, &m.lanes) {
        (Some(file), None) => {
            let path = maps.join(file);
            if !path.is_file() {
                return Err(format!("map file {} not found", path.display()));
            }
            if map_dir.is_none() {
                *map_dir = Some(MapDir::open(maps).map_err(|e| e.to_string())?);
            }
            let dir = map_dir.as_ref().expect("opened");
            let map = dir.get(&city).map_err(|e| e.to_string())?;
            if map.source.file_name() != path.file_name() {
                return Err(format!(
                    "the maps folder's file for city {} is {}, not {file}",
                    m.city,
                    map.source.display()
                ));
            }
            Ok(map)
        }
        (None, Some(lanes)) => {
            let records = lanes
                .iter()
                .map(|l| {
                    if l.centerline.len() < 2 {
                        return Err(format!("lane {}: fewer than 2 centerline points", l.id));
                    }
                    Ok(LaneRecord {
                        id: l.id,
                        centerline_m: l.centerline.clone(),
                        turn: match l.turn_direction.as_deref().unwrap_or("NONE") {
                            "NONE" => TurnDirection::None,
                            "LEFT" => TurnDirection::Left,
                            "RIGHT" => TurnDirection::Right,
                            other => {
                                return Err(format!("lane {}: turn_direction {other:?}", l.id))
                            }
                        },
                        has_traffic_control: l.has_traffic_control,
                        is_intersection: l.is_intersection,
                        left: l.left_neighbor,
                        right: l.right_neighbor,
                        predecessors: l.predecessors.clone(),
                        successors: l.successors.clone(),
                    })
                })
                .collect::<std::result::Result<Vec<_>, _>>()?;
            Ok(Arc::new(LaneMap::from_lanes(
                city,
                PathBuf::from("inline map message"),
                &records,
            )))
        }
        _ => Err("a map message has exactly one of map_file and lanes".into()),
    }
}
