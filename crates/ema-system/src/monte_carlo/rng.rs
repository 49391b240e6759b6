//! The random numbers of the draws: counter-based, a pure function of (seed, sample index,
//! key, draw counter), with no generator state.

/// SplitMix64's output function: a bijection of u64 with full avalanche.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// FNV-1a of the key: the same number on every platform (unlike `std`'s hasher).
pub(super) fn key_hash(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A uniform number in the open interval (0, 1) from the four counters.
pub(super) fn unit_interval(seed: u64, index: u64, key: u64, counter: u64) -> f64 {
    let bits = mix(mix(mix(mix(seed) ^ index) ^ key) ^ counter);
    // The top 53 bits, centred in their cell: never 0 (ln) nor 1.
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}
