//! SplitMix64 (Steele, Lea & Flood 2014): the one integer hash behind the crate's
//! reproducible, dependency-free streams (`adp::plant::ProbingNoise`, `dp::gridworld`).

/// The stream's increment, `2^64 / phi` rounded to odd.
pub(crate) const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
