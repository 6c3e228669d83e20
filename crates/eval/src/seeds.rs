//! Deterministic seed derivation: every problem and run gets its own seed from the root seed,
//! a stream tag and its indices, so results do not depend on thread count or run order.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The SplitMix64 finaliser: a bijective mix of 64 bits.
#[must_use]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hashes a tag string into 64 bits (FNV-1a, then mixed).
#[must_use]
fn tag_hash(tag: &str) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in tag.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01B3);
    }
    mix(h)
}

/// The seed of item `index` in stream `tag` under `root`.
#[must_use]
pub fn derive_seed(root: u64, tag: &str, index: u64) -> u64 {
    mix(mix(root ^ tag_hash(tag)).wrapping_add(index))
}

/// A ChaCha8 generator seeded by [`derive_seed`].
#[must_use]
pub fn rng_for(root: u64, tag: &str, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(root, tag, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_indices_give_distinct_seeds() {
        let mut seen = std::collections::HashSet::new();
        for tag in ["free", "five", "cluttered", "hard"] {
            for i in 0..1000 {
                assert!(seen.insert(derive_seed(7, tag, i)), "{tag} {i}");
            }
        }
        assert_eq!(derive_seed(7, "free", 3), derive_seed(7, "free", 3));
        assert_ne!(derive_seed(7, "free", 3), derive_seed(8, "free", 3));
    }
}
