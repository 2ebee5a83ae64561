//! Recursive-descent parser for formulas in problem files.

use std::ops::Range;

use super::node::Expr;

/// What went wrong while parsing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// A character that starts no token.
    InvalidCharacter,
    /// A token where it cannot stand.
    UnexpectedToken,
    /// The input ended where more was needed (empty formula, missing `)`).
    UnexpectedEnd,
    /// A call of a function that does not exist.
    UnknownFunction {
        /// The name written.
        name: String,
        /// A known function with a close name.
        suggestion: Option<String>,
    },
    /// A call with the wrong number of arguments.
    WrongArity {
        /// The function.
        name: String,
        /// Its number of arguments.
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// A malformed number.
    InvalidNumber,
}

/// A parse error with the byte range of the offending text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// The kind of error.
    pub kind: ParseErrorKind,
    /// Byte offsets in the source of the offending text.
    pub span: Range<usize>,
    /// A human-readable message naming the offending text.
    pub message: String,
}

/// Parse a formula. Identifiers become symbols (the caller checks them against declared
/// names); function names and arities are checked here.
///
/// # Errors
/// A [`ParseError`] with the span of the offending text.
pub fn parse(_src: &str) -> Result<Expr, ParseError> {
    todo!()
}
