//! The models shared by tests, benchmarks and examples, each defined once here (not part
//! of the public API). Problems with an example file are read from that file where the
//! test needs the file's form (`examples/*.toml`); these are the variants a test builds
//! with the Rust API.
//!
//! - [`one_link`], [`van_der_pol`]: the paper's problems (eqs 30-32, 42) as [`crate::ocp::Ocp`];
//! - [`two_link`]: the two-link arm's dynamics, symbolic and by hand (expression tests);
//! - [`Hs071`]: an NLP with a known solution (direct-method tests).

mod hs071;
mod ocps;
pub mod two_link;

pub use hs071::Hs071;
pub use ocps::{one_link, van_der_pol};
