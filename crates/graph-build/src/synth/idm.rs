//! The Intelligent Driver Model (Treiber, Hennecke and Helbing 2000), shared by every traffic
//! model of the generator: the grid's ([`super::traffic`]) and the lane graph's
//! ([`super::lane_traffic`]). Parameters are the published urban values (Treiber and Kesting,
//! "Traffic Flow Dynamics", 2013, table 11.2: a = 1.0-1.5 m/s², b = 1.5-2.0 m/s², T = 1.0-1.5 s,
//! s0 = 2 m), the emergency deceleration bound of a passenger car on dry asphalt (8 m/s²).

/// Vehicle length, metres (gap = distance between centres minus this).
pub(super) const VEHICLE_LENGTH_M: f64 = 4.5;
/// IDM: maximum acceleration, m/s^2.
pub(super) const IDM_ACCEL: f64 = 1.5;
/// IDM: comfortable deceleration, m/s^2.
pub(super) const IDM_DECEL: f64 = 2.0;
/// Strongest deceleration a vehicle can achieve, m/s^2.
pub(super) const MAX_DECEL: f64 = 8.0;
/// IDM: jam distance, metres.
pub(super) const IDM_JAM_GAP_M: f64 = 2.0;
/// IDM: time headway, seconds.
pub(super) const IDM_HEADWAY_S: f64 = 1.2;
/// IDM acceleration for speed `v`, desired speed `v0`, and an optional (gap, leader speed).
pub(super) fn idm(v: f64, v0: f64, lead: Option<(f64, f64)>) -> f64 {
    let free = 1.0 - (v / v0.max(0.1)).powi(4);
    let interaction = lead.map_or(0.0, |(gap, lv)| {
        let gap = (gap - VEHICLE_LENGTH_M).max(0.1);
        let s_star = IDM_JAM_GAP_M
            + (v * IDM_HEADWAY_S + v * (v - lv) / (2.0 * (IDM_ACCEL * IDM_DECEL).sqrt())).max(0.0);
        (s_star / gap).powi(2)
    });
    (IDM_ACCEL * (free - interaction)).max(-MAX_DECEL)
}
