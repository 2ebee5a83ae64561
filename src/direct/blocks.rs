//! Compiled derivative blocks and their assembly into a sparse NLP.
//!
//! A [`Block`] is a small vector function `e(z; d)` of local variables `z` (differentiated)
//! and data `d` (not differentiated), compiled once into three tapes:
//! values `e`, the nonzero entries of the Jacobian `de/dz`, and the nonzero lower-triangle
//! entries of the Hessian of the weighted sum `sum_o w_o e_o` (weights as extra inputs),
//! all from `expr`'s symbolic derivatives. An [`Instance`] places a block in the NLP: it
//! maps `z` to global variable indices and each output to the objective or to a constraint
//! row. Several instances may add into the same row (integral constraints) and share
//! variables (neighbouring intervals share a node); IPOPT sums duplicate triplets.

use std::cell::RefCell;

use super::nlp::Nlp;
use super::DirectError;
use crate::expr::{hessian, jacobian, Expr, Tape, TapeScratch};

/// One compiled block (see the module documentation).
pub(crate) struct Block {
    n_z: usize,
    n_data: usize,
    n_out: usize,
    values: Tape,
    jac: Tape,
    /// `(output, local variable)` of each Jacobian tape output.
    jac_entries: Vec<(usize, usize)>,
    hess: Tape,
    /// `(i, j)`, `i >= j`, local indices of each Hessian tape output.
    hess_entries: Vec<(usize, usize)>,
    scratch: RefCell<[TapeScratch; 3]>,
}

/// Name prefix of the Lagrangian weight symbols of a block's Hessian tape.
const WEIGHT_PREFIX: &str = "__direct_w";

fn compile_error(what: &str, e: impl std::fmt::Display) -> DirectError {
    DirectError::Transcription { what: format!("compiling the {what}: {e}") }
}

impl Block {
    /// Compiles `outputs(z; data)`. `what` names the block in error messages.
    pub(crate) fn compile(
        what: &str,
        outputs: &[Expr],
        z: &[Expr],
        data: &[Expr],
    ) -> Result<Block, DirectError> {
        let inputs: Vec<Expr> = z.iter().chain(data).cloned().collect();
        let values = Tape::compile(outputs, &inputs).map_err(|e| compile_error(what, e))?;
        let jac_full = jacobian(outputs, z);
        let mut jac_entries = Vec::new();
        let mut jac_exprs = Vec::new();
        for (o, row) in jac_full.iter().enumerate() {
            for (j, d) in row.iter().enumerate() {
                if d.as_constant() != Some(0.0) {
                    jac_entries.push((o, j));
                    jac_exprs.push(d.clone());
                }
            }
        }
        let jac = Tape::compile(&jac_exprs, &inputs).map_err(|e| compile_error(what, e))?;
        let weights: Vec<Expr> =
            (0..outputs.len()).map(|o| Expr::symbol(&format!("{WEIGHT_PREFIX}{o}"))).collect();
        let lagrangian = outputs
            .iter()
            .zip(&weights)
            .fold(Expr::zero(), |acc, (e, w)| acc + w * e);
        let h = hessian(&lagrangian, z);
        let mut hess_entries = Vec::new();
        let mut hess_exprs = Vec::new();
        for (i, row) in h.iter().enumerate() {
            for (j, d) in row.iter().enumerate().take(i + 1) {
                if d.as_constant() != Some(0.0) {
                    hess_entries.push((i, j));
                    hess_exprs.push(d.clone());
                }
            }
        }
        let hess_inputs: Vec<Expr> = inputs.iter().chain(&weights).cloned().collect();
        let hess = Tape::compile(&hess_exprs, &hess_inputs).map_err(|e| compile_error(what, e))?;
        let scratch = RefCell::new([values.scratch(), jac.scratch(), hess.scratch()]);
        Ok(Block {
            n_z: z.len(),
            n_data: data.len(),
            n_out: outputs.len(),
            values,
            jac,
            jac_entries,
            hess,
            hess_entries,
            scratch,
        })
    }
}

/// Where a block output goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// Added to the objective.
    Objective,
    /// Added to constraint row `r`.
    Row(usize),
}

/// A block placed in the NLP.
pub(crate) struct Instance {
    pub block: usize,
    /// Global index of each local variable.
    pub vars: Vec<usize>,
    /// Data values.
    pub data: Vec<f64>,
    /// Target of each output.
    pub targets: Vec<Target>,
}

/// A sparse NLP assembled from block instances, plus bounds and a starting point.
pub(crate) struct Assembled {
    pub blocks: Vec<Block>,
    pub instances: Vec<Instance>,
    pub n: usize,
    pub m: usize,
    pub x_l: Vec<f64>,
    pub x_u: Vec<f64>,
    pub g_l: Vec<f64>,
    pub g_u: Vec<f64>,
    pub x0: Vec<f64>,
    /// Reusable input buffer.
    buf: RefCell<Vec<f64>>,
    /// Reusable output buffer.
    out: RefCell<Vec<f64>>,
}

impl Assembled {
    pub(crate) fn new(blocks: Vec<Block>, instances: Vec<Instance>, n: usize, m: usize) -> Self {
        Assembled {
            blocks,
            instances,
            n,
            m,
            x_l: vec![f64::NEG_INFINITY; n],
            x_u: vec![f64::INFINITY; n],
            g_l: vec![0.0; m],
            g_u: vec![0.0; m],
            x0: vec![0.0; n],
            buf: RefCell::new(Vec::new()),
            out: RefCell::new(Vec::new()),
        }
    }

    /// Fills the input buffer `[x[vars], data, extra]` of an instance.
    fn gather(&self, inst: &Instance, x: &[f64], extra: &[f64], buf: &mut Vec<f64>) {
        buf.clear();
        buf.extend(inst.vars.iter().map(|&v| x[v]));
        buf.extend_from_slice(&inst.data);
        buf.extend_from_slice(extra);
    }

    /// Calls `sink(instance, outputs)` with the value outputs of every instance.
    fn for_each_value(&self, x: &[f64], mut sink: impl FnMut(&Instance, &[f64])) {
        let (mut buf, mut out) = (self.buf.borrow_mut(), self.out.borrow_mut());
        for inst in &self.instances {
            let b = &self.blocks[inst.block];
            self.gather(inst, x, &[], &mut buf);
            out.resize(b.n_out, 0.0);
            b.values.eval(&buf, &mut out, &mut b.scratch.borrow_mut()[0]);
            sink(inst, &out);
        }
    }

    /// Calls `sink(instance, block, jacobian values)` for every instance.
    fn for_each_jac(&self, x: &[f64], mut sink: impl FnMut(&Instance, &Block, &[f64])) {
        let (mut buf, mut out) = (self.buf.borrow_mut(), self.out.borrow_mut());
        for inst in &self.instances {
            let b = &self.blocks[inst.block];
            self.gather(inst, x, &[], &mut buf);
            out.resize(b.jac_entries.len(), 0.0);
            b.jac.eval(&buf, &mut out, &mut b.scratch.borrow_mut()[1]);
            sink(inst, b, &out);
        }
    }

    /// The values of all block outputs per instance (for reporting), in instance order.
    pub(crate) fn instance_values(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let mut all = Vec::with_capacity(self.instances.len());
        self.for_each_value(x, |_, out| all.push(out.to_vec()));
        all
    }
}

impl Nlp for Assembled {
    fn n_vars(&self) -> usize {
        self.n
    }
    fn n_cons(&self) -> usize {
        self.m
    }
    fn var_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&self.x_l);
        hi.copy_from_slice(&self.x_u);
    }
    fn con_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&self.g_l);
        hi.copy_from_slice(&self.g_u);
    }
    fn initial_point(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let mut f = 0.0;
        self.for_each_value(x, |inst, out| {
            for (t, v) in inst.targets.iter().zip(out) {
                if *t == Target::Objective {
                    f += v;
                }
            }
        });
        f
    }
    fn gradient(&self, x: &[f64], grad: &mut [f64]) {
        grad.fill(0.0);
        self.for_each_jac(x, |inst, b, vals| {
            for (&(o, j), v) in b.jac_entries.iter().zip(vals) {
                if inst.targets[o] == Target::Objective {
                    grad[inst.vars[j]] += v;
                }
            }
        });
    }
    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        self.for_each_value(x, |inst, out| {
            for (t, v) in inst.targets.iter().zip(out) {
                if let Target::Row(r) = *t {
                    g[r] += v;
                }
            }
        });
    }
    /// Instance by instance, the block's Jacobian entries that go to constraint rows.
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for inst in &self.instances {
            for &(o, j) in &self.blocks[inst.block].jac_entries {
                if let Target::Row(r) = inst.targets[o] {
                    s.push((r, inst.vars[j]));
                }
            }
        }
        s
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) {
        let mut k = 0;
        self.for_each_jac(x, |inst, b, vals| {
            for (&(o, _), v) in b.jac_entries.iter().zip(vals) {
                if matches!(inst.targets[o], Target::Row(_)) {
                    values[k] = *v;
                    k += 1;
                }
            }
        });
    }
    /// Instance by instance, the block's Hessian entries mapped to global indices and
    /// swapped into the lower triangle.
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        let mut s = Vec::new();
        for inst in &self.instances {
            for &(i, j) in &self.blocks[inst.block].hess_entries {
                let (gi, gj) = (inst.vars[i], inst.vars[j]);
                s.push((gi.max(gj), gi.min(gj)));
            }
        }
        Some(s)
    }
    fn hessian_values(&self, x: &[f64], obj_factor: f64, lambda: &[f64], values: &mut [f64]) {
        let (mut buf, mut out) = (self.buf.borrow_mut(), self.out.borrow_mut());
        let mut weights = Vec::new();
        let mut k = 0;
        for inst in &self.instances {
            let b = &self.blocks[inst.block];
            weights.clear();
            weights.extend(inst.targets.iter().map(|t| match *t {
                Target::Objective => obj_factor,
                Target::Row(r) => lambda[r],
            }));
            self.gather(inst, x, &weights, &mut buf);
            debug_assert_eq!(buf.len(), b.n_z + b.n_data + b.n_out);
            out.resize(b.hess_entries.len(), 0.0);
            b.hess.eval(&buf, &mut out, &mut b.scratch.borrow_mut()[2]);
            values[k..k + out.len()].copy_from_slice(&out);
            k += out.len();
        }
    }
}
