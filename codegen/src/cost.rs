//! The cost model: what a set of outputs costs once emitted. Differentiation builds several
//! candidate derivative graphs and keeps the cheapest by this measure; emission applies the
//! same rewrites ([`emission_form`]) before it writes code, so the two agree by construction.
//!
//! The measure is the number of operations of the outputs' live cone after the default
//! pre-emission rewrites (constant factors carried outwards, shared reciprocals), which change
//! the counts unevenly between candidates: one that looks dearer as built can be cheaper as
//! emitted.

use crate::graph::{GraphData, Id};
use crate::reciprocal::share_reciprocals;
use crate::scale::propagate_scales;

/// The rewrites [`crate::FunctionBuilder`] applies before emission by default.
pub(crate) fn emission_form(g: &mut GraphData, roots: &[Id]) -> Vec<Id> {
    let scaled = propagate_scales(g, roots);
    share_reciprocals(g, &scaled)
}

/// The operations `roots` need once emitted (shared work counted once).
pub(crate) fn emitted_ops(g: &mut GraphData, roots: &[Id]) -> usize {
    let emitted = emission_form(g, roots);
    g.ops(&emitted)
}
