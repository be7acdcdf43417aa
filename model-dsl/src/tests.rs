//! Tests of the expansion on token streams.
