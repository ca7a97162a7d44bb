//! Which steps a pass predicts and which cooperative messages apply: every step not predicted and
//! every message left out is counted by reason.

use super::*;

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
