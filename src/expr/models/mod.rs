//! Shared test/benchmark models (not part of the public API).

pub mod two_link;
