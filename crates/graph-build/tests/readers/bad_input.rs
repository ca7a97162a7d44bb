//! Bad input.

use super::*;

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
