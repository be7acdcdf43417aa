//! Cross-crate integration tests of costate live in `tests/tests/`. This library holds the
//! models declared with `#[costate::model]` that those tests exercise, and makes the README's
//! tour a doctest, so the README cannot drift from the API.

#[doc = include_str!("../../README.md")]
#[cfg(doctest)]
pub struct ReadmeTour;

// the cart-pole and Crocoddyl's unicycle are the examples' models, tested here too
pub use costate_examples::models::{cartpole, unicycle};
include!("models/arm2.rs");
include!("models/rocket.rs");
include!("models/pendulum.rs");
include!("models/chain.rs");
include!("models/quadrotor_affine.rs");
include!("models/lagrangian_chain.rs");
include!("models/lagrangian_pendulum.rs");
include!("models/lagrangian_cartpole.rs");
// the chain of `models/lagrangian_chain.rs` with three links, written by build.rs
include!(concat!(env!("OUT_DIR"), "/lagrangian_chain3.rs"));
