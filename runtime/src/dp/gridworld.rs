//! A seeded stochastic gridworld, defined by an integer hash so that another program (the
//! SciPy side of `scripts/compare_dp.py`) can build the same table bit for bit.
//!
//! `width x height` cells, state `s = y * width + x`; four actions, `a = 0..4` = up (`y - 1`),
//! right (`x + 1`), down (`y + 1`), left (`x - 1`). Row `k = 4 s + a` draws
//! `h = splitmix64(seed + (k + 1) * 0x9E3779B97F4A7C15)` (the `k`-th output of a SplitMix64
//! stream started at `seed`; wrapping arithmetic) and has three successors, in this order:
//! - the intended neighbour with probability `p = (4 + (h & 3)) / 8` (0.5 to 0.875),
//! - the neighbours in the directions `(a + 1) % 4` and `(a + 3) % 4` with `(1 - p) / 2` each;
//!
//! a move off the grid stays in `s` (so a row may list `s` more than once). The reward is
//! `r(s, a) = -(h >> 11) / 2^53`, in `(-1, 0]`. Every probability is a multiple of 1/16, exact
//! in `f32` and `f64`, and each row sums to one exactly.

use super::table::{Probability, Successor, TransitionTable};
use super::{Count, DpError, Empty};
use crate::splitmix::{GOLDEN, mix};

/// The hash of row `k` of the gridworld with `seed`.
pub fn row_hash(seed: u64, k: u64) -> u64 {
    mix(seed.wrapping_add(k.wrapping_add(1).wrapping_mul(GOLDEN)))
}

/// The seeded `width x height` gridworld of the [module docs](self).
pub fn stochastic_gridworld<P: Probability>(
    width: usize,
    height: usize,
    seed: u64,
) -> Result<TransitionTable<P>, DpError> {
    let n = width.checked_mul(height).ok_or(DpError::TooLarge {
        what: Count::States,
    })?;
    if n == 0 {
        return Err(DpError::Empty {
            what: Empty::Grid { width, height },
        });
    }
    let rows = n
        .checked_mul(4)
        .ok_or(DpError::TooLarge { what: Count::Rows })?;
    let too_large = |what| DpError::TooLarge { what };
    u32::try_from(rows.checked_mul(3).ok_or(too_large(Count::Entries))?)
        .map_err(|_| too_large(Count::Entries))?;
    let action_start: Vec<u32> = (0..=n).map(|s| (4 * s) as u32).collect();
    let entry_start: Vec<u32> = (0..=rows).map(|k| (3 * k) as u32).collect();
    let mut entries = Vec::with_capacity(3 * rows);
    let mut rewards = Vec::with_capacity(rows);
    let neighbour = |x: usize, y: usize, dir: usize| -> u32 {
        let (nx, ny) = match dir {
            0 if y > 0 => (x, y - 1),
            1 if x + 1 < width => (x + 1, y),
            2 if y + 1 < height => (x, y + 1),
            3 if x > 0 => (x - 1, y),
            _ => (x, y),
        };
        (ny * width + nx) as u32
    };
    for y in 0..height {
        for x in 0..width {
            let s = y * width + x;
            for a in 0..4 {
                let h = row_hash(seed, (4 * s + a) as u64);
                let p = (4 + (h & 3)) as f64 / 8.0;
                let side = P::from_f64((1.0 - p) / 2.0);
                entries.push(Successor {
                    state: neighbour(x, y, a),
                    probability: P::from_f64(p),
                });
                entries.push(Successor {
                    state: neighbour(x, y, (a + 1) % 4),
                    probability: side,
                });
                entries.push(Successor {
                    state: neighbour(x, y, (a + 3) % 4),
                    probability: side,
                });
                rewards.push(-((h >> 11) as f64) / (1u64 << 53) as f64);
            }
        }
    }
    TransitionTable::from_csr(n, action_start, entry_start, entries, rewards)
}
