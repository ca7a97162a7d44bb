//! The traffic model: vehicles follow routes through the [`RoadNetwork`] with the Intelligent
//! Driver Model (IDM), choose a random exit at every intersection (changing lanes to reach a lane
//! that allows it), make occasional discretionary lane changes, and brake hard at random.
//! Everything advances at 10 Hz.

use rand::Rng;

use super::road_network::{RoadNetwork, LANES_PER_DIRECTION};
use crate::map::TurnDirection;

/// Simulation step, seconds (10 Hz).
pub const DT_S: f64 = 0.1;
/// Vehicle length, metres (gap = distance between centres minus this).
const VEHICLE_LENGTH_M: f64 = 4.5;
/// IDM: maximum acceleration, m/s^2.
const IDM_ACCEL: f64 = 1.5;
/// IDM: comfortable deceleration, m/s^2.
const IDM_DECEL: f64 = 2.0;
/// IDM: jam distance, metres.
const IDM_JAM_GAP_M: f64 = 2.0;
/// IDM: time headway, seconds.
const IDM_HEADWAY_S: f64 = 1.2;
/// Speed through a turn, m/s.
const TURN_SPEED: f64 = 6.0;
/// Duration of a lane change, seconds.
const LANE_CHANGE_S: f64 = 3.0;
/// Probability per step that a vehicle starts a hard-braking episode.
const BRAKE_PROBABILITY: f64 = 0.006;
/// Probability per step of a discretionary lane change on a road.
const LANE_CHANGE_PROBABILITY: f64 = 0.004;

/// Where a vehicle is: on a road (with a lateral lane coordinate) or inside a connector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
    /// On road `road` at lateral coordinate `lane` (0.0 = lane 0, 1.0 = lane 1), heading for
    /// `target_lane`; `exit` is the connector chosen at the road's end.
    Road {
        /// Road index.
        road: usize,
        /// Lateral lane coordinate.
        lane: f64,
        /// Lane being changed to (equal to the current lane when not changing).
        target_lane: usize,
        /// Chosen exit connector.
        exit: usize,
    },
    /// Inside connector `connector`.
    Connector {
        /// Connector index.
        connector: usize,
    },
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
}

/// Picks an exit of `road` at random and the lane that leads to it.
fn choose_exit(net: &RoadNetwork, road: usize, rng: &mut impl Rng) -> (usize, usize) {
    let exits = &net.roads[road].exits;
    let exit = exits[rng.random_range(0..exits.len())];
    (exit, net.connectors[exit].from.1)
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
                road: r, lane: l, ..
            } => r == road && l.round() as usize == lane && (v.s_m - s_m).abs() < 12.0,
            Place::Connector { .. } => false,
        });
        if crowded {
            continue;
        }
        let (exit, exit_lane) = choose_exit(net, road, rng);
        let v_desired = rng.random_range(8.0..15.0);
        vehicles.push(Vehicle {
            place: Place::Road {
                road,
                lane: lane as f64,
                target_lane: exit_lane,
                exit,
            },
            s_m,
            v: v_desired * rng.random_range(0.4..1.0),
            v_desired,
            braking: (0.0, 0.0),
        });
    }
    vehicles
}

/// The city-frame position of a vehicle, metres.
pub fn position(net: &RoadNetwork, v: &Vehicle) -> [f64; 2] {
    match v.place {
        Place::Road { road, lane, .. } => net.roads[road].point(v.s_m, lane),
        Place::Connector { connector } => net.connectors[connector].point(v.s_m),
    }
}

/// The lane element a vehicle occupies for car following: (is connector, index, lane).
fn element(v: &Vehicle) -> (bool, usize, usize) {
    match v.place {
        Place::Road { road, lane, .. } => (false, road, lane.round() as usize),
        Place::Connector { connector } => (true, connector, 0),
    }
}

/// Distance to the leader along the vehicle's path and the leader's speed, if one is within
/// 80 m.
fn leader(net: &RoadNetwork, vehicles: &[Vehicle], me: usize) -> Option<(f64, f64)> {
    let v = &vehicles[me];
    let here = element(v);
    let mut best: Option<(f64, f64)> = None;
    let mut consider = |gap: f64, speed: f64| {
        if (0.0..80.0).contains(&gap) && best.is_none_or(|(g, _)| gap < g) {
            best = Some((gap, speed));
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
            consider(u.s_m - v.s_m, u.v);
            continue;
        }
        match u.place {
            Place::Connector { connector } if Some(connector) == exit => {
                consider(rest + u.s_m, u.v)
            }
            Place::Road { road, lane, .. } => {
                if let Some((r, l)) = out {
                    let ahead = match exit {
                        Some(e) => rest + net.connectors[e].len_m(),
                        None => rest,
                    };
                    if road == r && lane.round() as usize == l {
                        consider(ahead + u.s_m, u.v);
                    }
                }
            }
            _ => {}
        }
    }
    best
}

/// IDM acceleration for speed `v`, desired speed `v0`, and an optional (gap, leader speed).
fn idm(v: f64, v0: f64, lead: Option<(f64, f64)>) -> f64 {
    let free = 1.0 - (v / v0.max(0.1)).powi(4);
    let interaction = lead.map_or(0.0, |(gap, lv)| {
        let gap = (gap - VEHICLE_LENGTH_M).max(0.1);
        let s_star = IDM_JAM_GAP_M
            + (v * IDM_HEADWAY_S + v * (v - lv) / (2.0 * (IDM_ACCEL * IDM_DECEL).sqrt())).max(0.0);
        (s_star / gap).powi(2)
    });
    IDM_ACCEL * (free - interaction)
}

/// Advances every vehicle by one step of [`DT_S`].
pub fn step(net: &RoadNetwork, vehicles: &mut [Vehicle], rng: &mut impl Rng) {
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
            let a = idm(v.v, v0, leader(net, vehicles, k));
            if v.braking.0 > 0.0 {
                a.min(-v.braking.1)
            } else {
                a
            }
        })
        .collect();
    for (v, a) in vehicles.iter_mut().zip(accel) {
        if v.braking.0 > 0.0 {
            v.braking.0 -= DT_S;
        } else if rng.random_bool(BRAKE_PROBABILITY) {
            v.braking = (rng.random_range(1.0..2.5), rng.random_range(3.0..6.0));
        }
        v.v = (v.v + a * DT_S).max(0.0);
        v.s_m += v.v * DT_S;
        advance_place(net, v, rng);
    }
}

/// Lane changes and transitions between roads and connectors.
fn advance_place(net: &RoadNetwork, v: &mut Vehicle, rng: &mut impl Rng) {
    loop {
        match &mut v.place {
            Place::Road {
                road,
                lane,
                target_lane,
                exit,
            } => {
                let goal = *target_lane as f64;
                let rate = DT_S / LANE_CHANGE_S;
                if (*lane - goal).abs() <= rate {
                    *lane = goal;
                    // A discretionary change, if the chosen exit allows the other lane too.
                    if rng.random_bool(LANE_CHANGE_PROBABILITY) {
                        let other = 1 - *target_lane;
                        if let Some(&e) = net.roads[*road].exits.iter().find(|&&e| {
                            net.connectors[e].from.1 == other
                                && net.connectors[e].to.0 == net.connectors[*exit].to.0
                        }) {
                            *target_lane = other;
                            *exit = e;
                        }
                    }
                } else {
                    *lane += rate * (goal - *lane).signum();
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
                let (exit, target_lane) = choose_exit(net, road, rng);
                v.place = Place::Road {
                    road,
                    lane: lane as f64,
                    target_lane,
                    exit,
                };
            }
        }
    }
}
