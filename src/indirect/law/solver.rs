//! The compiled control law, its workspace and warm start, and the active-set algorithm
//! (see the module documentation of [`super`]).

use super::{InfeasiblePolicy, LawSettings};
use crate::expr::{jacobian, CompileError, Expr, Func1, Func2, Node, Tape, TapeScratch};
use crate::indirect::linalg::{lu_factor, lu_solve, positive_definite, PD_REL};
use crate::indirect::PointDiagnostic;

mod global;
pub use global::{is_strictly_convex_in, MinimumGap};

/// Most active sets the enumeration of independent active sets tries at one point (a bound
/// on the cost of the fallback; a point has a few rows, e.g. 2 controls and 6 rows give 22).
pub const MAX_ENUMERATED_SETS: usize = 4096;

/// Most controls of one pointwise problem (the fixed-size stack buffers of the solver).
pub const MAX_CONTROLS: usize = 32;

/// Newton on one active set stops as stalled when a step is at least this fraction of the
/// previous one (no contraction) ...
const STALL_CONTRACTION: f64 = 0.5;
/// ... and below `STALL_LEVEL (1 + ||u||_inf)`, `sqrt(machine epsilon)`: see
/// `newton_on_active_set`.
const STALL_LEVEL: f64 = 1.490_116_119_384_765_6e-8;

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

/// A constraint row of the pointwise problem. The bound of a box row is an expression
/// (of the tape inputs other than `u`), evaluated with the law tape at every point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Row {
    /// `lo - u_i <= 0`.
    Lower {
        /// Index of the control in `u`.
        control: usize,
    },
    /// `u_i - hi <= 0`.
    Upper {
        /// Index of the control in `u`.
        control: usize,
    },
    /// `h_k <= 0`.
    Mixed {
        /// Index of the mixed row among the problem's rows `h`.
        index: usize,
    },
}

/// The pointwise problem `min_u H(u) s.t. lo <= u <= hi, h(u) <= 0`, through its
/// Lagrangian `Lag = H + sum_k mu_k h_k`: every expression is a function of the tape
/// `inputs`, which hold the controls `u`, the row multipliers `mu` and any parameters.
#[derive(Debug, Clone)]
pub struct LawProblem {
    /// The symbols of the tape input vector, in order (must contain `u` and `mu`).
    pub inputs: Vec<Expr>,
    /// The controls.
    pub u: Vec<Expr>,
    /// The multiplier of each row of `h` (`Lag_u` depends on them).
    pub mu: Vec<Expr>,
    /// `Lag = H + sum_k mu_k h_k` itself: the merit of the line search of the globalized
    /// minimization (run where `Lag_uu` depends on `u`).
    pub lag: Expr,
    /// `Lag_u` (one per control).
    pub lag_u: Vec<Expr>,
    /// `Lag_uu` (row-major, `r x r`); positive definite where the law is defined.
    pub lag_uu: Vec<Vec<Expr>>,
    /// The rows `h_k(u) <= 0`.
    pub h: Vec<Expr>,
    /// Softness `rho_k >= 0` of each row (0: hard), free of `u` and `mu`.
    pub softness: Vec<Expr>,
    /// `(lo, hi)` of each control, `None` for no bound; free of `u` and `mu`.
    pub boxes: Vec<(Option<Expr>, Option<Expr>)>,
    /// Names of the controls (diagnostics).
    pub control_names: Vec<String>,
    /// Names of the rows of `h` (diagnostics).
    pub constraint_names: Vec<String>,
    /// The objective already has a running cost strictly convex in `u` (a control
    /// regularization: [`is_strictly_convex_in`] of `H` at zero costates): a non-convex
    /// point's diagnostic then does not suggest adding one.
    pub regularized: bool,
}

impl LawProblem {
    /// The problem of the objective `hamiltonian` with the rows `rows = (name, h, rho)`,
    /// the boxes and the parameters `params` (the tape inputs are `params`, then `u`, then
    /// the multipliers `mu_<k>` of the rows): `Lag = H + sum_k mu_k h_k` and its derivatives.
    #[must_use]
    pub fn from_hamiltonian(
        hamiltonian: &Expr,
        controls: &[(&str, Option<Expr>, Option<Expr>)],
        rows: &[(&str, Expr, Expr)],
        params: &[Expr],
    ) -> Self {
        let u: Vec<Expr> = controls.iter().map(|(n, _, _)| Expr::symbol(n)).collect();
        let mu: Vec<Expr> = (0..rows.len()).map(|k| Expr::symbol(&format!("mu_{k}"))).collect();
        let mut lag = hamiltonian.clone();
        for ((_, h, _), m) in rows.iter().zip(&mu) {
            lag = lag + m * h;
        }
        let lag_u = crate::expr::gradient(&lag, &u);
        let regularized = is_strictly_convex_in(hamiltonian, &u, &|_| None);
        let lag_uu = jacobian(&lag_u, &u);
        let mut inputs = params.to_vec();
        inputs.extend(u.iter().cloned());
        inputs.extend(mu.iter().cloned());
        LawProblem {
            inputs,
            u,
            mu,
            lag,
            lag_u,
            lag_uu,
            h: rows.iter().map(|(_, h, _)| h.clone()).collect(),
            softness: rows.iter().map(|(_, _, rho)| rho.clone()).collect(),
            boxes: controls.iter().map(|(_, lo, hi)| (lo.clone(), hi.clone())).collect(),
            control_names: controls.iter().map(|(n, _, _)| (*n).to_owned()).collect(),
            constraint_names: rows.iter().map(|(n, _, _)| (*n).to_owned()).collect(),
            regularized,
        }
    }
}

/// The previous point's solution, the start of the next solve: its active set and `u`.
/// Passed to [`ControlLaw::solve`] and updated there.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// Active rows (indices into [`ControlLaw::rows`]).
    pub active: Vec<usize>,
    /// The control.
    pub u: Vec<f64>,
}

impl WarmStart {
    /// The cold start: no active row, `u = 0` (with room for every row, so that no solve
    /// allocates).
    #[must_use]
    pub fn new(law: &ControlLaw) -> Self {
        WarmStart {
            active: Vec::with_capacity(law.rows.len()),
            u: vec![0.0; law.r],
        }
    }

    /// Back to the cold start.
    pub fn reset(&mut self) {
        self.active.clear();
        self.u.fill(0.0);
    }
}

/// What a successful [`ControlLaw::solve`] reports beyond the solution in the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LawOutcome {
    /// A box bound yielded to a mixed row ([`InfeasiblePolicy::MixedOverBoxes`]).
    pub yielded: bool,
}

/// Scratch and result of [`ControlLaw::solve`]: the tape inputs (the caller fills every
/// entry but `u` and `mu` through [`LawWorkspace::inputs_mut`]), the law tape's outputs at
/// the solution, the multipliers and the active set of the last solve.
#[derive(Debug, Clone)]
pub struct LawWorkspace {
    pub(crate) v: Vec<f64>,
    pub(crate) law_out: Vec<f64>,
    s_law: TapeScratch,
    pub(crate) kkt: Vec<f64>,
    chol: Vec<f64>,
    pub(crate) piv: Vec<usize>,
    pub(crate) rhs: Vec<f64>,
    pub(crate) active: Vec<usize>,
    /// Saved active set and multipliers while the enumeration runs.
    active_save: Vec<usize>,
    mu_save: Vec<f64>,
    ignored: Vec<bool>,
    pub(crate) scale: Vec<f64>,
    pub(crate) mu_rows: Vec<f64>,
    u_prev: Vec<f64>,
    last_added: Option<usize>,
    /// Output and scratch of the value tape (the globalized minimization's merit).
    value_out: Vec<f64>,
    s_value: TapeScratch,
}

impl LawWorkspace {
    /// The tape input vector (see [`LawProblem::inputs`]).
    pub fn inputs_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }
    /// The tape input vector at the last solution (`u*` and `mu` included).
    #[must_use]
    pub fn inputs(&self) -> &[f64] {
        &self.v
    }
    /// Multiplier of each row at the last solution, `>= 0`.
    #[must_use]
    pub fn multipliers(&self) -> &[f64] {
        &self.mu_rows
    }
    /// Active rows at the last solution.
    #[must_use]
    pub fn active(&self) -> &[usize] {
        &self.active
    }
}

/// The compiled control law (see the module documentation of [`super`]).
#[derive(Debug, Clone)]
pub struct ControlLaw {
    /// Constraint rows: boxes with a bound (lower, upper per control), then the rows of `h`.
    pub rows: Vec<Row>,
    settings: LawSettings,
    closed_form: bool,
    /// `Lag_uu` and the rows' `u`-gradients do not depend on `u` (H quadratic, rows linear
    /// in u): Newton on an active set is exact in one step.
    linear_quadratic: bool,
    /// `Lag_uu` depends on `u` (a control entering through sin/cos or another
    /// non-polynomial term): each solve first runs the globalized minimization
    /// ([`global`]) and checks `Lag_uu` reduced to the controls off their bounds.
    curved: bool,
    /// Per control: it enters `Lag` through a trigonometric function (the global check
    /// samples one period around the local minimizer of an unbounded such control).
    trig: Vec<bool>,
    /// See [`LawProblem::regularized`].
    regularized: bool,
    /// Output `[Lag]`, the line search's merit.
    value_tape: Tape,
    r: usize,
    nh: usize,
    /// Input positions of `u` and of `mu`.
    u_at: Vec<usize>,
    mu_at: Vec<usize>,
    /// Per control, the rows of its lower and upper bound.
    box_rows: Vec<(Option<usize>, Option<usize>)>,
    control_names: Vec<String>,
    constraint_names: Vec<String>,
    /// Outputs `[Lag_u (r), Lag_uu (r r), h (nh), h_u (nh r), rho (nh), bounds (box rows)]`.
    tape: Tape,
    n_inputs: usize,
}

/// Whether `e` has a kink in `u`: a piecewise function (`abs`, `sign`, `min`, `max`,
/// `select`) whose argument depends on `u`. Such an `e` is not affine in `u` even where its
/// symbolic derivative in `u` is constant.
fn has_kink_in(e: &Expr, u: &Expr) -> bool {
    e.postorder().iter().any(|n| match n.node() {
        Node::Call1(Func1::Abs | Func1::Sign, a) => a.depends_on(u),
        Node::Call2(Func2::Min | Func2::Max, a, b) => a.depends_on(u) || b.depends_on(u),
        Node::Select(c, ..) => c.depends_on(u),
        _ => false,
    })
}

fn flat(m: Vec<Vec<Expr>>) -> Vec<Expr> {
    m.into_iter().flatten().collect()
}

impl ControlLaw {
    /// Compiles the law tape and decides between the closed form and the active-set method.
    ///
    /// # Errors
    /// The tape's [`CompileError`] if an expression uses a symbol outside `inputs`.
    ///
    /// # Panics
    /// If there are more than 32 controls, or `u` or `mu` is not among the inputs.
    pub fn new(problem: &LawProblem, settings: LawSettings) -> Result<Self, CompileError> {
        let p = problem;
        let (r, nh) = (p.u.len(), p.h.len());
        assert!(r <= MAX_CONTROLS, "more than {MAX_CONTROLS} controls");
        let at = |s: &Expr| p.inputs.iter().position(|i| i == s).expect("a control or multiplier is not a tape input");
        let u_at: Vec<usize> = p.u.iter().map(at).collect();
        let mu_at: Vec<usize> = p.mu.iter().map(at).collect();
        let h_u = jacobian(&p.h, &p.u);
        let mut rows = Vec::new();
        let mut bounds = Vec::new();
        let mut box_rows = Vec::new();
        for (i, (lo, hi)) in p.boxes.iter().enumerate() {
            let mut pair = (None, None);
            if let Some(lo) = lo {
                pair.0 = Some(rows.len());
                rows.push(Row::Lower { control: i });
                bounds.push(lo.clone());
            }
            if let Some(hi) = hi {
                pair.1 = Some(rows.len());
                rows.push(Row::Upper { control: i });
                bounds.push(hi.clone());
            }
            box_rows.push(pair);
        }
        rows.extend((0..nh).map(|index| Row::Mixed { index }));
        let mut law = p.lag_u.clone();
        law.extend(flat(p.lag_uu.clone()));
        law.extend(p.h.iter().cloned());
        law.extend(flat(h_u.clone()));
        law.extend(p.softness.iter().cloned());
        law.extend(bounds);
        let tape = Tape::compile(&law, &p.inputs)?;
        let free_of_u = |e: &Expr| !p.u.iter().any(|u| e.depends_on(u));
        // `Lag_u` affine in u needs more than a u-free `Lag_uu`: a kink in u (`|u|`, whose
        // derivative `sign(u)` has derivative 0) makes `Lag_u` piecewise.
        let smooth_in_u = !p.lag_u.iter().any(|e| p.u.iter().any(|u| has_kink_in(e, u)));
        // H quadratic in u with a diagonal Hessian and boxes only: the closed form is exact.
        let closed_form = settings.closed_form
            && nh == 0
            && smooth_in_u
            && p.lag_uu.iter().enumerate().all(|(i, row)| {
                row.iter().enumerate().all(|(k, e)| (i == k || e.is_const(0.0)) && free_of_u(e))
            });
        let linear_quadratic =
            smooth_in_u && p.lag_uu.iter().flatten().all(free_of_u) && h_u.iter().flatten().all(free_of_u);
        let curved = !closed_form && !p.lag_uu.iter().flatten().all(free_of_u);
        let trig = p.u.iter().map(|ui| global::enters_trigonometrically(&p.lag, ui)).collect();
        let value_tape = Tape::compile(std::slice::from_ref(&p.lag), &p.inputs)?;
        Ok(ControlLaw {
            rows,
            settings,
            closed_form,
            linear_quadratic,
            curved,
            trig,
            regularized: p.regularized,
            value_tape,
            r,
            nh,
            u_at,
            mu_at,
            box_rows,
            control_names: p.control_names.clone(),
            constraint_names: p.constraint_names.clone(),
            tape,
            n_inputs: p.inputs.len(),
        })
    }

    /// A workspace for this law (tape inputs zero).
    #[must_use]
    pub fn workspace(&self) -> LawWorkspace {
        let (r, nr) = (self.r, self.rows.len());
        let d = r + nr;
        LawWorkspace {
            v: vec![0.0; self.n_inputs],
            law_out: vec![0.0; self.tape.n_outputs()],
            s_law: self.tape.scratch(),
            kkt: vec![0.0; d * d],
            chol: vec![0.0; r * r],
            piv: vec![0; d],
            rhs: vec![0.0; d],
            active: Vec::with_capacity(nr),
            active_save: Vec::with_capacity(nr),
            mu_save: vec![0.0; nr],
            ignored: vec![false; nr],
            scale: vec![1.0; nr],
            mu_rows: vec![0.0; nr],
            u_prev: vec![0.0; r],
            last_added: None,
            value_out: vec![0.0; 1],
            s_value: self.value_tape.scratch(),
        }
    }

    /// Number of controls.
    #[must_use]
    pub fn n_controls(&self) -> usize {
        self.r
    }

    /// Whether the closed form is used (see [`LawSettings::closed_form`]).
    #[must_use]
    pub fn uses_closed_form(&self) -> bool {
        self.closed_form
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &LawSettings {
        &self.settings
    }

    /// The control `u*` at the last solution in `ws`.
    pub fn controls<'w>(&'w self, ws: &'w LawWorkspace) -> impl Iterator<Item = f64> + 'w {
        self.u_at.iter().map(|&k| ws.v[k])
    }

    /// The bound of box row `j` at the last evaluation in `ws` (`None` for a mixed row).
    #[must_use]
    pub fn bound(&self, ws: &LawWorkspace, j: usize) -> Option<f64> {
        match self.rows[j] {
            Row::Mixed { .. } => None,
            _ => Some(ws.law_out[self.off_bounds() + j]),
        }
    }

    /// Solves the pointwise problem at the inputs in `ws` (the caller's, `u` and `mu`
    /// aside), starting from `warm` and leaving the solution in `warm` (for the next point)
    /// and in `ws` (`u*` and `mu` in the inputs, the law tape's outputs, the multipliers and
    /// the active set). `t` only labels the diagnostics. No allocation.
    ///
    /// # Errors
    /// The pointwise diagnostic: not convex, infeasible, or no convergence.
    pub fn solve(&self, ws: &mut LawWorkspace, warm: &mut WarmStart, t: f64) -> Result<LawOutcome, PointDiagnostic> {
        ws.active.clear();
        ws.active.extend_from_slice(&warm.active);
        ws.u_prev.copy_from_slice(&warm.u);
        let out = self.control_law(ws, t);
        warm.active.clear();
        warm.active.extend_from_slice(&ws.active);
        warm.u.copy_from_slice(&ws.u_prev);
        out
    }

    fn off_bounds(&self) -> usize {
        let (r, nh) = (self.r, self.nh);
        r + r * r + nh + nh * r + nh
    }

    /// The closed-form control law (eqs 21-22): with `H_u(u) = g0 + B u`, `B` diagonal,
    /// `u_i = sat(-g0_i / B_ii, lo_i, hi_i)`; the bound multipliers from `H_u - mu_lo + mu_hi = 0`:
    /// `mu_lo = H_u,i(lo_i)`, `mu_hi = -H_u,i(hi_i)`.
    fn closed_form_law(&self, w: &mut LawWorkspace, u: &mut [f64], t: f64) -> Result<LawOutcome, PointDiagnostic> {
        let r = self.r;
        u.fill(0.0);
        w.mu_rows.fill(0.0);
        self.eval_law(w, u);
        let dmax = (0..r).fold(0.0_f64, |m, i| m.max(w.law_out[r + i * r + i].abs()));
        let ob = self.off_bounds();
        for (i, ui) in u.iter_mut().enumerate() {
            let b = w.law_out[r + i * r + i];
            if dmax == 0.0 || b.is_nan() || b <= PD_REL * dmax {
                return Err(self.non_convex(w, t, b, 0));
            }
            let (jl, jh) = self.box_rows[i];
            let lo = jl.map_or(f64::NEG_INFINITY, |j| w.law_out[ob + j]);
            let hi = jh.map_or(f64::INFINITY, |j| w.law_out[ob + j]);
            *ui = (-w.law_out[i] / b).clamp(lo, hi);
        }
        w.active.clear();
        for (j, row) in self.rows.iter().enumerate() {
            let (i, sign) = match *row {
                Row::Lower { control } => (control, 1.0),
                Row::Upper { control } => (control, -1.0),
                Row::Mixed { .. } => continue,
            };
            let bound = w.law_out[ob + j];
            if u[i] == bound {
                let b = w.law_out[r + i * r + i];
                w.mu_rows[j] = sign * (w.law_out[i] + b * bound);
                w.scale[j] = 1.0;
                w.active.push(j);
            }
        }
        self.eval_law(w, u);
        w.u_prev.copy_from_slice(u);
        Ok(LawOutcome { yielded: false })
    }

    /// Writes `u` and the mixed multipliers into `V` and evaluates the law tape.
    fn eval_law(&self, w: &mut LawWorkspace, u: &[f64]) {
        for (&k, &ui) in self.u_at.iter().zip(u) {
            w.v[k] = ui;
        }
        for (j, row) in self.rows.iter().enumerate() {
            if let Row::Mixed { index } = row {
                w.v[self.mu_at[*index]] = w.mu_rows[j];
            }
        }
        let LawWorkspace { v, law_out, s_law, .. } = w;
        self.tape.eval(v, law_out, s_law);
    }

    /// Value and `u`-gradient (unscaled) of row `j` at the current law evaluation.
    fn row_value(&self, w: &LawWorkspace, j: usize) -> f64 {
        let r = self.r;
        match self.rows[j] {
            Row::Lower { control } => w.law_out[self.off_bounds() + j] - w.v[self.u_at[control]],
            Row::Upper { control } => w.v[self.u_at[control]] - w.law_out[self.off_bounds() + j],
            Row::Mixed { index } => w.law_out[r + r * r + index],
        }
    }

    /// Softness `rho_j` of row `j` (0 for boxes and hard rows): the active row's equation is
    /// `c_j - rho_j mu_j = 0`. A negative or NaN value (a continuation past 0) counts as 0.
    pub(crate) fn softness(&self, w: &LawWorkspace, j: usize) -> f64 {
        match self.rows[j] {
            Row::Mixed { index } => {
                let r = self.r;
                w.law_out[r + r * r + self.nh + self.nh * r + index].max(0.0)
            }
            _ => 0.0,
        }
    }

    /// `||grad_u c_j||_2` of row `j` at the current point.
    fn row_grad_norm(&self, w: &LawWorkspace, j: usize) -> f64 {
        (0..self.r).map(|i| self.row_grad(w, j, i).powi(2)).sum::<f64>().sqrt()
    }

    fn row_grad(&self, w: &LawWorkspace, j: usize, i: usize) -> f64 {
        let r = self.r;
        match self.rows[j] {
            Row::Lower { control } => {
                if control == i {
                    -1.0
                } else {
                    0.0
                }
            }
            Row::Upper { control } => {
                if control == i {
                    1.0
                } else {
                    0.0
                }
            }
            Row::Mixed { index } => w.law_out[r + r * r + self.nh + index * r + i],
        }
    }

    /// The name of row `j` for diagnostics, with a box bound's value at the last evaluation.
    fn row_name(&self, w: &LawWorkspace, j: usize) -> String {
        let names = &self.control_names;
        match self.rows[j] {
            Row::Lower { control } => format!("{} >= {}", names[control], w.law_out[self.off_bounds() + j]),
            Row::Upper { control } => format!("{} <= {}", names[control], w.law_out[self.off_bounds() + j]),
            Row::Mixed { index } => format!("`{}` <= 0", self.constraint_names[index]),
        }
    }

    /// Assembles the scaled KKT matrix of the active set into `w.kkt` (dimension returned).
    pub(crate) fn assemble_kkt(&self, w: &mut LawWorkspace) -> usize {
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
    fn newton_on_active_set(&self, w: &mut LawWorkspace, u: &mut [f64], t: f64) -> Result<bool, PointDiagnostic> {
        let r = self.r;
        let s = &self.settings;
        let mut prev_step = f64::INFINITY;
        for it in 0..s.max_newton_iterations {
            self.eval_law(w, u);
            let curvature = if self.curved {
                self.reduced_positive_definite(w)
            } else {
                positive_definite(&w.law_out[r..r + r * r], r, &mut w.chol)
            };
            if let Err(pivot) = curvature {
                return Err(self.non_convex(w, t, pivot, 0));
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
            let LawWorkspace { kkt, piv, rhs, .. } = w;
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
    fn most_negative_multiplier(&self, w: &LawWorkspace) -> Option<(usize, f64)> {
        let s = &self.settings;
        let lag_norm = (0..self.r).fold(0.0_f64, |m, i| m.max(w.law_out[i].abs()));
        let mut worst: Option<(usize, f64)> = None;
        for &j in &w.active {
            let scaled = w.mu_rows[j] / w.scale[j].max(f64::MIN_POSITIVE);
            if scaled < -s.multiplier_tol * (1.0 + lag_norm) && worst.is_none_or(|(_, m)| scaled < m) {
                worst = Some((j, scaled));
            }
        }
        worst
    }

    /// The inactive, not ignored row with the largest violation `c_j / ||grad c_j||` above
    /// `feasibility_tol (1 + ||u||_inf)`, if any: `(j, violation, ||grad c_j||)`.
    fn most_violated_row(&self, w: &LawWorkspace, u: &[f64]) -> Option<(usize, f64, f64)> {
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
    fn enumerate_active_sets(&self, w: &mut LawWorkspace, u: &mut [f64], t: f64) -> bool {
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
        let mut u_save = [0.0_f64; MAX_CONTROLS];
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
    /// active set and `w.u_prev` `u*`.
    fn control_law(&self, w: &mut LawWorkspace, t: f64) -> Result<LawOutcome, PointDiagnostic> {
        let r = self.r;
        let s = self.settings;
        let mut u = [0.0_f64; MAX_CONTROLS];
        let u = &mut u[..r];
        if r == 0 {
            // No controls: nothing to minimize (a plain BVP of states and costates).
            return Ok(LawOutcome { yielded: false });
        }
        if self.closed_form {
            return self.closed_form_law(w, u, t);
        }
        if self.curved {
            // Globalized start: the global minimizer of Lag over the box (mixed rows aside),
            // with its binding bounds as the active set; the active-set Newton below then
            // converges to the KKT point from there.
            self.global_start(w, t)?;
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
                        if s.infeasible == InfeasiblePolicy::MixedOverBoxes && has_mixed && has_box {
                            // The box rows yield: the one just added, or all active ones.
                            for k in 0..self.rows.len() {
                                let drop = if is_box { k == j } else { !is_mixed(k) && w.active.contains(&k) };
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
                        let constraints = w.active.iter().map(|&k| self.row_name(w, k)).collect();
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
                    let constraints = vec![self.row_name(w, j)];
                    return Err(PointDiagnostic::Infeasible { t, constraints });
                }
                w.active.push(j);
                w.last_added = Some(j);
                continue;
            }
            // A row that is NaN or infinite at the minimizer was never seen as violated (NaN
            // compares false): it is an error here, not a constraint silently dropped.
            if let Some(j) = (0..self.rows.len()).find(|&j| !w.ignored[j] && !self.row_value(w, j).is_finite()) {
                return Err(PointDiagnostic::NonFiniteRow {
                    t,
                    constraint: self.row_name(w, j),
                    value: self.row_value(w, j),
                });
            }
            w.u_prev.copy_from_slice(u);
            return Ok(LawOutcome { yielded });
        }
        Err(PointDiagnostic::NoConvergence {
            t,
            iterations: s.max_active_set_changes,
        })
    }
}
