//! Whether two vehicles' bodies overlap: boxes of [`VEHICLE_LENGTH_M`] by [`VEHICLE_WIDTH_M`]
//! about their centres along their headings (a separating-axis test).

use super::idm::VEHICLE_LENGTH_M;
use super::lane_traffic::VEHICLE_WIDTH_M;

/// Whether the bodies at centres `a`, `b` with unit headings `ha`, `hb` (metres) overlap.
pub fn bodies_overlap(a: [f64; 2], ha: [f64; 2], b: [f64; 2], hb: [f64; 2]) -> bool {
    let half = [VEHICLE_LENGTH_M / 2.0, VEHICLE_WIDTH_M / 2.0];
    let axes = |h: [f64; 2]| [h, [-h[1], h[0]]];
    let (aa, ab) = (axes(ha), axes(hb));
    let d = [b[0] - a[0], b[1] - a[1]];
    aa.iter().chain(ab.iter()).all(|axis| {
        let extent = |ax: &[[f64; 2]; 2]| {
            half[0] * (ax[0][0] * axis[0] + ax[0][1] * axis[1]).abs()
                + half[1] * (ax[1][0] * axis[0] + ax[1][1] * axis[1]).abs()
        };
        (d[0] * axis[0] + d[1] * axis[1]).abs() <= extent(&aa) + extent(&ab)
    })
}

/// Whether any two of the bodies (centre, heading) overlap; `None` entries are absent.
pub fn any_overlap(bodies: &[Option<([f64; 2], [f64; 2])>]) -> bool {
    let reach = (VEHICLE_LENGTH_M.powi(2) + VEHICLE_WIDTH_M.powi(2)).sqrt();
    let mut present: Vec<([f64; 2], [f64; 2])> = bodies.iter().flatten().copied().collect();
    present.sort_by(|a, b| a.0[0].total_cmp(&b.0[0]));
    for (i, &(p, h)) in present.iter().enumerate() {
        for &(q, g) in present[i + 1..]
            .iter()
            .take_while(|(q, _)| q[0] - p[0] <= reach)
        {
            if (q[1] - p[1]).abs() <= reach && bodies_overlap(p, h, q, g) {
                return true;
            }
        }
    }
    false
}
