//! Standard normal draws for the generator: Box-Muller over the seeded generator, so no
//! distribution crate is needed. The same seed gives the same draws on the same platform; across
//! platforms the C library's `ln` and `cos` may round their last bit differently.

use rand::Rng;

/// One standard normal draw: two uniforms through Box-Muller (the cosine branch).
pub fn normal(rng: &mut impl Rng) -> f64 {
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
