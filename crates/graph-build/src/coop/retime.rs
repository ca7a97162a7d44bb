//! Beta re-timing of a ground-truth future (SPEC section 2): `q(t) = p(beta * t)`.

/// Re-times a future. `p` holds `p(0)` (the step-19 position) followed by `p(1) ..= p(H)`;
/// the result holds `q(1) ..= q(H)` with `q(t) = p(beta t)`:
/// linear interpolation between steps for fractional times, and for `beta t > H` linear
/// extrapolation with the last step's velocity `p(H) - p(H-1)`.
///
/// Preconditions: `p.len() >= 2` (H >= 1); `beta` finite and `>= 0`. Units: positions in metres
/// (any frame), times in steps.
pub fn retime(p: &[[f64; 2]], beta: f64) -> Vec<[f64; 2]> {
    debug_assert!(p.len() >= 2 && beta.is_finite() && beta >= 0.0);
    let h = p.len() - 1;
    (1..=h).map(|t| at(p, beta * t as f64)).collect()
}

/// `p(tau)` for a real time `tau >= 0`, steps.
fn at(p: &[[f64; 2]], tau: f64) -> [f64; 2] {
    let h = p.len() - 1;
    let lerp =
        |a: [f64; 2], b: [f64; 2], w: f64| [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])];
    if tau >= h as f64 {
        // Extrapolate from p(H) with velocity p(H) - p(H-1); w = tau - H >= 0.
        let (a, b) = (p[h - 1], p[h]);
        let w = tau - h as f64;
        return [b[0] + w * (b[0] - a[0]), b[1] + w * (b[1] - a[1])];
    }
    let i = tau.floor() as usize;
    lerp(p[i], p[i + 1], tau - i as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// p(t) = (t^2, -t) for t = 0..=4 (H = 4): a curve, so interpolation errors would show.
    fn curve() -> Vec<[f64; 2]> {
        (0..=4).map(|t| [(t * t) as f64, -(t as f64)]).collect()
    }

    #[test]
    fn beta_one_is_the_identity() {
        assert_eq!(retime(&curve(), 1.0), curve()[1..]);
    }

    #[test]
    fn beta_half_interpolates() {
        // q(t) = p(t/2): t=1 -> p(0.5) = (0.5, -0.5); t=2 -> p(1); t=3 -> p(1.5) = (2.5, -1.5);
        // t=4 -> p(2) = (4, -2).
        assert_eq!(
            retime(&curve(), 0.5),
            [[0.5, -0.5], [1.0, -1.0], [2.5, -1.5], [4.0, -2.0]]
        );
    }

    #[test]
    fn beta_one_and_a_half_interpolates_then_extrapolates() {
        // t=1 -> p(1.5) = (2.5, -1.5); t=2 -> p(3) = (9, -3);
        // t=3 -> p(4.5): beyond H = 4, p(4) + 0.5 (p(4) - p(3)) = (16 + 3.5, -4.5);
        // t=4 -> p(6) = p(4) + 2 (7, -1) = (30, -6).
        assert_eq!(
            retime(&curve(), 1.5),
            [[2.5, -1.5], [9.0, -3.0], [19.5, -4.5], [30.0, -6.0]]
        );
    }

    #[test]
    fn beta_two_extrapolates() {
        // t=1 -> p(2) = (4, -2); t=2 -> p(4) = (16, -4); t=3 -> p(6) = (30, -6);
        // t=4 -> p(8) = p(4) + 4 (7, -1) = (44, -8).
        assert_eq!(
            retime(&curve(), 2.0),
            [[4.0, -2.0], [16.0, -4.0], [30.0, -6.0], [44.0, -8.0]]
        );
    }

    #[test]
    fn beta_zero_stays_at_the_start() {
        assert_eq!(retime(&curve(), 0.0), [[0.0, 0.0]; 4]);
    }
}
