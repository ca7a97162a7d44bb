//! The messages of the log as Rust types (serde, JSON), one per schema of [`crate::schemas`].

use serde::{Deserialize, Serialize};

/// Seconds and nanoseconds since the epoch (Foxglove's `time`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds, `< 1e9`.
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds since the epoch.
    pub fn from_nanos(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch.
    pub fn nanos(self) -> u64 {
        self.sec * 1_000_000_000 + self.nsec as u64
    }

    /// Seconds since the epoch, f64.
    pub fn seconds(self) -> f64 {
        self.sec as f64 + self.nsec as f64 * 1e-9
    }
}

/// One tracked object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedObject {
    /// Track id.
    pub id: String,
    /// `AGENT`, `AV` or `OTHERS`.
    #[serde(rename = "type")]
    pub object_type: String,
    /// City frame, metres.
    pub x: f64,
    /// City frame, metres.
    pub y: f64,
    /// Radians (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    /// Metres per second (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<f64>,
}

/// `cooptraj.TrackedObjects`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackedObjects {
    /// The step's time.
    pub timestamp: Time,
    /// Always `map`.
    pub frame_id: String,
    /// The objects seen at this step.
    pub objects: Vec<TrackedObject>,
}

/// One point of a cooperative message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoopPoint {
    /// Seconds after the message's timestamp (trajectory points only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// City frame, metres.
    pub x: f64,
    /// City frame, metres.
    pub y: f64,
}

/// `cooptraj.CooperativeMessage`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoopMessageJson {
    /// When it was sent.
    pub timestamp: Time,
    /// Always `map`.
    pub frame_id: String,
    /// The sender's track id.
    pub id: String,
    /// `path` or `trajectory`.
    pub kind: String,
    /// The points.
    pub points: Vec<CoopPoint>,
}

/// One lane segment of an inline map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneJson {
    /// Argoverse lane id.
    pub id: u64,
    /// City frame, metres; at least two points.
    pub centerline: Vec<[f64; 2]>,
    /// `NONE`, `LEFT` or `RIGHT`.
    #[serde(default)]
    pub turn_direction: Option<String>,
    /// Traffic control.
    #[serde(default)]
    pub has_traffic_control: bool,
    /// In an intersection.
    #[serde(default)]
    pub is_intersection: bool,
    /// Left neighbour lane id.
    #[serde(default)]
    pub left_neighbor: Option<u64>,
    /// Right neighbour lane id.
    #[serde(default)]
    pub right_neighbor: Option<u64>,
    /// Predecessor lane ids.
    #[serde(default)]
    pub predecessors: Vec<u64>,
    /// Successor lane ids.
    #[serde(default)]
    pub successors: Vec<u64>,
}

/// `cooptraj.LaneMap`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneMapJson {
    /// City code.
    pub city: String,
    /// An Argoverse vector map file name, found in the maps folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_file: Option<String>,
    /// Or the lanes themselves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lanes: Option<Vec<LaneJson>>,
}
