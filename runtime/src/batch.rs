//! Many independent problems solved at once across cores (the `parallel` feature, on rayon):
//! initial states, parameters, a fleet of MPC controllers, Monte-Carlo runs.
//!
//! A [`Batch`] owns a thread pool and one workspace per worker thread (a [`crate::ddp::Solver`],
//! an [`crate::mpc::Mpc`], anything the solve reuses), built on the worker's first problem and
//! kept for the next calls, so a solve allocates no more than it does serially. The results come
//! back in the problems' order. Each problem is solved by one thread from start to end, by the
//! same code as a serial solve, so the results are bit for bit those of solving the problems
//! one after another, provided the solve does not read what the workspace kept from an earlier
//! problem: a [`crate::ddp::Solver`] solve starts from its warm start alone, an
//! [`crate::mpc::Mpc`] does after [`crate::mpc::Mpc::reset`].
//!
//! Past one machine the problems are independent jobs for an existing scheduler (GNU parallel,
//! Slurm, Ray): the fleet example `examples/examples/mpc_fleet.rs` reads problems as JSON
//! lines on stdin and writes results as JSON lines on stdout, and its docs show the recipe.
//!
//! ```
//! use costate::batch::Batch;
//! use costate::ddp::{Options, Problem, Solver, WarmStart};
//! use costate::model::{LinearDynamics, QuadraticCost, QuadraticTerminalCost};
//! use costate::nalgebra::{matrix, vector, SMatrix, SVector};
//!
//! // a double integrator brought to the origin from 100 initial offsets, on two threads
//! let m = LinearDynamics::new(matrix![1.0, 0.1; 0.0, 1.0], matrix![0.005; 0.1]);
//! let cost = QuadraticCost::new(SMatrix::identity(), SMatrix::identity() * 0.1);
//! let terminal = QuadraticTerminalCost::new(SMatrix::identity() * 10.0, Default::default());
//! let problem = Problem::new(&m, &cost, &terminal);
//! let starts: Vec<SVector<f64, 2>> = (0..100).map(|i| vector![0.01 * i as f64, 0.0]).collect();
//! let zeros = [SVector::<f64, 1>::zeros(); 30];
//! let mut batch = Batch::new(2)?;
//! let costs = batch.map(&starts, || Solver::<2, 1>::new(30), |solver, x0| {
//!     solver
//!         .ilqr(&problem, x0, WarmStart::Controls(&zeros), &Options::default())
//!         .map(|s| s.cost)
//! });
//! assert_eq!(costs.len(), 100);
//! assert!(costs[0].as_ref().is_ok_and(|&c| c == 0.0)); // from the origin, nothing to do
//! # Ok::<(), costate::batch::BatchError>(())
//! ```

use std::sync::{Mutex, PoisonError, TryLockError};

use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuildError, ThreadPoolBuilder};

/// Why a [`Batch`] could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    /// The operating system refused the worker threads.
    #[error("the batch's thread pool could not be built: {0}")]
    ThreadPool(#[from] ThreadPoolBuildError),
}

/// A thread pool and one workspace `W` per worker: [`Batch::map`] solves independent problems
/// across the workers (see the [module docs](self)).
pub struct Batch<W> {
    pool: ThreadPool,
    /// Slot `i` belongs to the pool's thread `i`; the lock is only ever taken by that thread
    /// (it is there because the slots are shared with the workers, not for contention).
    workspaces: Vec<Mutex<Option<W>>>,
}

impl<W> core::fmt::Debug for Batch<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Batch")
            .field("threads", &self.threads())
            .field("workspaces", &self.workspaces_built())
            .finish()
    }
}

impl<W> Batch<W> {
    /// The number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// How many workers have built their workspace so far (at most [`Batch::threads`]).
    pub fn workspaces_built(&self) -> usize {
        self.workspaces
            .iter()
            .filter(|w| w.lock().unwrap_or_else(PoisonError::into_inner).is_some())
            .count()
    }
}

impl<W: Send> Batch<W> {
    /// A batch on `threads` worker threads (`0`: rayon's default, the `RAYON_NUM_THREADS`
    /// environment variable or else one per logical core). No workspace is built yet.
    pub fn new(threads: usize) -> Result<Self, BatchError> {
        let pool = ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("costate-batch-{i}"))
            .build()?;
        let workspaces = (0..pool.current_num_threads())
            .map(|_| Mutex::new(None))
            .collect();
        Ok(Self { pool, workspaces })
    }

    /// `solve(workspace, problem)` for every problem, across the workers, in the problems'
    /// order. A worker builds its workspace with `workspace()` on its first problem (of this
    /// call or an earlier one) and reuses it for every later one.
    pub fn map<P, R>(
        &mut self,
        problems: &[P],
        workspace: impl Fn() -> W + Sync,
        solve: impl Fn(&mut W, &P) -> R + Sync,
    ) -> Vec<R>
    where
        P: Sync,
        R: Send,
    {
        let slots = &self.workspaces;
        self.pool.install(|| {
            problems
                .par_iter()
                .map(|problem| {
                    // inside `install` every closure runs on a pool thread, so the index is
                    // always there; slot 0 (shared under its lock) would still be correct
                    let i = rayon::current_thread_index().unwrap_or(0);
                    match slots[i].try_lock() {
                        Ok(mut slot) => solve(slot.get_or_insert_with(&workspace), problem),
                        Err(TryLockError::Poisoned(slot)) => {
                            solve(slot.into_inner().get_or_insert_with(&workspace), problem)
                        }
                        // this thread holds its slot already: `solve` itself ran rayon work
                        // and the pool handed this thread another problem meanwhile; a
                        // workspace of its own keeps it correct (and free of a deadlock)
                        Err(TryLockError::WouldBlock) => solve(&mut workspace(), problem),
                    }
                })
                .collect()
        })
    }
}
