//! Step 6: the control law (DESIGN.md 3.3) and the BVP `y' = F(t, y, p)` of the conditions,
//! with `y = (x, lambda, m)`, `p = (b, nu)` and analytic Jacobians.
//!
//! The control law at each point solves `min_u H(x, lambda, u)` subject to the boxes
//! `u_lo <= u <= u_hi` and the mixed constraints `h(x, u) <= 0` (eqs 10, 20-22) by an
//! active-set Newton method on the KKT system
//! ```text
//!   [Lag_uu  A^T] [du ]     [Lag_u]
//!   [A       0  ] [dmu] = - [c_A  ]       (A: gradients of the active constraints c_A)
//! ```
//! (exact in one step when H is quadratic and the constraints are linear in u), adding the
//! most violated constraint and dropping the most negative multiplier until the KKT
//! conditions hold; warm-started from the previous point's active set and control. The
//! constraint rows are scaled to unit gradient norm. A mixed row with softness `rho > 0`
//! (`normal::MixedConstraint::softness`) has the equation `h - rho mu = 0` when active,
//! i.e. `-rho` on its diagonal of the `0` block (scaled: `-rho s^2`), the KKT system of
//! `min H + max(h, 0)^2 / (2 rho)`: its multiplier `max(h, 0) / rho` is continuous in
//! `(x, lambda)` where a hard row's jumps (three active rows for two controls), and the
//! matrix is nonsingular whenever the hard rows of the active set are independent (boxes
//! always are), since `Lag_uu` is positive definite and `rho > 0`. Then, by the implicit function theorem
//! on the active set, `[Lag_uu A^T; A 0] [du/dz; dmu/dz] = -[Lag_uz; c_Az]` with
//! `z = (x, lambda, b)`, and `dF/dz = F_z + F_u du/dz + F_mu dmu/dz`.

use std::cell::RefCell;

use super::conditions::Conditions;
use super::error::{IndirectError, PointDiagnostic};
use super::linalg::{lu_factor, lu_solve, positive_definite};
use crate::bvp::BvpProblem;
use crate::expr::{jacobian, Expr, Tape, TapeScratch};

/// Most active sets `IndirectBvp::enumerate_active_sets` tries at one point (a bound on
/// the cost of the fallback; a point has a few rows, e.g. 2 controls and 6 rows give 22).
pub const MAX_ENUMERATED_SETS: usize = 4096;

/// Next combination of `idx.len()` indices out of `0..n` in lexicographic order
/// (`idx` strictly increasing); false after the last one.
fn next_combination(idx: &mut [usize], n: usize) -> bool {
    let k = idx.len();
    for q in (0..k).rev() {
        if idx[q] < n - k + q {
            idx[q] += 1;
            for p in q + 1..k {
                idx[p] = idx[p - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// What to do where the boxes and the mixed constraints cannot hold together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InfeasiblePolicy {
    /// The mixed constraints win: the conflicting box bounds are dropped at that point (as
    /// the paper's one-link code, where the FDA bound overrides `u >= -10`). The final
    /// solution reports any remaining box violation.
    #[default]
    MixedOverBoxes,
    /// The point fails: NaN goes to the BVP and a [`PointDiagnostic::Infeasible`] is kept.
    Fail,
}

/// Which Jacobian of `F` the BVP solver gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianMode {
    /// Analytic: symbolic partials plus the implicit function theorem on the active set.
    #[default]
    Analytic,
    /// Finite differences inside the BVP solver (fallback and test).
    FiniteDifference,
}

/// Newton on one active set stops as stalled when a step is at least this fraction of the
/// previous one (no contraction) ...
const STALL_CONTRACTION: f64 = 0.5;
/// ... and below `STALL_LEVEL (1 + ||u||_inf)`, `sqrt(machine epsilon)`: see
/// `newton_on_active_set`.
const STALL_LEVEL: f64 = 1.490_116_119_384_765_6e-8;

/// Settings of the control law and the BVP wrapper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawSettings {
    /// See [`InfeasiblePolicy`].
    pub infeasible: InfeasiblePolicy,
    /// See [`JacobianMode`].
    pub jacobian: JacobianMode,
    /// Maximal active-set changes per point. Default 50 (a point has at most a few
    /// constraints; more changes mean cycling).
    pub max_active_set_changes: usize,
    /// Maximal Newton iterations on one active set. Default 30.
    pub max_newton_iterations: usize,
    /// Newton stops when `||du||_inf <= newton_tol (1 + ||u||_inf)`. Default 1e-13.
    pub newton_tol: f64,
    /// A constraint counts as violated when `c_j / ||grad c_j|| > feasibility_tol (1 + ||u||_inf)`.
    /// Default 1e-11.
    pub feasibility_tol: f64,
    /// A multiplier counts as negative when `mu_j ||grad c_j|| < -multiplier_tol (1 + ||Lag_u||)`.
    /// Default 1e-11.
    pub multiplier_tol: f64,
    /// Use the closed form (solve `H_u = 0`, saturate; eqs 21-22) when it is exact: only box
    /// constraints and `Lag_uu` diagonal and independent of `u`. Default true; false forces
    /// the active-set method everywhere (a test of both).
    pub closed_form: bool,
    /// When a row to be added is linearly dependent on the active rows (singular KKT
    /// matrix), first look for a KKT point on an independent active set of at most `r`
    /// rows (`IndirectBvp::enumerate_active_sets`) and apply [`InfeasiblePolicy`] only if
    /// there is none. Default true. False declares the point infeasible at once, which is
    /// wrong at a feasible degenerate point: under `MixedOverBoxes` a box then yields
    /// (measured on examples/two_link_tocp_constrained.toml: u2 = 10.02 > 9 at c = 0.875,
    /// and the continuation stops there; with the enumeration it passes c = 0.93 with every
    /// bound met to 2e-10). With it, examples/abb_irb6400_constrained.toml's c = 0 solve
    /// needs 25 Newton iterations from the zero guess (its `[solver]` allows 30).
    pub enumerate_dependent: bool,
}

impl Default for LawSettings {
    fn default() -> Self {
        LawSettings {
            infeasible: InfeasiblePolicy::default(),
            jacobian: JacobianMode::default(),
            max_active_set_changes: 50,
            max_newton_iterations: 30,
            newton_tol: 1e-13,
            feasibility_tol: 1e-11,
            multiplier_tol: 1e-11,
            closed_form: true,
            enumerate_dependent: true,
        }
    }
}

/// A constraint row of the pointwise problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Row {
    /// `lo - u_i <= 0`.
    Lower { control: usize, bound: f64 },
    /// `u_i - hi <= 0`.
    Upper { control: usize, bound: f64 },
    /// `h_k <= 0`.
    Mixed { index: usize },
}

/// The pointwise result of the control law at the last evaluated point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSolution {
    /// `u*`.
    pub u: Vec<f64>,
    /// Multiplier of each row (boxes and mixed), `>= 0`.
    pub mu_rows: Vec<f64>,
    /// Indices of the active rows.
    pub active: Vec<usize>,
    /// The full tape input vector `V` at the point (see [`super::Layout::inputs`]).
    pub inputs: Vec<f64>,
}

/// Scratch of one evaluation (interior mutability: the BVP trait takes `&self`).
#[derive(Debug, Clone)]
struct Work {
    v: Vec<f64>,
    law_out: Vec<f64>,
    jac_out: Vec<f64>,
    s_law: TapeScratch,
    s_rhs: TapeScratch,
    s_jac: TapeScratch,
    s_bc: TapeScratch,
    s_bcj: TapeScratch,
    kkt: Vec<f64>,
    chol: Vec<f64>,
    piv: Vec<usize>,
    rhs: Vec<f64>,
    bc_in: Vec<f64>,
    bc_out: Vec<f64>,
    active: Vec<usize>,
    /// Saved active set and multipliers while `IndirectBvp::enumerate_active_sets` runs.
    active_save: Vec<usize>,
    mu_save: Vec<f64>,
    ignored: Vec<bool>,
    scale: Vec<f64>,
    mu_rows: Vec<f64>,
    u_prev: Vec<f64>,
    last_added: Option<usize>,
    diagnostic: Option<PointDiagnostic>,
    yielded_points: usize,
}

/// The BVP of the necessary conditions of one problem, for a settable `c`.
#[derive(Debug)]
pub struct IndirectBvp {
    /// The conditions it was compiled from.
    pub conditions: Conditions,
    /// Constraint rows (boxes with finite bounds, then mixed).
    pub rows: Vec<Row>,
    /// Values of the named constants.
    pub constant_values: Vec<f64>,
    settings: LawSettings,
    closed_form: bool,
    /// `Lag_uu` and the rows' `u`-gradients do not depend on `u` (H quadratic, rows linear
    /// in u): Newton on an active set is exact in one step.
    linear_quadratic: bool,
    c: f64,
    n: usize,
    r: usize,
    nh: usize,
    nz: usize,
    ny: usize,
    np: usize,
    nbc: usize,
    t_law: Tape,
    t_rhs: Tape,
    t_jac: Tape,
    t_bc: Tape,
    t_bcj: Tape,
    work: RefCell<Work>,
}

fn compile(what: &'static str, out: &[Expr], inputs: &[Expr]) -> Result<Tape, IndirectError> {
    Tape::compile(out, inputs).map_err(|source| IndirectError::Compile { what, source })
}

fn flat(m: Vec<Vec<Expr>>) -> Vec<Expr> {
    m.into_iter().flatten().collect()
}

impl IndirectBvp {
    /// Compiles the tapes (once) and allocates the scratch.
    ///
    /// # Errors
    /// [`IndirectError::Compile`] if an expression uses a symbol outside the layout.
    pub fn new(
        conditions: Conditions,
        constant_values: Vec<f64>,
        settings: LawSettings,
    ) -> Result<Self, IndirectError> {
        let l = &conditions.layout;
        let inputs = l.inputs();
        let (n, r, nh) = (l.n(), l.u.len(), l.mu.len());
        let z = l.z();
        let (nz, ny, np) = (z.len(), l.ny(), l.np());
        let nbc = conditions.bcs.len();
        // The softness of a row is a number for the control law (constants and c only): with
        // any other symbol the implicit-function Jacobian would miss its derivative.
        let allowed: Vec<&str> = l.constants.iter().chain([&l.c]).filter_map(Expr::as_symbol).collect();
        for (k, rho) in conditions.softness.iter().enumerate() {
            if let Some(s) = rho.free_symbols().into_iter().find(|s| !allowed.contains(&s.as_str())) {
                return Err(IndirectError::Invalid {
                    what: "softness of the mixed constraint",
                    name: conditions.constraint_names[k].clone(),
                    reason: format!("`{rho}` uses `{s}`; it may use constants and c only"),
                });
            }
        }
        // Law tape: [Lag_u (r), Lag_uu (r r), h (nh), h_u (nh r), rho (nh)].
        let h_u = jacobian(&conditions.h, &l.u);
        let mut law = conditions.lag_u.clone();
        law.extend(flat(conditions.lag_uu.clone()));
        law.extend(conditions.h.iter().cloned());
        law.extend(flat(h_u.clone()));
        law.extend(conditions.softness.iter().cloned());
        let t_law = compile("the control law", &law, &inputs)?;
        let t_rhs = compile("the BVP right-hand side", &conditions.rhs, &inputs)?;
        // Jacobian tape: [F_z (ny nz), F_u (ny r), F_mu (ny nh), Lag_uz (r nz), h_z (nh nz)].
        let mut jac = flat(jacobian(&conditions.rhs, &z));
        jac.extend(flat(jacobian(&conditions.rhs, &l.u)));
        jac.extend(flat(jacobian(&conditions.rhs, &l.mu)));
        jac.extend(flat(jacobian(&conditions.lag_u, &z)));
        jac.extend(flat(jacobian(&conditions.h, &z)));
        let t_jac = compile("the BVP Jacobian", &jac, &inputs)?;
        let bc_inputs = conditions.bc_inputs();
        let bc: Vec<Expr> = conditions.bcs.iter().map(|b| b.residual.clone()).collect();
        let t_bc = compile("the boundary conditions", &bc, &bc_inputs)?;
        let mut p_syms = l.b.clone();
        p_syms.extend(l.nu.iter().cloned());
        let mut bcj = flat(jacobian(&bc, &conditions.bc_ya));
        bcj.extend(flat(jacobian(&bc, &conditions.bc_yb)));
        bcj.extend(flat(jacobian(&bc, &p_syms)));
        let t_bcj = compile("the boundary-condition Jacobian", &bcj, &bc_inputs)?;
        let mut rows = Vec::new();
        for (i, &(lo, hi)) in conditions.boxes.iter().enumerate() {
            if lo.is_finite() {
                rows.push(Row::Lower {
                    control: i,
                    bound: lo,
                });
            }
            if hi.is_finite() {
                rows.push(Row::Upper {
                    control: i,
                    bound: hi,
                });
            }
        }
        rows.extend((0..nh).map(|index| Row::Mixed { index }));
        let nr = rows.len();
        let d = r + nr;
        let free_of_u = |e: &Expr| !l.u.iter().any(|u| e.depends_on(u));
        // H quadratic in u with a diagonal Hessian and boxes only: the closed form is exact.
        let closed_form = settings.closed_form
            && nh == 0
            && conditions.lag_uu.iter().enumerate().all(|(i, row)| {
                row.iter().enumerate().all(|(k, e)| (i == k || e.is_const(0.0)) && free_of_u(e))
            });
        let linear_quadratic =
            conditions.lag_uu.iter().flatten().all(free_of_u) && h_u.iter().flatten().all(free_of_u);
        let mut v = vec![0.0; l.len()];
        let oc = l.off_const();
        v[oc..oc + constant_values.len()].copy_from_slice(&constant_values);
        let work = Work {
            v,
            law_out: vec![0.0; t_law.n_outputs()],
            jac_out: vec![0.0; t_jac.n_outputs()],
            s_law: t_law.scratch(),
            s_rhs: t_rhs.scratch(),
            s_jac: t_jac.scratch(),
            s_bc: t_bc.scratch(),
            s_bcj: t_bcj.scratch(),
            kkt: vec![0.0; d * d],
            chol: vec![0.0; r * r],
            piv: vec![0; d],
            rhs: vec![0.0; d],
            bc_in: vec![0.0; bc_inputs.len()],
            bc_out: vec![0.0; t_bcj.n_outputs().max(nbc)],
            active: Vec::with_capacity(nr),
            active_save: Vec::with_capacity(nr),
            mu_save: vec![0.0; nr],
            ignored: vec![false; nr],
            scale: vec![1.0; nr],
            mu_rows: vec![0.0; nr],
            u_prev: vec![0.0; r],
            last_added: None,
            diagnostic: None,
            yielded_points: 0,
        };
        Ok(IndirectBvp {
            conditions,
            rows,
            constant_values,
            settings,
            closed_form,
            linear_quadratic,
            c: 0.0,
            n,
            r,
            nh,
            nz,
            ny,
            np,
            nbc,
            t_law,
            t_rhs,
            t_jac,
            t_bc,
            t_bcj,
            work: RefCell::new(work),
        })
    }

    /// Sets the homotopy parameter `c`.
    pub fn set_c(&mut self, c: f64) {
        self.c = c;
    }

    /// The current `c`.
    #[must_use]
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Sets the value of constant `index` (order of the layout).
    pub fn set_constant(&mut self, index: usize, value: f64) {
        self.constant_values[index] = value;
    }

    /// Whether the control law uses the closed form (see [`LawSettings::closed_form`]).
    #[must_use]
    pub fn uses_closed_form(&self) -> bool {
        self.closed_form
    }

    /// The closed-form control law (eqs 21-22): with `H_u(u) = g0 + B u`, `B` diagonal,
    /// `u_i = sat(-g0_i / B_ii, lo_i, hi_i)`; the bound multipliers from `H_u - mu_lo + mu_hi = 0`:
    /// `mu_lo = H_u,i(lo_i)`, `mu_hi = -H_u,i(hi_i)`.
    fn closed_form_law(&self, w: &mut Work, u: &mut [f64], t: f64) -> Result<(), PointDiagnostic> {
        let r = self.r;
        u.fill(0.0);
        w.mu_rows.fill(0.0);
        self.eval_law(w, u);
        let dmax = (0..r).fold(0.0_f64, |m, i| m.max(w.law_out[r + i * r + i].abs()));
        for (i, ui) in u.iter_mut().enumerate() {
            let b = w.law_out[r + i * r + i];
            if dmax == 0.0 || b.is_nan() || b <= super::linalg::PD_REL * dmax {
                return Err(PointDiagnostic::NonConvex { t, pivot: b });
            }
            let (lo, hi) = self.conditions.boxes[i];
            *ui = (-w.law_out[i] / b).clamp(lo, hi);
        }
        w.active.clear();
        for (j, row) in self.rows.iter().enumerate() {
            let (i, bound, sign) = match *row {
                Row::Lower { control, bound } => (control, bound, 1.0),
                Row::Upper { control, bound } => (control, bound, -1.0),
                Row::Mixed { .. } => continue,
            };
            if u[i] == bound {
                let b = w.law_out[r + i * r + i];
                w.mu_rows[j] = sign * (w.law_out[i] + b * bound);
                w.scale[j] = 1.0;
                w.active.push(j);
            }
        }
        self.eval_law(w, u);
        w.u_prev.copy_from_slice(u);
        Ok(())
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &LawSettings {
        &self.settings
    }

    /// The last pointwise failure (cleared by [`IndirectBvp::clear_diagnostic`]).
    #[must_use]
    pub fn last_diagnostic(&self) -> Option<PointDiagnostic> {
        self.work.borrow().diagnostic.clone()
    }

    /// Clears the stored diagnostic and counters.
    pub fn clear_diagnostic(&self) {
        let mut w = self.work.borrow_mut();
        w.diagnostic = None;
        w.yielded_points = 0;
    }

    /// Number of point evaluations at which a box bound yielded to a mixed constraint.
    #[must_use]
    pub fn yielded_points(&self) -> usize {
        self.work.borrow().yielded_points
    }

    /// Fills `V` with `t`, `y`, `p`, the constants and `c`.
    fn load(&self, w: &mut Work, t: f64, y: &[f64], p: &[f64]) {
        let l = &self.conditions.layout;
        w.v[0] = t;
        w.v[l.off_x()..l.off_x() + self.ny].copy_from_slice(&y[..self.ny]);
        w.v[l.off_b()..l.off_b() + self.np].copy_from_slice(&p[..self.np]);
        let oc = l.off_const();
        w.v[oc..oc + self.constant_values.len()].copy_from_slice(&self.constant_values);
        w.v[l.off_c()] = self.c;
    }

    /// Writes `u` and the mixed multipliers into `V` and evaluates the law tape.
    fn eval_law(&self, w: &mut Work, u: &[f64]) {
        let l = &self.conditions.layout;
        let ou = l.off_u();
        w.v[ou..ou + self.r].copy_from_slice(u);
        let om = l.off_mu();
        for (j, row) in self.rows.iter().enumerate() {
            if let Row::Mixed { index } = row {
                w.v[om + index] = w.mu_rows[j];
            }
        }
        let Work {
            v, law_out, s_law, ..
        } = w;
        self.t_law.eval(v, law_out, s_law);
    }

    /// Value and `u`-gradient (unscaled) of row `j` at the current law evaluation.
    fn row_value(&self, w: &Work, j: usize) -> f64 {
        let r = self.r;
        let u = &w.v[self.conditions.layout.off_u()..];
        match self.rows[j] {
            Row::Lower { control, bound } => bound - u[control],
            Row::Upper { control, bound } => u[control] - bound,
            Row::Mixed { index } => w.law_out[r + r * r + index],
        }
    }

    /// Softness `rho_j` of row `j` (0 for boxes and hard rows): the active row's equation is
    /// `c_j - rho_j mu_j = 0` ([`super::normal::MixedConstraint::softness`]). A negative or
    /// NaN value (a continuation past 0) counts as 0.
    fn softness(&self, w: &Work, j: usize) -> f64 {
        match self.rows[j] {
            Row::Mixed { index } => {
                let r = self.r;
                w.law_out[r + r * r + self.nh + self.nh * r + index].max(0.0)
            }
            _ => 0.0,
        }
    }

    /// `||grad_u c_j||_2` of row `j` at the current point.
    fn row_grad_norm(&self, w: &Work, j: usize) -> f64 {
        (0..self.r).map(|i| self.row_grad(w, j, i).powi(2)).sum::<f64>().sqrt()
    }

    fn row_grad(&self, w: &Work, j: usize, i: usize) -> f64 {
        let r = self.r;
        match self.rows[j] {
            Row::Lower { control, .. } => {
                if control == i {
                    -1.0
                } else {
                    0.0
                }
            }
            Row::Upper { control, .. } => {
                if control == i {
                    1.0
                } else {
                    0.0
                }
            }
            Row::Mixed { index } => w.law_out[r + r * r + self.nh + index * r + i],
        }
    }

    fn row_name(&self, j: usize) -> String {
        let names = &self.conditions.control_names;
        match self.rows[j] {
            Row::Lower { control, bound } => format!("{} >= {bound}", names[control]),
            Row::Upper { control, bound } => format!("{} <= {bound}", names[control]),
            Row::Mixed { index } => format!("`{}` <= 0", self.conditions.constraint_names[index]),
        }
    }

    /// Assembles the scaled KKT matrix of the active set into `w.kkt` (dimension returned).
    fn assemble_kkt(&self, w: &mut Work) -> usize {
        let r = self.r;
        let a = w.active.len();
        let d = r + a;
        for v in w.kkt[..d * d].iter_mut() {
            *v = 0.0;
        }
        for i in 0..r {
            for k in 0..r {
                w.kkt[i * d + k] = w.law_out[r + i * r + k];
            }
        }
        for q in 0..a {
            let j = w.active[q];
            for i in 0..r {
                let g = self.row_grad(w, j, i) * w.scale[j];
                w.kkt[i * d + r + q] = g;
                w.kkt[(r + q) * d + i] = g;
            }
            // Soft row (scaled): s_j (h_j - rho_j mu_j) with mu_j = s_j mu~_j.
            w.kkt[(r + q) * d + r + q] = -self.softness(w, j) * w.scale[j] * w.scale[j];
        }
        d
    }

    /// Newton on the KKT conditions of the current active set. `Ok(true)` converged,
    /// `Ok(false)` the KKT matrix is singular (dependent / conflicting active rows).
    fn newton_on_active_set(
        &self,
        w: &mut Work,
        u: &mut [f64],
        t: f64,
    ) -> Result<bool, PointDiagnostic> {
        let r = self.r;
        let s = &self.settings;
        let mut prev_step = f64::INFINITY;
        for it in 0..s.max_newton_iterations {
            self.eval_law(w, u);
            if let Err(pivot) = positive_definite(&w.law_out[r..r + r * r], r, &mut w.chol) {
                return Err(PointDiagnostic::NonConvex { t, pivot });
            }
            // Scales of the active rows: 1 / ||grad||.
            for q in 0..w.active.len() {
                let j = w.active[q];
                let norm = self.row_grad_norm(w, j);
                // A soft row without a u-gradient still has its equation h - rho mu = 0.
                let fallback = if self.softness(w, j) > 0.0 { 1.0 } else { 0.0 };
                w.scale[j] = if norm > 0.0 { 1.0 / norm } else { fallback };
            }
            let d = self.assemble_kkt(w);
            // Residual: Lag_u (mixed mu inside the tape) + box multipliers; scaled c_A.
            for i in 0..r {
                let mut g = w.law_out[i];
                for &j in &w.active {
                    if !matches!(self.rows[j], Row::Mixed { .. }) {
                        g += w.mu_rows[j] * self.row_grad(w, j, i);
                    }
                }
                w.rhs[i] = -g;
            }
            for q in 0..w.active.len() {
                let j = w.active[q];
                let soft = self.softness(w, j) * w.mu_rows[j];
                w.rhs[r + q] = -(self.row_value(w, j) - soft) * w.scale[j];
            }
            let Work { kkt, piv, rhs, .. } = w;
            if !lu_factor(kkt, d, piv) {
                return Ok(false);
            }
            lu_solve(kkt, d, piv, &mut rhs[..d]);
            let mut step = 0.0_f64;
            let mut size = 0.0_f64;
            for (ui, di) in u.iter_mut().zip(&w.rhs[..r]) {
                *ui += di;
                step = step.max(di.abs());
                size = size.max(ui.abs());
            }
            for q in 0..w.active.len() {
                let j = w.active[q];
                // Scaled multiplier increment -> unscaled: mu_j = s_j mu~_j.
                w.mu_rows[j] += w.rhs[r + q] * w.scale[j];
            }
            if !step.is_finite() {
                return Ok(false);
            }
            // Converged: in one step where the KKT system is linear in (u, mu) (H quadratic,
            // rows linear in u), else when the step is small, or stagnating at rounding
            // level: Newton contracts at least quadratically near the solution, so a step
            // that no longer halves and is below sqrt(eps) (1 + |u|) is the noise of an
            // ill-conditioned KKT matrix (a mixed row with gradient O(dt) beside a box row),
            // not progress.
            let stalled = step >= STALL_CONTRACTION * prev_step && step <= STALL_LEVEL * (1.0 + size);
            if self.linear_quadratic || step <= s.newton_tol * (1.0 + size) || (it > 0 && step == 0.0) || stalled {
                self.eval_law(w, u);
                return Ok(true);
            }
            prev_step = step;
        }
        Err(PointDiagnostic::NoConvergence {
            t,
            iterations: s.max_newton_iterations,
        })
    }

    /// The active row with the most negative scaled multiplier `mu_j / s_j` below
    /// `-multiplier_tol (1 + ||Lag_u||_inf)`, if any.
    fn most_negative_multiplier(&self, w: &Work) -> Option<(usize, f64)> {
        let s = &self.settings;
        let lag_norm = (0..self.r).fold(0.0_f64, |m, i| m.max(w.law_out[i].abs()));
        let mut worst: Option<(usize, f64)> = None;
        for &j in &w.active {
            let scaled = w.mu_rows[j] / w.scale[j].max(f64::MIN_POSITIVE);
            if scaled < -s.multiplier_tol * (1.0 + lag_norm)
                && worst.is_none_or(|(_, m)| scaled < m)
            {
                worst = Some((j, scaled));
            }
        }
        worst
    }

    /// The inactive, not ignored row with the largest violation `c_j / ||grad c_j||` above
    /// `feasibility_tol (1 + ||u||_inf)`, if any: `(j, violation, ||grad c_j||)`.
    fn most_violated_row(&self, w: &Work, u: &[f64]) -> Option<(usize, f64, f64)> {
        let s = &self.settings;
        let size = u.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let mut worst: Option<(usize, f64, f64)> = None;
        for j in 0..self.rows.len() {
            if w.ignored[j] || w.active.contains(&j) {
                continue;
            }
            let norm = self.row_grad_norm(w, j);
            let val = self.row_value(w, j);
            let viol = if norm > 0.0 { val / norm } else { val };
            if viol > s.feasibility_tol * (1.0 + size) && worst.is_none_or(|(_, m, _)| viol > m) {
                worst = Some((j, viol, norm));
            }
        }
        worst
    }

    /// Fallback when a row to be added is linearly dependent on the active rows (singular
    /// KKT matrix): that alone does not make the point infeasible (e.g. two controls at a
    /// vertex of two boxes with a mixed row through or near it). Tries the active sets
    /// `A` of the not ignored rows with `|A| <= r` in order of size, and accepts the first
    /// on which Newton converges (so the rows of `A` are independent: the KKT matrix was
    /// factored) with `mu_A >= 0` and every other row satisfied, i.e. the KKT conditions.
    /// For a convex pointwise problem that satisfies a constraint qualification (linear
    /// rows, as the FDA of an affine-in-u system), if a KKT point exists then one with
    /// linearly independent active gradients exists, by Caratheodory's theorem in its conic
    /// form (Rockafellar, Convex Analysis, 1970, Theorem 17.1: `-Lag_u` in the cone of the
    /// active gradients lies in the cone of an independent subset), so the enumeration
    /// finds it. Returns false (active set, multipliers and `u` restored) if no set passes
    /// or more than [`MAX_ENUMERATED_SETS`] would be tried: then the point is infeasible.
    /// Soft rows (`softness > 0`) are outside that argument (their equation is
    /// `h - rho mu = 0`): the sets tried have up to `r` + (the number of soft rows) rows.
    /// No allocation (the saved set has capacity for all rows).
    fn enumerate_active_sets(&self, w: &mut Work, u: &mut [f64], t: f64) -> bool {
        let r = self.r;
        let nr = self.rows.len();
        let eligible = (0..nr).filter(|&j| !w.ignored[j]).count();
        // Soft rows do not count against the r independent rows (their KKT block has -rho
        // on the diagonal): at a box vertex with a soft row, r + 1 rows are active.
        let soft = (0..nr).filter(|&j| !w.ignored[j] && self.softness(w, j) > 0.0).count();
        let kmax = (r + soft).min(eligible);
        // Number of candidate sets sum_{k <= kmax} C(eligible, k), saturating.
        let mut total = 0_usize;
        let mut binom = 1_usize;
        for k in 0..=kmax {
            total = total.saturating_add(binom);
            binom = binom.saturating_mul(eligible - k) / (k + 1);
        }
        if total > MAX_ENUMERATED_SETS {
            return false;
        }
        w.active_save.clear();
        w.active_save.extend_from_slice(&w.active);
        w.mu_save.copy_from_slice(&w.mu_rows);
        let mut u_save = [0.0_f64; 32];
        u_save[..r].copy_from_slice(u);
        // Combinations idx[0] < ... < idx[k-1] of the eligible rows (positions in 0..eligible).
        let mut idx = [0_usize; 32];
        for k in 0..=kmax {
            for (q, v) in idx[..k].iter_mut().enumerate() {
                *v = q;
            }
            loop {
                w.active.clear();
                for &pos in &idx[..k] {
                    let j = (0..nr).filter(|&j| !w.ignored[j]).nth(pos).unwrap_or(0);
                    w.active.push(j);
                }
                w.mu_rows.fill(0.0);
                u.copy_from_slice(&w.u_prev);
                let kkt = matches!(self.newton_on_active_set(w, u, t), Ok(true))
                    && self.most_negative_multiplier(w).is_none()
                    && self.most_violated_row(w, u).is_none();
                if kkt {
                    return true;
                }
                if !next_combination(&mut idx[..k], eligible) {
                    break;
                }
            }
        }
        w.active.clear();
        w.active.extend_from_slice(&w.active_save);
        w.mu_rows.copy_from_slice(&w.mu_save);
        u.copy_from_slice(&u_save[..r]);
        false
    }

    /// The pointwise minimum of H (see the module documentation). On success `V` holds `u*`
    /// and the mixed multipliers, `w.law_out` the law tape at that point, `w.active` the
    /// active set.
    fn control_law(&self, w: &mut Work, t: f64) -> Result<(), PointDiagnostic> {
        let r = self.r;
        let s = self.settings;
        let mut u = [0.0_f64; 32];
        assert!(r <= u.len(), "more than 32 controls");
        let u = &mut u[..r];
        if r == 0 {
            // No controls: nothing to minimize (a plain BVP of states and costates).
            return Ok(());
        }
        if self.closed_form {
            return self.closed_form_law(w, u, t);
        }
        u.copy_from_slice(&w.u_prev);
        for v in w.mu_rows.iter_mut() {
            *v = 0.0;
        }
        for v in w.ignored.iter_mut() {
            *v = false;
        }
        w.last_added = None;
        let mut yielded = false;
        for _change in 0..s.max_active_set_changes {
            let ok = self.newton_on_active_set(w, u, t)?;
            if !ok {
                // Singular KKT: the active rows are dependent or conflict.
                match w.last_added {
                    None => {
                        // The warm-started set was bad: start from the empty set.
                        w.active.clear();
                        w.mu_rows.fill(0.0);
                        w.last_added = Some(usize::MAX);
                        continue;
                    }
                    Some(j) => {
                        // Dependent rows: look for a KKT point on an independent active set
                        // before declaring the point infeasible.
                        if s.enumerate_dependent && self.enumerate_active_sets(w, u, t) {
                            w.last_added = None;
                            continue;
                        }
                        let is_mixed = |k: usize| matches!(self.rows[k], Row::Mixed { .. });
                        let is_box = j != usize::MAX && !is_mixed(j);
                        let has_mixed = w.active.iter().any(|&k| is_mixed(k));
                        let has_box = w.active.iter().any(|&k| !is_mixed(k));
                        if s.infeasible == InfeasiblePolicy::MixedOverBoxes && has_mixed && has_box
                        {
                            // The box rows yield: the one just added, or all active ones.
                            for k in 0..self.rows.len() {
                                let drop = if is_box {
                                    k == j
                                } else {
                                    !is_mixed(k) && w.active.contains(&k)
                                };
                                if drop {
                                    w.active.retain(|&a| a != k);
                                    w.ignored[k] = true;
                                    w.mu_rows[k] = 0.0;
                                }
                            }
                            yielded = true;
                            u.copy_from_slice(&w.u_prev);
                            continue;
                        }
                        let constraints = w.active.iter().map(|&k| self.row_name(k)).collect();
                        return Err(PointDiagnostic::Infeasible { t, constraints });
                    }
                }
            }
            // Most negative multiplier of an active row.
            if let Some((j, _)) = self.most_negative_multiplier(w) {
                w.active.retain(|&a| a != j);
                w.mu_rows[j] = 0.0;
                w.last_added = None;
                continue;
            }
            // Most violated inactive row.
            if let Some((j, _, norm)) = self.most_violated_row(w, u) {
                if norm == 0.0 && self.softness(w, j) == 0.0 {
                    // Violated and independent of u at this point.
                    let constraints = vec![self.row_name(j)];
                    return Err(PointDiagnostic::Infeasible { t, constraints });
                }
                w.active.push(j);
                w.last_added = Some(j);
                continue;
            }
            w.u_prev.copy_from_slice(u);
            if yielded {
                w.yielded_points += 1;
            }
            return Ok(());
        }
        Err(PointDiagnostic::NoConvergence {
            t,
            iterations: s.max_active_set_changes,
        })
    }

    /// Runs the control law at `(t, y, p)`; on failure stores the diagnostic and returns false.
    fn law_at(&self, w: &mut Work, t: f64, y: &[f64], p: &[f64]) -> bool {
        self.load(w, t, y, p);
        if y[..self.ny]
            .iter()
            .chain(&p[..self.np])
            .any(|v| !v.is_finite())
        {
            return false;
        }
        match self.control_law(w, t) {
            Ok(()) => true,
            Err(d) => {
                w.diagnostic = Some(d);
                // Next point starts afresh.
                w.active.clear();
                for v in w.u_prev.iter_mut() {
                    *v = 0.0;
                }
                false
            }
        }
    }

    /// The control law at one point: `u*`, the row multipliers and the active set.
    ///
    /// # Errors
    /// The pointwise diagnostic.
    pub fn point(&self, t: f64, y: &[f64], p: &[f64]) -> Result<PointSolution, PointDiagnostic> {
        let mut w = self.work.borrow_mut();
        self.load(&mut w, t, y, p);
        self.control_law(&mut w, t)?;
        let ou = self.conditions.layout.off_u();
        Ok(PointSolution {
            u: w.v[ou..ou + self.r].to_vec(),
            mu_rows: w.mu_rows.clone(),
            active: w.active.clone(),
            inputs: w.v.clone(),
        })
    }

    /// Resets the warm start (active set and previous control).
    pub fn reset_warm_start(&self) {
        let mut w = self.work.borrow_mut();
        w.active.clear();
        for v in w.u_prev.iter_mut() {
            *v = 0.0;
        }
    }

    /// Number of BVP components and parameters.
    #[must_use]
    pub fn dims(&self) -> (usize, usize) {
        (self.ny, self.np)
    }
}

impl BvpProblem for IndirectBvp {
    fn n_states(&self) -> usize {
        self.ny
    }

    fn n_params(&self) -> usize {
        self.np
    }

    fn rhs(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        let mut w = self.work.borrow_mut();
        if !self.law_at(&mut w, t, y, p) {
            dy[..self.ny].fill(f64::NAN);
            return;
        }
        let Work { v, s_rhs, .. } = &mut *w;
        self.t_rhs.eval(v, &mut dy[..self.ny], s_rhs);
    }

    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) {
        let mut w = self.work.borrow_mut();
        self.load_bc(&mut w, ya, yb, p);
        let Work { bc_in, s_bc, .. } = &mut *w;
        self.t_bc.eval(bc_in, &mut res[..self.nbc], s_bc);
    }

    fn rhs_jac(
        &self,
        t: f64,
        _region: usize,
        y: &[f64],
        p: &[f64],
        dfdy: &mut [f64],
        dfdp: &mut [f64],
    ) -> bool {
        if self.settings.jacobian == JacobianMode::FiniteDifference {
            return false;
        }
        let (ny, np, nz, r, n) = (self.ny, self.np, self.nz, self.r, self.n);
        let mut w = self.work.borrow_mut();
        dfdy[..ny * ny].fill(0.0);
        dfdp[..ny * np].fill(0.0);
        if !self.law_at(&mut w, t, y, p) {
            dfdy[..ny * ny].fill(f64::NAN);
            return true;
        }
        {
            let Work {
                v, jac_out, s_jac, ..
            } = &mut *w;
            self.t_jac.eval(v, jac_out, s_jac);
        }
        let nh = self.nh;
        let o_fu = ny * nz;
        let o_fmu = o_fu + ny * r;
        let o_luz = o_fmu + ny * nh;
        let o_hz = o_luz + r * nz;
        let a = w.active.len();
        let d = r + a;
        // IFT: factor the scaled KKT matrix at the solution.
        let have_ift = r > 0 && {
            self.assemble_kkt(&mut w);
            let Work { kkt, piv, .. } = &mut *w;
            lu_factor(kkt, d, piv)
        };
        for k in 0..nz {
            // Column k of dF/dz, total derivative.
            let col_into = |i: usize, val: f64, dfdy: &mut [f64], dfdp: &mut [f64]| {
                if k < 2 * n {
                    dfdy[i * ny + k] = val;
                } else {
                    dfdp[i * np + (k - 2 * n)] = val;
                }
            };
            if have_ift {
                for i in 0..r {
                    w.rhs[i] = -w.jac_out[o_luz + i * nz + k];
                }
                for q in 0..a {
                    let j = w.active[q];
                    w.rhs[r + q] = match self.rows[j] {
                        Row::Mixed { index } => -w.jac_out[o_hz + index * nz + k] * w.scale[j],
                        _ => 0.0,
                    };
                }
                let Work { kkt, piv, rhs, .. } = &mut *w;
                lu_solve(kkt, d, piv, &mut rhs[..d]);
            }
            for i in 0..ny {
                let mut val = w.jac_out[i * nz + k];
                if have_ift {
                    for q in 0..r {
                        val += w.jac_out[o_fu + i * r + q] * w.rhs[q];
                    }
                    for q in 0..a {
                        let j = w.active[q];
                        if let Row::Mixed { index } = self.rows[j] {
                            val += w.jac_out[o_fmu + i * nh + index] * w.rhs[r + q] * w.scale[j];
                        }
                    }
                }
                col_into(i, val, dfdy, dfdp);
            }
        }
        true
    }

    fn bc_jac(
        &self,
        ya: &[f64],
        yb: &[f64],
        p: &[f64],
        dya: &mut [f64],
        dyb: &mut [f64],
        dp: &mut [f64],
    ) -> bool {
        let (ny, np, nbc) = (self.ny, self.np, self.nbc);
        let mut w = self.work.borrow_mut();
        self.load_bc(&mut w, ya, yb, p);
        let Work {
            bc_in,
            bc_out,
            s_bcj,
            ..
        } = &mut *w;
        self.t_bcj.eval(bc_in, bc_out, s_bcj);
        dya[..nbc * ny].copy_from_slice(&bc_out[..nbc * ny]);
        dyb[..nbc * ny].copy_from_slice(&bc_out[nbc * ny..2 * nbc * ny]);
        dp[..nbc * np].copy_from_slice(&bc_out[2 * nbc * ny..2 * nbc * ny + nbc * np]);
        true
    }
}

impl IndirectBvp {
    fn load_bc(&self, w: &mut Work, ya: &[f64], yb: &[f64], p: &[f64]) {
        let (ny, np) = (self.ny, self.np);
        w.bc_in[..ny].copy_from_slice(&ya[..ny]);
        w.bc_in[ny..2 * ny].copy_from_slice(&yb[..ny]);
        w.bc_in[2 * ny..2 * ny + np].copy_from_slice(&p[..np]);
        let k = self.constant_values.len();
        w.bc_in[2 * ny + np..2 * ny + np + k].copy_from_slice(&self.constant_values);
        w.bc_in[2 * ny + np + k] = self.c;
    }
}
