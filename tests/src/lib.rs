//! Cross-crate integration tests of costate live in `tests/tests/`; this library is empty.
