//! Argoverse 1 vector map XML → [`LaneMap`].
//!
//! The official layout (argoverse-api `vector_map_loader.py`): `<node id x y/>` elements, then one
//! `<way lane_id>` per lane holding `<tag k v/>` attributes (`has_traffic_control`,
//! `turn_direction`, `is_intersection`, `l_neighbor_id`, `r_neighbor_id`, repeated `predecessor`
//! and `successor`) and the centerline as `<nd ref/>` elements. Nodes may appear in any order
//! relative to the ways; refs are resolved after the whole file is read.

use std::collections::HashMap;
use std::path::Path;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::map_name::parse_map_file_name;
use crate::error::{Error, Result};
use crate::map::{LaneMap, LaneRecord, TurnDirection};
use crate::scene::{City, MAX_ABS_COORD_M};

/// Reads a map file. The city comes from the file name
/// (`pruned_argoverse_<CITY>_<ID>_vector_map.xml`), or is `"UNKNOWN"` for other names.
pub fn read_map(path: &Path) -> Result<LaneMap> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let city = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(parse_map_file_name)
        .map(|(c, _)| c.to_string())
        .unwrap_or_else(|| "UNKNOWN".to_string());
    parse_map(&bytes, path, City(city))
}

/// A lane while its `<nd>` refs are not yet resolved.
struct PendingLane {
    record: LaneRecord,
    /// (node id, byte offset of the `<nd>`) per centerline point.
    refs: Vec<(u64, usize)>,
    /// Byte offset of the lane's closing tag.
    end: usize,
}

/// Parses map XML text. `path` is used in error messages only.
pub fn parse_map(bytes: &[u8], path: &Path, city: City) -> Result<LaneMap> {
    let line_at = |offset: usize| {
        1 + bytes[..offset.min(bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    };
    let err = |offset: usize, detail: String| Error::MapXml {
        path: path.to_path_buf(),
        line: line_at(offset),
        detail,
    };
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(Error::EmptyFile {
            path: path.to_path_buf(),
        });
    }

    let text = std::str::from_utf8(bytes)
        .map_err(|e| err(e.valid_up_to(), "the text is not valid UTF-8".into()))?;
    let mut reader = Reader::from_str(text);
    let mut nodes: HashMap<u64, [f64; 2]> = HashMap::with_capacity(bytes.len() / 60);
    let mut lanes: Vec<PendingLane> = Vec::new();
    let mut lane_index: HashMap<u64, usize> = HashMap::new();
    let mut current: Option<PendingLane> = None;

    loop {
        let offset = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            err(
                reader.error_position() as usize,
                format!("malformed XML: {e}"),
            )
        })?;
        let (e, self_closing) = match event {
            Event::Eof => break,
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) if e.name().as_ref() == "way" => {
                let mut lane = current
                    .take()
                    .ok_or_else(|| err(offset, "</way> without <way>".into()))?;
                lane.end = offset;
                close_lane(lane, &mut lanes, &mut lane_index, path, &line_at, &err)?;
                continue;
            }
            _ => continue,
        };
        match e.name().as_ref() {
            "node" => {
                let id = attr_u64(&e, "id", offset, &err)?;
                let x = attr_coordinate(&e, "x", offset, &err)?;
                let y = attr_coordinate(&e, "y", offset, &err)?;
                if nodes.insert(id, [x, y]).is_some() {
                    return Err(err(offset, format!("node id {id} is defined twice")));
                }
            }
            "way" => {
                if current.is_some() {
                    return Err(err(offset, "a <way> inside a <way>".into()));
                }
                let lane = PendingLane {
                    record: LaneRecord {
                        id: attr_u64(&e, "lane_id", offset, &err)?,
                        ..LaneRecord::default()
                    },
                    refs: Vec::with_capacity(10),
                    end: offset,
                };
                if self_closing {
                    close_lane(lane, &mut lanes, &mut lane_index, path, &line_at, &err)?;
                } else {
                    current = Some(lane);
                }
            }
            "nd" => {
                let lane = current
                    .as_mut()
                    .ok_or_else(|| err(offset, "<nd> outside a <way>".into()))?;
                let node = attr_u64(&e, "ref", offset, &err)?;
                lane.refs.push((node, offset));
            }
            "tag" => {
                if let Some(lane) = current.as_mut() {
                    apply_tag(&mut lane.record, &e, offset, &err)?;
                }
            }
            _ => {}
        }
    }
    if let Some(lane) = current {
        return Err(err(
            lane.end,
            format!("lane {} is not closed by </way>", lane.record.id),
        ));
    }

    let mut records = Vec::with_capacity(lanes.len());
    for mut lane in lanes {
        let mut points = Vec::with_capacity(lane.refs.len());
        for &(node, offset) in &lane.refs {
            let p = nodes.get(&node).ok_or_else(|| Error::DanglingNodeRef {
                path: path.to_path_buf(),
                line: line_at(offset),
                lane_id: lane.record.id,
                node_ref: node,
            })?;
            points.push(*p);
        }
        lane.record.centerline_m = points;
        records.push(lane.record);
    }
    Ok(LaneMap::from_lanes(city, path.to_path_buf(), &records))
}

/// Checks a finished lane (at least two points, a new id) and appends it.
fn close_lane(
    lane: PendingLane,
    lanes: &mut Vec<PendingLane>,
    lane_index: &mut HashMap<u64, usize>,
    path: &Path,
    line_at: &impl Fn(usize) -> usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<()> {
    if lane.refs.len() < 2 {
        return Err(Error::ShortLane {
            path: path.to_path_buf(),
            line: line_at(lane.end),
            lane_id: lane.record.id,
            points: lane.refs.len(),
        });
    }
    if lane_index.insert(lane.record.id, lanes.len()).is_some() {
        return Err(err(
            lane.end,
            format!("lane id {} is defined twice", lane.record.id),
        ));
    }
    lanes.push(lane);
    Ok(())
}

fn apply_tag(
    lane: &mut LaneRecord,
    e: &BytesStart<'_>,
    offset: usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<()> {
    let k = attr_str(e, "k", offset, err)?;
    let v = attr_str(e, "v", offset, err)?;
    let v: &str = &v;
    let bool_value = |v: &str| match v {
        "True" => Ok(true),
        "False" => Ok(false),
        _ => Err(err(
            offset,
            format!("tag {k}: expected True or False, found {v:?}"),
        )),
    };
    let id_value = |v: &str| {
        v.parse::<u64>()
            .map_err(|_| err(offset, format!("tag {k}: expected a lane id, found {v:?}")))
    };
    let optional_id = |v: &str| {
        if v == "None" {
            Ok(None)
        } else {
            id_value(v).map(Some)
        }
    };
    match &*k {
        "has_traffic_control" => lane.has_traffic_control = bool_value(v)?,
        "is_intersection" => lane.is_intersection = bool_value(v)?,
        "turn_direction" => {
            lane.turn = match v {
                "NONE" => TurnDirection::None,
                "LEFT" => TurnDirection::Left,
                "RIGHT" => TurnDirection::Right,
                _ => {
                    return Err(err(
                        offset,
                        format!("tag turn_direction: expected LEFT, RIGHT or NONE, found {v:?}"),
                    ))
                }
            }
        }
        "l_neighbor_id" => lane.left = optional_id(v)?,
        "r_neighbor_id" => lane.right = optional_id(v)?,
        "predecessor" => lane.predecessors.push(id_value(v)?),
        "successor" => lane.successors.push(id_value(v)?),
        _ => {}
    }
    Ok(())
}

/// The value of attribute `name`, as text (ids, numbers and keywords need no unescaping).
fn attr_str<'a>(
    e: &'a BytesStart<'_>,
    name: &str,
    offset: usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<std::borrow::Cow<'a, str>> {
    let element = || e.name().as_ref().to_string();
    for attr in e.attributes() {
        let attr = attr.map_err(|x| err(offset, format!("<{}>: bad attribute: {x}", element())))?;
        if attr.key.as_ref() == name {
            return Ok(attr.value);
        }
    }
    Err(err(
        offset,
        format!("<{}> lacks the attribute {}", element(), name),
    ))
}

fn attr_u64(
    e: &BytesStart<'_>,
    name: &str,
    offset: usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<u64> {
    let s = attr_str(e, name, offset, err)?;
    s.trim().parse().map_err(|_| {
        err(
            offset,
            format!(
                "attribute {}: expected a non-negative integer, found {s:?}",
                name
            ),
        )
    })
}

fn attr_f64(
    e: &BytesStart<'_>,
    name: &str,
    offset: usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<f64> {
    let s = attr_str(e, name, offset, err)?;
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(err(
            offset,
            format!("attribute {}: expected a finite number, found {s:?}", name),
        )),
    }
}

/// A node coordinate: a finite number with `|v| <= MAX_ABS_COORD_M`, metres.
fn attr_coordinate(
    e: &BytesStart<'_>,
    name: &str,
    offset: usize,
    err: &impl Fn(usize, String) -> Error,
) -> Result<f64> {
    let v = attr_f64(e, name, offset, err)?;
    if v.abs() > MAX_ABS_COORD_M {
        return Err(err(
            offset,
            format!("attribute {name}: {v} m is outside the accepted range [-1e7, 1e7] m"),
        ));
    }
    Ok(v)
}

/// Writes lanes in the official XML layout: all `<node>`s (numbered 0, 1, ... lane after lane),
/// then one `<way>` per lane with its tags, `<nd>` refs, predecessors and successors.
pub fn write_map(lanes: &[LaneRecord]) -> String {
    use std::fmt::Write;
    let points: usize = lanes.iter().map(|l| l.centerline_m.len()).sum();
    let mut out = String::with_capacity(points * 120 + lanes.len() * 400);
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ArgoverseVectorMap>\n");
    let mut node = 0usize;
    for lane in lanes {
        for [x, y] in &lane.centerline_m {
            let _ = writeln!(out, "  <node id=\"{node}\" x=\"{x}\" y=\"{y}\" />");
            node += 1;
        }
    }
    let py_bool = |b: bool| if b { "True" } else { "False" };
    let id_or_none = |id: Option<u64>| id.map_or("None".to_string(), |i| i.to_string());
    node = 0;
    for lane in lanes {
        let _ = writeln!(out, "  <way lane_id=\"{}\">", lane.id);
        let tags = [
            (
                "has_traffic_control",
                py_bool(lane.has_traffic_control).to_string(),
            ),
            ("turn_direction", lane.turn.as_str().to_string()),
            ("is_intersection", py_bool(lane.is_intersection).to_string()),
            ("l_neighbor_id", id_or_none(lane.left)),
            ("r_neighbor_id", id_or_none(lane.right)),
        ];
        for (k, v) in tags {
            let _ = writeln!(out, "    <tag k=\"{k}\" v=\"{v}\" />");
        }
        for _ in &lane.centerline_m {
            let _ = writeln!(out, "    <nd ref=\"{node}\" />");
            node += 1;
        }
        for p in &lane.predecessors {
            let _ = writeln!(out, "    <tag k=\"predecessor\" v=\"{p}\" />");
        }
        for s in &lane.successors {
            let _ = writeln!(out, "    <tag k=\"successor\" v=\"{s}\" />");
        }
        out.push_str("  </way>\n");
    }
    out.push_str("</ArgoverseVectorMap>\n");
    out
}
