//! `cooptraj mcap predict`: one streaming pass over a drive log. It keeps the last 20 steps of
//! tracked objects (2 s at 10 Hz), the lane map and the cooperative messages just received;
//! at every step with 20 steps of history it builds the AGENT-centred graph, predicts every
//! actor, and writes the predictions and a `foxglove.SceneUpdate` at that step's time. The input
//! messages are copied into the output, so one file opens in Foxglove with everything.
//!
//! Memory is bounded by the window, not the log: the input is memory-mapped and read once, in
//! file order. A gap of more than 0.15 s between steps starts a new window (a new scene). A
//! cooperative message applies to the steps within 0.15 s after it was sent (a trajectory's
//! times are re-based to each step); its track must be one of the window's.

use std::collections::{BTreeMap, HashSet, VecDeque};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use graph_build::coop::messages::{CoopMessage, CoopMessages, STEP_S};
use graph_build::graph::build::build_scene_graph_given;
use graph_build::map::{LaneRecord, TurnDirection};
use graph_build::scene::{ObjectType, HISTORY_STEPS};
use graph_build::SceneGraph;
use graph_build::{City, LaneMap, MapDir, Scene, TrackId};
use infer::Model;
use serde_json::json;

use crate::error::{Error, LogPosition, Result};
use crate::messages::{CoopMessageJson, LaneMapJson, Time, TrackedObjects};
use crate::scene_update::scene_update;
use crate::schemas::*;
use crate::writer::{mcap_error, LogWriter, SchemaSpec};

/// The longest gap between two steps of one window, nanoseconds.
const MAX_STEP_GAP_NS: u64 = 150_000_000;
/// How long a cooperative message applies after it was sent, nanoseconds.
const COOP_VALID_NS: u64 = 150_000_000;

/// What [`predict_log`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PredictReport {
    /// The output log.
    pub path: PathBuf,
    /// Steps predicted.
    pub predictions: usize,
    /// Input messages read.
    pub messages: usize,
    /// One line per unknown topic (skipped: copied, not read).
    pub warnings: Vec<String>,
}

/// The predictions of one step, as written on [`PREDICTIONS_TOPIC`].
#[derive(Debug, Clone, PartialEq)]
pub struct StepPrediction {
    /// The step's time.
    pub time: Time,
    /// The AOI's track id.
    pub aoi: String,
    /// The step's graph (the actors' ids, in prediction order, are `graph.actors.ids`).
    pub graph: SceneGraph,
    /// The engine's prediction.
    pub prediction: infer::Prediction,
}

/// One step of tracked objects.
struct Frame {
    time: u64,
    objects: Vec<(String, ObjectType, [f64; 2])>,
}

/// The state of one pass.
struct Pass<'a> {
    input: PathBuf,
    maps: PathBuf,
    model: &'a Model,
    out: LogWriter,
    report: PredictReport,
    window: VecDeque<Frame>,
    lane_map: Option<Arc<LaneMap>>,
    map_dir: Option<MapDir>,
    /// The latest message per track: sent at, message, where it was read.
    coop: BTreeMap<String, (u64, CoopMessage, LogPosition)>,
    unknown: HashSet<String>,
    /// A step whose objects arrived and whose prediction waits for the messages of its time.
    pending: Option<LogPosition>,
    schemas: [SchemaSpec; 2],
}

/// Predicts every step of the log `input` with `model` (map references are files of `maps`)
/// into the log `output`; `progress(messages_read, file_bytes)` after each message, `on_step`
/// with each step's prediction.
pub fn predict_log(
    input: &Path,
    model: &Model,
    maps: &Path,
    output: &Path,
    mut progress: impl FnMut(usize, u64),
    mut on_step: impl FnMut(&StepPrediction),
) -> Result<PredictReport> {
    let file = File::open(input).map_err(|source| Error::Io {
        path: input.to_path_buf(),
        source,
    })?;
    // SAFETY: a read-only map; the log must not change while it is read.
    let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|source| Error::Io {
        path: input.to_path_buf(),
        source,
    })?;
    check_records(input, &map)?;
    let stream =
        mcap::MessageStream::new_with_options(&map, mcap::read::Options::ValidateChunkCrcs.into())
            .map_err(|e| mcap_error(input, e))?;
    let mut pass = Pass {
        input: input.to_path_buf(),
        maps: maps.to_path_buf(),
        model,
        out: LogWriter::create(output)?,
        report: PredictReport {
            path: output.to_path_buf(),
            ..PredictReport::default()
        },
        window: VecDeque::with_capacity(HISTORY_STEPS + 1),
        lane_map: None,
        map_dir: None,
        coop: BTreeMap::new(),
        unknown: HashSet::new(),
        pending: None,
        schemas: [
            SchemaSpec::json(PREDICTIONS_SCHEMA, &predictions_schema()),
            SchemaSpec::json(SCENE_SCHEMA, SCENE_UPDATE_JSON_SCHEMA),
        ],
    };
    let mut last: Option<LogPosition> = None;
    for message in stream {
        let message = message.map_err(|e| Error::Mcap {
            path: input.to_path_buf(),
            detail: match &last {
                Some(p) => format!("{e} (after the message on {p})"),
                None => format!("{e} (before the first message)"),
            },
        })?;
        let position = LogPosition {
            topic: message.channel.topic.clone(),
            log_time: message.log_time,
            sequence: message.sequence,
        };
        // A pending step is predicted once the log moves past its time.
        if let Some(p) = &pass.pending {
            if message.log_time > p.log_time {
                let p = pass.pending.take().expect("pending");
                pass.predict_step(&p, &mut on_step)?;
            }
        }
        pass.handle(&message, &position)?;
        pass.report.messages += 1;
        progress(pass.report.messages, map.len() as u64);
        last = Some(position);
    }
    if let Some(p) = pass.pending.take() {
        pass.predict_step(&p, &mut on_step)?;
    }
    let Pass {
        out, mut report, ..
    } = pass;
    report.path = out.finish()?;
    Ok(report)
}

impl Pass<'_> {
    fn bad(&self, position: &LogPosition, detail: String) -> Error {
        Error::Message {
            path: self.input.clone(),
            position: position.clone(),
            detail,
        }
    }

    /// Copies `message` into the output and reads it if its topic is one of ours.
    fn handle(&mut self, message: &mcap::Message<'_>, position: &LogPosition) -> Result<()> {
        let topic = position.topic.as_str();
        if topic == PREDICTIONS_TOPIC || topic == SCENE_TOPIC {
            return Ok(()); // an earlier pass's outputs: written anew
        }
        let schema = message.channel.schema.as_ref().map_or_else(
            || SchemaSpec {
                name: String::new(),
                encoding: String::new(),
                data: Vec::new(),
            },
            |s| SchemaSpec {
                name: s.name.clone(),
                encoding: s.encoding.clone(),
                data: s.data.to_vec(),
            },
        );
        self.out.write(
            topic,
            &schema,
            &message.channel.message_encoding,
            message.log_time,
            message.publish_time,
            &message.data,
        )?;
        let data: &[u8] = &message.data;
        match topic {
            MAP_TOPIC => {
                let m: LaneMapJson = parse(data).map_err(|d| self.bad(position, d))?;
                let map = load_map(&m, &self.maps, &mut self.map_dir)
                    .map_err(|d| self.bad(position, d))?;
                self.lane_map = Some(map);
            }
            COOP_TOPIC => {
                let m: CoopMessageJson = parse(data).map_err(|d| self.bad(position, d))?;
                let known = self
                    .window
                    .back()
                    .is_some_and(|f| f.objects.iter().any(|(id, _, _)| *id == m.id));
                if !known {
                    return Err(self.bad(
                        position,
                        format!(
                            "cooperative message from track {:?}, which the latest tracked \
                             objects do not hold (unknown track)",
                            m.id
                        ),
                    ));
                }
                let points: Vec<Vec<f64>> = m
                    .points
                    .iter()
                    .map(|p| match p.t {
                        Some(t) => vec![t, p.x, p.y],
                        None => vec![p.x, p.y],
                    })
                    .collect();
                let parsed = CoopMessage::from_points(&m.kind, &points)
                    .map_err(|d| self.bad(position, d))?;
                self.coop
                    .insert(m.id, (m.timestamp.nanos(), parsed, position.clone()));
            }
            OBJECTS_TOPIC => {
                let m: TrackedObjects = parse(data).map_err(|d| self.bad(position, d))?;
                if m.frame_id != "map" {
                    return Err(
                        self.bad(position, format!("frame_id {:?}, not \"map\"", m.frame_id))
                    );
                }
                let time = m.timestamp.nanos();
                if self
                    .window
                    .back()
                    .is_some_and(|f| time <= f.time || time - f.time > MAX_STEP_GAP_NS)
                {
                    self.window.clear(); // a new scene
                }
                let mut objects = Vec::with_capacity(m.objects.len());
                for o in m.objects {
                    let t = ObjectType::parse(&o.object_type).ok_or_else(|| {
                        self.bad(
                            position,
                            format!("object {}: type {:?}", o.id, o.object_type),
                        )
                    })?;
                    if !(o.x.is_finite() && o.y.is_finite()) {
                        return Err(
                            self.bad(position, format!("object {}: position not finite", o.id))
                        );
                    }
                    objects.push((o.id, t, [o.x, o.y]));
                }
                self.window.push_back(Frame { time, objects });
                if self.window.len() > HISTORY_STEPS {
                    self.window.pop_front();
                }
                if self.window.len() == HISTORY_STEPS {
                    self.pending = Some(position.clone());
                }
            }
            other => {
                if self.unknown.insert(other.to_string()) {
                    self.report.warnings.push(format!(
                        "topic {other}: not a cooptraj topic; copied, not read"
                    ));
                }
            }
        }
        Ok(())
    }

    /// Predicts the window's last step (its objects message at `position`).
    fn predict_step(
        &mut self,
        position: &LogPosition,
        on_step: &mut impl FnMut(&StepPrediction),
    ) -> Result<()> {
        let Some(map) = self.lane_map.clone() else {
            return Err(self.bad(
                position,
                "no map message precedes this step (missing map)".into(),
            ));
        };
        let Some(scene) = self.window_scene(&map) else {
            return Ok(()); // no AGENT at this step: nothing to centre a graph on
        };
        let now = self.window.back().expect("a full window").time;
        let messages = self.messages_at(now);
        let build = |e| Error::Build {
            path: self.input.clone(),
            position: Some(position.clone()),
            source: Box::new(e),
        };
        let graph = build_scene_graph_given(&scene, &map, &messages).map_err(build)?;
        let prediction = self.model.predict(&graph).map_err(|source| Error::Infer {
            path: self.input.clone(),
            source: Box::new(source),
        })?;
        let time = Time::from_nanos(now);
        let step = StepPrediction {
            time,
            aoi: scene.track_ids[0].0.clone(),
            graph,
            prediction,
        };
        let [pred_schema, scene_schema] = self.schemas.clone();
        self.out.write_json(
            PREDICTIONS_TOPIC,
            &pred_schema,
            now,
            &predictions_json(&step),
        )?;
        let frame = graph_build::normalize(&scene)
            .map_err(|e| Error::Build {
                path: self.input.clone(),
                position: Some(position.clone()),
                source: Box::new(e),
            })?
            .frame;
        let crop = map.crop(&frame);
        let lanes: Vec<&[[f64; 2]]> = crop.iter().map(|&l| map.centerline(l as usize)).collect();
        let update = scene_update(&step.graph, &step.prediction, &lanes, time);
        self.out
            .write_json(SCENE_TOPIC, &scene_schema, now, &update)?;
        self.report.predictions += 1;
        on_step(&step);
        Ok(())
    }

    /// The window as a 20-step scene: the AGENT of the last step first, the other tracks sorted
    /// by (id, type) as the CSV reader sorts them; `None` without an AGENT at the last step.
    fn window_scene(&self, map: &LaneMap) -> Option<Scene> {
        let last = self.window.back()?;
        let agent = last
            .objects
            .iter()
            .find(|(_, t, _)| *t == ObjectType::Agent)?
            .0
            .clone();
        let mut tracks: Vec<(String, ObjectType)> = Vec::new();
        for f in &self.window {
            for (id, t, _) in &f.objects {
                if *id != agent && !tracks.iter().any(|(i, _)| i == id) {
                    tracks.push((id.clone(), *t));
                }
            }
        }
        tracks.sort_by(|a, b| (&a.0, a.1.as_str()).cmp(&(&b.0, b.1.as_str())));
        tracks.insert(0, (agent, ObjectType::Agent));
        let steps = self.window.len();
        let mut xy_m = vec![[0.0; 2]; tracks.len() * steps];
        let mut observed = vec![false; tracks.len() * steps];
        for (s, f) in self.window.iter().enumerate() {
            for (id, _, p) in &f.objects {
                let k = tracks.iter().position(|(i, _)| i == id).expect("collected");
                xy_m[k * steps + s] = *p;
                observed[k * steps + s] = true;
            }
        }
        Some(Scene {
            name: format!("t{}", last.time),
            city: map.city.clone(),
            timestamps_s: self.window.iter().map(|f| f.time as f64 * 1e-9).collect(),
            track_ids: tracks.iter().map(|(i, _)| TrackId(i.clone())).collect(),
            object_types: tracks.iter().map(|(_, t)| *t).collect(),
            xy_m,
            observed,
        })
    }

    /// The cooperative messages that apply at `now`: sent within the last 0.15 s, trajectories
    /// re-based to `now` (points no longer ahead dropped; a trajectory that then ends before the
    /// horizon is left out).
    fn messages_at(&self, now: u64) -> CoopMessages {
        let mut out = CoopMessages {
            by_track: Default::default(),
            source_name: format!("{}", self.input.display()),
        };
        let horizon = graph_build::scene::FUTURE_STEPS as f64 * STEP_S;
        for (id, (sent, message, _)) in &self.coop {
            if *sent > now || now - sent > COOP_VALID_NS {
                continue;
            }
            let age = (now - sent) as f64 * 1e-9;
            let message = match message {
                CoopMessage::Path(p) => CoopMessage::Path(p.clone()),
                CoopMessage::Trajectory(points) => {
                    let ahead: Vec<(f64, [f64; 2])> = points
                        .iter()
                        .map(|&(t, p)| (t - age, p))
                        .filter(|&(t, _)| t > 0.0)
                        .collect();
                    if ahead.last().is_none_or(|&(t, _)| t < horizon - 1e-9) {
                        continue;
                    }
                    CoopMessage::Trajectory(ahead)
                }
            };
            out.by_track.insert(id.clone(), message);
        }
        out
    }
}

/// The `cooptraj.Predictions` message of a step: per actor, its modes with probabilities and
/// city-frame points 0.1 s apart.
fn predictions_json(step: &StepPrediction) -> serde_json::Value {
    let p = &step.prediction;
    let n = p.steps * 2;
    let t0 = step.time.nanos();
    let actors: Vec<serde_json::Value> = (0..p.actors)
        .map(|a| {
            let modes: Vec<serde_json::Value> = (0..p.modes)
                .map(|m| {
                    let traj = &p.traj_city[(a * p.modes + m) * n..][..n];
                    let points: Vec<serde_json::Value> = traj
                        .chunks_exact(2)
                        .enumerate()
                        .map(|(k, q)| {
                            let t = Time::from_nanos(t0 + (k as u64 + 1) * 100_000_000);
                            json!({"timestamp": t, "x": q[0], "y": q[1]})
                        })
                        .collect();
                    json!({"probability": p.probs[a * p.modes + m], "points": points})
                })
                .collect();
            json!({"id": step.graph.actors.ids[a], "modes": modes})
        })
        .collect();
    json!({"timestamp": step.time, "frame_id": "map", "aoi": step.aoi, "actors": actors})
}

/// The largest decompressed size a chunk may declare: 1000 times its compressed size plus 1 MiB,
/// and at most 4 GiB. A corrupt header would otherwise make the decoder allocate what it claims.
fn chunk_size_limit(compressed: usize) -> u64 {
    (compressed as u64)
        .saturating_mul(1000)
        .saturating_add(1 << 20)
        .min(1 << 32)
}

/// Scans the log's records once before streaming them: every record's length within the file,
/// every chunk of a known compression and a plausible declared size, its records framed within
/// its decompressed bytes. What this rejects, the message stream would fail on, or abort the
/// process allocating for (the `mcap` crate sizes buffers by the lengths it reads; found by
/// `tests/round_trip.rs`'s damaged logs).
fn check_records(path: &Path, buf: &[u8]) -> Result<()> {
    let reader = mcap::read::LinearReader::new(buf).map_err(|e| mcap_error(path, e))?;
    for (i, record) in reader.enumerate() {
        let record = record.map_err(|e| Error::Mcap {
            path: path.to_path_buf(),
            detail: format!("record {i}: {e}"),
        })?;
        if let mcap::records::Record::Chunk { header, data } = record {
            let known = matches!(header.compression.as_str(), "" | "zstd");
            let limit = chunk_size_limit(data.len());
            let corrupt = |detail: String| Error::Mcap {
                path: path.to_path_buf(),
                detail: format!("record {i}: a chunk {detail} (corrupt)"),
            };
            if !known || header.uncompressed_size > limit {
                return Err(corrupt(format!(
                    "of {} compressed bytes ({:?}) declares {} bytes uncompressed (at most {limit} \
                     read)",
                    data.len(),
                    header.compression,
                    header.uncompressed_size
                )));
            }
            // Its records, framed within the decompressed bytes.
            {
                let plain = match header.compression.as_str() {
                    "zstd" => zstd::bulk::decompress(&data, header.uncompressed_size as usize)
                        .map_err(|e| corrupt(format!("does not decompress: {e}")))?,
                    _ => data.to_vec(),
                };
                if plain.len() as u64 != header.uncompressed_size {
                    return Err(corrupt(format!(
                        "holds {} bytes, its header says {}",
                        plain.len(),
                        header.uncompressed_size
                    )));
                }
                for inner in mcap::read::LinearReader::sans_magic(&plain) {
                    inner.map_err(|e| corrupt(format!("holds a bad record: {e}")))?;
                }
            }
        }
    }
    Ok(())
}

fn parse<T: serde::de::DeserializeOwned>(data: &[u8]) -> std::result::Result<T, String> {
    serde_json::from_slice(data).map_err(|e| format!("does not match its schema: {e}"))
}

/// The lane map of a map message: the named file of `maps`, or the inline lanes.
fn load_map(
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
