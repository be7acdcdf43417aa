//! Where a workspace keeps its per-knot buffers: on the heap, sized at run time ([`Heap`], with
//! the `std` feature), or inline, sized by a const generic ([`Fixed`], also without `std`).
//!
//! [`super::Solver`] and [`crate::mpc::Mpc`] are generic over a [`Storage`]; the algorithm is
//! the same code for both. A storage names a buffer type per element type (a generic
//! associated type) that dereferences to a slice of the knots in use, so the solver indexes,
//! iterates and copies it as it would a `Vec`, and it names the per-iteration log kept by a
//! solve (per entry type: the inner solver's [`IterationLog`], the augmented Lagrangian's
//! [`super::OuterIterationLog`]).

use core::fmt::Debug;
use core::ops::{Deref, DerefMut};

use super::IterationLog;

mod sealed {
    pub trait Sealed {}
}

/// How a workspace stores its per-knot buffers and its log: [`Heap`] or [`Fixed`] (sealed: the
/// solver relies on a buffer holding the length it was built with).
pub trait Storage: sealed::Sealed + Debug + Clone {
    /// A buffer of knots, a slice to the solver.
    type Buf<T: Copy + Debug>: Deref<Target = [T]> + DerefMut + Clone + Debug;
    /// The per-iteration log of a solve, of entries `E`.
    type Log<E: Copy + Debug>: IterationRecord<E>;

    /// A buffer of knots that only some models need (DDP's kept
    /// [`StageSensitivities`](crate::model::ode::StageSensitivities)), built when a solve first
    /// asks for one: of any length on the heap, of [`Fixed`]'s second capacity inline.
    type Kept<T: Copy + Debug>: Deref<Target = [T]> + DerefMut + Clone + Debug;

    /// A buffer of `len` copies of `value` (at most the storage's capacity, for [`Fixed`]).
    fn buffer<T: Copy + Debug>(len: usize, value: T) -> Self::Buf<T>;

    /// A kept buffer of `len` copies of `value` (at most `KEPT` of them, for [`Fixed`]).
    fn kept<T: Copy + Debug>(len: usize, value: T) -> Self::Kept<T>;

    /// The most knots a kept buffer holds (`KEPT` for [`Fixed`], unbounded on the heap).
    fn kept_capacity() -> usize;
}

/// What a solve does with its log entries `E` (by default [`IterationLog`]s).
pub trait IterationRecord<E = IterationLog>: sealed::Sealed + Default + Debug + Clone {
    /// Forgets the last solve's entries and makes room for up to `iterations` entries.
    fn start(&mut self, iterations: usize);
    /// Records one iteration.
    fn record(&mut self, entry: E);
    /// The entries kept, oldest first.
    fn entries(&self) -> &[E];
}

/// Buffers on the heap, sized at construction ([`super::Solver::new`] takes the horizon); the
/// log keeps every iteration of a solve, reserving its capacity once at the start.
#[cfg(feature = "std")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Heap;

#[cfg(feature = "std")]
impl sealed::Sealed for Heap {}

#[cfg(feature = "std")]
impl Storage for Heap {
    type Buf<T: Copy + Debug> = Vec<T>;
    type Log<E: Copy + Debug> = Vec<E>;
    type Kept<T: Copy + Debug> = Vec<T>;

    fn buffer<T: Copy + Debug>(len: usize, value: T) -> Vec<T> {
        vec![value; len]
    }

    fn kept<T: Copy + Debug>(len: usize, value: T) -> Vec<T> {
        vec![value; len]
    }

    fn kept_capacity() -> usize {
        usize::MAX
    }
}

#[cfg(feature = "std")]
impl<E> sealed::Sealed for Vec<E> {}

#[cfg(feature = "std")]
impl<E: Copy + Debug> IterationRecord<E> for Vec<E> {
    fn start(&mut self, iterations: usize) {
        self.clear();
        self.reserve(iterations);
    }

    fn record(&mut self, entry: E) {
        // capacity reserved by `start`: a solve never reallocates its log
        if self.len() < self.capacity() {
            self.push(entry);
        }
    }

    fn entries(&self) -> &[E] {
        self
    }
}

/// Buffers inline in the workspace, for `KNOTS` knots: the states `x_0 .. x_T` with
/// `T = KNOTS - 1` the horizon, the `T` controls in buffers of the same capacity (a const
/// generic cannot be written `T + 1` on stable Rust, so the capacity counts the knots, not the
/// controls). No allocation, so it works without `std` and `alloc`; the workspace is a plain
/// value the caller places (on the stack, in a `static`, inside its own struct). The log keeps
/// the last iteration only ([`LastIteration`]).
///
/// `KEPT` (0 unless given) is the capacity of the buffers only some models use: DDP on a model
/// integrated through several stages at run time keeps each knot's stage sensitivities for
/// its backward pass ([`crate::model::SecondOrderDynamics::keeps_stage_sensitivities`]) where
/// `KEPT` covers the horizon (`Fixed<51, 51>`), and computes them again otherwise, with the
/// same results. They are `12 NX^2 + 8 NX NU + 8 NX` numbers a knot, so the choice is memory
/// against time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Fixed<const KNOTS: usize, const KEPT: usize = 0>;

impl<const KNOTS: usize, const KEPT: usize> sealed::Sealed for Fixed<KNOTS, KEPT> {}

impl<const KNOTS: usize, const KEPT: usize> Storage for Fixed<KNOTS, KEPT> {
    type Buf<T: Copy + Debug> = FixedBuf<T, KNOTS>;
    type Log<E: Copy + Debug> = LastIteration<E>;
    type Kept<T: Copy + Debug> = FixedBuf<T, KEPT>;

    fn buffer<T: Copy + Debug>(len: usize, value: T) -> FixedBuf<T, KNOTS> {
        FixedBuf::new(len, value)
    }

    fn kept<T: Copy + Debug>(len: usize, value: T) -> FixedBuf<T, KEPT> {
        FixedBuf::new(len, value)
    }

    fn kept_capacity() -> usize {
        KEPT
    }
}

/// The buffer of [`Fixed`]: `N` slots inline, of which the first `len` are in use (a slice of
/// them is what it dereferences to).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedBuf<T, const N: usize> {
    items: [T; N],
    len: usize,
}

impl<T: Copy, const N: usize> FixedBuf<T, N> {
    /// `len` copies of `value` in use, capped at the capacity `N`.
    fn new(len: usize, value: T) -> Self {
        Self {
            items: [value; N],
            len: len.min(N),
        }
    }
}

impl<T, const N: usize> Deref for FixedBuf<T, N> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        &self.items[..self.len]
    }
}

impl<T, const N: usize> DerefMut for FixedBuf<T, N> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.items[..self.len]
    }
}

/// The log of [`Fixed`]: the last iteration of the last solve (an allocation-free record; the
/// [`super::Solution`] has the final numbers in any case).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LastIteration<E = IterationLog>(Option<E>);

impl<E> Default for LastIteration<E> {
    fn default() -> Self {
        Self(None)
    }
}

impl<E> sealed::Sealed for LastIteration<E> {}

impl<E: Copy + Debug> IterationRecord<E> for LastIteration<E> {
    fn start(&mut self, _: usize) {
        self.0 = None;
    }

    fn record(&mut self, entry: E) {
        self.0 = Some(entry);
    }

    fn entries(&self) -> &[E] {
        self.0.as_slice()
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn fixed_buffers_are_the_slices_they_were_built_with() {
        let mut b = <Fixed<5> as Storage>::buffer(4, 1.5);
        assert_eq!(b.len(), 4);
        b[3] = 2.0;
        assert_eq!(&*b, &[1.5, 1.5, 1.5, 2.0]);
        // a longer request is capped at the capacity, not a panic
        assert_eq!(<Fixed<3> as Storage>::buffer(7, 0u8).len(), 3);
        assert_eq!(&*<Heap as Storage>::buffer(2, 7u8), &[7, 7]);
        // kept buffers: none inline unless asked for, capped at their own capacity
        assert!(<Fixed<5> as Storage>::kept(4, 1u8).is_empty());
        assert_eq!(<Fixed<5, 3> as Storage>::kept(4, 1u8).len(), 3);
        assert_eq!(&*<Heap as Storage>::kept(2, 7u8), &[7, 7]);
    }

    #[test]
    fn logs_keep_what_they_promise() {
        let entry = |iteration| IterationLog {
            iteration,
            cost: 1.0,
            expected_reduction: 0.0,
            step: 1.0,
            regularization: 0.0,
            gradient: 0.0,
            max_gap: 0.0,
            clamped: 0,
            second_order: false,
        };
        let mut last = LastIteration::<IterationLog>::default();
        last.start(10);
        assert!(last.entries().is_empty());
        last.record(entry(1));
        last.record(entry(2));
        assert_eq!(last.entries(), &[entry(2)]);
        let mut all: Vec<IterationLog> = vec![entry(9)];
        all.start(2);
        assert!(all.entries().is_empty() && all.capacity() >= 2);
        all.record(entry(1));
        all.record(entry(2));
        assert_eq!(all.entries(), &[entry(1), entry(2)]);
    }
}
