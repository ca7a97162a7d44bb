//! The synthetic road network: a grid of signalised intersections joined by straight two-way
//! roads with two lanes per direction (right-hand traffic), plus one connector lane for every
//! legal movement through each intersection.
//!
//! Lane 0 of a road is the inner (left) lane and may go straight or turn left; lane 1 is the
//! outer lane and may go straight or turn right. Where a lane has no such exit (grid corners)
//! it may take any exit. Vehicles change between lane 0 and lane 1 along a road.

use rand::Rng;

use crate::map::{LaneRecord, TurnDirection};

/// Lane width, metres.
pub const LANE_WIDTH_M: f64 = 3.5;
/// Lanes per direction on every road.
pub const LANES_PER_DIRECTION: usize = 2;
/// Distance from an intersection centre to where its roads start, metres.
pub const INTERSECTION_RADIUS_M: f64 = 12.0;
/// Longest lane segment along a road, metres.
pub const MAX_SEGMENT_M: f64 = 30.0;
/// Points per lane centerline (Argoverse 1 lanes mostly have 10).
pub const POINTS_PER_LANE: usize = 10;
/// Lane id of the first lane.
const FIRST_LANE_ID: u64 = 1_000_000;

/// A directed road between two intersections.
#[derive(Clone, Debug)]
pub struct Road {
    /// Start of the road's centre line (the median between the two directions), city frame, m.
    pub start: [f64; 2],
    /// Unit direction of travel.
    pub dir: [f64; 2],
    /// Length, metres.
    pub len_m: f64,
    /// The intersection it runs into.
    pub to_node: usize,
    /// Map lane indices of the lane segments, per lane, in travel order.
    pub segments: [Vec<usize>; LANES_PER_DIRECTION],
    /// Arc length at which each segment starts, metres (same for both lanes).
    pub segment_start_m: Vec<f64>,
    /// Connectors leaving the end of this road.
    pub exits: Vec<usize>,
}

impl Road {
    /// The point at arc length `s_m` and lateral lane coordinate `lane` (0.0 = centre of lane 0,
    /// 1.0 = centre of lane 1, fractional during a lane change), city frame, metres.
    pub fn point(&self, s_m: f64, lane: f64) -> [f64; 2] {
        let offset = (lane + 0.5) * LANE_WIDTH_M;
        // The right-hand normal of the direction of travel is (dir.y, -dir.x).
        [
            self.start[0] + self.dir[0] * s_m + self.dir[1] * offset,
            self.start[1] + self.dir[1] * s_m - self.dir[0] * offset,
        ]
    }
}

/// A lane through an intersection from the end of one road lane to the start of another.
#[derive(Clone, Debug)]
pub struct Connector {
    /// Incoming road and lane.
    pub from: (usize, usize),
    /// Outgoing road and lane.
    pub to: (usize, usize),
    /// The movement.
    pub turn: TurnDirection,
    /// Dense polyline, city frame, metres.
    pub points: Vec<[f64; 2]>,
    /// Arc length at each point, metres.
    pub cum_m: Vec<f64>,
    /// The map lane index.
    pub lane: usize,
}

impl Connector {
    /// Length, metres.
    pub fn len_m(&self) -> f64 {
        *self.cum_m.last().expect("a connector has points")
    }

    /// The point at arc length `s_m` (clamped to the connector), city frame, metres.
    pub fn point(&self, s_m: f64) -> [f64; 2] {
        let s = s_m.clamp(0.0, self.len_m());
        let k = self
            .cum_m
            .partition_point(|&c| c < s)
            .clamp(1, self.points.len() - 1);
        let (s0, s1) = (self.cum_m[k - 1], self.cum_m[k]);
        let w = if s1 > s0 { (s - s0) / (s1 - s0) } else { 0.0 };
        let (a, b) = (self.points[k - 1], self.points[k]);
        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
    }
}

/// The whole network: roads and connectors for the traffic model, lanes for the map file.
#[derive(Clone, Debug)]
pub struct RoadNetwork {
    /// Directed roads.
    pub roads: Vec<Road>,
    /// Intersection connectors.
    pub connectors: Vec<Connector>,
    /// Lane segments in the official map layout, ids ascending.
    pub lanes: Vec<LaneRecord>,
}

/// Builds a random grid network: `nx x ny` intersections, 90–140 m apart, placed at a city-frame
/// offset of a few kilometres (as Argoverse city frames are).
pub fn build(rng: &mut impl Rng, nx: usize, ny: usize) -> RoadNetwork {
    let mut xs: Vec<f64> = vec![rng.random_range(1500.0..2500.0)];
    for _ in 1..nx {
        xs.push(xs.last().unwrap() + rng.random_range(90.0..140.0));
    }
    let mut ys: Vec<f64> = vec![rng.random_range(1000.0..2000.0)];
    for _ in 1..ny {
        ys.push(ys.last().unwrap() + rng.random_range(90.0..140.0));
    }
    let node_pos = |n: usize| [xs[n % nx], ys[n / nx]];
    let mut edges = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let n = j * nx + i;
            if i + 1 < nx {
                edges.push((n, n + 1));
                edges.push((n + 1, n));
            }
            if j + 1 < ny {
                edges.push((n, n + nx));
                edges.push((n + nx, n));
            }
        }
    }
    let mut net = RoadNetwork {
        roads: Vec::new(),
        connectors: Vec::new(),
        lanes: Vec::new(),
    };
    for &(a, b) in &edges {
        let (pa, pb) = (node_pos(a), node_pos(b));
        let d = [pb[0] - pa[0], pb[1] - pa[1]];
        let dist = d[0].hypot(d[1]);
        let dir = [d[0] / dist, d[1] / dist];
        let len_m = dist - 2.0 * INTERSECTION_RADIUS_M;
        let pieces = (len_m / MAX_SEGMENT_M).ceil() as usize;
        let mut road = Road {
            start: [
                pa[0] + dir[0] * INTERSECTION_RADIUS_M,
                pa[1] + dir[1] * INTERSECTION_RADIUS_M,
            ],
            dir,
            len_m,
            to_node: b,
            segments: Default::default(),
            segment_start_m: (0..pieces)
                .map(|k| len_m * k as f64 / pieces as f64)
                .collect(),
            exits: Vec::new(),
        };
        for lane in 0..LANES_PER_DIRECTION {
            for k in 0..pieces {
                let (s0, s1) = (
                    len_m * k as f64 / pieces as f64,
                    len_m * (k + 1) as f64 / pieces as f64,
                );
                let centerline = (0..POINTS_PER_LANE)
                    .map(|p| {
                        let s = s0 + (s1 - s0) * p as f64 / (POINTS_PER_LANE - 1) as f64;
                        road.point(s, lane as f64)
                    })
                    .collect();
                road.segments[lane].push(net.lanes.len());
                net.lanes.push(LaneRecord {
                    id: FIRST_LANE_ID + net.lanes.len() as u64,
                    centerline_m: centerline,
                    ..LaneRecord::default()
                });
            }
        }
        // Along-road topology and neighbours (lane 0 is left of lane 1).
        for lane in 0..LANES_PER_DIRECTION {
            for k in 0..pieces {
                let me = road.segments[lane][k];
                if k > 0 {
                    let prev = road.segments[lane][k - 1];
                    let (prev_id, me_id) = (net.lanes[prev].id, net.lanes[me].id);
                    net.lanes[me].predecessors.push(prev_id);
                    net.lanes[prev].successors.push(me_id);
                }
                if lane > 0 {
                    net.lanes[me].left = Some(net.lanes[road.segments[lane - 1][k]].id);
                }
                if lane + 1 < LANES_PER_DIRECTION {
                    net.lanes[me].right = Some(net.lanes[road.segments[lane + 1][k]].id);
                }
            }
        }
        net.roads.push(road);
    }
    add_connectors(&mut net);
    net
}

/// Adds one connector lane per legal movement through each intersection.
fn add_connectors(net: &mut RoadNetwork) {
    for r_in in 0..net.roads.len() {
        let node = net.roads[r_in].to_node;
        let exits: Vec<(usize, TurnDirection)> = (0..net.roads.len())
            .filter(|&r| starts_at(net, r, node))
            .filter_map(|r_out| {
                let turn = movement(net.roads[r_in].dir, net.roads[r_out].dir)?;
                Some((r_out, turn))
            })
            .collect();
        for lane in 0..LANES_PER_DIRECTION {
            let preferred = if lane == 0 {
                TurnDirection::Left
            } else {
                TurnDirection::Right
            };
            let mut allowed: Vec<(usize, TurnDirection)> = exits
                .iter()
                .copied()
                .filter(|&(_, t)| t == TurnDirection::None || t == preferred)
                .collect();
            if allowed.is_empty() {
                allowed = exits.clone();
            }
            for (r_out, turn) in allowed {
                add_connector(net, (r_in, lane), (r_out, lane), turn);
            }
        }
    }
}

/// Whether road `r` leaves intersection `node`.
fn starts_at(net: &RoadNetwork, r: usize, node: usize) -> bool {
    // A road leaves `node` when its twin (the reverse road) runs into it: the roads are created
    // in twin pairs, so road `r ^ 1` is the reverse of road `r`.
    net.roads[r ^ 1].to_node == node
}

/// The movement from a road with direction `a` onto one with direction `b`; `None` for a U-turn.
fn movement(a: [f64; 2], b: [f64; 2]) -> Option<TurnDirection> {
    let cross = a[0] * b[1] - a[1] * b[0];
    let dot = a[0] * b[0] + a[1] * b[1];
    if dot > 0.5 {
        Some(TurnDirection::None)
    } else if dot < -0.5 {
        None
    } else if cross > 0.0 {
        Some(TurnDirection::Left)
    } else {
        Some(TurnDirection::Right)
    }
}

/// A cubic Hermite curve from the end of `from` to the start of `to`, sampled densely for the
/// traffic model and at [`POINTS_PER_LANE`] points for the map.
fn add_connector(
    net: &mut RoadNetwork,
    from: (usize, usize),
    to: (usize, usize),
    turn: TurnDirection,
) {
    let (a, b) = (&net.roads[from.0], &net.roads[to.0]);
    let p0 = a.point(a.len_m, from.1 as f64);
    let p1 = b.point(0.0, to.1 as f64);
    let chord = (p1[0] - p0[0]).hypot(p1[1] - p0[1]);
    let (t0, t1) = (
        [a.dir[0] * chord, a.dir[1] * chord],
        [b.dir[0] * chord, b.dir[1] * chord],
    );
    let curve = |u: f64| {
        let (h00, h10) = (
            2.0 * u.powi(3) - 3.0 * u * u + 1.0,
            u.powi(3) - 2.0 * u * u + u,
        );
        let (h01, h11) = (-2.0 * u.powi(3) + 3.0 * u * u, u.powi(3) - u * u);
        [
            h00 * p0[0] + h10 * t0[0] + h01 * p1[0] + h11 * t1[0],
            h00 * p0[1] + h10 * t0[1] + h01 * p1[1] + h11 * t1[1],
        ]
    };
    let dense: Vec<[f64; 2]> = (0..=60).map(|k| curve(k as f64 / 60.0)).collect();
    let mut cum_m = vec![0.0];
    for w in dense.windows(2) {
        cum_m.push(cum_m.last().unwrap() + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let lane = net.lanes.len();
    let in_lane = *net.roads[from.0].segments[from.1].last().unwrap();
    let out_lane = net.roads[to.0].segments[to.1][0];
    let id = FIRST_LANE_ID + lane as u64;
    let (in_id, out_id) = (net.lanes[in_lane].id, net.lanes[out_lane].id);
    let mut connector = Connector {
        from,
        to,
        turn,
        points: dense,
        cum_m,
        lane,
    };
    let len = connector.len_m();
    net.lanes.push(LaneRecord {
        id,
        centerline_m: (0..POINTS_PER_LANE)
            .map(|k| connector.point(len * k as f64 / (POINTS_PER_LANE - 1) as f64))
            .collect(),
        turn,
        has_traffic_control: true,
        is_intersection: true,
        left: None,
        right: None,
        predecessors: vec![in_id],
        successors: vec![out_id],
    });
    net.lanes[in_lane].successors.push(id);
    net.lanes[out_lane].predecessors.push(id);
    // Keep the map's lists sorted by lane id, as the Argoverse files are.
    net.lanes[in_lane].successors.sort_unstable();
    net.lanes[out_lane].predecessors.sort_unstable();
    connector.points.shrink_to_fit();
    net.roads[from.0].exits.push(net.connectors.len());
    net.connectors.push(connector);
}
