//! The exponential of a softmax's shifted scores, written out for speed.

/// `e^x` for `x <= 0` (a softmax's shifted scores), within 2 ulp of the exact value (Cephes'
/// `expf`: `x = n ln 2 + r`, a degree-6 polynomial in `r`, times `2^n`), and 0 below the
/// smallest normal result, where a weight under 1e-38 changes no sum at f32 precision.
///
/// Written out rather than calling the C library's `expf`: this crate's loops are compiled for
/// SSE2 and the library's AVX-512 `expf` costs a register-state transition on every return
/// (measured: 60 % of the attention's time went to the instruction after the call).
pub(super) fn exp_or_zero(x: f32) -> f32 {
    if x < MIN_EXP_ARG {
        return 0.0;
    }
    let n = (x * std::f32::consts::LOG2_E + 0.5).floor();
    let r = x - n * 0.693_359_4 - n * -2.121_944_4e-4;
    let p = 1.987_569_2e-4;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 0.166_666_65;
    let p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    y * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

/// `ln` of the smallest normal f32 (about -87.34).
const MIN_EXP_ARG: f32 = -87.33;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_within_2_ulp_of_f64_exp() {
        let mut x = -87.3f32;
        while x <= 0.0 {
            let want = (x as f64).exp();
            let got = exp_or_zero(x) as f64;
            assert!(
                ((got - want) / want).abs() < 2.5e-7,
                "exp({x}) = {got}, want {want}"
            );
            x += 0.013;
        }
        assert_eq!(exp_or_zero(0.0), 1.0);
        assert_eq!(exp_or_zero(-100.0), 0.0);
    }
}
