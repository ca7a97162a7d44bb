//! `cooptraj mcap predict`: one streaming pass over a drive log. It keeps the last 20 steps of
//! tracked objects (2 s at 10 Hz), the lane map and the cooperative messages that may still
//! apply; at every step with 20 steps of history it builds the AGENT-centred graph, predicts
//! every actor, and writes the predictions and a `foxglove.SceneUpdate` at that step's time. The
//! input messages are copied into the output, so one file opens in Foxglove with everything.
//!
//! Memory is bounded by the window, not the log: the input is read once, in file order, through
//! a buffer, one record (or one chunk, decompressed to check its CRC) at a time, and no record or
//! chunk above [`MAX_RECORD_BYTES`] is read. A gap of more than 0.15 s between steps, or a step
//! at or before the previous one's time, starts a new window (a new scene). A cooperative
//! message applies to the steps within 0.15 s after it was sent (a trajectory's times are
//! re-based to each step), and is forgotten after; its sender must be among the latest tracked
//! objects when it arrives. Every step not predicted is counted, by reason ([`NotPredicted`]),
//! and so is every message a step leaves out ([`CoopLeftOut`]: its sender is no longer a kept
//! actor, or a re-based trajectory falls short of the horizon).

use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use graph_build::coop::messages::{CoopMessage, CoopMessages, STEP_S};
use graph_build::graph::build::{build_scene_graph_given, kept_actor};
use graph_build::map::{LaneRecord, TurnDirection};
use graph_build::scene::{ObjectType, HISTORY_STEPS};
use graph_build::SceneGraph;
use graph_build::{City, LaneMap, MapDir, Scene, TrackId};
use infer::Model;
use mcap::sans_io::LinearReaderOptions;
use serde_json::json;

use crate::error::{Error, LogPosition, Result};
use crate::messages::{CoopMessageJson, LaneMapJson, Time, TrackedObjects};
use crate::scene_update::scene_update;
use crate::schemas::*;
use crate::writer::{LogWriter, SchemaSpec};

/// The longest gap between two steps of one window, nanoseconds.
const MAX_STEP_GAP_NS: u64 = 150_000_000;
/// How long a cooperative message applies after it was sent, nanoseconds.
const COOP_VALID_NS: u64 = 150_000_000;
/// The largest record, and the largest chunk (compressed or decompressed), the reader holds,
/// bytes: 256 MiB. A log with a larger one is refused (a clear error naming the limit); the
/// reader's memory is bounded by it, whatever the log's length.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// Steps (tracked-objects messages) a pass did not predict, by reason. With
/// [`PredictReport::predictions`] they add up to the log's steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NotPredicted {
    /// Fewer than 20 steps (2 s) of history since the log's first step.
    pub log_start: usize,
    /// Fewer than 20 steps of history since a gap of more than 0.15 s between two steps.
    pub after_gap: usize,
    /// Fewer than 20 steps of history since a step at or before the previous step's time (the
    /// log's time went back).
    pub after_time_back: usize,
    /// 2 s of history, but no AGENT at the step to centre the graph on.
    pub no_agent: usize,
}

impl NotPredicted {
    /// Steps not predicted, all reasons.
    pub fn total(&self) -> usize {
        self.history() + self.no_agent
    }

    /// Steps not predicted for lack of 2 s of history.
    pub fn history(&self) -> usize {
        self.log_start + self.after_gap + self.after_time_back
    }

    fn count(&mut self, start: WindowStart) {
        match start {
            WindowStart::LogStart => self.log_start += 1,
            WindowStart::Gap => self.after_gap += 1,
            WindowStart::TimeBack => self.after_time_back += 1,
        }
    }
}

/// Cooperative messages sent within 0.15 s before a predicted step that its graph leaves out,
/// by reason: one per message and step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CoopLeftOut {
    /// The sender is not a kept actor of the step's scene (not observed at the step, or beyond
    /// 100 m of the AGENT): a vehicle that left, or one too far to be in the graph.
    pub sender_not_kept: usize,
    /// A trajectory that, its times re-based to the step, no longer reaches the 3 s horizon.
    pub trajectory_too_short: usize,
}

impl CoopLeftOut {
    /// Messages left out, all reasons.
    pub fn total(&self) -> usize {
        self.sender_not_kept + self.trajectory_too_short
    }
}

/// What started the current window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum WindowStart {
    LogStart,
    Gap,
    TimeBack,
}

/// What [`predict_log`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PredictReport {
    /// The output log.
    pub path: PathBuf,
    /// Steps predicted.
    pub predictions: usize,
    /// Input messages read.
    pub messages: usize,
    /// Steps not predicted, by reason.
    pub not_predicted: NotPredicted,
    /// Cooperative messages left out of a predicted step's graph, by reason.
    pub coop_left_out: CoopLeftOut,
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

/// What a pass remembers between steps: the window of the last 20 steps, and the latest
/// cooperative message per track among those that may still apply.
struct History {
    window: VecDeque<Frame>,
    /// The latest message per track: sent at (ns), message, where it was read.
    coop: BTreeMap<String, (u64, CoopMessage, LogPosition)>,
    start: WindowStart,
}

impl History {
    fn new() -> Self {
        History {
            window: VecDeque::with_capacity(HISTORY_STEPS + 1),
            coop: BTreeMap::new(),
            start: WindowStart::LogStart,
        }
    }

    /// Adds the step at `time` (ns): a gap of more than 0.15 s or a time at or before the
    /// previous step's starts a new window (the messages are forgotten too); messages that no
    /// longer apply at `time` are dropped. Returns `None` when the step has 20 steps of history,
    /// else what started its window.
    fn push(
        &mut self,
        time: u64,
        objects: Vec<(String, ObjectType, [f64; 2])>,
    ) -> Option<WindowStart> {
        let restart = self.window.back().and_then(|f| {
            if time <= f.time {
                Some(WindowStart::TimeBack)
            } else if time - f.time > MAX_STEP_GAP_NS {
                Some(WindowStart::Gap)
            } else {
                None
            }
        });
        if let Some(start) = restart {
            self.window.clear();
            self.coop.clear();
            self.start = start;
        }
        self.coop
            .retain(|_, (sent, _, _)| sent.saturating_add(COOP_VALID_NS) >= time);
        self.window.push_back(Frame { time, objects });
        if self.window.len() > HISTORY_STEPS {
            self.window.pop_front();
        }
        (self.window.len() < HISTORY_STEPS).then_some(self.start)
    }

    /// Whether the latest step holds track `id`.
    fn holds(&self, id: &str) -> bool {
        self.window
            .back()
            .is_some_and(|f| f.objects.iter().any(|(i, _, _)| i == id))
    }

    /// The window as a 20-step scene: the AGENT of the last step first, the other tracks sorted
    /// by (id, type) as the CSV reader sorts them; `None` without an AGENT at the last step.
    fn scene(&self, map: &LaneMap) -> Option<Scene> {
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
    /// horizon is left out, and counted in `left_out`). `source_name` names them in errors.
    fn messages_at(
        &self,
        now: u64,
        source_name: String,
        left_out: &mut CoopLeftOut,
    ) -> CoopMessages {
        let mut out = CoopMessages {
            by_track: Default::default(),
            source_name,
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
                        left_out.trajectory_too_short += 1;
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

/// The state of one pass.
struct Pass<'a> {
    input: PathBuf,
    maps: PathBuf,
    model: &'a Model,
    out: LogWriter,
    report: PredictReport,
    history: History,
    lane_map: Option<Arc<LaneMap>>,
    map_dir: Option<MapDir>,
    /// The output channel of each input channel (by id) copied so far.
    copies: HashMap<u16, u16>,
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
    let io = |source| Error::Io {
        path: input.to_path_buf(),
        source,
    };
    let mut file = File::open(input).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    check_end(input, &mut file, size)?;
    let options = LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let stream = mcap::io::MessageReader::new_with_options(BufReader::new(file), options);
    let mut pass = Pass {
        input: input.to_path_buf(),
        maps: maps.to_path_buf(),
        model,
        out: LogWriter::create(output)?,
        report: PredictReport {
            path: output.to_path_buf(),
            ..PredictReport::default()
        },
        history: History::new(),
        lane_map: None,
        map_dir: None,
        copies: HashMap::new(),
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
            detail: format!(
                "{}{}",
                read_error(e),
                match &last {
                    Some(p) => format!(" (after the message on {p})"),
                    None => " (before the first message)".into(),
                }
            ),
        })?;
        let position = LogPosition {
            topic: message.channel.topic.clone(),
            log_time: message.log_time,
            sequence: message.sequence,
        };
        // A pending step is predicted once the log moves past its time, or on to another step.
        if let Some(p) = &pass.pending {
            if message.log_time > p.log_time || position.topic == OBJECTS_TOPIC {
                let p = pass.pending.take().expect("pending");
                pass.predict_step(&p, &mut on_step)?;
            }
        }
        pass.handle(&message, &position)?;
        pass.report.messages += 1;
        progress(pass.report.messages, size);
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

/// The reader's error, the size limits named.
fn read_error(e: mcap::McapError) -> String {
    match e {
        mcap::McapError::RecordTooLarge { .. } | mcap::McapError::ChunkTooLarge(_) => format!(
            "{e}: this reader holds records and chunks of at most {} MiB",
            MAX_RECORD_BYTES >> 20
        ),
        e => e.to_string(),
    }
}

/// Checks, before the pass, that the log of `size` bytes ends as an MCAP file does (a footer
/// record, then the magic): a truncated log (a recording cut short) is refused at once.
fn check_end(path: &Path, file: &mut File, size: u64) -> Result<()> {
    const FOOTER_RECORD: u64 = 1 + 8 + 20; // opcode, length, summary start, offset start, crc
    let magic = mcap::MAGIC;
    let tail_len = FOOTER_RECORD + magic.len() as u64;
    let bad = |detail: &str| Error::Mcap {
        path: path.to_path_buf(),
        detail: format!("{detail} (a truncated or corrupt log)"),
    };
    if size < magic.len() as u64 + tail_len {
        return Err(bad(&format!("{size} bytes, too short for an MCAP file")));
    }
    let mut tail = vec![0; tail_len as usize];
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    file.seek(SeekFrom::Start(size - tail_len)).map_err(io)?;
    file.read_exact(&mut tail).map_err(io)?;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    let (footer, end) = tail.split_at(FOOTER_RECORD as usize);
    if end != magic {
        return Err(bad("the file does not end with the MCAP magic"));
    }
    if footer[0] != mcap::records::op::FOOTER || footer[1..9] != 20u64.to_le_bytes() {
        return Err(bad("no footer record before the closing magic"));
    }
    Ok(())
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
        let channel = match self.copies.get(&message.channel.id) {
            Some(&c) => c,
            None => {
                let schema = message.channel.schema.as_ref().map(|s| SchemaSpec {
                    name: s.name.clone(),
                    encoding: s.encoding.clone(),
                    data: s.data.to_vec(),
                });
                let c = self.out.add_channel(
                    topic,
                    schema.as_ref(),
                    &message.channel.message_encoding,
                    &message.channel.metadata,
                )?;
                self.copies.insert(message.channel.id, c);
                c
            }
        };
        self.out.write_to_channel(
            channel,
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
                if !self.history.holds(&m.id) {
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
                self.history
                    .coop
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
                match self.history.push(time, objects) {
                    None => self.pending = Some(position.clone()),
                    Some(start) => self.report.not_predicted.count(start),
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
        let Some(scene) = self.history.scene(&map) else {
            self.report.not_predicted.no_agent += 1; // nothing to centre a graph on
            return Ok(());
        };
        let now = self.history.window.back().expect("a full window").time;
        let build = |e| Error::Build {
            path: self.input.clone(),
            position: Some(position.clone()),
            source: Box::new(e),
        };
        let norm = graph_build::normalize(&scene).map_err(build)?;
        let left_out = &mut self.report.coop_left_out;
        let mut messages =
            self.history
                .messages_at(now, self.input.display().to_string(), left_out);
        let applied = messages.by_track.len();
        messages
            .by_track
            .retain(|track, _| kept_actor(&scene, &norm, track).is_some());
        left_out.sender_not_kept += applied - messages.by_track.len();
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
        let [pred_schema, scene_schema] = &self.schemas;
        self.out.write_json(
            PREDICTIONS_TOPIC,
            pred_schema,
            now,
            &predictions_json(&step),
        )?;
        let crop = map.crop(&norm.frame);
        let lanes: Vec<&[[f64; 2]]> = crop.iter().map(|&l| map.centerline(l as usize)).collect();
        let update = scene_update(&step.graph, &step.prediction, &lanes, time);
        self.out
            .write_json(SCENE_TOPIC, scene_schema, now, &update)?;
        self.report.predictions += 1;
        on_step(&step);
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    const STEP_NS: u64 = 100_000_000;

    fn objects(n: usize) -> Vec<(String, ObjectType, [f64; 2])> {
        (0..n)
            .map(|k| (format!("v{k}"), ObjectType::Others, [k as f64, 0.0]))
            .collect()
    }

    fn position(t: u64) -> LogPosition {
        LogPosition {
            topic: COOP_TOPIC.into(),
            log_time: t,
            sequence: 0,
        }
    }

    #[test]
    fn history_keeps_only_the_messages_that_may_still_apply() {
        let mut h = History::new();
        let t0 = 10_000_000_000u64;
        let path = CoopMessage::Path(vec![[0.0, 0.0], [1.0, 1.0]]);
        // 200 steps, a new track transmitting at each: only the messages of the last 0.15 s
        // remain (this step's and the previous one's), and both apply.
        for k in 0..200u64 {
            let t = t0 + k * STEP_NS;
            let start = h.push(t, objects(3));
            assert_eq!(start, (k < 19).then_some(WindowStart::LogStart), "step {k}");
            h.coop
                .insert(format!("sender{k}"), (t, path.clone(), position(t)));
            assert_eq!(h.coop.len(), (k as usize + 1).min(2), "step {k}");
            assert_eq!(
                h.messages_at(t, "log".into(), &mut CoopLeftOut::default())
                    .by_track
                    .len(),
                h.coop.len(),
                "step {k}"
            );
            assert!(h.window.len() <= HISTORY_STEPS);
        }
        // A message sent ahead of the steps stays until it no longer applies.
        let last = t0 + 199 * STEP_NS;
        h.coop.insert(
            "ahead".into(),
            (last + 5 * STEP_NS, path.clone(), position(last)),
        );
        h.push(last + STEP_NS, objects(3));
        assert!(h.coop.contains_key("ahead"));
        assert!(!h
            .messages_at(last + STEP_NS, "log".into(), &mut CoopLeftOut::default())
            .by_track
            .contains_key("ahead"));
        // The time goes back: a new window, every message forgotten. Then a gap.
        assert_eq!(h.push(t0, objects(3)), Some(WindowStart::TimeBack));
        assert!(h.coop.is_empty() && h.window.len() == 1);
        h.coop.insert("x".into(), (t0, path, position(t0)));
        assert_eq!(
            h.push(t0 + STEP_NS, objects(3)),
            Some(WindowStart::TimeBack)
        );
        assert_eq!(h.coop.len(), 1, "0.1 s later it still applies");
        assert_eq!(h.push(t0 + 4 * STEP_NS, objects(3)), Some(WindowStart::Gap));
        assert!(h.coop.is_empty() && h.window.len() == 1);
    }
}
