//! Plain-text (parseable) and LaTeX printing.

use std::fmt;

use super::node::Expr;

impl fmt::Display for Expr {
    fn fmt(&self, _f: &mut fmt::Formatter<'_>) -> fmt::Result {
        todo!()
    }
}

impl Expr {
    /// LaTeX rendering (for `derive` output and documentation).
    #[must_use]
    pub fn to_latex(&self) -> String {
        todo!()
    }
}
