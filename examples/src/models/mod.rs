//! The models of the solver examples, each declared with `#[costate::model]`. They live in the
//! library so that several examples (an open-loop solve and its MPC, say) share one declaration.
//!
//! Each file holds one `#[costate::model] pub mod NAME { ... }` and is included here (an
//! attribute macro cannot take a module declared in its own file), so the model is
//! `costate_examples::models::NAME`.

include!("arm2.rs");
include!("cartpole.rs");
include!("chain7.rs");
include!("panda.rs");
include!("pendulum.rs");
include!("quadrotor.rs");
include!("rocket.rs");
include!("unicycle.rs");
include!("talos_arm.rs");
include!("ur5.rs");
include!("vamvoudakis_lewis.rs");
