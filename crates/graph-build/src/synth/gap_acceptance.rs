//! Gap acceptance for a lane change: MOBIL's safety criterion (Kesting, Treiber and Helbing 2007,
//! "General lane-changing model MOBIL for car-following models"): the change is safe when the
//! new follower would not have to brake harder than `B_SAFE_MS2`, and neither gap is below the
//! IDM's jam distance. The vehicle itself must not have to brake harder than that behind its new
//! leader either.

use super::idm::{idm, IDM_JAM_GAP_M, VEHICLE_LENGTH_M};

/// The safe deceleration bound of MOBIL, m/s² (its paper's 4 m/s²).
pub const B_SAFE_MS2: f64 = 4.0;

/// A vehicle next to the gap: its centre distance from the changing vehicle along the target
/// lane (metres, positive), its speed and desired speed (m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Centre-to-centre distance along the target lane, metres.
    pub gap_m: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Desired speed, m/s.
    pub v_desired: f64,
}

/// Whether a vehicle at speed `v` (desired speed `v_desired`) may move between `ahead` (its new
/// leader) and `behind` (its new follower) in the target lane.
pub fn accepts(
    v: f64,
    v_desired: f64,
    ahead: Option<Neighbour>,
    behind: Option<Neighbour>,
) -> bool {
    let room = |n: &Neighbour| n.gap_m - VEHICLE_LENGTH_M >= IDM_JAM_GAP_M;
    let me_ok =
        ahead.is_none_or(|a| room(&a) && idm(v, v_desired, Some((a.gap_m, a.v))) >= -B_SAFE_MS2);
    let them_ok =
        behind.is_none_or(|b| room(&b) && idm(b.v, b.v_desired, Some((b.gap_m, v))) >= -B_SAFE_MS2);
    me_ok && them_ok
}

#[cfg(test)]
mod tests {
    use super::*;

    fn n(gap_m: f64, v: f64) -> Option<Neighbour> {
        Some(Neighbour {
            gap_m,
            v,
            v_desired: 12.0,
        })
    }

    #[test]
    fn an_empty_lane_is_accepted() {
        assert!(accepts(10.0, 12.0, None, None));
    }

    #[test]
    fn a_gap_shorter_than_a_car_is_refused() {
        assert!(!accepts(10.0, 12.0, n(5.0, 10.0), None));
        assert!(!accepts(10.0, 12.0, None, n(6.0, 10.0)));
    }

    #[test]
    fn a_fast_follower_close_behind_is_refused_a_far_one_accepted() {
        // Follower at 15 m/s, 10 m behind a vehicle at 8 m/s: the IDM asks it to brake hard.
        let close = idm(15.0, 12.0, Some((10.0, 8.0)));
        assert!(close < -B_SAFE_MS2, "{close}");
        assert!(!accepts(8.0, 12.0, None, n(10.0, 15.0)));
        let far = idm(15.0, 12.0, Some((60.0, 8.0)));
        assert!(far >= -B_SAFE_MS2, "{far}");
        assert!(accepts(8.0, 12.0, None, n(60.0, 15.0)));
    }

    #[test]
    fn a_slow_leader_close_ahead_is_refused() {
        assert!(!accepts(15.0, 15.0, n(10.0, 2.0), None));
        assert!(accepts(15.0, 15.0, n(80.0, 14.0), None));
    }
}
