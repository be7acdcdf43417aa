//! Seed 004's TD example, learned as `examples/gridworld_q.rs` learns it: the seed's worked
//! values after episodes 1 and 2 by backward updates with the first sample taken whole, and
//! the hand-computed one-step TD(0) values for contrast.

use costate::dp::{DpError, LearningRate, QTable, UpdateOrder};
use costate_examples::problems::{seed_cell, seed_episodes};

/// `Q((1,1), right)` after each of seed 004's episodes (discount 0.1, alpha 0.5), learned with
/// the given update order and learning-rate rule.
fn q_after_episodes(order: UpdateOrder, rate: LearningRate) -> Result<Vec<f64>, DpError> {
    let mut q = QTable::new(6, 5)?;
    let mut after = Vec::new();
    for episode in seed_episodes() {
        q.learn_episode(&episode, 0.1, rate, order)?;
        after.push(q.value(seed_cell(1, 1), 1)?);
    }
    Ok(after)
}

#[test]
fn backward_updates_with_the_first_sample_reproduce_the_seed() {
    let q = q_after_episodes(
        UpdateOrder::Backward,
        LearningRate::FirstSampleThenConstant(0.5),
    )
    .unwrap();
    assert!((q[0] - 0.1).abs() < 1e-15, "{q:?}");
    assert!(
        (q[1] - ((1.0 - 0.5) * 0.1 + 0.5 * 0.001)).abs() < 1e-15,
        "{q:?}"
    );
    // episode 3 by hand: Q(exit) = 10, Q((3,2), up) = 1 (first sample),
    // Q((2,2), right) = 0.5 * 0.1 + 0.5 * 0.1 = 0.1, Q((2,1), right) = 0.5 * 1 + 0.5 * 0.01,
    // Q((1,1), right) = 0.5 * 0.0505 + 0.5 * 0.1 * 0.505
    assert!(
        (q[2] - (0.5 * 0.0505 + 0.5 * 0.1 * 0.505)).abs() < 1e-15,
        "{q:?}"
    );
}

#[test]
fn one_step_td0_from_zero_moves_the_reward_back_one_state_per_episode() {
    let q = q_after_episodes(UpdateOrder::Forward, LearningRate::Constant(0.5)).unwrap();
    // Q(exit) = 5 after episode 1, Q((2,1), right) = 0.5 * 0.1 * 5 = 0.25 after episode 2,
    // then Q((1,1), right) = 0.5 * 0.1 * 0.25 in episode 3
    assert_eq!(q[0], 0.0);
    assert_eq!(q[1], 0.0);
    assert!((q[2] - 0.0125).abs() < 1e-15, "{q:?}");
}
