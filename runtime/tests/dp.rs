//! `costate::dp`: backward induction against seed 000's table, value iteration against an
//! exact linear solve of its policy's Bellman equation and against policy iteration, tabular
//! Q-learning against value iteration, the sweeps allocating nothing, and the typed errors.

use costate::dp::gridworld::stochastic_gridworld;
use costate::dp::{
    Buffer, DpError, Empty, Index, LearningRate, OffsetFault, Offsets, Options, PolicyIteration,
    QLearningOptions, QTable, Setting, Simulator, Status, Successor, TableBuilder, TableSimulator,
    Transition, TransitionTable, UpdateOrder, ValueIteration, backward_induction, q_learning,
};
use faer::Mat;
use faer::linalg::solvers::Solve;
use rand::SeedableRng;
use rand::rngs::StdRng;

/// Seed 000's five-state graph (A..E): each state may stay (edge reward 0) or traverse an
/// edge; the reward of an action is the current node's reward plus the edge's. Node rewards
/// A 0, B 0, C 0, D 100, E 0 (the terminal values V_N). The edges, read off the lecture's
/// tables (each value there is one of these backups): A-D -35, B-C -15, B-E -5, C-D -5,
/// D-E -10. Actions per state: stay, then its neighbours in alphabetical order.
fn seed_graph() -> (TransitionTable, Vec<f64>) {
    let node = [0.0, 0.0, 0.0, 100.0, 0.0];
    let edges = [
        (0, 3, -35.0),
        (1, 2, -15.0),
        (1, 4, -5.0),
        (2, 3, -5.0),
        (3, 4, -10.0),
    ];
    let mut b = TableBuilder::new(5);
    for s in 0..5 {
        b.action(s, node[s], [(s, 1.0)]).unwrap();
        let mut nbrs: Vec<(usize, f64)> = edges
            .iter()
            .filter_map(|&(i, j, r)| match s {
                _ if s == i => Some((j, r)),
                _ if s == j => Some((i, r)),
                _ => None,
            })
            .collect();
        nbrs.sort_by_key(|n| n.0);
        for (t, r) in nbrs {
            b.action(s, node[s] + r, [(t, 1.0)]).unwrap();
        }
    }
    (b.build().unwrap(), node.to_vec())
}

#[test]
fn backward_induction_reproduces_the_lecture_table() {
    let (table, terminal) = seed_graph();
    let sol = backward_induction(&table, 3, 1.0, &terminal).unwrap();
    // the lecture's tables: stage N-1, N-2, N-3 (our stages 2, 1, 0), policy as target state.
    // The extracted slide shows 165 for A at N-3 with policy D; its own backup says
    // -35 + V_{N-2}(D) = -35 + 300 = 265 (the 1 is an extraction error: the policy D and every
    // other entry of the row are consistent only with 265).
    let lecture: [([f64; 5], [usize; 5]); 3] = [
        ([265.0, 185.0, 295.0, 400.0, 290.0], [3, 4, 3, 3, 3]),
        ([165.0, 85.0, 195.0, 300.0, 190.0], [3, 4, 3, 3, 3]),
        ([65.0, 0.0, 95.0, 200.0, 90.0], [3, 1, 3, 3, 3]),
    ];
    assert_eq!(sol.values[3], terminal);
    for (t, (v, target)) in lecture.iter().enumerate() {
        assert_eq!(&sol.values[t][..], &v[..], "values at stage {t}");
        for s in 0..5 {
            let (_, row) = table.row(s, sol.policy[t][s] as usize).unwrap();
            assert_eq!(
                row[0].state as usize, target[s],
                "policy of {s} at stage {t}"
            );
        }
    }
    assert_eq!(sol.path(&table, 1).unwrap(), vec![1, 4, 3, 3]);
}

fn solve_vi(table: &TransitionTable<f64>, discount: f64) -> ValueIteration {
    let mut vi = ValueIteration::new(table.n_states());
    let r = vi.solve(table, discount, &Options::default()).unwrap();
    assert_eq!(r.status, Status::Converged);
    assert!(r.error_bound < 1e-8, "{r:?}");
    vi
}

/// `(I - discount P_pi) v = r_pi` solved densely (faer LU), for the policy's exact values.
fn exact_policy_values(table: &TransitionTable<f64>, discount: f64, policy: &[u32]) -> Vec<f64> {
    let n = table.n_states();
    let mut a = Mat::<f64>::identity(n, n);
    let mut rhs = Mat::<f64>::zeros(n, 1);
    for s in 0..n {
        let (r, row) = table.row(s, policy[s] as usize).unwrap();
        rhs[(s, 0)] = r;
        for e in row {
            a[(s, e.state as usize)] -= discount * e.probability;
        }
    }
    let v = a.partial_piv_lu().solve(&rhs);
    (0..n).map(|s| v[(s, 0)]).collect()
}

/// A seeded MDP with 1 to 4 actions per state and 1 to 5 successors per row (the general,
/// non-uniform sweep path), probabilities from normalised uniform weights.
fn random_mdp(n: usize, seed: u64) -> TransitionTable<f64> {
    use rand::RngExt;
    let mut rng = StdRng::seed_from_u64(seed);
    let mut b = TableBuilder::new(n);
    for s in 0..n {
        for _ in 0..rng.random_range(1..=4) {
            let k = rng.random_range(1..=5);
            let w: Vec<(usize, f64)> = (0..k)
                .map(|_| (rng.random_range(0..n), rng.random::<f64>() + 0.1))
                .collect();
            let total: f64 = w.iter().map(|x| x.1).sum();
            b.action(
                s,
                rng.random_range(-1.0..1.0),
                w.iter().map(|&(t, p)| (t, p / total)),
            )
            .unwrap();
        }
    }
    let t = b.build().unwrap();
    assert!(t.uniform_shape().is_none());
    t
}

#[test]
fn value_iteration_solves_the_bellman_equation_of_its_policy() {
    for (table, discount) in [
        (stochastic_gridworld::<f64>(8, 8, 7).unwrap(), 0.95),
        (random_mdp(60, 3), 0.9),
    ] {
        let vi = solve_vi(&table, discount);
        let exact = exact_policy_values(&table, discount, vi.policy());
        for s in 0..table.n_states() {
            assert!((vi.values()[s] - exact[s]).abs() < 1e-8, "state {s}");
            // no action does better than the policy's (Bellman optimality)
            for a in 0..table.n_actions(s) {
                let q = table.action_value(discount, &exact, s, a).unwrap();
                assert!(q <= exact[s] + 1e-9, "state {s} action {a}");
            }
        }
    }
}

#[test]
fn value_iteration_equals_policy_iteration() {
    for (table, discount) in [
        (stochastic_gridworld::<f64>(20, 15, 11).unwrap(), 0.97),
        (random_mdp(300, 5), 0.9),
    ] {
        let vi = solve_vi(&table, discount);
        let mut pi = PolicyIteration::new(table.n_states());
        let r = pi.solve(&table, discount, &Options::default()).unwrap();
        assert_eq!(r.status, Status::Converged, "{r:?}");
        assert!(r.improvements >= 1);
        assert_eq!(vi.policy(), pi.policy());
        let gap = vi
            .values()
            .iter()
            .zip(pi.values())
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(gap < 1e-8, "{gap}");
    }
}

#[test]
fn f32_probabilities_give_the_f64_solution_on_exact_probabilities() {
    // the gridworld's probabilities are multiples of 1/16: the two precisions hold the same
    // numbers, so the sweeps must agree bit for bit
    let (t32, t64) = (
        stochastic_gridworld::<f32>(30, 20, 9).unwrap(),
        stochastic_gridworld::<f64>(30, 20, 9).unwrap(),
    );
    let (mut v32, mut v64) = (ValueIteration::new(600), ValueIteration::new(600));
    let o = Options {
        max_sweeps: 50,
        ..Options::default()
    };
    v32.solve(&t32, 0.95, &o).unwrap();
    v64.solve(&t64, 0.95, &o).unwrap();
    assert_eq!(v32.values(), v64.values());
    // per row: three successors (8 bytes in f32, 16 in f64: u32 + padding + f64) and a reward
    assert_eq!(t32.bytes_per_sweep(), 2400 * (3 * 8 + 8));
    assert_eq!(t64.bytes_per_sweep(), 2400 * (3 * 16 + 8));
}

#[test]
fn q_learning_converges_to_the_value_iteration_solution() {
    let discount = 0.8;
    let table = stochastic_gridworld::<f64>(4, 4, 21).unwrap();
    let vi = solve_vi(&table, discount);
    let (mut sim, na) = TableSimulator::new(&table).unwrap();
    let mut q = QTable::new(table.n_states(), na).unwrap();
    let opts = QLearningOptions {
        discount,
        learning_rate: LearningRate::Visits { power: 0.8 },
        epsilon: 0.5,
        episodes: 10_000,
        max_steps: 100,
    };
    let mut rng = StdRng::seed_from_u64(2024);
    let report = q_learning(&mut sim, &mut q, &opts, &mut rng).unwrap();
    assert_eq!(report.steps, 1_000_000);
    // Q* from the value-iteration values
    let mut worst = 0.0f64;
    for s in 0..table.n_states() {
        for a in 0..na {
            let q_star = table.action_value(discount, vi.values(), s, a).unwrap();
            worst = worst.max((q.value(s, a).unwrap() - q_star).abs());
        }
    }
    let scale = vi.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // tolerance: 1.5 % of the largest |V*| (1.3 here; the seeded run reaches 0.7 %) on every
    // (state, action) pair
    assert!(
        worst < 0.015 * scale,
        "max |Q - Q*| = {worst}, |V*| up to {scale}"
    );
    for s in 0..table.n_states() {
        assert_eq!(
            q.greedy_action(s).unwrap(),
            vi.policy()[s] as usize,
            "state {s}"
        );
    }
}

#[test]
fn solves_allocate_nothing() {
    let table = stochastic_gridworld::<f32>(40, 40, 1).unwrap();
    let mut vi = ValueIteration::new(table.n_states());
    let mut pi = PolicyIteration::new(table.n_states());
    let (mut v, mut out) = (vec![0.0; 1600], vec![0.0; 1600]);
    let mut policy = vec![0u32; 1600];
    let mut sweeps = 0;
    let info = allocation_counter::measure(|| {
        sweeps += vi.solve(&table, 0.95, &Options::default()).unwrap().sweeps;
        sweeps += pi.solve(&table, 0.95, &Options::default()).unwrap().sweeps;
        for _ in 0..10 {
            table
                .bellman_sweep_with_policy(0.9, &v, &mut out, &mut policy)
                .unwrap();
            std::mem::swap(&mut v, &mut out);
            table.policy_sweep(0.9, &policy, &v, &mut out).unwrap();
        }
    });
    assert!(sweeps > 100);
    assert_eq!(info.count_total, 0, "{info:?}");
}

fn csr(
    n: usize,
    action_start: Vec<u32>,
    entry_start: Vec<u32>,
    entries: Vec<(u32, f64)>,
    rewards: Vec<f64>,
) -> Result<TransitionTable, DpError> {
    let entries = entries
        .into_iter()
        .map(|(state, probability)| Successor { state, probability })
        .collect();
    TransitionTable::from_csr(n, action_start, entry_start, entries, rewards)
}

/// A valid two-state table (state 0: one action to state 1; state 1: one action to 0 or 1
/// with probability 1/2 each) that each error case below breaks in one place.
#[derive(Clone)]
struct Csr {
    n: usize,
    action_start: Vec<u32>,
    entry_start: Vec<u32>,
    entries: Vec<(u32, f64)>,
    rewards: Vec<f64>,
}

impl Csr {
    fn valid() -> Self {
        Self {
            n: 2,
            action_start: vec![0, 1, 2],
            entry_start: vec![0, 1, 3],
            entries: vec![(1, 1.0), (0, 0.5), (1, 0.5)],
            rewards: vec![0.0, 1.0],
        }
    }

    /// The valid table with `change` applied, built.
    fn with(change: impl FnOnce(&mut Self)) -> Result<TransitionTable, DpError> {
        let mut c = Self::valid();
        change(&mut c);
        csr(c.n, c.action_start, c.entry_start, c.entries, c.rewards)
    }
}

#[test]
fn bad_tables_are_typed_errors() {
    assert!(Csr::with(|_| {}).is_ok());
    let e = csr(0, vec![0], vec![0], vec![], vec![]).unwrap_err();
    assert_eq!(
        e,
        DpError::Empty {
            what: Empty::NoStates
        }
    );
    assert_eq!(e.to_string(), "empty transition table: no states");
    // state 1 has no actions; row 1 (state 1, action 0) has no successors
    let e = Csr::with(|c| c.action_start = vec![0, 2, 2]).unwrap_err();
    assert_eq!(
        e,
        DpError::Empty {
            what: Empty::NoActions { state: 1 }
        }
    );
    assert_eq!(
        e.to_string(),
        "empty transition table: state 1 has no actions"
    );
    assert_eq!(
        Csr::with(|c| {
            c.entry_start = vec![0, 1, 1];
            c.entries.truncate(1);
        }),
        Err(DpError::Empty {
            what: Empty::NoSuccessors {
                state: 1,
                action: 0
            }
        })
    );
    // offsets of the wrong length, not ending at the data, decreasing
    let e = Csr::with(|c| c.action_start = vec![0, 2]).unwrap_err();
    assert_eq!(
        e,
        DpError::BadOffsets {
            what: Offsets::ActionStart,
            fault: OffsetFault::Count {
                len: 2,
                expected: 3
            },
        }
    );
    assert_eq!(
        e.to_string(),
        "inconsistent table: action_start has 2 offsets, expected 3"
    );
    let e = Csr::with(|c| c.entry_start = vec![0, 1, 2]).unwrap_err();
    assert_eq!(
        e,
        DpError::BadOffsets {
            what: Offsets::EntryStart,
            fault: OffsetFault::Ends {
                first: 0,
                last: 2,
                expected_last: 3
            },
        }
    );
    assert_eq!(
        e.to_string(),
        "inconsistent table: entry_start runs from 0 to 2, expected 0 to 3"
    );
    assert_eq!(
        Csr::with(|c| c.action_start = vec![0, 3, 2]),
        Err(DpError::BadOffsets {
            what: Offsets::ActionStart,
            fault: OffsetFault::Decreases { after: 1 },
        })
    );
    // probabilities summing to 0.9, beyond the tolerance, and within it
    assert!(matches!(
        Csr::with(|c| c.entries[2].1 = 0.4),
        Err(DpError::ProbabilitySum {
            state: 1,
            action: 0,
            ..
        })
    ));
    assert!(Csr::with(|c| c.entries[2].1 = 0.5 + 1e-12).is_ok());
    // a probability outside [0, 1] (though the row sums to 1), NaN
    for bad in [
        |c: &mut Csr| c.entries[1..].copy_from_slice(&[(0, 1.5), (1, -0.5)]),
        |c: &mut Csr| c.entries[1].1 = f64::NAN,
    ] {
        assert!(matches!(
            Csr::with(bad),
            Err(DpError::BadProbability { .. })
        ));
    }
    let e = Csr::with(|c| c.entries[2].0 = 2).unwrap_err();
    assert_eq!(
        e,
        DpError::BadIndex {
            what: Index::SuccessorState,
            index: 2,
            len: 2,
        }
    );
    assert_eq!(
        e.to_string(),
        "successor state index 2 out of range (there are 2)"
    );
    assert!(matches!(
        Csr::with(|c| c.rewards[1] = f64::NAN),
        Err(DpError::NonFiniteReward { state: 1, .. })
    ));
    // f32 rows are held to their own tolerance
    let t32 = TransitionTable::<f32>::from_csr(
        1,
        vec![0, 1],
        vec![0, 3],
        vec![
            Successor {
                state: 0,
                probability: 0.1
            };
            3
        ],
        vec![0.0],
    );
    assert!(matches!(t32, Err(DpError::ProbabilitySum { .. })));

    // the builder: states out of order, out of range, skipped
    let mut b = TableBuilder::<f64>::new(3);
    b.action(1, 0.0, [(0, 1.0)]).unwrap();
    let e = b.action(0, 0.0, [(0, 1.0)]).unwrap_err();
    assert_eq!(e, DpError::StateOrder { state: 0, after: 1 });
    assert_eq!(e.to_string(), "state 0 added after state 1");
    assert!(matches!(
        b.action(3, 0.0, [(0, 1.0)]),
        Err(DpError::BadIndex { .. })
    ));
    b.action(2, 0.0, [(0, 1.0)]).unwrap();
    assert_eq!(
        b.build(),
        Err(DpError::Empty {
            what: Empty::NoActions { state: 0 }
        })
    );
}

#[test]
fn bad_arguments_are_typed_errors() {
    assert_eq!(
        stochastic_gridworld::<f64>(0, 3, 0),
        Err(DpError::Empty {
            what: Empty::Grid {
                width: 0,
                height: 3
            }
        })
    );
    let t = stochastic_gridworld::<f64>(3, 3, 0).unwrap();
    let (v, mut out) = (vec![0.0; 9], vec![0.0; 9]);
    for d in [-0.1, 1.5, f64::NAN] {
        assert!(matches!(
            t.bellman_sweep(d, &v, &mut out),
            Err(DpError::InvalidOption {
                option: Setting::Discount,
                ..
            })
        ));
    }
    let e = t.bellman_sweep(1.5, &v, &mut out).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid option `discount`: must be in [0, 1]"
    );
    let mut vi = ValueIteration::new(9);
    assert!(matches!(
        vi.solve(&t, 1.0, &Options::default()),
        Err(DpError::InvalidOption { .. })
    ));
    let bad_tol = Options {
        tolerance: f64::NAN,
        ..Options::default()
    };
    assert!(matches!(
        vi.solve(&t, 0.9, &bad_tol),
        Err(DpError::InvalidOption { .. })
    ));
    assert_eq!(
        ValueIteration::new(8).solve(&t, 0.9, &Options::default()),
        Err(DpError::LengthMismatch {
            what: Buffer::Workspace,
            len: 8,
            expected: 9,
        })
    );
    let e = t.bellman_sweep(0.9, &v[..8], &mut out).unwrap_err();
    assert_eq!(
        e,
        DpError::LengthMismatch {
            what: Buffer::Values,
            len: 8,
            expected: 9,
        }
    );
    assert_eq!(e.to_string(), "values has 8 entries, the table 9 states");
    assert_eq!(
        t.bellman_sweep(0.9, &v, &mut out[..8]),
        Err(DpError::LengthMismatch {
            what: Buffer::Out,
            len: 8,
            expected: 9,
        })
    );
    assert_eq!(
        t.policy_sweep(0.9, &[0; 10], &v, &mut out),
        Err(DpError::LengthMismatch {
            what: Buffer::Policy,
            len: 10,
            expected: 9,
        })
    );
    let mut nan = v.clone();
    nan[4] = f64::NAN;
    assert_eq!(
        t.bellman_sweep(0.9, &nan, &mut out),
        Err(DpError::NonFiniteValue { state: 4 })
    );
    vi.values_mut()[2] = f64::INFINITY;
    assert_eq!(
        vi.solve(&t, 0.9, &Options::default()),
        Err(DpError::NonFiniteValue { state: 2 })
    );
    assert!(matches!(
        t.policy_sweep(0.9, &[4; 9], &v, &mut out),
        Err(DpError::BadIndex { .. })
    ));
    assert!(matches!(t.row(9, 0), Err(DpError::BadIndex { .. })));
    assert!(matches!(t.row(0, 4), Err(DpError::BadIndex { .. })));
    assert!(matches!(
        backward_induction(&t, 2, 1.0, &[f64::NAN; 9]),
        Err(DpError::NonFiniteReward { .. })
    ));
    assert_eq!(
        backward_induction(&t, 2, 1.0, &[0.0; 3]),
        Err(DpError::LengthMismatch {
            what: Buffer::Terminal,
            len: 3,
            expected: 9,
        })
    );

    // Q-learning
    let e = QTable::new(0, 4).unwrap_err();
    assert_eq!(
        e,
        DpError::Empty {
            what: Empty::QTable {
                states: 0,
                actions: 4
            }
        }
    );
    assert_eq!(
        e.to_string(),
        "empty transition table: Q table of 0 states x 4 actions"
    );
    let mut q = QTable::new(9, 4).unwrap();
    let e = q.state_values(&mut [0.0; 8]).unwrap_err();
    assert_eq!(
        e,
        DpError::LengthMismatch {
            what: Buffer::StateValues,
            len: 8,
            expected: 9,
        }
    );
    assert_eq!(e.to_string(), "out has 8 entries, the Q table 9 states");
    let step = Transition {
        state: 0,
        action: 1,
        reward: 1.0,
        next: Some(3),
    };
    for rate in [
        LearningRate::Constant(0.0),
        LearningRate::Constant(1.5),
        LearningRate::Visits { power: 0.5 },
    ] {
        assert!(matches!(
            q.update(&step, 0.9, rate),
            Err(DpError::InvalidOption { .. })
        ));
    }
    let rate = LearningRate::Constant(0.5);
    assert!(matches!(
        q.update(
            &Transition {
                reward: f64::NAN,
                ..step
            },
            0.9,
            rate
        ),
        Err(DpError::NonFiniteReward { .. })
    ));
    assert!(matches!(
        q.update(
            &Transition {
                next: Some(9),
                ..step
            },
            0.9,
            rate
        ),
        Err(DpError::BadIndex { .. })
    ));
    assert!(matches!(
        q.update(&Transition { action: 4, ..step }, 0.9, rate),
        Err(DpError::BadIndex { .. })
    ));
    assert!(matches!(
        q.learn_episode(&[step, step], 0.9, rate, UpdateOrder::Backward),
        Ok(())
    ));
    assert_eq!(q.value(0, 1).unwrap(), 0.75);

    struct Broken;
    impl Simulator for Broken {
        fn start<R: rand::Rng + ?Sized>(&mut self, _: &mut R) -> usize {
            0
        }
        fn step<R: rand::Rng + ?Sized>(
            &mut self,
            _: usize,
            _: usize,
            _: &mut R,
        ) -> costate::dp::Outcome {
            costate::dp::Outcome {
                reward: f64::INFINITY,
                next: Some(1),
            }
        }
    }
    let mut rng = StdRng::seed_from_u64(0);
    let opts = QLearningOptions::default();
    assert!(matches!(
        q_learning(&mut Broken, &mut q, &opts, &mut rng),
        Err(DpError::NonFiniteReward { .. })
    ));
    let eps = QLearningOptions {
        epsilon: 2.0,
        ..opts
    };
    assert!(matches!(
        q_learning(&mut Broken, &mut q, &eps, &mut rng),
        Err(DpError::InvalidOption { .. })
    ));
    let (table, _) = seed_graph();
    // state 0 (A) may stay or go to D, state 1 (B) stay or go to C or E
    let e = TableSimulator::new(&table).unwrap_err();
    assert_eq!(
        e,
        DpError::UnequalActions {
            state: 1,
            actions: 3,
            expected: 2,
        }
    );
    assert_eq!(
        e.to_string(),
        "state 1 has 3 actions, state 0 2: a Q table needs the same number"
    );
}
