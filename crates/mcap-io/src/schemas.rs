//! Topic names and the JSON schemas of the log's messages (`docs/mcap.md`). Every schema has
//! encoding `jsonschema`, every message encoding `json`; the schemas inline every definition (no
//! `$ref`), so a viewer needs nothing else.

/// Tracked objects, one message per time step.
pub const OBJECTS_TOPIC: &str = "/cooptraj/objects";
/// Cooperative messages (paths and trajectories connected vehicles transmit).
pub const COOP_TOPIC: &str = "/cooptraj/coop";
/// The lane map (or a reference to an Argoverse map file), once at the start.
pub const MAP_TOPIC: &str = "/cooptraj/map";
/// Predictions, written by `cooptraj mcap predict`.
pub const PREDICTIONS_TOPIC: &str = "/cooptraj/predictions";
/// The Foxglove 3D scene, written by `cooptraj mcap predict`.
pub const SCENE_TOPIC: &str = "/cooptraj/scene";

/// Schema names.
pub const OBJECTS_SCHEMA: &str = "cooptraj.TrackedObjects";
/// Schema name of [`COOP_TOPIC`].
pub const COOP_SCHEMA: &str = "cooptraj.CooperativeMessage";
/// Schema name of [`MAP_TOPIC`].
pub const MAP_SCHEMA: &str = "cooptraj.LaneMap";
/// Schema name of [`PREDICTIONS_TOPIC`].
pub const PREDICTIONS_SCHEMA: &str = "cooptraj.Predictions";
/// Schema name of [`SCENE_TOPIC`], exactly Foxglove's.
pub const SCENE_SCHEMA: &str = "foxglove.SceneUpdate";

/// Foxglove's published JSON schema of `foxglove.SceneUpdate` (`schemas/README.md`: source and
/// commit).
pub const SCENE_UPDATE_JSON_SCHEMA: &str = include_str!("../schemas/foxglove.SceneUpdate.json");

/// The `time` object of Foxglove's schemas: seconds and nanoseconds since the epoch.
const TIME: &str = r#"{"type": "object", "title": "time", "required": ["sec", "nsec"], "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}, "additionalProperties": false}"#;

/// A finite coordinate of the city frame, metres.
const COORD: &str = r#"{"type": "number", "minimum": -10000000, "maximum": 10000000}"#;

/// The JSON schema of [`OBJECTS_TOPIC`].
pub fn objects_schema() -> String {
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{OBJECTS_SCHEMA}",
"description": "The tracked objects at one time step, city frame of the map, metres",
"type": "object", "required": ["timestamp", "frame_id", "objects"], "additionalProperties": false,
"properties": {{
  "timestamp": {TIME},
  "frame_id": {{"type": "string", "const": "map", "description": "the city frame of the map message"}},
  "objects": {{"type": "array", "items": {{
    "type": "object", "required": ["id", "type", "x", "y"], "additionalProperties": false,
    "properties": {{
      "id": {{"type": "string", "minLength": 1, "description": "track id"}},
      "type": {{"enum": ["AGENT", "AV", "OTHERS"], "description": "Argoverse object type; one AGENT per step: the actor of interest"}},
      "x": {COORD}, "y": {COORD},
      "heading": {{"type": "number", "description": "radians, counter-clockwise from +x (informative)"}},
      "velocity": {{"type": "number", "minimum": 0, "description": "metres per second (informative)"}}
    }}}}}}
}}}}"#
    )
}

/// The JSON schema of [`COOP_TOPIC`].
pub fn coop_schema() -> String {
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{COOP_SCHEMA}",
"description": "What one connected vehicle transmits: its intended path (no time) or its planned trajectory (times after the message's timestamp)",
"type": "object", "required": ["timestamp", "frame_id", "id", "kind", "points"], "additionalProperties": false,
"properties": {{
  "timestamp": {TIME},
  "frame_id": {{"type": "string", "const": "map"}},
  "id": {{"type": "string", "minLength": 1, "description": "the sender's track id"}},
  "kind": {{"enum": ["path", "trajectory"]}},
  "points": {{"type": "array", "minItems": 1, "maxItems": 4096, "items": {{
    "type": "object", "required": ["x", "y"], "additionalProperties": false,
    "properties": {{
      "t": {{"type": "number", "exclusiveMinimum": 0, "maximum": 10, "description": "seconds after timestamp (trajectory points only; increasing, the last at least 3.0)"}},
      "x": {COORD}, "y": {COORD}
    }}}}}}
}}}}"#
    )
}

/// The JSON schema of [`MAP_TOPIC`].
pub fn map_schema() -> String {
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{MAP_SCHEMA}",
"description": "The lane map: an Argoverse vector map file in the folder given to cooptraj (map_file), or the lane segments themselves (lanes)",
"type": "object", "required": ["city"], "additionalProperties": false,
"properties": {{
  "city": {{"type": "string", "minLength": 1, "description": "Argoverse city code (MIA, PIT, ...)"}},
  "map_file": {{"type": "string", "description": "file name of a pruned_argoverse_<CITY>_<ID>_vector_map.xml"}},
  "lanes": {{"type": "array", "items": {{
    "type": "object", "required": ["id", "centerline"], "additionalProperties": false,
    "properties": {{
      "id": {{"type": "integer", "minimum": 0}},
      "centerline": {{"type": "array", "minItems": 2, "items": {{"type": "array", "prefixItems": [{COORD}, {COORD}], "minItems": 2, "maxItems": 2}}}},
      "turn_direction": {{"enum": ["NONE", "LEFT", "RIGHT"]}},
      "has_traffic_control": {{"type": "boolean"}},
      "is_intersection": {{"type": "boolean"}},
      "left_neighbor": {{"type": "integer", "minimum": 0}},
      "right_neighbor": {{"type": "integer", "minimum": 0}},
      "predecessors": {{"type": "array", "items": {{"type": "integer", "minimum": 0}}}},
      "successors": {{"type": "array", "items": {{"type": "integer", "minimum": 0}}}}
    }}}}}}
}}}}"#
    )
}

/// The JSON schema of [`PREDICTIONS_TOPIC`].
pub fn predictions_schema() -> String {
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{PREDICTIONS_SCHEMA}",
"description": "Every actor's predicted modes at one time step, city frame, metres",
"type": "object", "required": ["timestamp", "frame_id", "aoi", "actors"], "additionalProperties": false,
"properties": {{
  "timestamp": {TIME},
  "frame_id": {{"type": "string", "const": "map"}},
  "aoi": {{"type": "string", "description": "track id of the actor of interest whose frame the graph used"}},
  "actors": {{"type": "array", "items": {{
    "type": "object", "required": ["id", "modes"], "additionalProperties": false,
    "properties": {{
      "id": {{"type": "string"}},
      "modes": {{"type": "array", "items": {{
        "type": "object", "required": ["probability", "points"], "additionalProperties": false,
        "properties": {{
          "probability": {{"type": "number", "minimum": 0, "maximum": 1}},
          "points": {{"type": "array", "items": {{
            "type": "object", "required": ["timestamp", "x", "y"], "additionalProperties": false,
            "properties": {{"timestamp": {TIME}, "x": {{"type": "number"}}, "y": {{"type": "number"}}}}}}}}
        }}}}}}
    }}}}}}
}}}}"#
    )
}
