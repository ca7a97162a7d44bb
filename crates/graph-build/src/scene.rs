//! The scene model: tracks with typed ids and per-step positions in the city frame.
//!
//! A [`Scene`] is plain data laid out as a struct of arrays: per track an id and an object type,
//! and per (track, step) a position and an "observed" flag, row-major with `num_steps` columns.
//! Track 0 is always the AGENT, the actor of interest (AOI).

use std::fmt;

/// The step that is "now" in every Argoverse scene (0-based): the last history step.
pub const NOW_STEP: usize = 19;
/// Number of history steps, T_h (steps 0..=19).
pub const HISTORY_STEPS: usize = 20;
/// Number of future steps, H (steps 20..=49).
pub const FUTURE_STEPS: usize = 30;
/// Steps in a full train/val scene, T = T_h + H.
pub const TOTAL_STEPS: usize = HISTORY_STEPS + FUTURE_STEPS;
/// Largest accepted absolute value of a city-frame coordinate, metres (10,000 km; Argoverse city
/// coordinates are below 10 km). The readers reject larger values, so every local-frame value
/// (a difference of two such coordinates, rotated) is far inside the f32 range.
pub const MAX_ABS_COORD_M: f64 = 1e7;

/// Argoverse 1 `OBJECT_TYPE`.
///
/// The derived order (`Agent < Av < Others`) is the order of the CSV strings, which is what the
/// actor order of SPEC section 1 sorts by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ObjectType {
    /// The actor of interest.
    Agent,
    /// The autonomous vehicle that recorded the scene.
    Av,
    /// Every other tracked object.
    Others,
}

impl ObjectType {
    /// The CSV spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectType::Agent => "AGENT",
            ObjectType::Av => "AV",
            ObjectType::Others => "OTHERS",
        }
    }

    /// Parses the CSV spelling; `None` for anything else.
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "AGENT" => Some(ObjectType::Agent),
            "AV" => Some(ObjectType::Av),
            "OTHERS" => Some(ObjectType::Others),
            _ => None,
        }
    }
}

impl fmt::Display for ObjectType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A track id as written in the CSV (Argoverse 1 uses UUID-like strings).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TrackId(pub String);

impl fmt::Display for TrackId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// A city code: `PIT`, `MIA`, or the code of a synthetic map. It pairs a scene with its map file
/// `pruned_argoverse_<CITY>_<ID>_vector_map.xml`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct City(pub String);

impl fmt::Display for City {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// One forecasting scene in the city frame.
///
/// Invariants (upheld by the readers): track 0 is the only AGENT track and is observed at
/// [`NOW_STEP`]; `20 <= num_steps() <= 50`; `xy_m` and `observed` have
/// `num_tracks() * num_steps()` entries; unobserved cells hold `[0.0, 0.0]`; every observed
/// position is finite with `|x|, |y| <= MAX_ABS_COORD_M` (graph building checks this again and
/// names the scene if a hand-made scene breaks it).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Scene name (the CSV file stem, e.g. `"2645"`).
    pub name: String,
    /// City of every row.
    pub city: City,
    /// Unique timestamps in seconds, ascending; step `k` is `timestamps_s[k]`.
    pub timestamps_s: Vec<f64>,
    /// Track ids; index 0 is the AGENT, the rest sorted by (TRACK_ID, OBJECT_TYPE).
    pub track_ids: Vec<TrackId>,
    /// Object type per track.
    pub object_types: Vec<ObjectType>,
    /// Positions, city frame, metres, row-major `[track][step]`.
    pub xy_m: Vec<[f64; 2]>,
    /// Whether the track has a row at that step, row-major `[track][step]`.
    pub observed: Vec<bool>,
}

impl Scene {
    /// Number of tracks (the AGENT included).
    pub fn num_tracks(&self) -> usize {
        self.track_ids.len()
    }

    /// Number of steps: 50 for train/val scenes, 20 for test scenes.
    pub fn num_steps(&self) -> usize {
        self.timestamps_s.len()
    }

    /// The city-frame position of `track` at `step`, if observed.
    ///
    /// Precondition: `track < num_tracks()` and `step < num_steps()`.
    pub fn position(&self, track: usize, step: usize) -> Option<[f64; 2]> {
        let k = track * self.num_steps() + step;
        self.observed[k].then(|| self.xy_m[k])
    }

    /// Number of observed rows (the CSV's data rows).
    pub fn num_rows(&self) -> usize {
        self.observed.iter().filter(|&&o| o).count()
    }
}
