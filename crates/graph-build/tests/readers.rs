//! Readers against hand-computed truth: the hand-made map and scene in `tests/fixtures/hand`
//! (every expected value below was worked out by hand from those files), and one test per kind
//! of bad input, each checking the error names the file and line.

use std::path::{Path, PathBuf};

use graph_build::argoverse1::csv::{parse_scene, read_scene, write_scene};
use graph_build::argoverse1::map_xml::{parse_map, read_map, write_map};
use graph_build::map::{LaneRecord, NO_LANE};
use graph_build::{normalize, City, Error, MapDir, ObjectType, TurnDirection};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

fn hand_map() -> graph_build::LaneMap {
    read_map(&fixtures().join("hand/map_files/pruned_argoverse_HND_1_vector_map.xml")).unwrap()
}

#[test]
fn hand_scene_steps_order_and_histories() {
    let scene = read_scene(&fixtures().join("hand/forecasting/hand.csv")).unwrap();
    assert_eq!(scene.name, "hand");
    assert_eq!(scene.city, City("HND".into()));
    assert_eq!(scene.num_steps(), 20, "a test scene has 20 steps");
    assert_eq!(scene.timestamps_s[0], 100.0);
    let ids: Vec<&str> = scene.track_ids.iter().map(|t| t.0.as_str()).collect();
    assert_eq!(ids, ["agent", "av", "b-late", "c-gone", "far"]);
    assert_eq!(scene.object_types[0], ObjectType::Agent);
    assert_eq!(scene.num_rows(), 88);
    assert_eq!(scene.position(0, 19), Some([0.0, 0.0]));
    assert_eq!(scene.position(0, 0), Some([-19.0, 0.0]));
    assert_eq!(
        scene.position(2, 7),
        None,
        "b-late has a gap at steps 6..=9"
    );
    assert_eq!(scene.position(2, 4), Some([-56.0, -3.5]));

    let norm = normalize(&scene).unwrap();
    // Heading from step 18 (-1, 0) relative to the origin: theta = pi - atan2(0, -1) = 0.
    assert_eq!(norm.frame.origin, [0.0, 0.0]);
    assert_eq!(norm.frame.theta, 0.0);
    assert_eq!(norm.frame.rotation, [[1.0, -0.0], [0.0, 1.0]]);
    // Kept: agent, av, b-late (far is at x = 150 > 100; c-gone is not observed at step 19).
    assert_eq!(norm.actors.track, [0, 1, 2]);
    assert_eq!(norm.actors.history_start, [0, 0, 10]);
    assert_eq!(
        norm.actors.pos_now,
        [[0.0, 0.0], [5.0, -3.5], [-11.0, -3.5]]
    );
}

#[test]
fn hand_map_topology_and_crop() {
    let map = hand_map();
    assert_eq!(map.city, City("HND".into()));
    assert_eq!(map.lane_ids, [100, 101, 102, 110, 200, 300, 301]);
    assert_eq!(map.centerline(2), [[20.0, 0.0], [25.0, 2.0], [27.0, 7.0]]);
    assert_eq!(map.successors_of(0), [1, 2]);
    assert_eq!(map.predecessors_of(1), [0]);
    assert_eq!(map.predecessors_of(2), [0]);
    assert_eq!(map.right[0], 3);
    assert_eq!(map.left[3], 0);
    assert_eq!(map.left[0], NO_LANE);
    assert_eq!(
        map.successors_of(3),
        [] as [u32; 0],
        "999 is not in the map"
    );
    assert_eq!(map.dropped_lane_refs, 1);
    assert_eq!(map.turn[2], TurnDirection::Left);
    assert_eq!(map.turn[5], TurnDirection::Right);
    assert!(map.is_intersection[2] && map.has_traffic_control[2]);
    assert!(!map.is_intersection[0] && !map.has_traffic_control[0]);
    // Lane box = centerline box +- 1.9 m.
    assert_eq!(map.lane_box(2), [20.0 - 1.9, -1.9, 27.0 + 1.9, 7.0 + 1.9]);

    let scene = read_scene(&fixtures().join("hand/forecasting/hand.csv")).unwrap();
    let frame = normalize(&scene).unwrap().frame;
    // 200 is outside the +-200 m query; 300 is inside it but its local x range [150, 160] lies
    // beyond 100 m; 301 starts at x = 99 and is kept whole.
    assert_eq!(map.crop(&frame), [0, 1, 2, 3, 6]);
    assert_eq!(
        map.lanes_in_box([-200.0, -200.0], [200.0, 200.0]),
        [0, 1, 2, 3, 5, 6]
    );
    // The query box is closed: lane 300's box starts at x = 148.1.
    assert_eq!(map.lanes_in_box([148.1, 0.0], [148.1, 0.0]), [5]);
    assert_eq!(
        map.lanes_in_box([148.0, 0.0], [148.09, 0.0]),
        [] as [u32; 0]
    );
}

#[test]
fn rotated_frame_matches_hand_computation() {
    // AGENT moving north: p18 = (0, -1) relative to the origin, so
    // theta = pi - atan2(-1, 0) = pi + pi/2; R maps (0, 1) (north) to (1, 0) (+x).
    let mut text = String::from("TIMESTAMP,TRACK_ID,OBJECT_TYPE,X,Y,CITY_NAME\n");
    for k in 0..20 {
        text += &format!("{k},a,AGENT,100.0,{},HND\n", 200 + k);
    }
    let scene = parse_scene(&text, Path::new("north.csv"), "north".into()).unwrap();
    let norm = normalize(&scene).unwrap();
    assert_eq!(norm.frame.origin, [100.0, 219.0]);
    assert_eq!(norm.frame.theta, std::f64::consts::PI * 1.5);
    let q = norm.frame.to_local([100.0, 229.0]);
    assert!((q[0] - 10.0).abs() < 1e-5 && q[1].abs() < 1e-5, "{q:?}");
    let back = norm.frame.to_city([10.0, 0.0]);
    assert!((back[0] - 100.0).abs() < 1e-5 && (back[1] - 229.0).abs() < 1e-5);
}

#[test]
fn stationary_aoi_takes_heading_from_earlier_step() {
    // Steps 17, 18 and 19 at the same place: the heading comes from step 16 (moving +y).
    let mut text = String::from("TIMESTAMP,TRACK_ID,OBJECT_TYPE,X,Y,CITY_NAME\n");
    for k in 0..20 {
        text += &format!("{k},a,AGENT,0.0,{},HND\n", k.min(17));
    }
    let scene = parse_scene(&text, Path::new("s.csv"), "s".into()).unwrap();
    assert_eq!(
        normalize(&scene).unwrap().frame.theta,
        std::f64::consts::PI * 1.5
    );
    // Never moving: theta = 0.
    let text: String =
        std::iter::once("TIMESTAMP,TRACK_ID,OBJECT_TYPE,X,Y,CITY_NAME\n".to_string())
            .chain((0..20).map(|k| format!("{k},a,AGENT,3.0,4.0,HND\n")))
            .collect();
    let scene = parse_scene(&text, Path::new("s.csv"), "s".into()).unwrap();
    assert_eq!(normalize(&scene).unwrap().frame.theta, 0.0);
}

#[test]
fn csv_round_trip_is_exact() {
    let path = fixtures().join("argoverse1/forecasting/7.csv");
    let scene = read_scene(&path).unwrap();
    let again = parse_scene(&write_scene(&scene), &path, scene.name.clone()).unwrap();
    assert_eq!(scene, again);
}

#[test]
fn map_round_trip_is_exact() {
    let map = hand_map();
    let records: Vec<LaneRecord> = (0..map.num_lanes())
        .map(|i| LaneRecord {
            id: map.lane_ids[i],
            centerline_m: map.centerline(i).to_vec(),
            turn: map.turn[i],
            has_traffic_control: map.has_traffic_control[i],
            is_intersection: map.is_intersection[i],
            left: (map.left[i] != NO_LANE).then(|| map.lane_ids[map.left[i] as usize]),
            right: (map.right[i] != NO_LANE).then(|| map.lane_ids[map.right[i] as usize]),
            predecessors: map
                .predecessors_of(i)
                .iter()
                .map(|&j| map.lane_ids[j as usize])
                .collect(),
            successors: map
                .successors_of(i)
                .iter()
                .map(|&j| map.lane_ids[j as usize])
                .collect(),
        })
        .collect();
    let xml = write_map(&records);
    let again = parse_map(xml.as_bytes(), Path::new("x.xml"), City("HND".into())).unwrap();
    assert_eq!(again.lane_ids, map.lane_ids);
    assert_eq!(again.centerline_m, map.centerline_m);
    assert_eq!(again.successors, map.successors);
    assert_eq!(again.predecessors, map.predecessors);
    assert_eq!(
        (again.left.clone(), again.right.clone()),
        (map.left.clone(), map.right.clone())
    );
    assert_eq!(again.turn, map.turn);
}

// ---------------------------------------------------------------- bad input

const HEADER: &str = "TIMESTAMP,TRACK_ID,OBJECT_TYPE,X,Y,CITY_NAME\n";

/// A valid 20-step scene text with an AGENT and an AV.
fn valid_rows() -> String {
    let mut text = String::from(HEADER);
    for k in 0..20 {
        text += &format!("{k}.5,a,AGENT,{k}.0,1.0,PIT\n{k}.5,v,AV,{k}.0,5.0,PIT\n");
    }
    text
}

fn parse_err(text: &str) -> Error {
    parse_scene(text, Path::new("bad.csv"), "bad".into()).unwrap_err()
}

#[test]
fn truncated_csv_names_the_line() {
    let mut text = valid_rows();
    text.truncate(text.len() - 14); // cut inside the last row
    let e = parse_err(&text);
    assert!(matches!(e, Error::CsvShape { line: 41, .. }), "{e}");
    assert!(e.to_string().starts_with("bad.csv:41:"), "{e}");
}

#[test]
fn ragged_csv_row() {
    let text = valid_rows().replacen(
        "3.5,a,AGENT,3.0,1.0,PIT",
        "3.5,a,AGENT,3.0,1.0,PIT,extra",
        1,
    );
    assert!(matches!(parse_err(&text), Error::CsvShape { line: 8, .. }));
}

#[test]
fn wrong_header() {
    let text = valid_rows().replacen("X,Y", "EAST,NORTH", 1);
    let e = parse_err(&text);
    assert!(matches!(e, Error::CsvShape { line: 1, .. }), "{e}");
    assert!(e.to_string().contains("lacks column X"));
}

#[test]
fn non_numeric_x() {
    let text = valid_rows().replacen("3.5,a,AGENT,3.0", "3.5,a,AGENT,3.o", 1);
    let e = parse_err(&text);
    assert!(
        matches!(
            e,
            Error::CsvField {
                line: 8,
                column: "X",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("\"3.o\""));
}

#[test]
fn nan_and_inf_are_rejected() {
    for bad in ["NaN", "inf", "-Infinity"] {
        let text = valid_rows().replacen("3.5,v,AV,3.0,5.0", &format!("3.5,v,AV,3.0,{bad}"), 1);
        let e = parse_err(&text);
        assert!(
            matches!(
                e,
                Error::NonFinite {
                    line: 9,
                    column: "Y",
                    ..
                }
            ),
            "{bad}: {e}"
        );
    }
    let text = valid_rows().replacen("3.5,v", "nan,v", 1);
    assert!(matches!(
        parse_err(&text),
        Error::NonFinite {
            column: "TIMESTAMP",
            ..
        }
    ));
}

#[test]
fn coordinates_outside_the_accepted_range_name_the_line() {
    // The case: an AGENT at X = 1e39 used to give a graph whose origin was inf.
    for (bad, column) in [("1e39", "X"), ("-10000000.5", "X"), ("2e7", "Y")] {
        let row = if column == "X" {
            format!("3.5,a,AGENT,{bad},1.0")
        } else {
            format!("3.5,a,AGENT,3.0,{bad}")
        };
        let text = valid_rows().replacen("3.5,a,AGENT,3.0,1.0", &row, 1);
        let e = parse_err(&text);
        assert!(
            matches!(&e, Error::CoordinateRange { line: 8, column: c, .. } if *c == column),
            "{bad}: {e}"
        );
        assert!(e.to_string().starts_with("bad.csv:8:"), "{e}");
    }
    // The bound itself is accepted.
    let text = valid_rows().replacen("3.5,a,AGENT,3.0,1.0", "3.5,a,AGENT,-1e7,1e7", 1);
    parse_scene(&text, Path::new("ok.csv"), "ok".into()).unwrap();
}

#[test]
fn hand_made_scene_with_an_out_of_range_aoi_is_named() {
    // A scene built in code skips the reader's check; normalisation names the scene instead of
    // returning a frame with an infinite origin.
    let mut scene = parse_scene(&valid_rows(), Path::new("ok.csv"), "ok".into()).unwrap();
    let k = 19; // track 0 (the AGENT), step 19
    scene.xy_m[k] = [1e39, 1.0];
    let e = normalize(&scene).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidScene { scene, detail } if scene == "ok" && detail.contains("track a step 19")),
        "{e}"
    );
    scene.xy_m[k] = [f64::NAN, 1.0];
    assert!(matches!(normalize(&scene), Err(Error::InvalidScene { .. })));
    // The AGENT moved to another track index: named, not a panic.
    let mut swapped = parse_scene(&valid_rows(), Path::new("ok.csv"), "ok".into()).unwrap();
    swapped.object_types.swap(0, 1);
    let e = normalize(&swapped).unwrap_err();
    assert!(e.to_string().contains("track 0 must be the AGENT"), "{e}");
}

#[test]
fn unknown_object_type() {
    let text = valid_rows().replacen(",AV,", ",CAR,", 1);
    assert!(matches!(
        parse_err(&text),
        Error::CsvField {
            column: "OBJECT_TYPE",
            line: 3,
            ..
        }
    ));
}

#[test]
fn scene_without_agent() {
    let text = valid_rows().replace("AGENT", "OTHERS");
    let e = parse_err(&text);
    assert!(matches!(e, Error::Agent { .. }), "{e}");
    assert!(e.to_string().contains("bad.csv"));
}

#[test]
fn two_agents() {
    let text = valid_rows().replace(",AV,", ",AGENT,");
    assert!(matches!(parse_err(&text), Error::Agent { .. }));
}

#[test]
fn agent_not_observed_at_step_19() {
    let text: String = valid_rows()
        .lines()
        .filter(|l| !l.starts_with("19.5,a,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = parse_err(&text);
    assert!(matches!(e, Error::AgentNotObservedNow { .. }), "{e}");
}

#[test]
fn duplicate_track_timestamp() {
    let text = valid_rows() + "4.5,a,AGENT,9.0,9.0,PIT\n";
    let e = parse_err(&text);
    assert!(
        matches!(
            e,
            Error::DuplicateRow {
                line: 42,
                first_line: 10,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn too_few_steps() {
    let text: String = valid_rows()
        .lines()
        .take(20)
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(matches!(
        parse_err(&text),
        Error::StepCount { count: 10, .. }
    ));
}

#[test]
fn mixed_cities() {
    let text = valid_rows().replacen("3.5,v,AV,3.0,5.0,PIT", "3.5,v,AV,3.0,5.0,MIA", 1);
    assert!(matches!(parse_err(&text), Error::MixedCity { line: 9, .. }));
}

#[test]
fn empty_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.csv");
    std::fs::write(&path, "").unwrap();
    let e = read_scene(&path).unwrap_err();
    assert!(matches!(e, Error::EmptyFile { .. }), "{e}");
    assert!(e.to_string().contains("empty.csv"));
    std::fs::write(&path, HEADER).unwrap();
    assert!(matches!(
        read_scene(&path).unwrap_err(),
        Error::EmptyFile { .. }
    ));
}

#[test]
fn missing_scene_file() {
    let e = read_scene(Path::new("/no/such/scene.csv")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("/no/such/scene.csv"));
}

#[test]
fn unknown_city() {
    let maps = MapDir::open(&fixtures().join("hand/map_files")).unwrap();
    let e = maps.get(&City("XYZ".into())).unwrap_err();
    assert!(matches!(e, Error::UnknownCity { .. }), "{e}");
    assert!(e.to_string().contains("found maps for: HND"), "{e}");
    assert_eq!(maps.get(&City("HND".into())).unwrap().num_lanes(), 7);
}

#[test]
fn missing_map_file_and_folder() {
    let e = read_map(Path::new("/no/pruned_argoverse_PIT_10314_vector_map.xml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e
        .to_string()
        .contains("/no/pruned_argoverse_PIT_10314_vector_map.xml"));
    assert!(matches!(
        MapDir::open(Path::new("/no/maps")).unwrap_err(),
        Error::Io { .. }
    ));
}

fn map_err(xml: &str) -> Error {
    parse_map(xml.as_bytes(), Path::new("bad.xml"), City("T".into())).unwrap_err()
}

#[test]
fn map_coordinates_outside_the_accepted_range_name_the_line() {
    let xml = "<ArgoverseVectorMap>\n<node id=\"0\" x=\"0\" y=\"0\" />\n\
               <node id=\"1\" x=\"1e39\" y=\"0\" />\n</ArgoverseVectorMap>\n";
    let e = map_err(xml);
    assert!(matches!(e, Error::MapXml { line: 3, .. }), "{e}");
    assert!(e.to_string().contains("outside the accepted range"), "{e}");
}

#[test]
fn dangling_node_ref() {
    let xml = "<ArgoverseVectorMap>\n<node id=\"0\" x=\"0\" y=\"0\" />\n<way lane_id=\"5\">\n\
               <nd ref=\"0\" />\n<nd ref=\"7\" />\n</way>\n</ArgoverseVectorMap>\n";
    let e = map_err(xml);
    assert!(
        matches!(
            e,
            Error::DanglingNodeRef {
                line: 5,
                lane_id: 5,
                node_ref: 7,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().starts_with("bad.xml:5:"));
}

#[test]
fn one_point_lane() {
    let xml = "<ArgoverseVectorMap>\n<node id=\"0\" x=\"0\" y=\"0\" />\n<way lane_id=\"5\">\n\
               <nd ref=\"0\" />\n</way>\n</ArgoverseVectorMap>\n";
    let e = map_err(xml);
    assert!(
        matches!(
            e,
            Error::ShortLane {
                line: 5,
                lane_id: 5,
                points: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn malformed_xml() {
    let e = map_err(
        "<ArgoverseVectorMap>\n<node id=\"0\" x=\"0\" y=\"0\" />\n<way lane_id=\"1\">\n</node>\n",
    );
    assert!(matches!(e, Error::MapXml { .. }), "{e}");
    let e = map_err(
        "<ArgoverseVectorMap>\n<node id=\"0\" x=\"zero\" y=\"0\" />\n</ArgoverseVectorMap>",
    );
    assert!(matches!(e, Error::MapXml { line: 2, .. }), "{e}");
    let e = map_err(
        "<ArgoverseVectorMap>\n<way lane_id=\"1\">\n<tag k=\"turn_direction\" v=\"UP\" />\n",
    );
    assert!(matches!(e, Error::MapXml { line: 3, .. }), "{e}");
    assert!(matches!(map_err(""), Error::EmptyFile { .. }));
}

// Random edits of scene and map files, taken on through the full graph build, are in
// `tests/robustness.rs`.

// ---------------------------------------------------------------- lane graph (hand-computed)

#[test]
fn hand_lane_graph() {
    use graph_build::graph::lanes::build_lane_graph;
    let map = hand_map();
    let scene = read_scene(&fixtures().join("hand/forecasting/hand.csv")).unwrap();
    let frame = normalize(&scene).unwrap().frame;
    let crop = map.crop(&frame);
    let g = build_lane_graph(&map, &frame, &crop);
    // Lanes 100 (nodes 0, 1), 101 (2, 3), 102 (4, 5), 110 (6), 301 (7, 8).
    assert_eq!(g.num_nodes(), 9);
    assert_eq!(g.lane_of_node, [0, 0, 1, 1, 2, 2, 3, 4, 4]);
    assert_eq!(g.ctr[0], [5.0, 0.0]);
    assert_eq!(g.vec[4], [5.0, 2.0]);
    assert_eq!(g.ctr[5], [26.0, 4.5]);
    assert_eq!(g.turn[4], [1.0, 0.0]);
    assert_eq!(
        (g.control[4], g.intersect[4], g.control[0]),
        (1.0, 1.0, 0.0)
    );
    // pre (u <- v): along lanes, plus 101's and 102's first nodes from 100's last node.
    let pre: Vec<(u32, u32)> = g.pre[0].pairs().collect();
    assert_eq!(pre, [(1, 0), (2, 1), (3, 2), (4, 1), (5, 4), (8, 7)]);
    let suc: Vec<(u32, u32)> = g.suc[0].pairs().collect();
    assert_eq!(suc, [(0, 1), (1, 2), (1, 4), (2, 3), (4, 5), (7, 8)]);
    // Two steps back: 3 <- 1, 5 <- 1, 2 <- 0, 4 <- 0.
    assert_eq!(
        g.pre[1].pairs().collect::<Vec<_>>(),
        [(2, 0), (3, 1), (4, 0), (5, 1)]
    );
    assert_eq!(g.pre.len(), 6);
    assert_eq!(g.pre[5].pairs().count(), 0);

    // A crop with no lane builds an empty graph.
    let empty = build_lane_graph(&map, &frame, &[]);
    assert_eq!(empty.num_nodes(), 0);
    assert!(empty.pre.iter().all(|m| m.pairs().count() == 0));
}
