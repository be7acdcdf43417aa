//! costate-codegen: the symbolic engine of costate.
//!
//! Build an expression graph with ordinary arithmetic, differentiate it exactly, and emit the
//! result as straight-line Rust:
//!
//! ```
//! use costate_codegen::{FunctionBuilder, Graph};
//!
//! let g = Graph::new();
//! let x = g.symbols("x", 2); // x[0], x[1]
//! // a pendulum: theta' = omega, omega' = -sin(theta)
//! let f = vec![x[1], -x[0].sin()];
//! let jac = g.jacobian(&f, &x).unwrap();
//! assert_eq!(jac.sparsity().nnz(), 2); // d f0/d x1 = 1, d f1/d x0 = -cos(x0)
//!
//! // check against the interpreter
//! let at = [(x[0], 0.3), (x[1], -1.0)];
//! let d = g.eval(&[jac.get(1, 0).unwrap()], &at).unwrap();
//! assert!((d[0] + 0.3f64.cos()).abs() < 1e-15);
//!
//! let code = FunctionBuilder::new(&g, "pendulum_jac")
//!     .input("x", &x)
//!     .output_matrix("jac", &jac)
//!     .emit()
//!     .unwrap();
//! assert_eq!(code.ops.total(), 2); // cos, then its negation
//! let text = code.tokens.to_string();
//! assert!(text.contains("pub fn pendulum_jac (x : & [f64 ; 2] , jac : & mut [[f64 ; 2] ; 2])"));
//! ```
//!
//! # How it works
//! - [`Graph`] is an arena of hash-consed nodes addressed by [`Id`]: structurally equal
//!   subexpressions are one node, so common subexpressions are shared by construction. Every
//!   child has a smaller id than its parent, so id order is a topological order.
//! - Each operation ([`Op`]) has its value rule, its derivative rule and its Rust spelling in
//!   one table (`op.rs`).
//! - Nodes are simplified as they are built (`simplify.rs`): constant folding (refused when it
//!   would produce NaN or an infinity), identities such as `x*0`, `x*1`, `x+0`, `x-x`, `--x`,
//!   power chains, and a canonical order of commutative operands. A rule only changes a value
//!   where the original is undefined.
//! - Differentiation (`diff.rs`) runs forward and reverse sweeps on the graph itself and adds
//!   the derivative nodes to it: [`Graph::forward`], [`Graph::reverse`], [`Graph::jacobian`],
//!   [`Graph::gradient`], [`Graph::hessian`] and [`Graph::lambda_hessian`], the symmetric
//!   second-order term `d^2 (lambda' f) / dz^2` that DDP needs. Jacobians and Hessians are
//!   accumulated three ways, by forward mode, reverse mode and vertex elimination in
//!   Markowitz order (`eliminate.rs`), and the one needing the fewest operations once emitted
//!   is kept; [`Graph::jacobian_by`] pins a [`JacobianMethod`].
//! - Expressions built once at their own symbols are applied at others by substitution
//!   ([`Graph::substitute`], [`Function`]): a model's dynamics, derived once, evaluated at
//!   every Runge-Kutta stage ([`integrate`]).
//! - [`ExprMatrix`] and [`SymmetricMatrix`] carry products, blocks and transposes written
//!   out entry by entry, and [`SymmetricMatrix::solve`] a straight-line `L D L'` solve for
//!   symmetric positive-definite systems such as mass matrices ([`Ldl`]);
//!   [`Graph::sum`], [`Graph::cumsum`] and [`Graph::dot`] sum vectors.
//! - [`FunctionBuilder`] emits a function of `let` statements over `f64` for the live nodes
//!   only, reading `&[f64; N]` or nalgebra `SVector` inputs and writing `&mut` array or
//!   nalgebra `SVector` / `SMatrix` outputs, with an [`OpCount`].
//!   On request it fuses multiply-adds (`contract.rs`, for targets with hardware FMA) and
//!   takes its math from a libm-compatible crate (for `no_std`). [`Tape`] interprets the same
//!   program, for tests.
//!
//! The crate depends on no proc-macro machinery beyond `proc-macro2`, so it works both inside
//! the `#[costate::model]` macro and from a `build.rs` (see the `costate-benches` crate).

mod compose;
mod contract;
mod cost;
mod diff;
mod eliminate;
mod emit;
mod error;
mod eval;
mod expr;
mod graph;
mod guard;
pub mod integrate;
mod linalg;
mod matrix;
mod mechanics;
pub mod models;
mod op;
mod reciprocal;
pub mod rigid;
mod scale;
mod simplify;

pub use compose::Function;
pub use diff::JacobianMethod;
pub use emit::{DEFAULT_MAX_STATEMENTS, Emitted, FunctionBuilder, OpCount, Shape, target_has_fma};
pub use error::{Error, Result};
pub use eval::Tape;
pub use expr::{Cond, Expr, Graph, IntoExpr};
pub use graph::{Id, Node};
pub use linalg::Ldl;
pub use matrix::{ExprMatrix, Sparsity, SymmetricMatrix};
pub use mechanics::EquationsOfMotion;
pub use op::{Cmp, Op, OpClass, Partials};
