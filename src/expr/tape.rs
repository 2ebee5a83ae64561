//! Compilation of expressions into a flat f64 tape.

use super::node::Expr;

/// Error compiling a tape.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompileError {
    /// An output uses a symbol that is not among the inputs.
    #[error("symbol `{name}` is used by output {output} but is not an input")]
    UnboundSymbol {
        /// The symbol.
        name: String,
        /// Index of the first output using it.
        output: usize,
    },
    /// An input is not a symbol.
    #[error("input {index} (`{text}`) is not a symbol")]
    InputNotSymbol {
        /// Position in the inputs.
        index: usize,
        /// The expression given.
        text: String,
    },
    /// The same symbol is given twice as input.
    #[error("input `{name}` is given twice")]
    DuplicateInput {
        /// The symbol.
        name: String,
    },
}

/// A compiled list of expressions.
#[derive(Debug, Clone)]
pub struct Tape {}

/// Registers for [`Tape::eval`]; create with [`Tape::scratch`].
#[derive(Debug, Clone)]
pub struct TapeScratch {}

impl Tape {
    /// Compile `outputs` as functions of `inputs` (symbols, in order).
    ///
    /// # Errors
    /// See [`CompileError`].
    pub fn compile(_outputs: &[Expr], _inputs: &[Expr]) -> Result<Tape, CompileError> {
        todo!()
    }
    /// Number of inputs.
    #[must_use]
    pub fn n_inputs(&self) -> usize {
        todo!()
    }
    /// Number of outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        todo!()
    }
    /// Number of instructions.
    #[must_use]
    pub fn n_instructions(&self) -> usize {
        todo!()
    }
    /// Fresh registers for this tape.
    #[must_use]
    pub fn scratch(&self) -> TapeScratch {
        todo!()
    }
    /// Evaluate at one point.
    pub fn eval(&self, _inputs: &[f64], _outputs: &mut [f64], _scratch: &mut TapeScratch) {
        todo!()
    }
    /// Evaluate at many points (row-major).
    pub fn eval_batch(&self, _inputs: &[f64], _outputs: &mut [f64], _scratch: &mut TapeScratch) {
        todo!()
    }
}
