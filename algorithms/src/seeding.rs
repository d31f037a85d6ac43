//! Named random streams derived from one seed (ALGORITHM.md §1.7).
//!
//! `stream(seed, name)` is ChaCha8 seeded with `seed` (expanded to 32 bytes by rand's
//! documented PCG32 procedure) on stream number `FNV-1a-64(name)`. ChaCha's 2⁶⁴ streams are
//! independent keystreams of the same key, so every consumer (`"td3/explore"`,
//! `"env/reset"`, …) draws from its own sequence, and adding a consumer never shifts the
//! numbers another one sees.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random stream called `name` of run seed `seed`.
#[must_use]
pub fn stream(seed: u64, name: &str) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(fnv1a64(name.as_bytes()));
    rng
}

/// The stream called `name` with the same key as `of` (the same run seed): for a consumer
/// that is handed another stream of the run rather than its seed.
#[must_use]
pub fn sibling(of: &ChaCha8Rng, name: &str) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::from_seed(of.get_seed());
    rng.set_stream(fnv1a64(name.as_bytes()));
    rng
}

/// FNV-1a, 64 bit: a fixed, documented hash, so stream numbers never change between builds.
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &b| (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_sibling_is_the_named_stream_of_the_same_seed() {
        let coins = stream(42, "c2hrl/hm-coins");
        assert_eq!(sibling(&coins, "c2hrl/tie-break"), stream(42, "c2hrl/tie-break"));
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let draw = |seed, name| stream(seed, name).random::<u64>();
        assert_eq!(draw(0, "env/reset"), draw(0, "env/reset"));
        assert_ne!(draw(0, "env/reset"), draw(0, "td3/explore"));
        assert_ne!(draw(0, "env/reset"), draw(1, "env/reset"));
    }
}
