//! Deterministic seeds: every random draw of a sample comes from a generator seeded by a hash of
//! (base seed, epoch, scene index), so a sample never depends on worker count, order or thread.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Hashes a sequence of words into one well-mixed seed (SplitMix64 finaliser after each word).
pub fn mix(words: &[u64]) -> u64 {
    let mut h: u64 = 0x6A09_E667_F3BC_C908;
    for &w in words {
        let mut z = (h ^ w).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h = z ^ (z >> 31);
    }
    h
}

/// The generator of one sample: seeded by `hash(base_seed, epoch, scene_index)`.
pub fn sample_rng(base_seed: u64, epoch: u64, scene_index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix(&[base_seed, epoch, scene_index]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn every_word_matters() {
        let base = mix(&[1, 2, 3]);
        assert_ne!(base, mix(&[1, 2, 4]));
        assert_ne!(base, mix(&[1, 3, 3]));
        assert_ne!(base, mix(&[2, 2, 3]));
        assert_ne!(base, mix(&[3, 2, 1]), "order matters");
        assert_eq!(base, mix(&[1, 2, 3]));
        let a: f64 = sample_rng(0, 0, 5).random();
        let b: f64 = sample_rng(0, 1, 5).random();
        assert_ne!(a, b);
    }
}
