//! Path resampling (SPEC section 2): a cooperative path is the polyline
//! `[p(0), q(1), ..., q(H)]` resampled at exact 2 m arc-length spacing.

/// Arc-length spacing of path points, metres.
pub const PATH_SPACING_M: f64 = 2.0;
/// Most points a path keeps (SPEC section 2 decision): its first 256, i.e. 512 m.
pub const MAX_PATH_POINTS: usize = 256;

/// Points at arc length `s = 2, 4, ... <= min(total length, 512 m)` along `polyline` (metres;
/// the start point itself is not included): at most [`MAX_PATH_POINTS`], and the walk stops
/// there, so the work is bounded whatever the polyline's length. If the polyline is shorter than
/// 2 m the path is one point, its last point (`q(H)`).
///
/// Preconditions: `polyline.len() >= 1`; finite coordinates. Zero-length segments are allowed.
pub fn resample_path(polyline: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut next_s = PATH_SPACING_M;
    let mut s0 = 0.0;
    for w in polyline.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let s1 = s0 + len;
        while next_s <= s1 && len > 0.0 {
            if out.len() == MAX_PATH_POINTS {
                return out;
            }
            let u = (next_s - s0) / len;
            out.push([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]);
            next_s += PATH_SPACING_M;
        }
        s0 = s1;
    }
    if out.is_empty() {
        out.push(*polyline.last().expect("precondition: at least one point"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_hand_computed() {
        // 7 m along +x: points at 2, 4, 6.
        assert_eq!(
            resample_path(&[[0.0, 0.0], [3.0, 0.0], [7.0, 0.0]]),
            [[2.0, 0.0], [4.0, 0.0], [6.0, 0.0]]
        );
        // Exactly 4 m: s = 4 <= 4 is included.
        assert_eq!(
            resample_path(&[[0.0, 0.0], [0.0, 4.0]]),
            [[0.0, 2.0], [0.0, 4.0]]
        );
    }

    #[test]
    fn corner_is_followed_by_arc_length() {
        // 1.5 m east then north: s = 2 is 0.5 m up the second leg.
        assert_eq!(
            resample_path(&[[0.0, 0.0], [1.5, 0.0], [1.5, 3.0]]),
            [[1.5, 0.5], [1.5, 2.5]]
        );
    }

    #[test]
    fn short_path_is_its_last_point() {
        assert_eq!(
            resample_path(&[[0.0, 0.0], [1.0, 1.0], [1.2, 1.1]]),
            [[1.2, 1.1]]
        );
        assert_eq!(
            resample_path(&[[5.0, 5.0]; 31]),
            [[5.0, 5.0]],
            "a stationary actor"
        );
    }

    #[test]
    fn long_paths_keep_their_first_256_points() {
        // 10 km in one segment: 5,000 points without the cap; the first 256 are kept.
        let pts = resample_path(&[[0.0, 0.0], [10_000.0, 0.0]]);
        assert_eq!(pts.len(), MAX_PATH_POINTS);
        assert_eq!(pts[0], [2.0, 0.0]);
        assert_eq!(pts[255], [512.0, 0.0]);
        // Exactly 512 m: all 256 points; 514 m: still 256.
        assert_eq!(resample_path(&[[0.0, 0.0], [0.0, 512.0]]).len(), 256);
        assert_eq!(resample_path(&[[0.0, 0.0], [0.0, 514.0]]).len(), 256);
        // A corrupt 1e9 m jump returns at once with 256 points (the walk stops at the cap).
        let pts = resample_path(&[[0.0, 0.0], [1.0, 0.0], [1e9, 1e9]]);
        assert_eq!(pts.len(), 256);
    }

    #[test]
    fn spacing_is_two_metres_on_a_real_shaped_curve() {
        // A quarter circle of radius 20 m sampled at 31 points (a turning vehicle's future),
        // with repeated points (a stop) in the middle.
        let mut poly: Vec<[f64; 2]> = (0..=30)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 * k as f64 / 30.0;
                [20.0 * a.sin(), 20.0 - 20.0 * a.cos()]
            })
            .collect();
        poly.insert(15, poly[15]);
        let pts = resample_path(&poly);
        // Arc length of the polyline up to each output point, measured independently.
        let arc_to = |p: [f64; 2]| -> f64 {
            let mut s = 0.0;
            for w in poly.windows(2) {
                let (a, b) = (w[0], w[1]);
                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                let cross = (p[0] - a[0]) * (b[1] - a[1]) - (p[1] - a[1]) * (b[0] - a[0]);
                let dot = (p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1]);
                if len > 0.0 && cross.abs() < 1e-9 * len && dot >= 0.0 && dot <= len * len {
                    return s + dot / len;
                }
                s += len;
            }
            panic!("point {p:?} is not on the polyline");
        };
        let total: f64 = poly
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        assert_eq!(pts.len(), (total / 2.0).floor() as usize);
        for (k, p) in pts.iter().enumerate() {
            assert!(
                (arc_to(*p) - 2.0 * (k + 1) as f64).abs() < 1e-4,
                "point {k}"
            );
        }
    }
}
