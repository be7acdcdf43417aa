//! Cross-crate integration tests of costate live in `tests/tests/`. This library only makes the
//! README's tour a doctest, so the README cannot drift from the API.

#[doc = include_str!("../../README.md")]
#[cfg(doctest)]
pub struct ReadmeTour;
