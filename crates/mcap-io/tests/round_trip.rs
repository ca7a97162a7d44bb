//! Convert an Argoverse scene to a drive log, predict it, read the result back: the prediction
//! at the scene's last history step equals the engine on the scene's own graph; the topics and
//! schemas are those documented; bad logs are named errors with their position, and a failed
//! pass leaves no file under the target name.

use std::path::{Path, PathBuf};

use graph_build::coop::sample::{CoopConfig, Mode};
use graph_build::coop::source::CoopSource;
use graph_build::dataset::build_file;
use graph_build::{MapDir, Sampling};
use infer::Model;
use mcap_io::convert::convert;
use mcap_io::predict_log::{predict_log, StepPrediction};
use mcap_io::schemas::*;
use mcap_io::writer::{LogWriter, SchemaSpec};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixtures() -> (PathBuf, PathBuf) {
    let f = root().join("tests/fixtures/argoverse1");
    (f.join("forecasting"), f.join("map_files"))
}

fn model() -> Model {
    Model::load(root().join("models/small-synth-v2")).unwrap()
}

fn sampling() -> Sampling {
    Sampling {
        config: CoopConfig {
            mode: Mode::Eval,
            theta_gt: Some(1.0),
            theta_type: Some(0.5),
            theta_aoi: true,
            beta: Some(0.8),
        },
        seed: 1,
        epoch: 0,
    }
}

/// `scene` converted with [`sampling`] into `dir/drive.mcap`.
fn converted(scene: &Path, maps: &Path, dir: &Path) -> PathBuf {
    let drive = dir.join("drive.mcap");
    let coop = CoopSource::Simulated(sampling());
    convert(
        &[scene.to_path_buf()],
        &MapDir::open(maps).unwrap(),
        &coop,
        &drive,
        |_| {},
    )
    .unwrap();
    drive
}

/// Every message of a log: topic, schema name, schema encoding, message encoding, data.
fn read_log(path: &Path) -> Vec<(String, String, String, String, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let s = m.channel.schema.clone().unwrap();
            (
                m.channel.topic.clone(),
                s.name.clone(),
                s.encoding.clone(),
                m.channel.message_encoding.clone(),
                m.data.to_vec(),
            )
        })
        .collect()
}

#[test]
fn predictions_at_the_present_equal_the_engine_on_the_scene() {
    let (scenes, maps) = fixtures();
    let tmp = tempfile::tempdir().unwrap();
    let (drive, out) = (tmp.path().join("drive.mcap"), tmp.path().join("out.mcap"));
    let scene = scenes.join("2645.csv");
    let map_dir = MapDir::open(&maps).unwrap();
    let coop = CoopSource::Simulated(sampling());
    let report = convert(
        std::slice::from_ref(&scene),
        &map_dir,
        &coop,
        &drive,
        |_| {},
    )
    .unwrap();
    assert_eq!(report.scenes, 1);
    let model = model();
    let mut steps: Vec<StepPrediction> = Vec::new();
    let r = predict_log(
        &drive,
        &model,
        &maps,
        &out,
        |_, _| {},
        |s| steps.push(s.clone()),
    )
    .unwrap();
    assert_eq!(r.predictions, 31, "steps 19..49 of a 50-step scene");
    assert!(r.warnings.is_empty());

    // Step 19: the same graph as the scene file's, up to the frame round trip of the messages.
    let first = &steps[0];
    let want_graph = build_file(&scene, &map_dir, &sampling()).unwrap();
    assert_eq!(first.graph.actors.ids, want_graph.actors.ids);
    assert_eq!(first.graph.actors.kind, want_graph.actors.kind);
    assert!(want_graph.actors.kind.contains(&1) && want_graph.actors.kind.contains(&2));
    let want = model.predict(&want_graph).unwrap();
    let got = &first.prediction;
    for (a, b) in got.traj_city.iter().zip(&want.traj_city) {
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
    }
    for (a, b) in got.probs.iter().zip(&want.probs) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }

    // Read back with the mcap crate: the topics, schemas and encodings, the predictions' points.
    let log = read_log(&out);
    for (topic, schema) in [
        (OBJECTS_TOPIC, OBJECTS_SCHEMA),
        (COOP_TOPIC, COOP_SCHEMA),
        (MAP_TOPIC, MAP_SCHEMA),
        (PREDICTIONS_TOPIC, PREDICTIONS_SCHEMA),
        (SCENE_TOPIC, SCENE_SCHEMA),
    ] {
        let m = log
            .iter()
            .find(|m| m.0 == topic)
            .unwrap_or_else(|| panic!("{topic}"));
        assert_eq!(
            (m.1.as_str(), m.2.as_str(), m.3.as_str()),
            (schema, "jsonschema", "json")
        );
    }
    let scene_schema = log.iter().find(|m| m.0 == SCENE_TOPIC).unwrap();
    assert_eq!(scene_schema.1, "foxglove.SceneUpdate");
    let first_pred: serde_json::Value =
        serde_json::from_slice(&log.iter().find(|m| m.0 == PREDICTIONS_TOPIC).unwrap().4).unwrap();
    let mode0 = &first_pred["actors"][0]["modes"][0];
    let x29 = mode0["points"][29]["x"].as_f64().unwrap();
    assert!((x29 - got.traj_city[58]).abs() < 1e-9);
    assert_eq!(first_pred["aoi"], first.aoi);
    assert_eq!(log.iter().filter(|m| m.0 == OBJECTS_TOPIC).count(), 50);
}

/// A log of `messages` (topic, schema, JSON text) at 0.1 s steps.
fn write_log(path: &Path, messages: &[(&str, SchemaSpec, String, u64)]) {
    let mut w = LogWriter::create(path).unwrap();
    for (topic, schema, text, t) in messages {
        w.write(topic, schema, "json", *t, *t, text.as_bytes())
            .unwrap();
    }
    w.finish().unwrap();
}

fn objects_text(t: u64, ids: &[&str]) -> String {
    let objects: Vec<String> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            let kind = if k == 0 { "AGENT" } else { "OTHERS" };
            format!(
                r#"{{"id": "{id}", "type": "{kind}", "x": {}, "y": 1200.0}}"#,
                2500.0 + t as f64 * 1e-9
            )
        })
        .collect();
    format!(
        r#"{{"timestamp": {{"sec": {}, "nsec": {}}}, "frame_id": "map", "objects": [{}]}}"#,
        t / 1_000_000_000,
        t % 1_000_000_000,
        objects.join(", ")
    )
}

#[test]
fn bad_logs_name_the_problem_and_the_position() {
    let (scenes, maps) = fixtures();
    let tmp = tempfile::tempdir().unwrap();
    let model = model();
    let run = |input: &Path, maps: &Path| {
        let out = tmp.path().join("out.mcap");
        let r = predict_log(input, &model, maps, &out, |_, _| {}, |_| {});
        if r.is_err() {
            assert!(
                !out.exists(),
                "a failed pass leaves nothing under the target name"
            );
        }
        r
    };
    // Truncated.
    let drive = converted(&scenes.join("1.csv"), &maps, tmp.path());
    let bytes = std::fs::read(&drive).unwrap();
    let cut = tmp.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = run(&cut, &maps).unwrap_err().to_string();
    assert!(err.contains("cut.mcap") && err.contains("MCAP"), "{err}");

    let objects = SchemaSpec::json(OBJECTS_SCHEMA, &objects_schema());
    let map = SchemaSpec::json(MAP_SCHEMA, &map_schema());
    let coop = SchemaSpec::json(COOP_SCHEMA, &coop_schema());
    let map_msg = r#"{"city": "MIA", "map_file": "pruned_argoverse_MIA_10316_vector_map.xml"}"#;
    let t0 = 1_000_000_000_000u64;
    // A known topic with a message that does not match its schema.
    let bad = tmp.path().join("bad.mcap");
    write_log(
        &bad,
        &[
            (MAP_TOPIC, map.clone(), map_msg.into(), t0),
            (
                OBJECTS_TOPIC,
                objects.clone(),
                r#"{"objects": 3}"#.into(),
                t0,
            ),
        ],
    );
    let err = run(&bad, &maps).unwrap_err().to_string();
    assert!(
        err.contains("topic /cooptraj/objects at log time 1000000000000 ns"),
        "{err}"
    );
    assert!(err.contains("does not match its schema"), "{err}");
    // A missing map.
    let nomap = tmp.path().join("nomap.mcap");
    write_log(
        &nomap,
        &[(
            MAP_TOPIC,
            map.clone(),
            r#"{"city": "MIA", "map_file": "pruned_argoverse_MIA_99999_vector_map.xml"}"#.into(),
            t0,
        )],
    );
    let err = run(&nomap, &maps).unwrap_err().to_string();
    assert!(
        err.contains("99999") && err.contains("not found") && err.contains("/cooptraj/map"),
        "{err}"
    );
    // A cooperative message from an unknown track.
    let ghost = tmp.path().join("ghost.mcap");
    write_log(
        &ghost,
        &[
            (MAP_TOPIC, map.clone(), map_msg.into(), t0),
            (OBJECTS_TOPIC, objects.clone(), objects_text(t0, &["a", "b"]), t0),
            (
                COOP_TOPIC,
                coop.clone(),
                r#"{"timestamp": {"sec": 1000, "nsec": 0}, "frame_id": "map", "id": "ghost", "kind": "path", "points": [{"x": 1, "y": 2}]}"#.into(),
                t0,
            ),
        ],
    );
    let err = run(&ghost, &maps).unwrap_err().to_string();
    assert!(
        err.contains("unknown track") && err.contains("ghost") && err.contains("/cooptraj/coop"),
        "{err}"
    );
    // Unknown topics: skipped (copied unread) with one warning each.
    let other = tmp.path().join("other.mcap");
    let any = SchemaSpec::json("x.Any", "{}");
    write_log(
        &other,
        &[
            ("/camera", any.clone(), "{}".into(), t0),
            ("/camera", any.clone(), "{}".into(), t0 + 1),
            ("/lidar", any, "{}".into(), t0 + 2),
        ],
    );
    let r = run(&other, &maps).unwrap();
    assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
    assert_eq!(read_log(&r.path).len(), 3, "copied");
}

/// Two lanes in a row along x, and their left neighbour pair, 200 m each (city SYN).
fn syn_lanes() -> Vec<graph_build::map::LaneRecord> {
    use graph_build::map::{LaneRecord, TurnDirection};
    let lane =
        |id: u64, y: f64, x0: f64, pre: Vec<u64>, suc: Vec<u64>, left: Option<u64>| LaneRecord {
            id,
            centerline_m: (0..=20).map(|k| [x0 + 10.0 * k as f64, y]).collect(),
            turn: TurnDirection::None,
            has_traffic_control: false,
            is_intersection: false,
            left,
            right: None,
            predecessors: pre,
            successors: suc,
        };
    vec![
        lane(1, 0.0, 0.0, vec![], vec![2], Some(3)),
        lane(2, 0.0, 200.0, vec![1], vec![], Some(4)),
        lane(3, 3.5, 0.0, vec![], vec![4], None),
        lane(4, 3.5, 200.0, vec![3], vec![], None),
    ]
}

/// The `/cooptraj/map` message holding `lanes` inline (city SYN).
fn inline_map(lanes: &[graph_build::map::LaneRecord]) -> String {
    let inline: Vec<String> = lanes
        .iter()
        .map(|l| {
            let c: Vec<String> = l
                .centerline_m
                .iter()
                .map(|p| format!("[{}, {}]", p[0], p[1]))
                .collect();
            format!(
                r#"{{"id": {}, "centerline": [{}], "predecessors": {:?}, "successors": {:?}{}}}"#,
                l.id,
                c.join(", "),
                l.predecessors,
                l.successors,
                l.left
                    .map_or(String::new(), |n| format!(r#", "left_neighbor": {n}"#))
            )
        })
        .collect();
    format!(r#"{{"city": "SYN", "lanes": [{}]}}"#, inline.join(", "))
}

#[test]
fn an_inline_map_predicts_as_the_same_map_in_a_file() {
    use graph_build::argoverse1::map_xml::write_map;
    let lanes = syn_lanes();
    let tmp = tempfile::tempdir().unwrap();
    let maps = tmp.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::write(
        maps.join("pruned_argoverse_SYN_1_vector_map.xml"),
        write_map(&lanes),
    )
    .unwrap();
    let map = SchemaSpec::json(MAP_SCHEMA, &map_schema());
    let objects = SchemaSpec::json(OBJECTS_SCHEMA, &objects_schema());
    let t0 = 2_000_000_000_000u64;
    let steps = |map_text: String| {
        let mut m = vec![(MAP_TOPIC, map.clone(), map_text, t0)];
        for k in 0..25u64 {
            let t = t0 + k * 100_000_000;
            let x = 50.0 + k as f64; // 10 m/s along lane 1
            let text = format!(
                r#"{{"timestamp": {{"sec": {}, "nsec": {}}}, "frame_id": "map", "objects": [
                    {{"id": "a", "type": "AGENT", "x": {x}, "y": 0.2}},
                    {{"id": "b", "type": "OTHERS", "x": {}, "y": 3.4}}]}}"#,
                t / 1_000_000_000,
                t % 1_000_000_000,
                x + 12.0
            );
            m.push((OBJECTS_TOPIC, objects.clone(), text, t));
        }
        m
    };
    let model = model();
    let mut results = Vec::new();
    for (name, text) in [
        (
            "file",
            r#"{"city": "SYN", "map_file": "pruned_argoverse_SYN_1_vector_map.xml"}"#.to_string(),
        ),
        ("inline", inline_map(&lanes)),
    ] {
        let input = tmp.path().join(format!("{name}.mcap"));
        write_log(&input, &steps(text));
        let mut got = Vec::new();
        let out = tmp.path().join(format!("{name}-out.mcap"));
        let r = predict_log(
            &input,
            &model,
            &maps,
            &out,
            |_, _| {},
            |s| got.push(s.prediction.clone()),
        )
        .unwrap();
        assert_eq!(r.predictions, 6, "steps 19..24");
        assert!(got.iter().all(|p| p.actors == 2));
        results.push(got);
    }
    assert_eq!(results[0], results[1]);
}

#[test]
fn damaged_logs_are_errors_never_panics() {
    let (scenes, maps) = fixtures();
    let tmp = tempfile::tempdir().unwrap();
    let drive = converted(&scenes.join("3861.csv"), &maps, tmp.path());
    let bytes = std::fs::read(&drive).unwrap();
    let model = model();
    let damaged = tmp.path().join("damaged.mcap");
    let out = tmp.path().join("out.mcap");
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for trial in 0..40 {
        let mut b = bytes.clone();
        if trial % 2 == 0 {
            b.truncate((next() % bytes.len() as u64) as usize);
        } else {
            for _ in 0..8 {
                let i = (next() % b.len() as u64) as usize;
                b[i] ^= 1 << (next() % 8);
            }
        }
        std::fs::write(&damaged, &b).unwrap();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            predict_log(&damaged, &model, &maps, &out, |_, _| {}, |_| {})
        }));
        let r = result.unwrap_or_else(|_| panic!("trial {trial} panicked"));
        if let Err(e) = r {
            assert!(e.to_string().contains("damaged.mcap"), "{e}");
            assert!(!out.exists());
        }
    }
}

#[test]
fn convert_refuses_given_messages_as_predict_does_and_writes_nothing() {
    use graph_build::argoverse1::csv::read_scene;
    use graph_build::coop::messages::CoopMessages;
    use graph_build::graph::build::build_scene_graph_given;
    let (scenes, maps) = fixtures();
    let map_dir = MapDir::open(&maps).unwrap();
    let scene_path = scenes.join("1.csv");
    let scene = read_scene(&scene_path).unwrap();
    let map = map_dir.get(&scene.city).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let messages = CoopMessages::parse(
        r#"{"format": "cooptraj-coop", "version": 1, "messages": [
            {"track_id": "ghost", "kind": "path", "points": [[0, 0], [1, 1]]}]}"#,
        "ghost.json",
    )
    .unwrap();
    // What the graph builder (`cooptraj predict --coop`, `mcap predict`) says of them.
    let want = build_scene_graph_given(&scene, &map, &messages)
        .unwrap_err()
        .to_string();
    assert!(want.contains("no track \"ghost\""), "{want}");
    let out = tmp.path().join("drive.mcap");
    let err = convert(
        std::slice::from_ref(&scene_path),
        &map_dir,
        &CoopSource::Given(messages),
        &out,
        |_| {},
    )
    .unwrap_err()
    .to_string();
    assert_eq!(err, format!("{}: {want}", scene_path.display()));
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert!(left.is_empty(), "nothing written: {left:?}");
}

const STEP_NS: u64 = 100_000_000;

/// The `/cooptraj/objects` message of a step at `t` on the SYN lanes: AGENT `a` (when `agent`)
/// at x = `x`, `b` 12 m ahead on the left lane.
fn syn_step(t: u64, x: f64, agent: bool) -> String {
    let a = format!(r#"{{"id": "a", "type": "AGENT", "x": {x}, "y": 0.2}}, "#);
    format!(
        r#"{{"timestamp": {{"sec": {}, "nsec": {}}}, "frame_id": "map", "objects": [{}
            {{"id": "b", "type": "OTHERS", "x": {}, "y": 3.4}}]}}"#,
        t / 1_000_000_000,
        t % 1_000_000_000,
        if agent { a.as_str() } else { "" },
        x + 12.0
    )
}

/// `n` steps from `start`, 0.1 s apart, the AGENT at the first `with_agent` of them.
fn syn_steps(start: u64, n: u64, with_agent: u64) -> Vec<(u64, String)> {
    (0..n)
        .map(|k| {
            let t = start + k * STEP_NS;
            (t, syn_step(t, 50.0 + k as f64, k < with_agent))
        })
        .collect()
}

/// Predicts `messages` (topic, schema, text, time) on the SYN map: the report and the steps.
fn predict_syn(
    dir: &Path,
    messages: &[(&str, SchemaSpec, String, u64)],
) -> (mcap_io::predict_log::PredictReport, Vec<StepPrediction>) {
    let input = dir.join("syn.mcap");
    write_log(&input, messages);
    let mut steps = Vec::new();
    let r = predict_log(
        &input,
        &model(),
        dir,
        &dir.join("syn-out.mcap"),
        |_, _| {},
        |s| steps.push(s.clone()),
    )
    .unwrap();
    (r, steps)
}

#[test]
fn every_step_not_predicted_is_counted_by_reason() {
    use mcap_io::predict_log::NotPredicted;
    let map = SchemaSpec::json(MAP_SCHEMA, &map_schema());
    let objects = SchemaSpec::json(OBJECTS_SCHEMA, &objects_schema());
    let t0 = 3_000_000_000_000u64;
    // A: 25 steps from the log's start. B: 22 steps after a 0.6 s gap. C: 21 steps after the
    // time went back (to within A). D: 21 steps after a 1 s gap, no AGENT at the last 2.
    let a = syn_steps(t0, 25, 25);
    let b = syn_steps(a[24].0 + 600_000_000, 22, 22);
    let c = syn_steps(t0 + 10 * STEP_NS, 21, 21);
    let d = syn_steps(c[20].0 + 1_000_000_000, 21, 19);
    let mut log = vec![(MAP_TOPIC, map, inline_map(&syn_lanes()), t0)];
    for (t, text) in a.iter().chain(&b).chain(&c).chain(&d) {
        log.push((OBJECTS_TOPIC, objects.clone(), text.clone(), *t));
    }
    let tmp = tempfile::tempdir().unwrap();
    let (r, steps) = predict_syn(tmp.path(), &log);
    assert_eq!(
        r.not_predicted,
        NotPredicted {
            log_start: 19,
            after_gap: 19 + 19,
            after_time_back: 19,
            no_agent: 2,
        }
    );
    assert_eq!(r.predictions + r.not_predicted.total(), 25 + 22 + 21 + 21);
    // Every step with 2 s of history and an AGENT, B's last one too (the time goes back after
    // it), in log order.
    let want: Vec<u64> = [(&a, 19..25), (&b, 19..22), (&c, 19..21)]
        .into_iter()
        .flat_map(|(s, range)| s[range].iter().map(|(t, _)| *t))
        .collect();
    let got: Vec<u64> = steps.iter().map(|s| s.time.nanos()).collect();
    assert_eq!(got, want);
    assert_eq!(r.predictions, want.len());
}

#[test]
fn a_message_sent_before_the_time_went_back_does_not_apply_after() {
    let map = SchemaSpec::json(MAP_SCHEMA, &map_schema());
    let objects = SchemaSpec::json(OBJECTS_SCHEMA, &objects_schema());
    let coop = SchemaSpec::json(COOP_SCHEMA, &coop_schema());
    let t0 = 4_000_000_000_000u64;
    // Two windows over the same 2 s; b transmits its path at the end of the first.
    let first = syn_steps(t0, 20, 20);
    let second = syn_steps(t0, 20, 20);
    let sent = first[19].0;
    let path = format!(
        r#"{{"timestamp": {{"sec": {}, "nsec": {}}}, "frame_id": "map", "id": "b", "kind": "path",
            "points": [{{"x": 90.0, "y": 3.5}}, {{"x": 110.0, "y": 3.5}}, {{"x": 130.0, "y": 3.5}}]}}"#,
        sent / 1_000_000_000,
        sent % 1_000_000_000
    );
    let mut log = vec![(MAP_TOPIC, map, inline_map(&syn_lanes()), t0)];
    for (t, text) in &first {
        log.push((OBJECTS_TOPIC, objects.clone(), text.clone(), *t));
    }
    log.push((COOP_TOPIC, coop, path, sent));
    for (t, text) in &second {
        log.push((OBJECTS_TOPIC, objects.clone(), text.clone(), *t));
    }
    let tmp = tempfile::tempdir().unwrap();
    let (r, steps) = predict_syn(tmp.path(), &log);
    assert_eq!(r.predictions, 2);
    assert_eq!(steps[0].time, steps[1].time, "the same time, twice");
    assert_eq!(
        steps[0].graph.actors.kind,
        vec![0, 1],
        "b transmits its path"
    );
    assert_eq!(
        steps[1].graph.actors.kind,
        vec![0, 0],
        "not in the second window"
    );
}

#[test]
fn copies_keep_each_channel_its_schema_encoding_and_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("channels.mcap");
    let mut w = LogWriter::create(&input).unwrap();
    let meta: std::collections::BTreeMap<String, String> =
        [("frame".to_string(), "front".to_string())].into();
    let a = w
        .add_channel(
            "/camera",
            Some(&SchemaSpec::json("x.A", r#"{"title": "A"}"#)),
            "json",
            &Default::default(),
        )
        .unwrap();
    let b = w
        .add_channel(
            "/camera",
            Some(&SchemaSpec::json("x.B", r#"{"title": "B"}"#)),
            "json",
            &meta,
        )
        .unwrap();
    let raw = w
        .add_channel("/raw", None, "cbor", &Default::default())
        .unwrap();
    for k in 0..3u64 {
        w.write_to_channel(a, 10 * k, 10 * k, b"\"x.A\"").unwrap();
        w.write_to_channel(b, 10 * k + 1, 10 * k + 1, b"\"x.B\"")
            .unwrap();
        w.write_to_channel(raw, 10 * k + 2, 10 * k + 2, b"\xa0")
            .unwrap();
    }
    w.finish().unwrap();
    let out = tmp.path().join("out.mcap");
    let (_, maps) = fixtures();
    let r = predict_log(&input, &model(), &maps, &out, |_, _| {}, |_| {}).unwrap();
    assert_eq!(r.messages, 9);
    let bytes = std::fs::read(&out).unwrap();
    let mut seen = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let c = &m.channel;
        match c.topic.as_str() {
            "/camera" => {
                let schema = c.schema.as_ref().unwrap();
                assert_eq!(m.data.as_ref(), format!("{:?}", schema.name).as_bytes());
                assert_eq!(
                    (schema.encoding.as_str(), c.message_encoding.as_str()),
                    ("jsonschema", "json")
                );
                let want_meta = if schema.name == "x.B" {
                    meta.clone()
                } else {
                    Default::default()
                };
                assert_eq!(c.metadata, want_meta);
            }
            "/raw" => {
                assert!(c.schema.is_none(), "no schema, as in the input");
                assert_eq!(
                    (c.message_encoding.as_str(), m.data.as_ref()),
                    ("cbor", &b"\xa0"[..])
                );
            }
            other => panic!("{other}"),
        }
        seen += 1;
    }
    assert_eq!(seen, 9);
}

/// The byte offset of the first chunk record of an MCAP file.
fn first_chunk(bytes: &[u8]) -> usize {
    let mut at = 8; // the magic
    loop {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            return at;
        }
        at += 9 + len;
    }
}

#[test]
fn a_chunk_beyond_the_size_cap_is_refused_naming_the_cap() {
    let (scenes, maps) = fixtures();
    let tmp = tempfile::tempdir().unwrap();
    let drive = converted(&scenes.join("1.csv"), &maps, tmp.path());
    let mut bytes = std::fs::read(&drive).unwrap();
    // The chunk's uncompressed size (after start and end times) set to 300 MiB.
    let at = first_chunk(&bytes) + 9 + 16;
    bytes[at..at + 8].copy_from_slice(&(300u64 << 20).to_le_bytes());
    let big = tmp.path().join("big.mcap");
    std::fs::write(&big, &bytes).unwrap();
    let out = tmp.path().join("out.mcap");
    let err = predict_log(&big, &model(), &maps, &out, |_, _| {}, |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("big.mcap") && err.contains("at most 256 MiB") && err.contains("314572800"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_chunk_that_compresses_a_thousandfold_is_read() {
    // 8 MiB of JSON whitespace: zstd makes it a few hundred bytes.
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("blob.mcap");
    let text = format!(r#"{{"pad": "{}"}}"#, " ".repeat(8 << 20));
    write_log(
        &input,
        &[("/blob", SchemaSpec::json("x.Blob", "{}"), text.clone(), 5)],
    );
    let bytes = std::fs::read(&input).unwrap();
    assert!(bytes.len() * 1000 < text.len(), "{} bytes", bytes.len());
    let (_, maps) = fixtures();
    let out = tmp.path().join("out.mcap");
    let r = predict_log(&input, &model(), &maps, &out, |_, _| {}, |_| {}).unwrap();
    assert_eq!(r.messages, 1);
    let log = read_log(&out);
    assert_eq!(log.len(), 1);
    assert_eq!(log[0].4, text.as_bytes());
}

#[test]
fn a_message_whose_sender_the_step_does_not_keep_is_left_out_and_counted() {
    use mcap_io::predict_log::CoopLeftOut;
    let map = SchemaSpec::json(MAP_SCHEMA, &map_schema());
    let objects = SchemaSpec::json(OBJECTS_SCHEMA, &objects_schema());
    let coop = SchemaSpec::json(COOP_SCHEMA, &coop_schema());
    let t0 = 5_000_000_000_000u64;
    let time = |t: u64| {
        format!(
            r#"{{"sec": {}, "nsec": {}}}"#,
            t / 1_000_000_000,
            t % 1_000_000_000
        )
    };
    let mut log = vec![(MAP_TOPIC, map, inline_map(&syn_lanes()), t0)];
    // a (AGENT) and b for 21 steps; c for the first 20 only (it leaves after step 19).
    for k in 0..21u64 {
        let (t, x) = (t0 + k * STEP_NS, 50.0 + k as f64);
        let c = if k < 20 {
            format!(
                r#", {{"id": "c", "type": "OTHERS", "x": {}, "y": 3.4}}"#,
                x - 15.0
            )
        } else {
            String::new()
        };
        let text = format!(
            r#"{{"timestamp": {}, "frame_id": "map", "objects": [
                {{"id": "a", "type": "AGENT", "x": {x}, "y": 0.2}},
                {{"id": "b", "type": "OTHERS", "x": {}, "y": 3.4}}{c}]}}"#,
            time(t),
            x + 12.0
        );
        log.push((OBJECTS_TOPIC, objects.clone(), text, t));
        if k == 19 {
            // At step 19: b sends a 3.0 s trajectory, c its path.
            let points: Vec<String> = (1..=30)
                .map(|j| {
                    let s = j as f64 * 0.1;
                    format!(r#"{{"t": {s:.1}, "x": {}, "y": 3.5}}"#, x + 12.0 + 10.0 * s)
                })
                .collect();
            let trajectory = format!(
                r#"{{"timestamp": {}, "frame_id": "map", "id": "b", "kind": "trajectory",
                    "points": [{}]}}"#,
                time(t),
                points.join(", ")
            );
            let path = format!(
                r#"{{"timestamp": {}, "frame_id": "map", "id": "c", "kind": "path",
                    "points": [{{"x": {}, "y": 3.5}}, {{"x": {}, "y": 3.5}}]}}"#,
                time(t),
                x,
                x + 20.0
            );
            log.push((COOP_TOPIC, coop.clone(), trajectory, t));
            log.push((COOP_TOPIC, coop.clone(), path, t));
        }
    }
    let tmp = tempfile::tempdir().unwrap();
    let (r, steps) = predict_syn(tmp.path(), &log);
    assert_eq!(r.predictions, 2);
    // Step 19: both apply (b a trajectory, c a path). Step 20 (0.1 s later, within their
    // validity): c is gone, and b's trajectory re-based ends at 2.9 s, short of the horizon.
    assert_eq!(steps[0].graph.actors.ids, ["a", "b", "c"]);
    assert_eq!(steps[0].graph.actors.kind, vec![0, 2, 1]);
    assert_eq!(steps[1].graph.actors.ids, ["a", "b"]);
    assert_eq!(steps[1].graph.actors.kind, vec![0, 0]);
    assert_eq!(
        r.coop_left_out,
        CoopLeftOut {
            sender_not_kept: 1,
            trajectory_too_short: 1,
        }
    );
}
