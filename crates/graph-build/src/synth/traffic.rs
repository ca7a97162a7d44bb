//! The traffic model: vehicles follow routes through the [`RoadNetwork`] with the Intelligent
//! Driver Model (IDM), choose a random exit at every intersection (changing lanes to reach a lane
//! that allows it), make occasional discretionary lane changes, and brake hard at random.
//! Everything advances at 10 Hz.

use rand::Rng;

use super::idm::idm;
use super::road_network::{RoadNetwork, LANES_PER_DIRECTION};
use crate::map::TurnDirection;

/// Simulation step, seconds (10 Hz).
pub const DT_S: f64 = 0.1;
/// Speed through a turn, m/s.
const TURN_SPEED: f64 = 6.0;
/// Duration of a lane change, seconds.
const LANE_CHANGE_S: f64 = 3.0;
/// Probability per step that a vehicle starts a hard-braking episode.
const BRAKE_PROBABILITY: f64 = 0.006;
/// Probability per step of a discretionary lane change on a road.
const LANE_CHANGE_PROBABILITY: f64 = 0.004;

/// Where a vehicle is: on a road (possibly changing lanes) or inside a connector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
    /// On road `road`, changing from `from_lane` to `target_lane` (equal when not changing);
    /// `exit` is the connector chosen at the road's end.
    Road {
        /// Road index.
        road: usize,
        /// Lane the vehicle is in, or leaves during a lane change.
        from_lane: usize,
        /// Lane being changed to (equal to `from_lane` when not changing).
        target_lane: usize,
        /// Progress of the lane change, 0..1.
        progress: f64,
        /// Chosen exit connector.
        exit: usize,
    },
    /// Inside connector `connector`.
    Connector {
        /// Connector index.
        connector: usize,
    },
}

impl Place {
    /// The lateral lane coordinate on a road (0.0 = centre of lane 0, 1.0 = lane 1): a smooth
    /// (cosine) blend during a lane change.
    fn lane(&self) -> f64 {
        match *self {
            Place::Road {
                from_lane,
                target_lane,
                progress,
                ..
            } => {
                let w = 0.5 - 0.5 * (std::f64::consts::PI * progress).cos();
                from_lane as f64 + (target_lane as f64 - from_lane as f64) * w
            }
            Place::Connector { .. } => 0.0,
        }
    }
}

/// One simulated vehicle.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// Where it is.
    pub place: Place,
    /// Arc length along the road or connector, metres.
    pub s_m: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Desired free-road speed, m/s.
    pub v_desired: f64,
    /// Remaining hard-braking time, seconds, and its deceleration, m/s^2.
    pub braking: (f64, f64),
    /// Remaining time of a forced acceleration, seconds, and its acceleration, m/s^2 (the
    /// leader-event family's acceleration event; zero otherwise).
    pub boost: (f64, f64),
}

/// Picks an exit of `road` at random and the lane that leads to it. With `keep_lane`, only exits
/// from that lane qualify (there is no room left for a lane change).
fn choose_exit(
    net: &RoadNetwork,
    road: usize,
    keep_lane: Option<usize>,
    rng: &mut impl Rng,
) -> (usize, usize) {
    let exits: Vec<usize> = net.roads[road]
        .exits
        .iter()
        .copied()
        .filter(|&e| keep_lane.is_none_or(|l| net.connectors[e].from.1 == l))
        .collect();
    let exit = exits[rng.random_range(0..exits.len())];
    (exit, net.connectors[exit].from.1)
}

/// Road length a lane change at speed `v` needs, metres.
fn lane_change_room_m(v: f64) -> f64 {
    v * LANE_CHANGE_S + 5.0
}

/// Places `count` vehicles at random on the roads, at least 12 m apart in each lane.
pub fn spawn(net: &RoadNetwork, count: usize, rng: &mut impl Rng) -> Vec<Vehicle> {
    let mut vehicles: Vec<Vehicle> = Vec::with_capacity(count);
    let mut tries = 0;
    while vehicles.len() < count && tries < count * 50 {
        tries += 1;
        let road = rng.random_range(0..net.roads.len());
        let lane = rng.random_range(0..LANES_PER_DIRECTION);
        let s_m = rng.random_range(0.0..net.roads[road].len_m);
        let crowded = vehicles.iter().any(|v| match v.place {
            Place::Road {
                road: r, from_lane, ..
            } => r == road && from_lane == lane && (v.s_m - s_m).abs() < 12.0,
            Place::Connector { .. } => false,
        });
        if crowded {
            continue;
        }
        let v_desired = rng.random_range(8.0..15.0);
        let v = v_desired * rng.random_range(0.4..1.0);
        let room = net.roads[road].len_m - s_m >= lane_change_room_m(v);
        let (exit, exit_lane) = choose_exit(net, road, (!room).then_some(lane), rng);
        vehicles.push(Vehicle {
            place: Place::Road {
                road,
                from_lane: lane,
                target_lane: exit_lane,
                progress: 0.0,
                exit,
            },
            s_m,
            v,
            v_desired,
            braking: (0.0, 0.0),
            boost: (0.0, 0.0),
        });
    }
    vehicles
}

/// The city-frame position of a vehicle, metres.
pub fn position(net: &RoadNetwork, v: &Vehicle) -> [f64; 2] {
    match v.place {
        Place::Road { road, .. } => net.roads[road].point(v.s_m, v.place.lane()),
        Place::Connector { connector } => net.connectors[connector].point(v.s_m),
    }
}

/// The lane element a vehicle occupies for car following: (is connector, index, lane).
fn element(v: &Vehicle) -> (bool, usize, usize) {
    match v.place {
        Place::Road { road, .. } => (false, road, v.place.lane().round() as usize),
        Place::Connector { connector } => (true, connector, 0),
    }
}

/// Whether a vehicle is changing lanes.
pub(super) fn changing_lanes(v: &Vehicle) -> bool {
    matches!(v.place, Place::Road { from_lane, target_lane, .. } if from_lane != target_lane)
}

/// Whether two vehicles are on the same road in the same lane (rounded lane coordinate).
pub(super) fn same_lane(a: &Vehicle, b: &Vehicle) -> bool {
    matches!(a.place, Place::Road { .. }) && element(a) == element(b)
}

/// Distance to the leader along the vehicle's path, the leader's speed and its index, if one is
/// within 80 m.
pub(super) fn leader(
    net: &RoadNetwork,
    vehicles: &[Vehicle],
    me: usize,
) -> Option<(f64, f64, usize)> {
    let v = &vehicles[me];
    let here = element(v);
    let mut best: Option<(f64, f64, usize)> = None;
    let mut consider = |gap: f64, speed: f64, k: usize| {
        if (0.0..80.0).contains(&gap) && best.is_none_or(|(g, _, _)| gap < g) {
            best = Some((gap, speed, k));
        }
    };
    // Remaining length of the current element, and the next elements along the route.
    let (rest, exit, out) = match v.place {
        Place::Road { road, exit, .. } => (
            net.roads[road].len_m - v.s_m,
            Some(exit),
            Some(net.connectors[exit].to),
        ),
        Place::Connector { connector } => (
            net.connectors[connector].len_m() - v.s_m,
            None,
            Some(net.connectors[connector].to),
        ),
    };
    for (k, u) in vehicles.iter().enumerate() {
        if k == me {
            continue;
        }
        if element(u) == here && u.s_m > v.s_m {
            consider(u.s_m - v.s_m, u.v, k);
            continue;
        }
        match u.place {
            Place::Connector { connector } if Some(connector) == exit => {
                consider(rest + u.s_m, u.v, k)
            }
            // Another connector merging into the same lane: whoever is closer to the merge
            // point leads.
            Place::Connector { connector }
                if exit.is_none() && Some(net.connectors[connector].to) == out =>
            {
                let their_rest = net.connectors[connector].len_m() - u.s_m;
                if their_rest < rest {
                    consider(rest - their_rest, u.v, k);
                }
            }
            Place::Road { road, .. } => {
                let lane = u.place.lane();
                if let Some((r, l)) = out {
                    let ahead = match exit {
                        Some(e) => rest + net.connectors[e].len_m(),
                        None => rest,
                    };
                    if road == r && lane.round() as usize == l {
                        consider(ahead + u.s_m, u.v, k);
                    }
                }
            }
            _ => {}
        }
    }
    best
}

/// Advances every vehicle by one step of [`DT_S`], with random hard brakes and discretionary
/// lane changes.
pub fn step(net: &RoadNetwork, vehicles: &mut [Vehicle], rng: &mut impl Rng) {
    step_with(net, vehicles, rng, true);
}

/// [`step`]; without `random_events`, no vehicle brakes hard or changes lanes at random (the
/// leader-event family, whose only event is its leader's).
pub(super) fn step_with(
    net: &RoadNetwork,
    vehicles: &mut [Vehicle],
    rng: &mut impl Rng,
    random_events: bool,
) {
    let accel: Vec<f64> = (0..vehicles.len())
        .map(|k| {
            let v = &vehicles[k];
            // Slow down for turns: the desired speed falls towards TURN_SPEED near a turn.
            let v0 = match v.place {
                Place::Road { road, exit, .. }
                    if net.connectors[exit].turn != TurnDirection::None =>
                {
                    let dist = net.roads[road].len_m - v.s_m;
                    v.v_desired.min(TURN_SPEED + 0.3 * dist)
                }
                Place::Connector { connector }
                    if net.connectors[connector].turn != TurnDirection::None =>
                {
                    TURN_SPEED
                }
                _ => v.v_desired,
            };
            let a = idm(v.v, v0, leader(net, vehicles, k).map(|(g, s, _)| (g, s)));
            if v.braking.0 > 0.0 {
                a.min(-v.braking.1)
            } else if v.boost.0 > 0.0 {
                a.max(v.boost.1)
            } else {
                a
            }
        })
        .collect();
    for (v, a) in vehicles.iter_mut().zip(accel) {
        if v.braking.0 > 0.0 {
            v.braking.0 -= DT_S;
        } else if random_events && rng.random_bool(BRAKE_PROBABILITY) {
            v.braking = (rng.random_range(1.0..2.5), rng.random_range(3.0..6.0));
        }
        if v.boost.0 > 0.0 {
            v.boost.0 -= DT_S;
        }
        v.v = (v.v + a * DT_S).max(0.0);
        v.s_m += v.v * DT_S;
        advance_place(net, v, rng, random_events);
    }
}

/// The other lane of `v`'s road and an exit from it, if `v` is on a road, not changing lanes,
/// and the road leaves room for a lane change after `ahead_m` more metres.
fn other_lane_exit(net: &RoadNetwork, v: &Vehicle, ahead_m: f64) -> Option<(usize, usize)> {
    let Place::Road {
        road,
        from_lane,
        target_lane,
        ..
    } = v.place
    else {
        return None;
    };
    let room = net.roads[road].len_m - v.s_m - ahead_m >= lane_change_room_m(v.v.max(3.0));
    if from_lane != target_lane || !room {
        return None;
    }
    let other = 1 - from_lane;
    let exit = *net.roads[road]
        .exits
        .iter()
        .find(|&&e| net.connectors[e].from.1 == other)?;
    Some((other, exit))
}

/// Whether `v` could start a lane change out of its lane after `ahead_m` more metres.
pub(super) fn lane_change_fits(net: &RoadNetwork, v: &Vehicle, ahead_m: f64) -> bool {
    other_lane_exit(net, v, ahead_m).is_some()
}

/// Starts a lane change of `v` into the other lane of its road, towards an exit from that lane,
/// if it is on a road, not changing lanes, and the road has room for the change; returns whether
/// it did.
pub(super) fn start_lane_change(net: &RoadNetwork, v: &mut Vehicle) -> bool {
    let Some((other, e)) = other_lane_exit(net, v, 0.0) else {
        return false;
    };
    if let Place::Road {
        target_lane, exit, ..
    } = &mut v.place
    {
        *target_lane = other;
        *exit = e;
    }
    true
}

/// Lane changes and transitions between roads and connectors.
fn advance_place(net: &RoadNetwork, v: &mut Vehicle, rng: &mut impl Rng, random_events: bool) {
    loop {
        match &mut v.place {
            Place::Road {
                road,
                from_lane,
                target_lane,
                progress,
                exit,
            } => {
                if from_lane != target_lane {
                    *progress += DT_S / LANE_CHANGE_S;
                    if *progress >= 1.0 {
                        *from_lane = *target_lane;
                        *progress = 0.0;
                    }
                } else {
                    // A discretionary change, if the chosen exit allows the other lane too.
                    let room = net.roads[*road].len_m - v.s_m >= lane_change_room_m(v.v);
                    if random_events
                        && room
                        && v.v > 3.0
                        && rng.random_bool(LANE_CHANGE_PROBABILITY)
                    {
                        let other = 1 - *target_lane;
                        if let Some(&e) = net.roads[*road].exits.iter().find(|&&e| {
                            net.connectors[e].from.1 == other
                                && net.connectors[e].to.0 == net.connectors[*exit].to.0
                        }) {
                            *target_lane = other;
                            *exit = e;
                        }
                    }
                }
                let len = net.roads[*road].len_m;
                if v.s_m < len {
                    return;
                }
                v.s_m -= len;
                v.place = Place::Connector { connector: *exit };
            }
            Place::Connector { connector } => {
                let c = &net.connectors[*connector];
                if v.s_m < c.len_m() {
                    return;
                }
                v.s_m -= c.len_m();
                let (road, lane) = c.to;
                let (exit, target_lane) = choose_exit(net, road, None, rng);
                v.place = Place::Road {
                    road,
                    from_lane: lane,
                    target_lane,
                    progress: 0.0,
                    exit,
                };
            }
        }
    }
}
