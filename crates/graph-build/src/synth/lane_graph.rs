//! [`LaneGraph`]: what a traffic model needs of a [`LaneMap`], computed once per city: arc length
//! along every centreline, the curve speed of every lane, the left and right neighbours that run
//! the same way, and which intersection lanes cross or merge (so that vehicles on them never meet).
//!
//! Any lane map feeds it: the real Argoverse 1 cities as well as the generator's grid maps.

use crate::map::{LaneMap, NO_LANE};

/// Lateral acceleration a driver accepts in a curve, m/s² (comfortable urban driving: 2-3 m/s²,
/// e.g. Xu et al. 2015, "Establishing style-oriented driver models", and AASHTO's side-friction
/// factors of 0.2-0.3 g at 20-40 km/h).
pub const LATERAL_ACCEL_MS2: f64 = 2.5;
/// Curvature at which the curve speed is computed is the largest over windows of this arc
/// length, metres (so one noisy vertex does not set it).
const CURVATURE_WINDOW_M: f64 = 4.0;
/// Two intersection lanes conflict when their centrelines come closer than this, metres (two car
/// widths, 2 x 1.9 m, less a margin).
pub const CONFLICT_DISTANCE_M: f64 = 3.2;
/// A neighbour counts only if its heading at the nearest point is within this of the lane's,
/// radians (30°): Argoverse's neighbours are same-direction lanes, but the derived maps hold a few
/// that are not.
const NEIGHBOUR_HEADING_RAD: f64 = std::f64::consts::FRAC_PI_6;

/// Two lanes whose centrelines cross at more than this angle are junction lanes, radians (30°).
pub const CROSSING_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_6;

/// A lane retracing another the opposite way within this distance is shadowed, metres: two cars
/// passing that close would touch or take each other for an obstacle (the lane band of
/// `lane_traffic` reaches 2.3 m).
pub const SHADOW_DISTANCE_M: f64 = 2.4;

/// The traffic view of one lane map. Lane indices are the map's.
#[derive(Clone, Debug)]
pub struct LaneGraph {
    /// Cumulative arc length at each centreline point, metres, laid out as the map's
    /// `centerline_m` (CSR by `centerline_offsets`).
    pub arc_m: Vec<f64>,
    /// Length of each lane, metres.
    pub len_m: Vec<f64>,
    /// Highest speed in each lane's sharpest curve, m/s: `sqrt(LATERAL_ACCEL_MS2 / curvature)`
    /// (infinite on a straight lane).
    pub curve_speed: Vec<f64>,
    /// Left neighbour running the same way, or [`NO_LANE`].
    pub left: Vec<u32>,
    /// Right neighbour running the same way, or [`NO_LANE`].
    pub right: Vec<u32>,
    /// Lanes no traffic uses: a lane whose middle lies on another, earlier lane running the
    /// opposite way (within [`SHADOW_DISTANCE_M`]); the derived maps hold a few such pairs, on
    /// which vehicles would meet head on.
    pub shadowed: Vec<bool>,
    /// Lanes where traffic must take turns: intersection lanes, and lanes that cross another lane
    /// (at more than [`CROSSING_ANGLE_RAD`]) without the map flagging either as an intersection.
    pub junction: Vec<bool>,
    /// CSR offsets into `conflicts`, one row per lane.
    pub conflict_offsets: Vec<u32>,
    /// For each junction lane, the other junction lanes whose centrelines come within
    /// [`CONFLICT_DISTANCE_M`] of it (crossing or merging), ascending. Lanes that only share their
    /// start (one queue diverging) and a lane's own predecessors and successors (one path) are not
    /// listed: car following keeps those apart.
    pub conflicts: Vec<u32>,
}

impl LaneGraph {
    /// Computes the traffic view of `map`.
    pub fn new(map: &LaneMap) -> Self {
        let n = map.num_lanes();
        let mut arc_m = Vec::with_capacity(map.centerline_m.len());
        let mut len_m = Vec::with_capacity(n);
        let mut curve_speed = Vec::with_capacity(n);
        for lane in 0..n {
            let pts = map.centerline(lane);
            let mut s = 0.0;
            arc_m.push(0.0);
            for w in pts.windows(2) {
                s += dist(w[0], w[1]);
                arc_m.push(s);
            }
            len_m.push(s);
            let kappa = max_curvature(pts, &arc_m[arc_m.len() - pts.len()..]);
            curve_speed.push(if kappa > 1e-6 {
                (LATERAL_ACCEL_MS2 / kappa).sqrt()
            } else {
                f64::INFINITY
            });
        }
        let mut graph = LaneGraph {
            arc_m,
            len_m,
            curve_speed,
            left: Vec::with_capacity(n),
            right: Vec::with_capacity(n),
            shadowed: vec![false; n],
            junction: map.is_intersection.clone(),
            conflict_offsets: vec![0],
            conflicts: Vec::new(),
        };
        for lane in 0..n {
            let keep = |nb: u32| {
                if nb == NO_LANE || nb as usize == lane {
                    return NO_LANE;
                }
                let mid = graph.point(map, lane, graph.len_m[lane] / 2.0, 0.0);
                let (s_nb, _) = graph.project(map, nb as usize, mid);
                let h = graph.heading(map, lane, graph.len_m[lane] / 2.0);
                let h_nb = graph.heading(map, nb as usize, s_nb);
                let cos = h[0] * h_nb[0] + h[1] * h_nb[1];
                if cos >= NEIGHBOUR_HEADING_RAD.cos() {
                    nb
                } else {
                    NO_LANE
                }
            };
            let (l, r) = (keep(map.left[lane]), keep(map.right[lane]));
            graph.left.push(l);
            graph.right.push(r);
        }
        for lane in 0..n {
            graph.shadowed[lane] = graph.retraces_earlier_lane(map, lane);
        }
        for lane in 0..n {
            if !graph.shadowed[lane] && !graph.junction[lane] {
                graph.junction[lane] = graph.crosses_another_lane(map, lane);
            }
        }
        for lane in 0..n {
            if graph.junction[lane] {
                let pts = map.centerline(lane);
                let (mut lo, mut hi) = bounds(pts);
                for k in 0..2 {
                    lo[k] -= CONFLICT_DISTANCE_M;
                    hi[k] += CONFLICT_DISTANCE_M;
                }
                for other in map.lanes_in_box(lo, hi) {
                    let o = other as usize;
                    let linked = map.successors_of(lane).contains(&other)
                        || map.predecessors_of(lane).contains(&other);
                    if o != lane
                        && graph.junction[o]
                        && !linked
                        && !shares_start(map, lane, o)
                        && polylines_within(pts, map.centerline(o), CONFLICT_DISTANCE_M)
                    {
                        graph.conflicts.push(other);
                    }
                }
            }
            graph.conflict_offsets.push(graph.conflicts.len() as u32);
        }
        graph
    }

    /// Whether `lane`'s centreline crosses that of a lane in traffic use (not shadowed, not one of
    /// its predecessors or successors) at more than [`CROSSING_ANGLE_RAD`].
    fn crosses_another_lane(&self, map: &LaneMap, lane: usize) -> bool {
        let pts = map.centerline(lane);
        let (lo, hi) = bounds(pts);
        let linked =
            |o: u32| map.successors_of(lane).contains(&o) || map.predecessors_of(lane).contains(&o);
        map.lanes_in_box(lo, hi).into_iter().any(|o| {
            let ou = o as usize;
            ou != lane
                && !self.shadowed[ou]
                && !linked(o)
                && pts.windows(2).any(|a| {
                    map.centerline(ou)
                        .windows(2)
                        .any(|b| crossing_angle(a[0], a[1], b[0], b[1]) > CROSSING_ANGLE_RAD)
                })
        })
    }

    /// Whether the middle of `lane` lies on a lane of smaller index running the opposite way.
    fn retraces_earlier_lane(&self, map: &LaneMap, lane: usize) -> bool {
        let len = self.len_m[lane];
        let m = self.point(map, lane, len / 2.0, 0.0);
        let h = self.heading(map, lane, len / 2.0);
        let d = SHADOW_DISTANCE_M;
        map.lanes_in_box([m[0] - d, m[1] - d], [m[0] + d, m[1] + d])
            .into_iter()
            .filter(|&o| (o as usize) < lane)
            .any(|o| {
                let o = o as usize;
                let (s_o, off) = self.project(map, o, m);
                let h_o = self.heading(map, o, s_o);
                off.abs() < d && h[0] * h_o[0] + h[1] * h_o[1] < -0.9
            })
    }

    /// The lanes that conflict with `lane` (empty unless it is an intersection lane).
    pub fn conflicts_of(&self, lane: usize) -> &[u32] {
        let (a, b) = (self.conflict_offsets[lane], self.conflict_offsets[lane + 1]);
        &self.conflicts[a as usize..b as usize]
    }

    /// The point at arc length `s_m` along `lane`, moved `offset_m` to the left of the
    /// centreline (negative: right). Beyond either end the end segment is extended.
    pub fn point(&self, map: &LaneMap, lane: usize, s_m: f64, offset_m: f64) -> [f64; 2] {
        let pts = map.centerline(lane);
        let arc = self.arc(map, lane);
        let k = segment_at(arc, s_m);
        let (a, b) = (pts[k], pts[k + 1]);
        let seg = (arc[k + 1] - arc[k]).max(1e-9);
        let t = (s_m - arc[k]) / seg;
        let h = [(b[0] - a[0]) / seg, (b[1] - a[1]) / seg];
        [
            a[0] + (b[0] - a[0]) * t - h[1] * offset_m,
            a[1] + (b[1] - a[1]) * t + h[0] * offset_m,
        ]
    }

    /// The unit direction of `lane` at arc length `s_m`.
    pub fn heading(&self, map: &LaneMap, lane: usize, s_m: f64) -> [f64; 2] {
        let pts = map.centerline(lane);
        let arc = self.arc(map, lane);
        let k = segment_at(arc, s_m);
        let seg = (arc[k + 1] - arc[k]).max(1e-9);
        [
            (pts[k + 1][0] - pts[k][0]) / seg,
            (pts[k + 1][1] - pts[k][1]) / seg,
        ]
    }

    /// The arc length of the point of `lane`'s centreline nearest `p` (clamped to the lane) and
    /// `p`'s signed distance to the left of it, metres.
    pub fn project(&self, map: &LaneMap, lane: usize, p: [f64; 2]) -> (f64, f64) {
        let pts = map.centerline(lane);
        let arc = self.arc(map, lane);
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for k in 0..pts.len() - 1 {
            let (a, b) = (pts[k], pts[k + 1]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len2 = (d[0] * d[0] + d[1] * d[1]).max(1e-18);
            let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0);
            let q = [a[0] + d[0] * t, a[1] + d[1] * t];
            let e = dist(p, q);
            if e < best.0 {
                let cross = d[0] * (p[1] - a[1]) - d[1] * (p[0] - a[0]);
                best = (e, arc[k] + t * (arc[k + 1] - arc[k]), e.copysign(cross));
            }
        }
        (best.1, best.2)
    }

    /// Distance from `p` to `lane`'s centreline, metres.
    pub fn distance_to(&self, map: &LaneMap, lane: usize, p: [f64; 2]) -> f64 {
        self.project(map, lane, p).1.abs()
    }

    fn arc<'a>(&'a self, map: &LaneMap, lane: usize) -> &'a [f64] {
        let (a, b) = (
            map.centerline_offsets[lane],
            map.centerline_offsets[lane + 1],
        );
        &self.arc_m[a as usize..b as usize]
    }
}

/// Euclidean distance, metres.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The segment `k` (points `k`, `k + 1`) holding arc length `s`; the first or last beyond the ends.
fn segment_at(arc: &[f64], s: f64) -> usize {
    let last = arc.len() - 2;
    arc[1..=last].partition_point(|&x| x <= s).min(last)
}

/// The largest curvature of a polyline, 1/m: the heading change over each window of at least
/// [`CURVATURE_WINDOW_M`] of arc, divided by its length (a lane shorter than that: its whole
/// heading change over the window).
fn max_curvature(pts: &[[f64; 2]], arc: &[f64]) -> f64 {
    // Segments of zero length have no heading: leave them out.
    let segs: Vec<usize> = (0..pts.len() - 1)
        .filter(|&k| arc[k + 1] > arc[k])
        .collect();
    let heading = |k: usize| (pts[k + 1][1] - pts[k][1]).atan2(pts[k + 1][0] - pts[k][0]);
    let turn = |i: usize, j: usize| {
        let dh = heading(j) - heading(i);
        ((dh + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI).abs()
    };
    let mut best: f64 = 0.0;
    let mut any_window = false;
    for (a, &i) in segs.iter().enumerate() {
        for &j in &segs[a + 1..] {
            // Heading change between segment i and segment j, over the arc between their middles.
            let span = (arc[j] + arc[j + 1] - arc[i] - arc[i + 1]) / 2.0;
            if span >= CURVATURE_WINDOW_M {
                best = best.max(turn(i, j) / span);
                any_window = true;
                break;
            }
        }
    }
    // A lane too short for one window: its whole heading change over its whole length.
    if !any_window && segs.len() >= 2 {
        let (i, j) = (segs[0], segs[segs.len() - 1]);
        // Over at least the window: a kink in a short lane is not a tight curve.
        let span = ((arc[j] + arc[j + 1] - arc[i] - arc[i + 1]) / 2.0).max(CURVATURE_WINDOW_M);
        best = turn(i, j) / span;
    }
    best
}

fn bounds(pts: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Whether two lanes start at the same point (within 0.5 m): one queue diverging.
fn shares_start(map: &LaneMap, a: usize, b: usize) -> bool {
    dist(map.centerline(a)[0], map.centerline(b)[0]) < 0.5
}

/// Whether two polylines come within `d` metres of each other (segment to segment).
fn polylines_within(a: &[[f64; 2]], b: &[[f64; 2]], d: f64) -> bool {
    a.windows(2).any(|s| {
        b.windows(2)
            .any(|t| segment_distance(s[0], s[1], t[0], t[1]) < d)
    })
}

/// The angle between segments `p0 p1` and `q0 q1` if they cross properly (each pair of ends on
/// both sides of the other), radians in [0, pi/2]; 0 if they do not cross.
fn crossing_angle(p0: [f64; 2], p1: [f64; 2], q0: [f64; 2], q1: [f64; 2]) -> f64 {
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let crosses = orient(q0, q1, p0) * orient(q0, q1, p1) < 0.0
        && orient(p0, p1, q0) * orient(p0, p1, q1) < 0.0;
    if !crosses {
        return 0.0;
    }
    let (u, w) = (
        [p1[0] - p0[0], p1[1] - p0[1]],
        [q1[0] - q0[0], q1[1] - q0[1]],
    );
    let cos = (u[0] * w[0] + u[1] * w[1]).abs() / ((u[0].hypot(u[1])) * (w[0].hypot(w[1])));
    cos.clamp(0.0, 1.0).acos()
}

/// Distance between segments `p0 p1` and `q0 q1`, metres.
fn segment_distance(p0: [f64; 2], p1: [f64; 2], q0: [f64; 2], q1: [f64; 2]) -> f64 {
    let orient = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let (d1, d2) = (orient(q0, q1, p0), orient(q0, q1, p1));
    let (d3, d4) = (orient(p0, p1, q0), orient(p0, p1, q1));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    point_segment(p0, q0, q1)
        .min(point_segment(p1, q0, q1))
        .min(point_segment(q0, p0, p1))
        .min(point_segment(q1, p0, p1))
}

/// Distance from `p` to segment `a b`, metres.
pub fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [a[0] + d[0] * t, a[1] + d[1] * t])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{LaneRecord, TurnDirection};
    use crate::scene::City;

    fn lane(id: u64, pts: Vec<[f64; 2]>, intersection: bool) -> LaneRecord {
        LaneRecord {
            id,
            centerline_m: pts,
            turn: TurnDirection::None,
            is_intersection: intersection,
            ..LaneRecord::default()
        }
    }

    #[test]
    fn arc_point_heading_and_projection_on_a_bent_lane() {
        // An L: 10 m east, then 10 m north.
        let map = LaneMap::from_lanes(
            City("T".into()),
            "t".into(),
            &[lane(1, vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], false)],
        );
        let g = LaneGraph::new(&map);
        assert_eq!(g.len_m, vec![20.0]);
        assert_eq!(g.point(&map, 0, 5.0, 0.0), [5.0, 0.0]);
        assert_eq!(
            g.point(&map, 0, 5.0, 1.0),
            [5.0, 1.0],
            "left of east is north"
        );
        assert_eq!(
            g.point(&map, 0, 15.0, 1.0),
            [9.0, 5.0],
            "left of north is west"
        );
        assert_eq!(
            g.point(&map, 0, 22.0, 0.0),
            [10.0, 12.0],
            "extended past the end"
        );
        assert_eq!(g.heading(&map, 0, 12.0), [0.0, 1.0]);
        assert_eq!(g.project(&map, 0, [4.0, -2.0]), (4.0, -2.0));
        assert_eq!(g.project(&map, 0, [12.0, 5.0]), (15.0, -2.0));
        // A right angle over 10 m of arc between segment middles: pi/2 / 10 per metre.
        let kappa = std::f64::consts::FRAC_PI_2 / 10.0;
        assert!((g.curve_speed[0] - (LATERAL_ACCEL_MS2 / kappa).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn crossing_and_merging_lanes_conflict_diverging_ones_do_not() {
        let lanes = [
            lane(1, vec![[0.0, 0.0], [20.0, 0.0]], true), // west to east
            lane(2, vec![[10.0, -10.0], [10.0, 10.0]], true), // crosses 1
            lane(3, vec![[0.0, 0.0], [20.0, 8.0]], true), // diverges from 1
            lane(4, vec![[0.0, 30.0], [20.0, 30.0]], true), // far away
            lane(5, vec![[5.0, -10.0], [19.0, 0.0]], true), // merges into 1's end
            lane(6, vec![[0.0, 60.0], [20.0, 80.0]], false), // not an intersection lane
        ];
        let map = LaneMap::from_lanes(City("T".into()), "t".into(), &lanes);
        let g = LaneGraph::new(&map);
        assert_eq!(g.conflicts_of(0), &[1, 4]);
        assert_eq!(g.conflicts_of(1), &[0, 2, 4]);
        assert_eq!(g.conflicts_of(2), &[1]);
        assert!(g.conflicts_of(3).is_empty());
        assert!(g.conflicts_of(5).is_empty());
    }

    #[test]
    fn lanes_crossing_outside_intersections_become_junction_lanes() {
        let lanes = [
            lane(1, vec![[0.0, 0.0], [20.0, 0.0]], false),
            lane(2, vec![[10.0, -10.0], [10.0, 10.0]], false), // crosses 1 at 90°
            lane(3, vec![[0.0, 5.0], [20.0, 7.0]], false),     // crosses 2, not 1
            lane(4, vec![[0.0, 30.0], [20.0, 30.0]], false),   // alone
            lane(5, vec![[0.0, 40.0], [20.0, 41.0]], false),   // crosses 6 at under 30°
            lane(6, vec![[0.0, 41.0], [20.0, 40.0]], false),
        ];
        let map = LaneMap::from_lanes(City("T".into()), "t".into(), &lanes);
        let g = LaneGraph::new(&map);
        assert_eq!(g.junction, [true, true, true, false, false, false]);
        assert_eq!(g.conflicts_of(0), &[1]);
        assert_eq!(g.conflicts_of(1), &[0, 2]);
        assert!(g.conflicts_of(3).is_empty());
    }

    #[test]
    fn a_lane_retracing_another_the_other_way_is_shadowed() {
        let lanes = [
            lane(1, vec![[0.0, 0.0], [20.0, 0.0]], false),
            lane(2, vec![[20.0, 1.5], [0.0, 1.5]], false), // 1.5 m away, the other way
            lane(3, vec![[20.0, -3.5], [0.0, -3.5]], false), // 3.5 m away: a real opposite lane
        ];
        let map = LaneMap::from_lanes(City("T".into()), "t".into(), &lanes);
        let g = LaneGraph::new(&map);
        assert_eq!(g.shadowed, [false, true, false]);
    }

    #[test]
    fn an_opposite_neighbour_is_dropped() {
        let mut a = lane(1, vec![[0.0, 0.0], [20.0, 0.0]], false);
        let mut b = lane(2, vec![[20.0, 3.8], [0.0, 3.8]], false);
        let mut c = lane(3, vec![[0.0, -3.8], [20.0, -3.8]], false);
        a.left = Some(2);
        a.right = Some(3);
        b.left = Some(1);
        c.left = Some(1);
        let map = LaneMap::from_lanes(City("T".into()), "t".into(), &[a, b, c]);
        let g = LaneGraph::new(&map);
        assert_eq!((g.left[0], g.right[0]), (NO_LANE, 2));
        assert_eq!(g.left[2], 0);
        assert_eq!(g.left[1], NO_LANE);
    }
}
