//! Seed 004's TD example: discount 0.1, alpha 0.5, three recorded episodes on a 3 x 2
//! gridworld whose exit from (3,1) pays +10; the Q-value of [(1,1), right] after each episode.
//!
//! The seed's worked values (0.1 after episode 1, (1 - 0.5) * 0.1 + 0.5 * 0.001 after episode 2)
//! come from updating each episode backwards (exit first) with a pair's first update taking
//! the sample itself (`UpdateOrder::Backward`, `LearningRate::FirstSampleThenConstant(0.5)`;
//! see `costate::dp`'s Q-learning docs). For contrast the example also prints textbook one-step
//! TD(0): updates in the order experienced, alpha = 0.5 throughout, Q = 0 at the start.
//! Writes `out/gridworld_q/q.csv` and `q.png`; ends with `RESULT {"q_after_episode":[...]}`.

use costate::dp::{DpError, LearningRate, QTable, UpdateOrder};
use costate_examples::problems::{SEED_ACTIONS, seed_cell, seed_episodes};
use costate_examples::{ExampleError, Series, line_plot, out_dir, result_line, write_csv};

/// The seed's worked solution after episodes 1 and 2.
const SEED: [f64; 2] = [0.1, (1.0 - 0.5) * 0.1 + 0.5 * 0.001];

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

fn main() -> Result<(), ExampleError> {
    let cell = |s: usize| format!("({},{})", s % 3 + 1, s / 3 + 1);
    for (i, episode) in seed_episodes().iter().enumerate() {
        let steps: Vec<String> = episode
            .iter()
            .map(|t| match t.next {
                Some(n) => format!("{} {} {}", cell(t.state), SEED_ACTIONS[t.action], cell(n)),
                None => format!(
                    "{} {} {:+}",
                    cell(t.state),
                    SEED_ACTIONS[t.action],
                    t.reward
                ),
            })
            .collect();
        println!("episode {}: {}", i + 1, steps.join(", "));
    }
    let seed_rule = q_after_episodes(
        UpdateOrder::Backward,
        LearningRate::FirstSampleThenConstant(0.5),
    )?;
    let td0 = q_after_episodes(UpdateOrder::Forward, LearningRate::Constant(0.5))?;
    println!("Q((1,1), right), discount 0.1, alpha 0.5");
    println!(
        "{:>7} {:>22} {:>14} {:>16}",
        "episode", "backward, first sample", "seed", "TD(0), Q0 = 0"
    );
    let mut rows = Vec::new();
    for e in 0..3 {
        let seed = SEED.get(e).map_or("...".to_string(), |v| format!("{v:.6}"));
        println!(
            "{:>7} {:>22.6} {:>14} {:>16.6}",
            e + 1,
            seed_rule[e],
            seed,
            td0[e]
        );
        rows.push(vec![
            (e + 1) as f64,
            seed_rule[e],
            SEED.get(e).copied().unwrap_or(f64::NAN),
            td0[e],
        ]);
    }
    println!(
        "the seed's values reproduced: {}",
        (0..2).all(|e| (seed_rule[e] - SEED[e]).abs() < 1e-15)
    );

    let dir = out_dir("gridworld_q")?;
    write_csv(
        &dir.join("q.csv"),
        &[
            "episode",
            "q_backward_first_sample",
            "q_seed",
            "q_td0_forward",
        ],
        &rows,
    )?;
    let pts = |v: &[f64]| {
        v.iter()
            .enumerate()
            .map(|(e, &y)| ((e + 1) as f64, y))
            .collect::<Vec<_>>()
    };
    line_plot(
        &dir.join("q.png"),
        "Q((1,1), right) per episode: seed 004, discount 0.1, alpha 0.5",
        "episode",
        "Q",
        &[
            Series::new("backward, first update takes the sample", pts(&seed_rule)),
            Series::dashed("one-step TD(0), forward, Q0 = 0", pts(&td0)),
            Series::reference("seed's worked values", pts(&SEED)),
        ],
    )?;
    result_line(&serde_json::json!({ "q_after_episode": seed_rule }));
    Ok(())
}
