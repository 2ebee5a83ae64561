//! Symbolic expressions: a hash-consed DAG with differentiation, trivial simplification,
//! printing (plain text and LaTeX), a parser for problem files, and compilation to a flat
//! `f64` tape.
//!
//! ```
//! use pontryagin::expr::{parse, sin, Expr, Tape};
//! let x = Expr::symbol("x");
//! let e = sin(&x) * &x;
//! assert_eq!(parse(&e.to_string()).unwrap(), e);
//! let de = e.diff(&x); // cos(x) * x + sin(x)
//! let tape = Tape::compile(&[e, de], &[x]).unwrap();
//! let mut out = [0.0; 2];
//! tape.eval(&[1.0], &mut out, &mut tape.scratch());
//! assert!((out[1] - (1f64.cos() + 1f64.sin())).abs() < 1e-15);
//! ```
//!
//! Limits: differentiation, substitution, printing and dropping recurse over the DAG, so an
//! expression nested deeper than about 10 000 levels (e.g. `acc = acc + term` in a loop of
//! 50 000 steps) can overflow a 2 MB thread stack. `Iterator::sum`/`product` build
//! balanced trees (depth log2 n) and are the way to write long sums. Evaluation, tape
//! compilation and `postorder` are iterative.
//!
//! Layout: [`node`] (nodes, interner, simplifying constructors, operators),
//! [`calculus`] (derivatives, substitution, reference evaluator), `print` (text and
//! LaTeX), `parse` (recursive descent with spans), [`simplify`] (display cleanup, [`tidy`]),
//! `tape` (compiled evaluation), [`table`] (tabulated functions: C2 splines).

pub mod calculus;
pub mod node;
mod parse;
mod print;
pub use print::number_text;
pub mod simplify;
pub mod table;
mod tape;

pub use calculus::{dag_size, gradient, hessian, jacobian, postorder, tree_size, EvalError};
pub use node::{
    abs, atan, atan2, cos, cosh, exp, ln, max, min, sat, select_nonneg, signum, sin, sinh,
    smooth_step, sqrt, tan, tanh, Expr, Func1, Func2, Node,
};
pub use parse::{parse, parse_with, parse_with_tables, ParseError, ParseErrorKind};
pub use simplify::tidy;
pub use table::{take_range_error, Table, TableError, TableFn, TableRangeError};
pub use tape::{CompileError, Tape, TapeScratch, LANES};
