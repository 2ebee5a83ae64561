//! A plain boundary value problem given by formulas (a bvp4c-style problem file), compiled
//! to f64 tapes, implementing [`BvpProblem`] with analytic Jacobians from
//! [`crate::expr::jacobian`].
//!
//! ```text
//! y' = F(t, y, p)   on [a, b], split at interior points tau_1 < ... < tau_K,
//! bc(y(a), y(tau_1-), y(tau_1+), ..., y(b), p) = 0     (n (K + 1) + n_p equations)
//! ```
//! Boundary symbols for a variable `y`: `y_a` = y(a), `y_b` = y(b), and at interior point k
//! (1-based) `y_l{k}` = y(tau_k-) and `y_r{k}` = y(tau_k+).

use std::cell::RefCell;
use std::fmt::{self, Write};

use crate::bvp::{BvpGuess, BvpProblem};
use crate::expr::{jacobian, CompileError, Expr, Tape, TapeScratch};
use crate::ocp::describe::plural;
use crate::ocp::{Constant, TIME};

/// Name of `var` at the left end `a`.
#[must_use]
pub fn left_symbol_name(var: &str) -> String {
    format!("{var}_a")
}
/// Name of `var` at the right end `b`.
#[must_use]
pub fn right_symbol_name(var: &str) -> String {
    format!("{var}_b")
}
/// Name of `var` just before interior point `k` (1-based).
#[must_use]
pub fn before_symbol_name(var: &str, k: usize) -> String {
    format!("{var}_l{k}")
}
/// Name of `var` just after interior point `k` (1-based).
#[must_use]
pub fn after_symbol_name(var: &str, k: usize) -> String {
    format!("{var}_r{k}")
}

/// How the initial guess is given.
#[derive(Debug, Clone, PartialEq)]
pub enum GuessSpec {
    /// `y_i(t)` per variable: expressions in `t` and constants, on a uniform mesh with
    /// `nodes` nodes per region.
    Formulas {
        /// `y_i(t)`, one per variable.
        values: Vec<Expr>,
        /// Nodes per region of the initial mesh.
        nodes: usize,
    },
    /// Tabulated: mesh `t` and one column per variable.
    Table {
        /// The mesh, from `a` to `b`.
        t: Vec<f64>,
        /// One column of values on `t` per variable, in variable order.
        columns: Vec<Vec<f64>>,
    },
}

struct Tapes {
    rhs: Tape,
    rhs_jac: Tape,
    bc: Tape,
    bc_jac: Tape,
}

struct Scratch {
    rhs: TapeScratch,
    rhs_jac: TapeScratch,
    bc: TapeScratch,
    bc_jac: TapeScratch,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
}

/// A BVP given by expressions. Fields describe the problem; the compiled tapes are private.
pub struct BvpModel {
    /// The problem's name (`bvp` if the file gives none).
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// Named constants (plain numbers), inputs of every tape.
    pub constants: Vec<Constant>,
    /// Names of the components of `y`, in order.
    pub variables: Vec<String>,
    /// Names of the unknown parameters `p`, in order.
    pub parameters: Vec<String>,
    /// Guesses of the parameters.
    pub parameter_guess: Vec<f64>,
    /// `[a, b]`.
    pub interval: [f64; 2],
    /// Interior points (multipoint problems).
    pub interior: Vec<f64>,
    /// `F_i(t, y, p)`.
    pub rhs: Vec<Expr>,
    /// Residuals of all boundary and interface conditions.
    pub bc: Vec<Expr>,
    /// The initial guess.
    pub guess: GuessSpec,
    tapes: Tapes,
    scratch: RefCell<Scratch>,
}

impl std::fmt::Debug for BvpModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BvpModel")
            .field("name", &self.name)
            .field("variables", &self.variables)
            .field("parameters", &self.parameters)
            .field("interval", &self.interval)
            .field("interior", &self.interior)
            .field("rhs", &self.rhs)
            .field("bc", &self.bc)
            .finish_non_exhaustive()
    }
}

impl BvpModel {
    /// Compiles the model. Inputs of the right-hand side tape: `[t, y, p, constants]`; of the
    /// bc tape: `[ya (R n, region-major), yb (R n), p, constants]` with the boundary symbols
    /// of the module documentation. Fails if an expression uses another symbol.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        constants: Vec<Constant>,
        variables: Vec<String>,
        parameters: Vec<String>,
        parameter_guess: Vec<f64>,
        interval: [f64; 2],
        interior: Vec<f64>,
        rhs: Vec<Expr>,
        bc: Vec<Expr>,
        guess: GuessSpec,
    ) -> Result<Self, CompileError> {
        let sym = |s: &String| Expr::symbol(s);
        let y: Vec<Expr> = variables.iter().map(sym).collect();
        let p: Vec<Expr> = parameters.iter().map(sym).collect();
        let k: Vec<Expr> = constants.iter().map(|c| Expr::symbol(&c.name)).collect();
        let mut rhs_in = vec![Expr::symbol(TIME)];
        rhs_in.extend(y.iter().cloned());
        rhs_in.extend(p.iter().cloned());
        rhs_in.extend(k.iter().cloned());
        let rhs_tape = Tape::compile(&rhs, &rhs_in)?;
        let mut jac_out: Vec<Expr> = jacobian(&rhs, &y).into_iter().flatten().collect();
        jac_out.extend(jacobian(&rhs, &p).into_iter().flatten());
        let rhs_jac = Tape::compile(&jac_out, &rhs_in)?;

        let (ya, yb) = boundary_symbols(&variables, interior.len());
        let mut bc_in: Vec<Expr> = ya.iter().chain(&yb).map(|s| Expr::symbol(s)).collect();
        let ends: Vec<Expr> = bc_in.clone();
        bc_in.extend(p.iter().cloned());
        bc_in.extend(k.iter().cloned());
        let bc_tape = Tape::compile(&bc, &bc_in)?;
        let mut bc_jac_out: Vec<Expr> = Vec::new();
        // rows: d bc / d [ya, yb, p], split per block later
        for row in jacobian(&bc, &ends.iter().cloned().chain(p.iter().cloned()).collect::<Vec<_>>()) {
            bc_jac_out.extend(row);
        }
        let bc_jac = Tape::compile(&bc_jac_out, &bc_in)?;
        let scratch = Scratch {
            rhs: rhs_tape.scratch(),
            rhs_jac: rhs_jac.scratch(),
            bc: bc_tape.scratch(),
            bc_jac: bc_jac.scratch(),
            inputs: Vec::new(),
            outputs: vec![0.0; bc_jac_out.len().max(jac_out.len())],
        };
        Ok(BvpModel {
            name: name.to_string(),
            description: String::new(),
            constants,
            variables,
            parameters,
            parameter_guess,
            interval,
            interior,
            rhs,
            bc,
            guess,
            tapes: Tapes {
                rhs: rhs_tape,
                rhs_jac,
                bc: bc_tape,
                bc_jac,
            },
            scratch: RefCell::new(scratch),
        })
    }

    /// The initial guess for [`crate::bvp::solve`].
    #[must_use]
    pub fn initial_guess(&self) -> BvpGuess {
        match &self.guess {
            GuessSpec::Formulas { values, nodes } => {
                let tape_in: Vec<Expr> = std::iter::once(Expr::symbol(TIME))
                    .chain(self.constants.iter().map(|c| Expr::symbol(&c.name)))
                    .collect();
                // the reader checked the symbols; an uncompilable guess falls back to 0
                let tape = Tape::compile(values, &tape_in).ok();
                let mut scratch = tape.as_ref().map(Tape::scratch);
                let mut input: Vec<f64> = std::iter::once(0.0).chain(self.constants.iter().map(|c| c.value)).collect();
                BvpGuess::from_fn(self, self.interval[0], self.interval[1], *nodes, &self.parameter_guess, |t, _, y| {
                    input[0] = t;
                    match (&tape, &mut scratch) {
                        (Some(tape), Some(s)) => tape.eval(&input, y, s),
                        _ => y.fill(0.0),
                    }
                })
            }
            GuessSpec::Table { t, columns } => {
                let n = self.variables.len();
                let mut y = vec![0.0; t.len() * n];
                for (i, col) in columns.iter().enumerate() {
                    for (k, v) in col.iter().enumerate() {
                        y[k * n + i] = *v;
                    }
                }
                BvpGuess::new(t.clone(), y, self.parameter_guess.clone())
            }
        }
    }

    fn fill_rhs_inputs(&self, s: &mut Scratch, t: f64, y: &[f64], p: &[f64]) {
        s.inputs.clear();
        s.inputs.push(t);
        s.inputs.extend_from_slice(y);
        s.inputs.extend_from_slice(p);
        s.inputs.extend(self.constants.iter().map(|c| c.value));
    }

    fn fill_bc_inputs(&self, s: &mut Scratch, ya: &[f64], yb: &[f64], p: &[f64]) {
        s.inputs.clear();
        s.inputs.extend_from_slice(ya);
        s.inputs.extend_from_slice(yb);
        s.inputs.extend_from_slice(p);
        s.inputs.extend(self.constants.iter().map(|c| c.value));
    }
}

/// Names of the `ya` and `yb` entries, region-major (see the module documentation).
#[must_use]
pub fn boundary_symbols(variables: &[String], n_interior: usize) -> (Vec<String>, Vec<String>) {
    let regions = n_interior + 1;
    let mut ya = Vec::new();
    let mut yb = Vec::new();
    for r in 0..regions {
        for v in variables {
            ya.push(if r == 0 { left_symbol_name(v) } else { after_symbol_name(v, r) });
            yb.push(if r + 1 == regions { right_symbol_name(v) } else { before_symbol_name(v, r + 1) });
        }
    }
    (ya, yb)
}

impl BvpProblem for BvpModel {
    fn n_states(&self) -> usize {
        self.variables.len()
    }
    fn n_params(&self) -> usize {
        self.parameters.len()
    }
    fn interfaces(&self) -> &[f64] {
        &self.interior
    }
    fn rhs(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        let s = &mut *self.scratch.borrow_mut();
        self.fill_rhs_inputs(s, t, y, p);
        self.tapes.rhs.eval(&s.inputs, dy, &mut s.rhs);
    }
    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) {
        let s = &mut *self.scratch.borrow_mut();
        self.fill_bc_inputs(s, ya, yb, p);
        self.tapes.bc.eval(&s.inputs, res, &mut s.bc);
    }
    fn rhs_jac(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dfdy: &mut [f64], dfdp: &mut [f64]) -> bool {
        let s = &mut *self.scratch.borrow_mut();
        self.fill_rhs_inputs(s, t, y, p);
        let (n, np) = (y.len(), p.len());
        let m = n * n + n * np;
        let Scratch { inputs, outputs, rhs_jac, .. } = s;
        self.tapes.rhs_jac.eval(inputs, &mut outputs[..m], rhs_jac);
        dfdy.copy_from_slice(&outputs[..n * n]);
        dfdp.copy_from_slice(&outputs[n * n..m]);
        true
    }
    fn bc_jac(&self, ya: &[f64], yb: &[f64], p: &[f64], dbc_dya: &mut [f64], dbc_dyb: &mut [f64], dbc_dp: &mut [f64]) -> bool {
        let s = &mut *self.scratch.borrow_mut();
        self.fill_bc_inputs(s, ya, yb, p);
        let (rn, np) = (ya.len(), p.len());
        let cols = 2 * rn + np;
        let rows = self.bc.len();
        let Scratch { inputs, outputs, bc_jac, .. } = s;
        self.tapes.bc_jac.eval(inputs, &mut outputs[..rows * cols], bc_jac);
        for m in 0..rows {
            let row = &outputs[m * cols..(m + 1) * cols];
            dbc_dya[m * rn..(m + 1) * rn].copy_from_slice(&row[..rn]);
            dbc_dyb[m * rn..(m + 1) * rn].copy_from_slice(&row[rn..2 * rn]);
            dbc_dp[m * np..(m + 1) * np].copy_from_slice(&row[2 * rn..]);
        }
        true
    }
}

impl fmt::Display for BvpModel {
    /// Several lines: sizes, interval, constants, equations, parameters and boundary
    /// conditions (what `pontryagin check` prints).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut o = String::new();
        writeln!(o, "boundary value problem `{}`", self.name)?;
        if !self.description.is_empty() {
            writeln!(o, "  {}", self.description.trim())?;
        }
        writeln!(
            o,
            "sizes: {}, {}, {}, {}",
            plural(self.variables.len(), "variable"),
            plural(self.parameters.len(), "parameter"),
            plural(self.constants.len(), "constant"),
            plural(self.bc.len(), "boundary condition")
        )?;
        writeln!(o, "interval: [{}, {}]", self.interval[0], self.interval[1])?;
        if !self.interior.is_empty() {
            writeln!(o, "interior points: {:?}", self.interior)?;
        }
        if !self.constants.is_empty() {
            writeln!(o, "constants:")?;
            for k in &self.constants {
                writeln!(o, "  {} = {}", k.name, k.value)?;
            }
        }
        writeln!(o, "equations:")?;
        for (v, e) in self.variables.iter().zip(&self.rhs) {
            writeln!(o, "  {v}' = {e}")?;
        }
        if !self.parameters.is_empty() {
            writeln!(o, "parameters:")?;
            for (p, g) in self.parameters.iter().zip(&self.parameter_guess) {
                writeln!(o, "  {p} (guess {g})")?;
            }
        }
        writeln!(o, "boundary conditions (= 0):")?;
        for b in &self.bc {
            writeln!(o, "  {b}")?;
        }
        f.write_str(o.trim_end())
    }
}
