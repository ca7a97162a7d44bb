//! Traffic on a [`LaneGraph`]: vehicles drive routes through real successors with the IDM
//! ([`super::idm`]), choose a successor at random at every branch, slow for curves, change lanes
//! to same-direction neighbours when the gap allows ([`super::gap_acceptance`]), stop before
//! intersections for random durations, and enter an intersection only when no vehicle holds a
//! crossing or merging lane of it. Everything advances at 10 Hz.
//!
//! Distributions and their sources:
//! - desired speed: normal, mean 12.5 m/s, sd 3.5 m/s, clamped to [3, 25] m/s (US urban speed
//!   limits are 25-45 mph, 11-20 m/s; free-flow speeds spread about 15 % around the limit, FHWA
//!   "Speed Concepts", 2009); a few vehicles above 20 m/s;
//! - curve speed: the lane's `sqrt(a_lat / curvature)` with a_lat = 2.5 m/s²
//!   ([`super::lane_graph::LATERAL_ACCEL_MS2`]), anticipated at the comfortable deceleration;
//! - stops before an intersection (the maps carry no signals): no stop (probability 0.55: a
//!   priority road or a green light), a stop-sign stop of 1-3 s (0.20), or the rest of a red
//!   light, 2-30 s (0.25; signal cycles of 60-120 s hold red for 20-60 s, FHWA "Signal Timing
//!   Manual", 2008, and a vehicle arriving at random waits half of it on average);
//! - discretionary lane changes: 0.002 per step, 0.03 per step behind a leader within 40 m slower
//!   than the desired speed by more than 3 m/s, never within a change's length plus the stopping
//!   approach of the next junction; a change lasts 3-5 s (NHTSA lane-change studies report
//!   4-6 s on average, Lee et al. 2004);
//! - hard brakes: 0.0015 per step, 3-6 m/s² for 1-2.5 s.

use rand::Rng;

use super::gap_acceptance::{accepts, Neighbour};
use super::gaussian::normal;
use super::idm::{
    idm, IDM_ACCEL, IDM_DECEL, IDM_HEADWAY_S, IDM_JAM_GAP_M, MAX_DECEL, VEHICLE_LENGTH_M,
};
use super::lane_graph::LaneGraph;
use crate::map::{LaneMap, NO_LANE};

/// Simulation step, seconds (10 Hz).
pub const DT_S: f64 = 0.1;
/// The route ahead a vehicle keeps chosen, metres.
const ROUTE_AHEAD_M: f64 = 100.0;
/// A vehicle on another lane merging into the route counts as a leader within this distance of
/// the merge, metres.
const MERGE_HORIZON_M: f64 = 40.0;
/// Car following and junctions are looked for this far ahead, metres.
const LOOK_AHEAD_M: f64 = 100.0;
/// Vehicle width, metres (a mid-size car, 1.8-1.9 m).
pub const VEHICLE_WIDTH_M: f64 = 1.9;
/// Lateral half-width of the band ahead of a vehicle in which it sees any part of another
/// whatever their lanes, metres (half its width plus a margin of 0.4 m).
const CORRIDOR_HALF_WIDTH_M: f64 = 1.35;
/// The band looks this far ahead for vehicles heading the same way (within 75°) or oncoming
/// (beyond 120°), metres.
const CORRIDOR_AHEAD_M: f64 = 25.0;
/// ... and this far for crossing ones, metres.
const CROSSING_AHEAD_M: f64 = 12.0;
/// Lane-change duration range, seconds.
const LANE_CHANGE_S: (f64, f64) = (3.0, 5.0);
/// Speed below which no lane change starts, m/s.
const LANE_CHANGE_MIN_SPEED: f64 = 3.0;
/// Room the target lane must leave ahead of the vehicle for a change to start, metres.
const LANE_CHANGE_ROOM_M: f64 = 20.0;
/// Per-step probability of a discretionary lane change, and behind a slow leader.
const LANE_CHANGE_P: (f64, f64) = (0.002, 0.03);
/// Per-step probability of a hard brake.
const BRAKE_P: f64 = 0.0015;
/// Highest speed any vehicle reaches, m/s (the desired speed's upper clamp).
pub const MAX_SPEED: f64 = 25.0;
/// Extra distance beyond [`approach_m`] at which a vehicle decides whether it stops and starts
/// to see the stop line of a junction it does not hold, metres.
const DECISION_MARGIN_M: f64 = 10.0;

/// The distance before a junction at which a vehicle at speed `v` asks to enter it, metres: the
/// IDM's desired gap to a standing obstacle at that speed plus 15 m (at most 90 m), so that a
/// vehicle let through at once brakes for the stop line only for the [`DECISION_MARGIN_M`] it
/// sees it first (about 0.5 m/s² at 12 m/s).
fn approach_m(v: f64) -> f64 {
    let s_star = IDM_JAM_GAP_M + v * IDM_HEADWAY_S + v * v / (2.0 * (IDM_ACCEL * IDM_DECEL).sqrt());
    (s_star + 15.0).min(LOOK_AHEAD_M - DECISION_MARGIN_M)
}

/// A vehicle's stop before the intersection it approaches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// No decision yet for the next intersection.
    Undecided,
    /// Drives through (once it may enter).
    Through,
    /// Will stop at the entry for this long once stopped, seconds.
    Stopping(f64),
    /// Has stopped and waited; may go once it may enter.
    Waited,
}

/// One vehicle on the lane graph.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// Current lane (during a lane change: the lane changed to).
    pub lane: u32,
    /// Arc length along `lane`, metres.
    pub s_m: f64,
    /// Lateral offset to the left of the lane's centreline, metres (non-zero during a lane change).
    pub offset_m: f64,
    /// Offset at the start of the current lane change, metres.
    offset0_m: f64,
    /// The lane change under way: its duration (seconds) and progress, 0..1.
    change: Option<(f64, f64)>,
    /// The lanes after `lane`, in driving order.
    pub route: Vec<u32>,
    /// Speed, m/s.
    pub v: f64,
    /// Acceleration of the last step, m/s².
    pub a: f64,
    /// Desired speed, m/s (0: a vehicle standing in its lane throughout).
    pub v_desired: f64,
    /// Remaining hard-braking time, seconds, and its deceleration, m/s².
    braking: (f64, f64),
    /// The stop at the next intersection entry.
    stop: Stop,
    /// The junction lanes it holds (the one it is on and those ahead it was let into), empty when
    /// it holds none; let go once its tail has left the last of them.
    pub held: Vec<u32>,
    /// Steps spent waiting for an intersection (orders the requests).
    waiting_steps: u32,
    /// Whether it is still on the map (false once it drove off a lane without successors).
    pub alive: bool,
}

impl Vehicle {
    /// Whether it is changing lanes.
    pub fn changing_lanes(&self) -> bool {
        self.change.is_some()
    }
}

/// Everything a step reads: the map and its traffic view.
#[derive(Clone, Copy)]
pub struct Road<'a> {
    /// The lane map.
    pub map: &'a LaneMap,
    /// Its traffic view.
    pub graph: &'a LaneGraph,
}

impl Road<'_> {
    /// Position of a vehicle, city frame, metres.
    pub fn position(&self, v: &Vehicle) -> [f64; 2] {
        self.graph
            .point(self.map, v.lane as usize, v.s_m, v.offset_m)
    }

    /// Heading of a vehicle's lane at its position, unit vector.
    pub fn heading(&self, v: &Vehicle) -> [f64; 2] {
        self.graph.heading(self.map, v.lane as usize, v.s_m)
    }

    fn len(&self, lane: u32) -> f64 {
        self.graph.len_m[lane as usize]
    }

    /// Whether `lane` is a junction lane ([`LaneGraph::junction`]): traffic takes turns there.
    fn is_intersection(&self, lane: u32) -> bool {
        self.graph.junction[lane as usize]
    }
}

/// A new vehicle at `s_m` on `lane`, with a random route ahead.
pub fn place(
    road: Road,
    (lane, s_m): (u32, f64),
    (v, v_desired): (f64, f64),
    rng: &mut impl Rng,
) -> Vehicle {
    let mut vehicle = Vehicle {
        lane,
        s_m,
        offset_m: 0.0,
        offset0_m: 0.0,
        change: None,
        route: Vec::new(),
        v,
        a: 0.0,
        v_desired,
        braking: (0.0, 0.0),
        stop: Stop::Undecided,
        held: Vec::new(),
        waiting_steps: 0,
        alive: true,
    };
    extend_route(road, &mut vehicle, rng);
    vehicle
}

/// A desired speed drawn from the module's distribution, m/s.
pub fn desired_speed(rng: &mut impl Rng) -> f64 {
    (12.5 + 3.5 * normal(rng)).clamp(3.0, MAX_SPEED)
}

/// Chooses successors at random until the route covers [`ROUTE_AHEAD_M`] past the vehicle (or
/// ends at a lane without successors).
fn extend_route(road: Road, v: &mut Vehicle, rng: &mut impl Rng) {
    let mut ahead = road.len(v.lane) - v.s_m + v.route.iter().map(|&l| road.len(l)).sum::<f64>();
    while ahead < ROUTE_AHEAD_M {
        let last = *v.route.last().unwrap_or(&v.lane);
        let next: Vec<u32> = road
            .map
            .successors_of(last as usize)
            .iter()
            .copied()
            .filter(|&l| !road.graph.shadowed[l as usize])
            .collect();
        if next.is_empty() {
            return;
        }
        let lane = next[rng.random_range(0..next.len())];
        ahead += road.len(lane);
        v.route.push(lane);
    }
}

/// The distance from a vehicle to the start of the first junction lane of its route (within
/// [`LOOK_AHEAD_M`]), if it is not on one now, and that lane's position in the route.
fn next_intersection(road: Road, v: &Vehicle) -> Option<(f64, usize)> {
    if road.is_intersection(v.lane) {
        return None;
    }
    let mut d = road.len(v.lane) - v.s_m;
    for (k, &lane) in v.route.iter().enumerate() {
        if road.is_intersection(lane) {
            return Some((d, k));
        }
        d += road.len(lane);
        if d > LOOK_AHEAD_M {
            return None;
        }
    }
    None
}

/// The junction lanes a vehicle holds, or would hold: the one it is on and the run of junction
/// lanes after it, or, before a junction, the run of junction lanes it starts.
fn held_lanes<'a>(road: Road<'a>, v: &'a Vehicle) -> impl Iterator<Item = u32> + 'a {
    let (first, from) = if road.is_intersection(v.lane) {
        (Some(v.lane), 0)
    } else {
        match next_intersection(road, v) {
            Some((_, k)) => (None, k),
            None => (None, v.route.len()),
        }
    };
    first.into_iter().chain(
        v.route[from..]
            .iter()
            .copied()
            .take_while(move |&l| road.is_intersection(l)),
    )
}

/// Whether any of `lanes` conflicts with any lane in `held`.
fn conflicts(road: Road, lanes: &[u32], held: impl Iterator<Item = u32>) -> bool {
    held.into_iter().any(|h| {
        lanes.iter().any(|&l| {
            road.graph
                .conflicts_of(l as usize)
                .binary_search(&h)
                .is_ok()
        })
    })
}

/// Whether vehicle `v` could hold its junction lanes now, given the lanes the others hold.
pub fn may_hold(road: Road, v: &Vehicle, others: &[Vehicle]) -> bool {
    let mine: Vec<u32> = held_lanes(road, v).collect();
    others
        .iter()
        .filter(|o| o.alive && !o.held.is_empty())
        .all(|o| !conflicts(road, &mine, o.held.iter().copied()))
}

/// Lets `v` hold the junction lanes it is on and about to enter (a vehicle placed inside a
/// junction, or granted its request).
pub fn hold(road: Road, v: &mut Vehicle) {
    let lanes: Vec<u32> = held_lanes(road, v).collect();
    for l in lanes {
        if !v.held.contains(&l) {
            v.held.push(l);
        }
    }
}

/// Whether `v` holds the junction lanes it is about to enter.
fn holds_next(road: Road, v: &Vehicle) -> bool {
    match next_intersection(road, v) {
        Some((_, k)) => v.held.contains(&v.route[k]),
        None => true,
    }
}

/// Vehicles per lane, sorted by arc length: `(s, index)`.
type Occupancy = std::collections::HashMap<u32, Vec<(f64, usize)>, foldhash::fast::FixedState>;

/// Every vehicle's position and heading, and their indices sorted by x (then index).
fn bodies(road: Road, vehicles: &[Vehicle]) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<usize>) {
    let pos: Vec<[f64; 2]> = vehicles.iter().map(|v| road.position(v)).collect();
    let head: Vec<[f64; 2]> = vehicles.iter().map(|v| road.heading(v)).collect();
    let mut by_x: Vec<usize> = (0..vehicles.len()).collect();
    by_x.sort_by(|&a, &b| pos[a][0].total_cmp(&pos[b][0]).then(a.cmp(&b)));
    (pos, head, by_x)
}

/// Every vehicle's route, copied (the step changes the vehicles while it reads them).
fn routes_of(vehicles: &[Vehicle]) -> Vec<Vec<u32>> {
    vehicles.iter().map(|v| v.route.clone()).collect()
}

fn occupancy(vehicles: &[Vehicle]) -> Occupancy {
    let mut occ: Occupancy = Occupancy::with_hasher(foldhash::fast::FixedState::with_seed(0));
    for (k, v) in vehicles.iter().enumerate().filter(|(_, v)| v.alive) {
        occ.entry(v.lane).or_default().push((v.s_m, k));
    }
    for list in occ.values_mut() {
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }
    occ
}

/// The nearest vehicle ahead of arc length `s` on `lane` and then along `route`, within
/// [`LOOK_AHEAD_M`]: (centre distance, its index). A vehicle on another lane merging into a lane
/// of the route counts when it is nearer the merge: it goes first, at the distance between the
/// two distances to the merge.
fn leader_along(
    road: Road,
    (occ, routes): (&Occupancy, &[Vec<u32>]),
    (lane, s, me): (u32, f64, usize),
    route: &[u32],
) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    let mut consider = |gap: f64, k: usize| {
        if k != me && gap >= 0.0 && best.is_none_or(|(g, j)| gap < g || (gap == g && k < j)) {
            best = Some((gap, k));
        }
    };
    let mut base = -s;
    let mut previous = None;
    for &l in std::iter::once(&lane).chain(route) {
        if base > LOOK_AHEAD_M {
            break;
        }
        if let (Some(prev), true) = (previous, base <= MERGE_HORIZON_M) {
            // `base` is the distance to the start of `l`: vehicles routed into it from another
            // predecessor, nearer that start, go first; their gap is at least a car and the jam
            // distance, so that a near tie does not read as a collision.
            for &p in road.map.predecessors_of(l as usize) {
                if p == prev || p == lane {
                    continue;
                }
                if let Some(list) = occ.get(&p) {
                    for &(so, k) in list {
                        let to_merge = road.len(p) - so;
                        let routed = routes[k].first() == Some(&l);
                        if routed && (to_merge < base || (to_merge == base && k < me)) {
                            consider((base - to_merge).max(VEHICLE_LENGTH_M + IDM_JAM_GAP_M), k);
                        }
                    }
                }
            }
        }
        if let Some(list) = occ.get(&l) {
            let from = if l == lane { s } else { f64::NEG_INFINITY };
            if let Some(&(s_other, k)) = list
                .iter()
                .find(|&&(so, k)| k != me && (so > from || (so == from && k > me && l == lane)))
            {
                consider(base + s_other, k);
                return best;
            }
        }
        previous = Some(l);
        base += road.len(l);
    }
    best
}

/// The centre distance from vehicle `k` to its leader along its lane and route, metres, if one
/// is within [`LOOK_AHEAD_M`].
pub fn leader_gap(road: Road, vehicles: &[Vehicle], k: usize) -> Option<f64> {
    let v = &vehicles[k];
    let routes = routes_of(vehicles);
    leader_along(
        road,
        (&occupancy(vehicles), &routes),
        (v.lane, v.s_m, k),
        &v.route,
    )
    .map(|(g, _)| g)
}

/// The nearest vehicle behind arc length `s` on `lane`, or on its predecessors when the lane
/// has none behind: (centre distance, its index).
fn follower_on(
    road: Road,
    occ: &Occupancy,
    (lane, s): (u32, f64),
    me: usize,
) -> Option<(f64, usize)> {
    let on_lane = occ.get(&lane).and_then(|list| {
        list.iter()
            .rev()
            .find(|&&(so, k)| k != me && so <= s)
            .map(|&(so, k)| (s - so, k))
    });
    if on_lane.is_some() {
        return on_lane;
    }
    road.map
        .predecessors_of(lane as usize)
        .iter()
        .filter_map(|p| occ.get(p).map(|list| (p, list)))
        .filter_map(|(&p, list)| {
            list.iter()
                .rev()
                .find(|&&(_, k)| k != me)
                .map(|&(so, k)| (s + road.len(p) - so, k))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
}

/// The nearest vehicle in the band ahead of `me` whatever its lane (see
/// [`CORRIDOR_HALF_WIDTH_M`]): (centre-equivalent distance, its speed along my heading). Of two
/// crossing vehicles that each see the other ahead, only the one behind along their mean heading
/// yields; oncoming ones both stop.
fn corridor_leader(
    road: Road,
    (pos, head, by_x): (&[[f64; 2]], &[[f64; 2]], &[usize]),
    vehicles: &[Vehicle],
    me: usize,
) -> Option<(f64, f64)> {
    // Whether `j`'s centre lies within the band around `i`'s own lane (or the next lane of its
    // route), offset as `i` is: on a curve the straight band ahead sweeps over other lanes.
    let on_my_lane = |i: usize, j: usize| -> bool {
        let v = &vehicles[i];
        let reach = CORRIDOR_HALF_WIDTH_M + VEHICLE_WIDTH_M / 2.0;
        let mut ahead = road.len(v.lane) - v.s_m;
        std::iter::once(v.lane)
            .chain(v.route.iter().copied().take_while(|&l| {
                let within = ahead <= CORRIDOR_AHEAD_M + VEHICLE_LENGTH_M;
                ahead += road.len(l);
                within
            }))
            .any(|l| {
                let (_, d) = road.graph.project(road.map, l as usize, pos[j]);
                (d - v.offset_m).abs() <= reach
            })
    };
    // Whether `j`'s body (its centre, corners and edge middles) reaches into the band ahead of
    // `i` (its width plus a margin); then the centre-equivalent distance: the nearest such point's
    // distance along `i`'s heading plus half a car (the IDM subtracts a car length).
    let sees = |i: usize, j: usize| -> Option<f64> {
        let (hi, hj) = (head[i], head[j]);
        let cos = hi[0] * hj[0] + hi[1] * hj[1];
        let reach = if !(-0.5..=0.25).contains(&cos) {
            CORRIDOR_AHEAD_M
        } else {
            CROSSING_AHEAD_M
        };
        let rel = [pos[j][0] - pos[i][0], pos[j][1] - pos[i][1]];
        // No body point can be in the band: the centre is too far behind, ahead or aside.
        let (long, lat) = (
            rel[0] * hi[0] + rel[1] * hi[1],
            rel[0] * hi[1] - rel[1] * hi[0],
        );
        let body = VEHICLE_LENGTH_M / 2.0 + VEHICLE_WIDTH_M / 2.0;
        if long < -body || long > reach + body || lat.abs() > CORRIDOR_HALF_WIDTH_M + body {
            return None;
        }
        let mut nearest = f64::INFINITY;
        for a in [-1.0, 0.0, 1.0] {
            for b in [-1.0, 0.0, 1.0] {
                let (dl, dw) = (a * VEHICLE_LENGTH_M / 2.0, b * VEHICLE_WIDTH_M / 2.0);
                let p = [
                    rel[0] + hj[0] * dl - hj[1] * dw,
                    rel[1] + hj[1] * dl + hj[0] * dw,
                ];
                let long = p[0] * hi[0] + p[1] * hi[1];
                let lat = p[0] * hi[1] - p[1] * hi[0];
                if long > 0.0 && long < reach && lat.abs() < CORRIDOR_HALF_WIDTH_M {
                    nearest = nearest.min(long);
                }
            }
        }
        // Same-way and oncoming vehicles count only in `i`'s own lane; crossing ones anywhere in
        // the band (a junction).
        let crossing = (-0.5..=0.25).contains(&cos);
        (nearest.is_finite() && (crossing || on_my_lane(i, j)))
            .then_some(nearest + VEHICLE_LENGTH_M / 2.0)
    };
    let mut best: Option<(f64, f64)> = None;
    let x = pos[me][0];
    let window = CORRIDOR_AHEAD_M + VEHICLE_LENGTH_M / 2.0 + VEHICLE_WIDTH_M / 2.0;
    let from = by_x.partition_point(|&j| pos[j][0] < x - window);
    for &j in by_x[from..]
        .iter()
        .take_while(|&&j| pos[j][0] <= x + window)
    {
        let u = &vehicles[j];
        if j == me || !u.alive {
            continue;
        }
        let Some(long) = sees(me, j) else { continue };
        let oncoming = head[me][0] * head[j][0] + head[me][1] * head[j][1] < -0.5;
        if !oncoming && sees(j, me).is_some() {
            // Mutual while crossing: the one further along the mean heading leads. (Oncoming
            // vehicles in each other's way both stop: neither can pass.)
            let mean = [head[me][0] + head[j][0], head[me][1] + head[j][1]];
            let rel = [pos[j][0] - pos[me][0], pos[j][1] - pos[me][1]];
            let ahead = rel[0] * mean[0] + rel[1] * mean[1];
            if ahead < 0.0 || (ahead == 0.0 && j > me) {
                continue;
            }
        }
        if best.is_none_or(|(g, _)| long < g) {
            let along = head[me][0] * head[j][0] + head[me][1] * head[j][1];
            best = Some((long, u.v * along.max(0.0)));
        }
    }
    best
}

/// Lowers the speeds of newly placed vehicles so that each can stop behind its leader (along its
/// route or in its corridor), or before an intersection it does not hold, at the comfortable
/// deceleration, 2 m short of it.
pub fn settle(road: Road, vehicles: &mut [Vehicle]) {
    let (occ, routes) = (occupancy(vehicles), routes_of(vehicles));
    let (pos, head, by_x) = bodies(road, vehicles);
    let caps: Vec<f64> = (0..vehicles.len())
        .map(|k| {
            let v = &vehicles[k];
            let route =
                leader_along(road, (&occ, &routes), (v.lane, v.s_m, k), &v.route).map(|(g, _)| g);
            let corridor = corridor_leader(road, (&pos, &head, &by_x), vehicles, k).map(|(g, _)| g);
            let line = match next_intersection(road, v) {
                Some((d, _)) if !holds_next(road, v) => d + VEHICLE_LENGTH_M / 2.0,
                _ => f64::INFINITY,
            };
            let gap = route
                .unwrap_or(f64::INFINITY)
                .min(corridor.unwrap_or(f64::INFINITY))
                .min(line);
            (2.0 * IDM_DECEL * (gap - VEHICLE_LENGTH_M - 2.0).max(0.0)).sqrt()
        })
        .collect();
    for (v, cap) in vehicles.iter_mut().zip(caps) {
        v.v = v.v.min(cap);
    }
}

/// Advances every vehicle by `dt_s` seconds, in equal steps of at most [`DT_S`].
pub fn advance(road: Road, vehicles: &mut [Vehicle], dt_s: f64, rng: &mut impl Rng) {
    let n = (dt_s / DT_S - 1e-9).ceil().max(1.0);
    for _ in 0..n as usize {
        step(road, vehicles, dt_s / n, rng);
    }
}

/// Advances every vehicle by one step of `dt_s` seconds (at most [`DT_S`]; the per-step
/// probabilities are per [`DT_S`] and scale with it).
fn step(road: Road, vehicles: &mut [Vehicle], dt_s: f64, rng: &mut impl Rng) {
    let scale = dt_s / DT_S;
    let (occ, routes) = (occupancy(vehicles), routes_of(vehicles));
    let (pos, head, by_x) = bodies(road, vehicles);

    let leads: Vec<Option<(f64, usize)>> = (0..vehicles.len())
        .map(|k| {
            let v = &vehicles[k];
            v.alive
                .then(|| leader_along(road, (&occ, &routes), (v.lane, v.s_m, k), &v.route))
                .flatten()
        })
        .collect();

    // Intersection requests, longest-waiting first (then by index).
    let mut requests: Vec<usize> = (0..vehicles.len())
        .filter(|&k| {
            let v = &vehicles[k];
            // A standing car never asks (it would hold the junction for good); a vehicle asks
            // only when its leader is past the junction with a car's room behind it, or moving,
            // so that it is not let into a junction it cannot leave.
            v.alive
                && v.v_desired > 0.0
                && !holds_next(road, v)
                && matches!(v.stop, Stop::Through | Stop::Waited)
                && next_intersection(road, v).is_some_and(|(d, at)| {
                    let run: f64 = v.route[at..]
                        .iter()
                        .take_while(|&&l| road.is_intersection(l))
                        .map(|&l| road.len(l))
                        .sum();
                    let room = d + run + VEHICLE_LENGTH_M + IDM_JAM_GAP_M;
                    d <= approach_m(v.v)
                        && leads[k].is_none_or(|(g, j)| g > room || (g > d && vehicles[j].v > 1.0))
                })
        })
        .collect();
    requests.sort_by_key(|&k| (std::cmp::Reverse(vehicles[k].waiting_steps), k));
    for k in requests {
        if may_hold(road, &vehicles[k], vehicles) {
            let v = &mut vehicles[k];
            hold(road, v);
            v.waiting_steps = 0;
        } else {
            vehicles[k].waiting_steps += 1;
        }
    }

    let accel: Vec<f64> = (0..vehicles.len())
        .map(|k| {
            let v = &vehicles[k];
            if !v.alive {
                return 0.0;
            }
            if v.v_desired == 0.0 {
                return 0.0;
            }
            // Desired speed, limited by the curves of this lane and those ahead.
            let mut v0 = v.v_desired.min(road.graph.curve_speed[v.lane as usize]);
            let mut d = road.len(v.lane) - v.s_m;
            for &l in &v.route {
                if d > LOOK_AHEAD_M {
                    break;
                }
                let c = road.graph.curve_speed[l as usize];
                v0 = v0.min((c * c + 2.0 * IDM_DECEL * d.max(0.0)).sqrt());
                d += road.len(l);
            }
            let mut lead = leads[k].map(|(g, j)| (g, vehicles[j].v));
            if let Some(c) = corridor_leader(road, (&pos, &head, &by_x), vehicles, k) {
                if lead.is_none_or(|(g, _)| c.0 < g) {
                    lead = Some(c);
                }
            }
            // A stop line: before an intersection it may not enter yet, or while it waits.
            if let Some((dist, _)) = next_intersection(road, v) {
                let blocked = !holds_next(road, v) || matches!(v.stop, Stop::Stopping(_));
                if blocked && dist <= approach_m(v.v) + DECISION_MARGIN_M {
                    let line = (dist + VEHICLE_LENGTH_M / 2.0, 0.0);
                    if lead.is_none_or(|(g, _)| line.0 < g) {
                        lead = Some(line);
                    }
                }
            }
            let mut a = idm(v.v, v0, lead);
            if v.v > v0 {
                a = a.min(-(v.v - v0)).max(-MAX_DECEL);
            }
            if v.braking.0 > 0.0 {
                a = a.min(-v.braking.1);
            }
            a
        })
        .collect();

    let mut started: Vec<Option<(u32, f64, f64)>> = vec![None; vehicles.len()];
    for k in 0..vehicles.len() {
        if vehicles[k].alive {
            started[k] =
                lane_change_choice(road, (&occ, &routes), vehicles, (k, leads[k], scale), rng);
        }
    }

    for (k, v) in vehicles.iter_mut().enumerate() {
        if !v.alive {
            continue;
        }
        if v.braking.0 > 0.0 {
            v.braking.0 -= dt_s;
        } else if v.v_desired > 0.0 && rng.random_bool(BRAKE_P * scale) {
            v.braking = (rng.random_range(1.0..2.5), rng.random_range(3.0..6.0));
        }
        if let Some((lane, s, duration)) = started[k] {
            v.offset0_m = road.graph.project(road.map, lane as usize, pos[k]).1;
            v.offset_m = v.offset0_m;
            v.lane = lane;
            v.s_m = s;
            v.change = Some((duration, 0.0));
            v.route.clear();
        }
        let a = accel[k];
        let v_new = (v.v + a * dt_s).clamp(0.0, MAX_SPEED);
        v.a = (v_new - v.v) / dt_s;
        v.v = v_new;
        v.s_m += v.v * dt_s;
        if let Some((duration, progress)) = v.change {
            let progress = progress + dt_s / duration;
            if progress >= 1.0 {
                v.change = None;
                v.offset_m = 0.0;
            } else {
                v.change = Some((duration, progress));
                v.offset_m = v.offset0_m * (0.5 + 0.5 * (std::f64::consts::PI * progress).cos());
            }
        }
        if v.v_desired > 0.0 {
            advance_stop(road, v, dt_s, rng);
        }
        advance_lane(road, v, rng);
    }
}

/// A lane change vehicle `k` (behind `lead`) starts this step (`scale` times [`DT_S`]), if any:
/// (target lane, arc length on it, duration in seconds).
fn lane_change_choice(
    road: Road,
    (occ, routes): (&Occupancy, &[Vec<u32>]),
    vehicles: &[Vehicle],
    (k, lead, scale): (usize, Option<(f64, usize)>, f64),
    rng: &mut impl Rng,
) -> Option<(u32, f64, f64)> {
    let v = &vehicles[k];
    if v.changing_lanes()
        || v.v < LANE_CHANGE_MIN_SPEED
        || v.v_desired == 0.0
        || road.is_intersection(v.lane)
        || !v.held.is_empty()
    {
        return None;
    }
    let slow = lead.is_some_and(|(g, j)| g < 40.0 && vehicles[j].v < v.v_desired - 3.0);
    let p = if slow {
        LANE_CHANGE_P.1
    } else {
        LANE_CHANGE_P.0
    };
    if !rng.random_bool((p * scale).min(1.0)) {
        return None;
    }
    let side = rng.random_bool(0.5);
    let (first, second) = if side {
        (
            road.graph.left[v.lane as usize],
            road.graph.right[v.lane as usize],
        )
    } else {
        (
            road.graph.right[v.lane as usize],
            road.graph.left[v.lane as usize],
        )
    };
    let duration = rng.random_range(LANE_CHANGE_S.0..LANE_CHANGE_S.1);
    // The change must end, and leave room to stop, before the next junction.
    if next_intersection(road, v).is_some_and(|(d, _)| d < v.v * duration + approach_m(v.v)) {
        return None;
    }
    let here = road.position(v);
    for target in [first, second] {
        if target == NO_LANE || road.is_intersection(target) || road.graph.shadowed[target as usize]
        {
            continue;
        }
        let (s, d) = road.graph.project(road.map, target as usize, here);
        // A foot clamped to either end of the target would move the vehicle along the road.
        if s <= 0.0 || d.abs() > 6.0 || road.len(target) - s < LANE_CHANGE_ROOM_M {
            continue;
        }
        let ahead =
            leader_along(road, (occ, routes), (target, s, k), &[]).map(|(g, j)| Neighbour {
                gap_m: g,
                v: vehicles[j].v,
                v_desired: vehicles[j].v_desired,
            });
        let behind = follower_on(road, occ, (target, s), k).map(|(g, j)| Neighbour {
            gap_m: g,
            v: vehicles[j].v,
            v_desired: vehicles[j].v_desired,
        });
        if accepts(v.v, v.v_desired, ahead, behind) {
            return Some((target, s, duration));
        }
    }
    None
}

/// Decides and counts down the stop before the next intersection.
fn advance_stop(road: Road, v: &mut Vehicle, dt_s: f64, rng: &mut impl Rng) {
    // Let go of the junction lanes behind once the tail has left them (those still ahead on
    // the route stay held).
    if !v.held.is_empty() && !road.is_intersection(v.lane) && v.s_m >= VEHICLE_LENGTH_M / 2.0 {
        let route = &v.route;
        v.held.retain(|l| route.contains(l));
    }
    match (next_intersection(road, v), v.stop) {
        (None, _) => {
            if !road.is_intersection(v.lane) && v.s_m >= VEHICLE_LENGTH_M / 2.0 {
                v.held.clear();
            }
            v.stop = Stop::Undecided;
        }
        (Some((d, _)), Stop::Undecided) if d <= approach_m(v.v) + DECISION_MARGIN_M => {
            let u = rng.random::<f64>();
            v.stop = if u < 0.55 {
                Stop::Through
            } else if u < 0.75 {
                Stop::Stopping(rng.random_range(1.0..3.0))
            } else {
                Stop::Stopping(rng.random_range(2.0..30.0))
            };
        }
        (Some((d, _)), Stop::Stopping(t)) if v.v < 0.3 && d < 8.0 => {
            v.stop = if t <= dt_s {
                Stop::Waited
            } else {
                Stop::Stopping(t - dt_s)
            };
        }
        _ => {}
    }
}

/// Moves a vehicle past the end of its lane onto its route (or off the map at a dead end).
fn advance_lane(road: Road, v: &mut Vehicle, rng: &mut impl Rng) {
    extend_route(road, v, rng);
    while v.s_m >= road.len(v.lane) {
        if v.route.is_empty() {
            v.alive = false;
            v.held.clear();
            return;
        }
        v.s_m -= road.len(v.lane);
        v.lane = v.route.remove(0);
        // A junction lane entered without being held (the route grew after the grant, or the
        // vehicle could not stop) is held from now on, so that others keep out of it.
        if road.is_intersection(v.lane) && !v.held.contains(&v.lane) {
            v.held.push(v.lane);
        }
        if road.is_intersection(v.lane) {
            v.stop = Stop::Undecided; // the next junction gets a decision of its own
        }
        extend_route(road, v, rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{LaneRecord, TurnDirection};
    use crate::scene::City;
    use rand::SeedableRng;

    fn lane(id: u64, pts: Vec<[f64; 2]>, junction: bool, next: &[u64]) -> LaneRecord {
        LaneRecord {
            id,
            centerline_m: pts,
            turn: TurnDirection::None,
            is_intersection: junction,
            successors: next.to_vec(),
            ..LaneRecord::default()
        }
    }

    /// West-to-east 1 -> 2 (junction) -> 3, and south-to-north 4 -> 5 (junction, crossing 2).
    fn crossing() -> (LaneMap, LaneGraph) {
        let map = LaneMap::from_lanes(
            City("T".into()),
            "t".into(),
            &[
                lane(1, vec![[0.0, 0.0], [50.0, 0.0]], false, &[2]),
                lane(2, vec![[50.0, 0.0], [70.0, 0.0]], true, &[3]),
                lane(3, vec![[70.0, 0.0], [200.0, 0.0]], false, &[]),
                lane(4, vec![[60.0, -60.0], [60.0, -10.0]], false, &[5]),
                lane(5, vec![[60.0, -10.0], [60.0, 10.0]], true, &[]),
            ],
        );
        let graph = LaneGraph::new(&map);
        (map, graph)
    }

    #[test]
    fn a_junction_is_held_while_crossed_and_let_go_after_and_a_standing_car_never_holds() {
        let (map, graph) = crossing();
        let road = Road {
            map: &map,
            graph: &graph,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut vehicles = vec![
            place(road, (0, 10.0), (10.0, 12.0), &mut rng),
            // Standing 4 m before the crossing junction: it must never take it.
            place(road, (3, 46.0), (0.0, 0.0), &mut rng),
        ];
        let (mut held_on_junction, mut crossed) = (false, false);
        for _ in 0..300 {
            advance(road, &mut vehicles, DT_S, &mut rng);
            let (mover, standing) = (&vehicles[0], &vehicles[1]);
            assert!(
                standing.held.is_empty(),
                "a standing car holds {:?}",
                standing.held
            );
            assert_eq!((standing.lane, standing.s_m), (3, 46.0));
            if mover.alive && mover.lane == 1 {
                held_on_junction |= mover.held == [1];
                assert_eq!(mover.held, [1], "on the junction, it holds exactly it");
            }
            if mover.alive && mover.lane == 2 && mover.s_m >= VEHICLE_LENGTH_M / 2.0 {
                assert!(mover.held.is_empty(), "its tail has left: {:?}", mover.held);
                crossed = true;
            }
        }
        assert!(held_on_junction && crossed);
    }
}
