//! Compilation of expressions into a flat f64 tape.
//!
//! The register file is laid out as `[inputs | constants | instruction results]`, one
//! result register per instruction (two for `SinCos`), in instruction order.
//! Instructions are emitted in topological order of the DAG (children first, sorted by
//! height), one per distinct operation node reachable from any output, so common
//! subexpressions (across all outputs) are computed once: the CSE comes from hash-consing.
//! A product used exactly once by a sum, difference or product is fused into its user
//! (`a*b + c`, `a*b - c*d`, `a*b*c`, ...), which cuts the number of dispatches by about a
//! third on derivative graphs without changing any result bit. Likewise a sum, difference
//! or product used exactly once by a division is computed inside the division
//! (`(a*b - c*d) / e`, ...), a quotient used once by a negation inside it (`-(a/b)`), and
//! `sin(x)` and `cos(x)` of the same argument are one `SinCos` instruction writing two
//! registers (one `sin_cos` call, which gives the same bits as `sin` and `cos` separately:
//! checked by tests/expr_tape.rs). Constants are loaded into
//! the scratch registers once, when the scratch is created; an evaluation copies the inputs
//! in, runs the instructions and copies the outputs out, without allocating.
//!
//! Results are bit-for-bit those of the reference evaluator [`Expr::eval`] (same IEEE
//! operations in the same order; `x^2` is `x * x` in both).

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use super::calculus::postorder;
use super::node::{select, sign, Expr, Func1, Func2, Node};
use super::table::TableFn;

/// Error compiling a tape.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompileError {
    /// An output uses a symbol that is not among the inputs.
    #[error("symbol `{name}` is used by output {output} but is not an input")]
    UnboundSymbol {
        /// The symbol's name.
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
        /// The symbol's name.
        name: String,
    },
}

/// Register index.
type Reg = u32;

/// One instruction; its result goes to the register `first_tmp + position`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Instr {
    Add(Reg, Reg),
    Sub(Reg, Reg),
    Mul(Reg, Reg),
    Div(Reg, Reg),
    Neg(Reg),
    /// `x * x`
    Square(Reg),
    /// `1 / x`
    Recip(Reg),
    Powi(Reg, i32),
    Pow(Reg, Reg),
    Sqrt(Reg),
    Exp(Reg),
    Ln(Reg),
    Sin(Reg),
    Cos(Reg),
    Tan(Reg),
    Atan(Reg),
    Sinh(Reg),
    Cosh(Reg),
    Tanh(Reg),
    Abs(Reg),
    Sign(Reg),
    Atan2(Reg, Reg),
    Min(Reg, Reg),
    Max(Reg, Reg),
    Select(Reg, Reg, Reg),
    // Fused forms (see `absorbed_products`); each computes exactly what the unfused pair
    // computes (IEEE + and * are commutative, and no FMA contraction happens).
    /// `a * b + c`
    MulAdd(Reg, Reg, Reg),
    /// `a * b - c`
    MulSub(Reg, Reg, Reg),
    /// `c - a * b`, stored as (c, a, b)
    SubMul(Reg, Reg, Reg),
    /// `a * b * c`
    Mul3(Reg, Reg, Reg),
    /// `a * b + c * d`
    MulMulAdd(Reg, Reg, Reg, Reg),
    /// `a * b - c * d`
    MulMulSub(Reg, Reg, Reg, Reg),
    // Divisions with their numerator fused (see `absorbed_numerators`): the numerator is
    // rounded first, then divided, exactly as in the unfused pair.
    /// `(a + b) / e`
    AddDiv(Reg, Reg, Reg),
    /// `(a - b) / e`
    SubDiv(Reg, Reg, Reg),
    /// `(a * b) / e`
    MulDiv(Reg, Reg, Reg),
    /// `(a * b + c) / e`
    MulAddDiv(Reg, Reg, Reg, Reg),
    /// `(a * b - c) / e`
    MulSubDiv(Reg, Reg, Reg, Reg),
    /// `(c - a * b) / e`, stored as (c, a, b, e)
    SubMulDiv(Reg, Reg, Reg, Reg),
    /// `(a * b + c * d) / e`
    MulMulAddDiv(Reg, Reg, Reg, Reg, Reg),
    /// `(a * b - c * d) / e`
    MulMulSubDiv(Reg, Reg, Reg, Reg, Reg),
    /// `-(a / b)`
    NegDiv(Reg, Reg),
    /// `sin(a)` into the instruction's register and `cos(a)` into the next one.
    SinCos(Reg),
    /// The tape's table function `k` at `(a)` or `(a, b)` (`b` = `a` for one argument).
    Table(u32, Reg, Reg),
}

impl Instr {
    /// Number of result registers (consecutive, from the instruction's first one).
    fn width(&self) -> usize {
        if matches!(self, Instr::SinCos(_)) {
            2
        } else {
            1
        }
    }
}

static NEXT_TAPE_ID: AtomicU64 = AtomicU64::new(1);

/// A compiled list of expressions: `outputs = f(inputs)` as a flat instruction list.
/// Clone, Send and Sync; evaluation needs a [`TapeScratch`] per thread.
#[derive(Debug, Clone)]
pub struct Tape {
    /// Identifies the scratch layout (clones share it).
    id: u64,
    n_inputs: usize,
    /// Constant pool, registers `n_inputs ..`.
    constants: Vec<f64>,
    instrs: Vec<Instr>,
    /// Result registers of all instructions (`instrs.len()` plus one per `SinCos`).
    n_results: usize,
    /// Register of each output.
    outputs: Vec<Reg>,
    /// The table functions of [`Instr::Table`], by index.
    tables: Vec<Arc<TableFn>>,
}

/// Points evaluated together by [`Tape::eval_batch`]: each instruction runs over a block
/// of `LANES` points (registers hold one value per lane), which amortizes the instruction
/// dispatch and lets the compiler vectorize the arithmetic. 8 f64 = one AVX-512 register or
/// two AVX2 registers; measured on the two-link Jacobian (bench/README.md).
pub const LANES: usize = 8;

/// Registers for [`Tape::eval`] and [`Tape::eval_batch`]; create with [`Tape::scratch`]
/// (holds the constants).
#[derive(Debug, Clone)]
pub struct TapeScratch {
    tape_id: u64,
    regs: Vec<f64>,
    /// Register file of the batch path: one `[f64; LANES]` per register.
    lanes: Vec<[f64; LANES]>,
}

impl Tape {
    /// Compile `outputs` as functions of `inputs` (distinct symbols, in order).
    ///
    /// # Errors
    /// [`CompileError::InputNotSymbol`], [`CompileError::DuplicateInput`], or
    /// [`CompileError::UnboundSymbol`] naming a symbol an output uses that is not an input.
    pub fn compile(outputs: &[Expr], inputs: &[Expr]) -> Result<Tape, CompileError> {
        let mut reg: HashMap<Expr, Reg> = HashMap::new();
        for (index, x) in inputs.iter().enumerate() {
            let Some(name) = x.as_symbol() else {
                return Err(CompileError::InputNotSymbol { index, text: x.to_string() });
            };
            if reg.insert(x.clone(), index as Reg).is_some() {
                return Err(CompileError::DuplicateInput { name: name.to_owned() });
            }
        }
        let order = postorder(outputs);
        // Constants first (their registers precede all instructions).
        let mut constants = Vec::new();
        for e in &order {
            if let Some(v) = e.as_constant() {
                reg.insert(e.clone(), (inputs.len() + constants.len()) as Reg);
                constants.push(v);
            }
        }
        let first_tmp = inputs.len() + constants.len();
        for e in &order {
            if let Node::Sym(name) = e.node() {
                if !reg.contains_key(e) {
                    let output = outputs.iter().position(|o| o.depends_on(e)).unwrap_or(0);
                    return Err(CompileError::UnboundSymbol { name: name.to_string(), output });
                }
            }
        }
        let absorbed = absorbed_products(&order, outputs);
        let numerators = absorbed_numerators(&order, outputs, &absorbed);
        let sin_cos = sin_cos_pairs(&order);
        let mut instrs = Vec::new();
        let mut tables: Vec<Arc<TableFn>> = Vec::new();
        let mut next = first_tmp; // first free result register
        for e in schedule(&order) {
            if absorbed.contains(&e) || numerators.contains(&e) || reg.contains_key(&e) {
                // Computed inside its only user's fused instruction, or a cosine already
                // computed by its sine's `SinCos`.
                continue;
            }
            let ins = match sin_cos.get(&e) {
                Some((sine, cosine)) => {
                    // The first of the pair in the schedule computes both.
                    let Node::Call1(_, a) = sine.node() else { unreachable!("a sine") };
                    let ins = Instr::SinCos(reg[a]);
                    reg.insert(sine.clone(), next as Reg);
                    reg.insert(cosine.clone(), (next + 1) as Reg);
                    ins
                }
                None if matches!(e.node(), Node::Table(..)) => {
                    let Node::Table(f, args) = e.node() else { unreachable!("a table") };
                    let k = tables.iter().position(|t| **t == **f).unwrap_or_else(|| {
                        tables.push(f.clone());
                        tables.len() - 1
                    });
                    let a = reg[&args[0]];
                    let b = args.get(1).map_or(a, |x| reg[x]);
                    let ins = Instr::Table(k as u32, a, b);
                    reg.insert(e, next as Reg);
                    ins
                }
                None => {
                    let ins = instruction(&e, &reg, &absorbed, &numerators);
                    reg.insert(e, next as Reg);
                    ins
                }
            };
            next += ins.width();
            instrs.push(ins);
        }
        let n_results = next - first_tmp;
        let outputs: Vec<Reg> = outputs.iter().map(|o| reg[o]).collect();
        // Checked always (not only in debug builds): `run` relies on it for memory safety.
        assert!(operands_precede(first_tmp, &instrs, &outputs), "Tape::compile: operand order violated");
        let id = NEXT_TAPE_ID.fetch_add(1, Ordering::Relaxed);
        Ok(Tape { id, n_inputs: inputs.len(), constants, instrs, n_results, outputs, tables })
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (one per distinct operation node, minus the operations fused
    /// into their user and the cosines computed with their sine; inputs and constants are
    /// registers, not instructions).
    #[must_use]
    pub fn n_instructions(&self) -> usize {
        self.instrs.len()
    }

    /// Number of distinct constants in the pool.
    #[must_use]
    pub fn n_constants(&self) -> usize {
        self.constants.len()
    }

    /// A readable listing of the tape, one line per instruction (`r7 = Mul(r0, r3)`), then
    /// the constant pool and the output registers; for debugging and documentation.
    #[must_use]
    pub fn listing(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let base = self.first_tmp();
        for (k, v) in self.constants.iter().enumerate() {
            let _ = writeln!(s, "r{} = {v:e}", self.n_inputs + k);
        }
        let mut d = base;
        for ins in &self.instrs {
            let _ = writeln!(s, "r{d} = {ins:?}");
            d += ins.width();
        }
        let _ = writeln!(s, "outputs: {:?}", self.outputs);
        s
    }

    fn first_tmp(&self) -> usize {
        self.n_inputs + self.constants.len()
    }

    /// Fresh registers for this tape (and its clones), with the constants loaded.
    #[must_use]
    pub fn scratch(&self) -> TapeScratch {
        let mut regs = vec![0.0; self.first_tmp() + self.n_results];
        regs[self.n_inputs..self.first_tmp()].copy_from_slice(&self.constants);
        let lanes = regs.iter().map(|&v| [v; LANES]).collect();
        TapeScratch { tape_id: self.id, regs, lanes }
    }

    /// Evaluate at one point: `outputs = f(inputs)`. Does not allocate. IEEE semantics; never
    /// panics on values.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()`, `outputs.len() != n_outputs()`, or `scratch` was not
    /// made by this tape (programming errors).
    pub fn eval(&self, inputs: &[f64], outputs: &mut [f64], scratch: &mut TapeScratch) {
        assert_eq!(inputs.len(), self.n_inputs, "Tape::eval: wrong number of inputs");
        assert_eq!(outputs.len(), self.outputs.len(), "Tape::eval: wrong number of outputs");
        assert_eq!(scratch.tape_id, self.id, "Tape::eval: scratch belongs to another tape");
        let r = &mut scratch.regs;
        r[..self.n_inputs].copy_from_slice(inputs);
        self.run(r);
        for (o, &k) in outputs.iter_mut().zip(&self.outputs) {
            *o = r[k as usize];
        }
    }

    /// Evaluate at `n` points: `inputs` is `n × n_inputs` row-major, `outputs` is
    /// `n × n_outputs` row-major. Does not allocate. Blocks of [`LANES`] points run
/// instruction by instruction over all lanes; the remainder point by point (same results
/// bit for bit).
    ///
    /// # Panics
    /// If the lengths are not multiples of the same `n`, or `scratch` is not this tape's.
    pub fn eval_batch(&self, inputs: &[f64], outputs: &mut [f64], scratch: &mut TapeScratch) {
        let (ni, no) = (self.n_inputs, self.outputs.len());
        let n = inputs.len().checked_div(ni).or_else(|| outputs.len().checked_div(no)).unwrap_or(0);
        assert_eq!(inputs.len(), n * ni, "Tape::eval_batch: inputs not a multiple of n_inputs");
        assert_eq!(outputs.len(), n * no, "Tape::eval_batch: outputs do not match the inputs");
        assert_eq!(scratch.tape_id, self.id, "Tape::eval_batch: scratch belongs to another tape");
        let full = n - n % LANES;
        for block in (0..full).step_by(LANES) {
            let lanes = &mut scratch.lanes;
            for i in 0..ni {
                for l in 0..LANES {
                    lanes[i][l] = inputs[(block + l) * ni + i];
                }
            }
            self.run_lanes(lanes);
            for (j, &k) in self.outputs.iter().enumerate() {
                for l in 0..LANES {
                    outputs[(block + l) * no + j] = lanes[k as usize][l];
                }
            }
        }
        for p in full..n {
            self.eval(&inputs[p * ni..(p + 1) * ni], &mut outputs[p * no..(p + 1) * no], scratch);
        }
    }

    /// [`Tape::run`] over blocks of `LANES` points (same safety argument).
    fn run_lanes(&self, r: &mut [[f64; LANES]]) {
        let base = self.first_tmp();
        assert_eq!(r.len(), base + self.n_results, "Tape: scratch of the wrong size");
        let p = r.as_mut_ptr();
        macro_rules! map {
            (|$x:ident| $body:expr, $a:expr) => {{
                // SAFETY: operand registers are < base + k <= r.len().
                let xa = unsafe { *p.add($a as usize) };
                std::array::from_fn(|l| {
                    let $x = xa[l];
                    $body
                })
            }};
            (|$x:ident, $y:ident| $body:expr, $a:expr, $b:expr) => {{
                // SAFETY: as above.
                let (xa, xb) = unsafe { (*p.add($a as usize), *p.add($b as usize)) };
                std::array::from_fn(|l| {
                    let ($x, $y) = (xa[l], xb[l]);
                    $body
                })
            }};
            (|$x:ident, $y:ident, $z:ident| $body:expr, $a:expr, $b:expr, $c:expr) => {{
                // SAFETY: as above.
                let (xa, xb, xc) = unsafe { (*p.add($a as usize), *p.add($b as usize), *p.add($c as usize)) };
                std::array::from_fn(|l| {
                    let ($x, $y, $z) = (xa[l], xb[l], xc[l]);
                    $body
                })
            }};
            (|$x:ident, $y:ident, $z:ident, $w:ident| $body:expr, $a:expr, $b:expr, $c:expr, $d:expr) => {{
                // SAFETY: as above.
                let (xa, xb, xc, xd) =
                    unsafe { (*p.add($a as usize), *p.add($b as usize), *p.add($c as usize), *p.add($d as usize)) };
                std::array::from_fn(|l| {
                    let ($x, $y, $z, $w) = (xa[l], xb[l], xc[l], xd[l]);
                    $body
                })
            }};
            (|$x:ident, $y:ident, $z:ident, $w:ident, $v:ident| $body:expr, $a:expr, $b:expr, $c:expr, $d:expr, $e:expr) => {{
                // SAFETY: as above.
                let (xa, xb, xc, xd, xe) = unsafe {
                    (*p.add($a as usize), *p.add($b as usize), *p.add($c as usize), *p.add($d as usize), *p.add($e as usize))
                };
                std::array::from_fn(|l| {
                    let ($x, $y, $z, $w, $v) = (xa[l], xb[l], xc[l], xd[l], xe[l]);
                    $body
                })
            }};
        }
        let mut dst = base;
        for ins in &self.instrs {
            let v: [f64; LANES] = match *ins {
                Instr::Add(a, b) => map!(|x, y| x + y, a, b),
                Instr::Sub(a, b) => map!(|x, y| x - y, a, b),
                Instr::Mul(a, b) => map!(|x, y| x * y, a, b),
                Instr::Div(a, b) => map!(|x, y| x / y, a, b),
                Instr::Neg(a) => map!(|x| -x, a),
                Instr::Square(a) => map!(|x| x * x, a),
                Instr::Recip(a) => map!(|x| 1.0 / x, a),
                Instr::Powi(a, n) => map!(|x| x.powi(n), a),
                Instr::Pow(a, b) => map!(|x, y| x.powf(y), a, b),
                Instr::Sqrt(a) => map!(|x| x.sqrt(), a),
                Instr::Exp(a) => map!(|x| x.exp(), a),
                Instr::Ln(a) => map!(|x| x.ln(), a),
                Instr::Sin(a) => map!(|x| x.sin(), a),
                Instr::Cos(a) => map!(|x| x.cos(), a),
                Instr::Tan(a) => map!(|x| x.tan(), a),
                Instr::Atan(a) => map!(|x| x.atan(), a),
                Instr::Sinh(a) => map!(|x| x.sinh(), a),
                Instr::Cosh(a) => map!(|x| x.cosh(), a),
                Instr::Tanh(a) => map!(|x| x.tanh(), a),
                Instr::Abs(a) => map!(|x| x.abs(), a),
                Instr::Sign(a) => map!(|x| sign(x), a),
                Instr::Atan2(a, b) => map!(|x, y| x.atan2(y), a, b),
                Instr::Min(a, b) => map!(|x, y| x.min(y), a, b),
                Instr::Max(a, b) => map!(|x, y| x.max(y), a, b),
                Instr::Select(c, t, f) => map!(|x, y, z| select(x, y, z), c, t, f),
                Instr::MulAdd(a, b, c) => map!(|x, y, z| x * y + z, a, b, c),
                Instr::MulSub(a, b, c) => map!(|x, y, z| x * y - z, a, b, c),
                Instr::SubMul(c, a, b) => map!(|z, x, y| z - x * y, c, a, b),
                Instr::Mul3(a, b, c) => map!(|x, y, z| x * y * z, a, b, c),
                Instr::MulMulAdd(a, b, c, d) => map!(|x, y, z, w| x * y + z * w, a, b, c, d),
                Instr::MulMulSub(a, b, c, d) => map!(|x, y, z, w| x * y - z * w, a, b, c, d),
                Instr::AddDiv(a, b, e) => map!(|x, y, v| (x + y) / v, a, b, e),
                Instr::SubDiv(a, b, e) => map!(|x, y, v| (x - y) / v, a, b, e),
                Instr::MulDiv(a, b, e) => map!(|x, y, v| (x * y) / v, a, b, e),
                Instr::MulAddDiv(a, b, c, e) => map!(|x, y, z, v| (x * y + z) / v, a, b, c, e),
                Instr::MulSubDiv(a, b, c, e) => map!(|x, y, z, v| (x * y - z) / v, a, b, c, e),
                Instr::SubMulDiv(c, a, b, e) => map!(|z, x, y, v| (z - x * y) / v, c, a, b, e),
                Instr::MulMulAddDiv(a, b, c, d, e) => map!(|x, y, z, w, v| (x * y + z * w) / v, a, b, c, d, e),
                Instr::MulMulSubDiv(a, b, c, d, e) => map!(|x, y, z, w, v| (x * y - z * w) / v, a, b, c, d, e),
                Instr::NegDiv(a, b) => map!(|x, y| -(x / y), a, b),
                Instr::Table(k, a, b) => {
                    let f = &self.tables[k as usize];
                    map!(|x, y| f.table.eval(&[x, y], f.orders), a, b)
                }
                Instr::SinCos(a) => {
                    // SAFETY: as above.
                    let xa = unsafe { *p.add(a as usize) };
                    let (mut sines, mut cosines) = ([0.0; LANES], [0.0; LANES]);
                    for l in 0..LANES {
                        (sines[l], cosines[l]) = xa[l].sin_cos();
                    }
                    // SAFETY: dst + 1 < base + n_results == r.len() (the second result).
                    unsafe { *p.add(dst) = sines };
                    dst += 1;
                    cosines
                }
            };
            // SAFETY: dst < base + n_results == r.len() (see `operands_precede`).
            unsafe { *p.add(dst) = v };
            dst += 1;
        }
    }

    /// Run the instructions over the register file.
    ///
    /// The register accesses are unchecked: [`Tape::compile`] verified (see
    /// [`operands_precede`]) that every operand of an instruction is a register below its
    /// first result register, and that the result registers, allotted in instruction
    /// order, end at `first_tmp + n_results`; the caller checked that `r` is this tape's
    /// scratch, whose length is `first_tmp + n_results`. (Bounds checks cost about a third
    /// of the run time on the two-link benchmark.)
    fn run(&self, r: &mut [f64]) {
        let base = self.first_tmp();
        assert_eq!(r.len(), base + self.n_results, "Tape: scratch of the wrong size");
        let p = r.as_mut_ptr();
        let mut dst = base;
        for ins in &self.instrs {
            // SAFETY: operand registers are < dst < r.len() (see above).
            let g = |i: Reg| unsafe { *p.add(i as usize) };
            let v = match *ins {
                Instr::Add(a, b) => g(a) + g(b),
                Instr::Sub(a, b) => g(a) - g(b),
                Instr::Mul(a, b) => g(a) * g(b),
                Instr::Div(a, b) => g(a) / g(b),
                Instr::Neg(a) => -g(a),
                Instr::Square(a) => g(a) * g(a),
                Instr::Recip(a) => 1.0 / g(a),
                Instr::Powi(a, n) => g(a).powi(n),
                Instr::Pow(a, b) => g(a).powf(g(b)),
                Instr::Sqrt(a) => g(a).sqrt(),
                Instr::Exp(a) => g(a).exp(),
                Instr::Ln(a) => g(a).ln(),
                Instr::Sin(a) => g(a).sin(),
                Instr::Cos(a) => g(a).cos(),
                Instr::Tan(a) => g(a).tan(),
                Instr::Atan(a) => g(a).atan(),
                Instr::Sinh(a) => g(a).sinh(),
                Instr::Cosh(a) => g(a).cosh(),
                Instr::Tanh(a) => g(a).tanh(),
                Instr::Abs(a) => g(a).abs(),
                Instr::Sign(a) => sign(g(a)),
                Instr::Atan2(a, b) => g(a).atan2(g(b)),
                Instr::Min(a, b) => g(a).min(g(b)),
                Instr::Max(a, b) => g(a).max(g(b)),
                Instr::Select(c, t, f) => select(g(c), g(t), g(f)),
                Instr::MulAdd(a, b, c) => g(a) * g(b) + g(c),
                Instr::MulSub(a, b, c) => g(a) * g(b) - g(c),
                Instr::SubMul(c, a, b) => g(c) - g(a) * g(b),
                Instr::Mul3(a, b, c) => g(a) * g(b) * g(c),
                Instr::MulMulAdd(a, b, c, d) => g(a) * g(b) + g(c) * g(d),
                Instr::MulMulSub(a, b, c, d) => g(a) * g(b) - g(c) * g(d),
                Instr::AddDiv(a, b, e) => (g(a) + g(b)) / g(e),
                Instr::SubDiv(a, b, e) => (g(a) - g(b)) / g(e),
                Instr::MulDiv(a, b, e) => (g(a) * g(b)) / g(e),
                Instr::MulAddDiv(a, b, c, e) => (g(a) * g(b) + g(c)) / g(e),
                Instr::MulSubDiv(a, b, c, e) => (g(a) * g(b) - g(c)) / g(e),
                Instr::SubMulDiv(c, a, b, e) => (g(c) - g(a) * g(b)) / g(e),
                Instr::MulMulAddDiv(a, b, c, d, e) => (g(a) * g(b) + g(c) * g(d)) / g(e),
                Instr::MulMulSubDiv(a, b, c, d, e) => (g(a) * g(b) - g(c) * g(d)) / g(e),
                Instr::NegDiv(a, b) => -(g(a) / g(b)),
                Instr::Table(k, a, b) => {
                    let f = &self.tables[k as usize];
                    f.table.eval(&[g(a), g(b)], f.orders)
                }
                Instr::SinCos(a) => {
                    let (sine, cosine) = g(a).sin_cos();
                    // SAFETY: dst + 1 < r.len() (a `SinCos` has two result registers).
                    unsafe { *p.add(dst) = sine };
                    dst += 1;
                    cosine
                }
            };
            // SAFETY: dst < base + n_results == r.len() (see above).
            unsafe { *p.add(dst) = v };
            dst += 1;
        }
    }
}

/// The operand registers of an instruction.
fn operands(ins: &Instr) -> Vec<Reg> {
    match *ins {
        Instr::Neg(a)
        | Instr::Square(a)
        | Instr::Recip(a)
        | Instr::Powi(a, _)
        | Instr::Sqrt(a)
        | Instr::Exp(a)
        | Instr::Ln(a)
        | Instr::Sin(a)
        | Instr::Cos(a)
        | Instr::Tan(a)
        | Instr::Atan(a)
        | Instr::Sinh(a)
        | Instr::Cosh(a)
        | Instr::Tanh(a)
        | Instr::Abs(a)
        | Instr::Sign(a)
        | Instr::SinCos(a) => vec![a],
        Instr::Add(a, b)
        | Instr::Sub(a, b)
        | Instr::Mul(a, b)
        | Instr::Div(a, b)
        | Instr::Pow(a, b)
        | Instr::Atan2(a, b)
        | Instr::Min(a, b)
        | Instr::Max(a, b)
        | Instr::NegDiv(a, b)
        | Instr::Table(_, a, b) => vec![a, b],
        Instr::Select(a, b, c)
        | Instr::MulAdd(a, b, c)
        | Instr::MulSub(a, b, c)
        | Instr::SubMul(a, b, c)
        | Instr::Mul3(a, b, c)
        | Instr::AddDiv(a, b, c)
        | Instr::SubDiv(a, b, c)
        | Instr::MulDiv(a, b, c) => vec![a, b, c],
        Instr::MulMulAdd(a, b, c, d)
        | Instr::MulMulSub(a, b, c, d)
        | Instr::MulAddDiv(a, b, c, d)
        | Instr::MulSubDiv(a, b, c, d)
        | Instr::SubMulDiv(a, b, c, d) => vec![a, b, c, d],
        Instr::MulMulAddDiv(a, b, c, d, e) | Instr::MulMulSubDiv(a, b, c, d, e) => vec![a, b, c, d, e],
    }
}

/// The invariant [`Tape::run`] relies on: with result registers allotted in instruction
/// order from `first_tmp` ([`Instr::width`] each), every operand of an instruction is a
/// register below its first result (inputs, constants or earlier results), and every
/// output register exists. The register file then has `first_tmp + n_results` registers,
/// `n_results` the sum of the widths (which `Tape::compile` stores).
fn operands_precede(first_tmp: usize, instrs: &[Instr], outputs: &[Reg]) -> bool {
    let mut dst = first_tmp;
    for ins in instrs {
        if !operands(ins).iter().all(|&a| (a as usize) < dst) {
            return false;
        }
        dst += ins.width();
    }
    outputs.iter().all(|&o| (o as usize) < dst)
}

/// The operation nodes of `order` (a post-order) sorted by height (longest path down to a
/// leaf; leaves have height 0), stably. Children have smaller heights, so this is still a
/// topological order, and consecutive instructions are mostly independent, which lets the
/// CPU overlap them (list scheduling by levels; the depth-first order chains each
/// instruction to the previous one). Measured on the two-link Jacobian: see bench/README.md.
fn schedule(order: &[Expr]) -> Vec<Expr> {
    let mut height: HashMap<&Expr, usize> = HashMap::new();
    let mut ops = Vec::new();
    for e in order {
        let h = e.node().children().into_iter().map(|c| height[c] + 1).max().unwrap_or(0);
        height.insert(e, h);
        if h > 0 {
            ops.push((h, e.clone()));
        }
    }
    ops.sort_by_key(|(h, _)| *h);
    ops.into_iter().map(|(_, e)| e).collect()
}

/// The products computed inside their user's instruction (superinstructions, to cut the
/// number of dispatches): a `Mul` node used exactly once (by an `Add`, `Sub` or `Mul`, and
/// not an output) that does not itself absorb anything. An `Add`/`Sub` may absorb both
/// operands, a `Mul` one (the first eligible).
fn absorbed_products(order: &[Expr], outputs: &[Expr]) -> HashSet<Expr> {
    let uses = use_counts(order, outputs);
    let mut absorbed = HashSet::new();
    let mut fusing: HashSet<&Expr> = HashSet::new();
    for e in order {
        let eligible = |c: &Expr| matches!(c.node(), Node::Mul(..)) && uses[c] == 1 && !fusing.contains(c);
        let take: Vec<&Expr> = match e.node() {
            Node::Add(a, b) | Node::Sub(a, b) => [a, b].into_iter().filter(|c| eligible(c)).collect(),
            Node::Mul(a, b) => [a, b].into_iter().find(|c| eligible(c)).into_iter().collect(),
            _ => vec![],
        };
        if !take.is_empty() {
            fusing.insert(e);
            absorbed.extend(take.into_iter().cloned());
        }
    }
    absorbed
}

/// Number of uses of each node of `order` (as an operand, or as an output).
fn use_counts<'a>(order: &'a [Expr], outputs: &'a [Expr]) -> HashMap<&'a Expr, usize> {
    let mut uses: HashMap<&Expr, usize> = HashMap::new();
    for e in order {
        for c in e.node().children() {
            *uses.entry(c).or_default() += 1;
        }
    }
    for o in outputs {
        *uses.entry(o).or_default() += 1;
    }
    uses
}

/// The operations computed inside the division (or negation) using them: the numerator
/// `n` of a `Div(n, e)` when `n` is an `Add`, `Sub` or `Mul` used exactly once (not an
/// output), not itself absorbed, and (for a `Mul`) not absorbing a product (there is no
/// `a*b*c / e` form); and a plain `Div` used exactly once by a `Neg`.
fn absorbed_numerators(order: &[Expr], outputs: &[Expr], absorbed: &HashSet<Expr>) -> HashSet<Expr> {
    let uses = use_counts(order, outputs);
    let absorbs_product =
        |x: &Expr| x.node().children().into_iter().any(|c| absorbed.contains(c));
    let mut numerators = HashSet::new();
    for e in order {
        match e.node() {
            Node::Div(n, _) if uses[n] == 1 && !absorbed.contains(n) => {
                let fusable = match n.node() {
                    Node::Add(..) | Node::Sub(..) => true,
                    Node::Mul(..) => !absorbs_product(n),
                    _ => false,
                };
                if fusable {
                    numerators.insert(n.clone());
                }
            }
            Node::Neg(q) if uses[q] == 1 && matches!(q.node(), Node::Div(..)) => {
                let Node::Div(n, _) = q.node() else { unreachable!() };
                if !numerators.contains(n) {
                    numerators.insert(q.clone());
                }
            }
            _ => {}
        }
    }
    numerators
}

/// The pairs `(sin(x), cos(x))` of nodes of `order` with the same argument, keyed by both
/// members (each pair becomes one `SinCos` instruction).
fn sin_cos_pairs(order: &[Expr]) -> HashMap<Expr, (Expr, Expr)> {
    let mut sines: HashMap<&Expr, &Expr> = HashMap::new();
    let mut cosines: HashMap<&Expr, &Expr> = HashMap::new();
    for e in order {
        match e.node() {
            Node::Call1(Func1::Sin, a) => {
                sines.insert(a, e);
            }
            Node::Call1(Func1::Cos, a) => {
                cosines.insert(a, e);
            }
            _ => {}
        }
    }
    let mut pairs = HashMap::new();
    for (a, sine) in sines {
        if let Some(cosine) = cosines.get(a) {
            let pair = (sine.clone(), (*cosine).clone());
            pairs.insert(sine.clone(), pair.clone());
            pairs.insert((*cosine).clone(), pair);
        }
    }
    pairs
}

/// The instruction computing the operation node `e` whose children have registers (or are
/// products in `absorbed` or numerators/quotients in `numerators`, whose operands have
/// registers).
fn instruction(e: &Expr, reg: &HashMap<Expr, Reg>, absorbed: &HashSet<Expr>, numerators: &HashSet<Expr>) -> Instr {
    let r = |x: &Expr| reg[x];
    if let Node::Div(n, d) = e.node() {
        if numerators.contains(n) {
            let d = r(d);
            return match instruction(n, reg, absorbed, numerators) {
                Instr::Add(a, b) => Instr::AddDiv(a, b, d),
                Instr::Sub(a, b) => Instr::SubDiv(a, b, d),
                Instr::Mul(a, b) => Instr::MulDiv(a, b, d),
                Instr::MulAdd(a, b, c) => Instr::MulAddDiv(a, b, c, d),
                Instr::MulSub(a, b, c) => Instr::MulSubDiv(a, b, c, d),
                Instr::SubMul(c, a, b) => Instr::SubMulDiv(c, a, b, d),
                Instr::MulMulAdd(a, b, c, p) => Instr::MulMulAddDiv(a, b, c, p, d),
                Instr::MulMulSub(a, b, c, p) => Instr::MulMulSubDiv(a, b, c, p, d),
                other => unreachable!("numerator {other:?} is not fusable"),
            };
        }
    }
    if let Node::Neg(q) = e.node() {
        if numerators.contains(q) {
            let Node::Div(a, b) = q.node() else { unreachable!("only quotients fuse into a Neg") };
            return Instr::NegDiv(r(a), r(b));
        }
    }
    // The factors of an absorbed product.
    let prod = |x: &Expr| match x.node() {
        Node::Mul(p, q) if absorbed.contains(x) => Some((r(p), r(q))),
        _ => None,
    };
    match e.node() {
        Node::Const(_) | Node::Sym(_) => unreachable!("leaves are registers"),
        Node::Add(a, b) => match (prod(a), prod(b)) {
            (Some((p, q)), Some((s, t))) => Instr::MulMulAdd(p, q, s, t),
            (Some((p, q)), None) => Instr::MulAdd(p, q, r(b)),
            (None, Some((s, t))) => Instr::MulAdd(s, t, r(a)),
            (None, None) => Instr::Add(r(a), r(b)),
        },
        Node::Sub(a, b) => match (prod(a), prod(b)) {
            (Some((p, q)), Some((s, t))) => Instr::MulMulSub(p, q, s, t),
            (Some((p, q)), None) => Instr::MulSub(p, q, r(b)),
            (None, Some((s, t))) => Instr::SubMul(r(a), s, t),
            (None, None) => Instr::Sub(r(a), r(b)),
        },
        Node::Mul(a, b) => match (prod(a), prod(b)) {
            (Some((p, q)), _) => Instr::Mul3(p, q, r(b)),
            (None, Some((s, t))) => Instr::Mul3(s, t, r(a)),
            (None, None) => Instr::Mul(r(a), r(b)),
        },
        Node::Div(a, b) => Instr::Div(r(a), r(b)),
        Node::Neg(a) => Instr::Neg(r(a)),
        Node::Powi(a, 2) => Instr::Square(r(a)),
        Node::Powi(a, -1) => Instr::Recip(r(a)),
        Node::Powi(a, n) => Instr::Powi(r(a), *n),
        Node::Pow(a, b) => Instr::Pow(r(a), r(b)),
        Node::Call1(f, a) => {
            let a = r(a);
            match f {
                Func1::Sqrt => Instr::Sqrt(a),
                Func1::Exp => Instr::Exp(a),
                Func1::Ln => Instr::Ln(a),
                Func1::Sin => Instr::Sin(a),
                Func1::Cos => Instr::Cos(a),
                Func1::Tan => Instr::Tan(a),
                Func1::Atan => Instr::Atan(a),
                Func1::Sinh => Instr::Sinh(a),
                Func1::Cosh => Instr::Cosh(a),
                Func1::Tanh => Instr::Tanh(a),
                Func1::Abs => Instr::Abs(a),
                Func1::Sign => Instr::Sign(a),
            }
        }
        Node::Call2(f, a, b) => {
            let (a, b) = (r(a), r(b));
            match f {
                Func2::Atan2 => Instr::Atan2(a, b),
                Func2::Min => Instr::Min(a, b),
                Func2::Max => Instr::Max(a, b),
            }
        }
        Node::Select(c, t, f) => Instr::Select(r(c), r(t), r(f)),
        Node::Table(..) => unreachable!("table calls are compiled by `Tape::compile`"),
    }
}
