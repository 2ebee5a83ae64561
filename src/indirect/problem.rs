//! Step 6: the BVP `y' = F(t, y, p)` of the conditions, with `y = (x, lambda, m)`,
//! `p = (b, nu)` and analytic Jacobians, around the control law of [`super::law`].
//!
//! [`IndirectBvp`] is the compiled problem: tapes, the [`ControlLaw`], the constants and
//! `c`; it is immutable during a solve (`Send + Sync`). [`SolveView`] is one solve's view
//! of it: the per-point scratch, the control law's warm start (the previous point's active
//! set and control), the last pointwise diagnostic and the count of yielded box bounds. It
//! implements [`BvpProblem`]; a fresh view per BVP solve makes each solve independent
//! of earlier ones.
//!
//! The Jacobian: by the implicit function theorem on the active set,
//! `[Lag_uu A^T; A 0] [du/dz; dmu/dz] = -[Lag_uz; c_Az]` with `z = (x, lambda, b)`, and
//! `dF/dz = F_z + F_u du/dz + F_mu dmu/dz` (box bounds are free of `z`).

use std::cell::RefCell;

use super::conditions::Conditions;
use super::error::{IndirectError, PointDiagnostic};
use super::law::{ControlLaw, JacobianMode, LawProblem, LawSettings, LawWorkspace, Row, WarmStart, MAX_CONTROLS};
use super::linalg::{lu_factor, lu_solve};
use crate::bvp::BvpProblem;
use crate::expr::{jacobian, Expr, Tape, TapeScratch};


/// The pointwise result of the control law at one point.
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

/// The BVP of the necessary conditions of one problem, for a settable `c` and constants.
#[derive(Debug)]
pub struct IndirectBvp {
    /// The conditions it was compiled from.
    pub conditions: Conditions,
    /// Values of the named constants.
    pub constant_values: Vec<f64>,
    law: ControlLaw,
    settings: LawSettings,
    c: f64,
    n: usize,
    r: usize,
    nh: usize,
    nz: usize,
    ny: usize,
    np: usize,
    nbc: usize,
    t_rhs: Tape,
    t_jac: Tape,
    t_bc: Tape,
    t_bcj: Tape,
}

fn compile(what: &'static str, out: &[Expr], inputs: &[Expr]) -> Result<Tape, IndirectError> {
    Tape::compile(out, inputs).map_err(|source| IndirectError::Compile { what, source })
}

fn flat(m: Vec<Vec<Expr>>) -> Vec<Expr> {
    m.into_iter().flatten().collect()
}

/// Refuses an expression `e` (of `what` of `name`) that uses a symbol outside `allowed`.
fn only_constants(what: &'static str, name: &str, e: &Expr, allowed: &[&str]) -> Result<(), IndirectError> {
    match e.free_symbols().into_iter().find(|s| !allowed.contains(&s.as_str())) {
        Some(s) => Err(IndirectError::Invalid {
            what,
            name: name.to_owned(),
            reason: format!("`{e}` uses `{s}`; it may use constants and c only"),
        }),
        None => Ok(()),
    }
}

impl IndirectBvp {
    /// Compiles the tapes and the control law (once).
    ///
    /// # Errors
    /// [`IndirectError::Compile`] if an expression uses a symbol outside the layout;
    /// [`IndirectError::Invalid`] for a softness or a control bound that uses more than
    /// the constants and `c` (the implicit-function Jacobian would miss its derivative), or
    /// for more than [`MAX_CONTROLS`] controls (the control law's fixed workspace).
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
        if r > MAX_CONTROLS {
            return Err(IndirectError::Invalid {
                what: "number of controls",
                name: format!("{r} controls"),
                reason: format!("the pointwise control law handles at most {MAX_CONTROLS}"),
            });
        }
        let allowed: Vec<&str> = l.constants.iter().chain([&l.c]).filter_map(Expr::as_symbol).collect();
        for (k, rho) in conditions.softness.iter().enumerate() {
            only_constants("softness of the mixed constraint", &conditions.constraint_names[k], rho, &allowed)?;
        }
        for (i, (lo, hi)) in conditions.boxes.iter().enumerate() {
            for b in [lo, hi].into_iter().flatten() {
                only_constants("bound of the control", &conditions.control_names[i], b, &allowed)?;
            }
        }
        let law_problem = LawProblem {
            inputs: inputs.clone(),
            u: l.u.clone(),
            mu: l.mu.clone(),
            lag: conditions.lagrangian.clone(),
            lag_u: conditions.lag_u.clone(),
            lag_uu: conditions.lag_uu.clone(),
            h: conditions.h.clone(),
            softness: conditions.softness.clone(),
            boxes: conditions.boxes.clone(),
            control_names: conditions.control_names.clone(),
            constraint_names: conditions.constraint_names.clone(),
            regularized: super::law::running_cost_is_strictly_convex(&conditions, &constant_values),
        };
        let law = ControlLaw::new(&law_problem, settings)
            .map_err(|source| IndirectError::Compile { what: "the control law", source })?;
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
        Ok(IndirectBvp {
            conditions,
            constant_values,
            law,
            settings,
            c: 0.0,
            n,
            r,
            nh,
            nz,
            ny,
            np,
            nbc,
            t_rhs,
            t_jac,
            t_bc,
            t_bcj,
        })
    }

    /// A fresh per-solve view (cold warm start, no diagnostic), the [`BvpProblem`] to solve.
    #[must_use]
    pub fn solve_view(&self) -> SolveView<'_> {
        let mut law = self.law.workspace();
        let oc = self.conditions.layout.off_const();
        law.inputs_mut()[oc..oc + self.constant_values.len()].copy_from_slice(&self.constant_values);
        let nbc_in = 2 * self.ny + self.np + self.constant_values.len() + 1;
        SolveView {
            bvp: self,
            state: RefCell::new(SolveState {
                warm: WarmStart::new(&self.law),
                law,
                jac_out: vec![0.0; self.t_jac.n_outputs()],
                s_rhs: self.t_rhs.scratch(),
                s_jac: self.t_jac.scratch(),
                s_bc: self.t_bc.scratch(),
                s_bcj: self.t_bcj.scratch(),
                bc_in: vec![0.0; nbc_in],
                bc_out: vec![0.0; self.t_bcj.n_outputs().max(self.nbc)],
                diagnostic: None,
                yielded_points: 0,
            }),
        }
    }

    /// The control law.
    #[must_use]
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// Constraint rows of the control law (boxes with a bound, then mixed).
    #[must_use]
    pub fn rows(&self) -> &[Row] {
        &self.law.rows
    }

    /// The bound of each row at the current constants and `c` (`NaN` for a mixed row).
    #[must_use]
    pub fn row_bounds(&self) -> Vec<f64> {
        let l = &self.conditions.layout;
        let value = |name: &str| {
            if l.c.as_symbol() == Some(name) {
                return Some(self.c);
            }
            let i = l.constants.iter().position(|s| s.as_symbol() == Some(name))?;
            Some(self.constant_values[i])
        };
        let bound = |e: &Option<Expr>| e.as_ref().map_or(f64::NAN, |e| e.eval(&value).unwrap_or(f64::NAN));
        self.law
            .rows
            .iter()
            .map(|row| match *row {
                Row::Lower { control } => bound(&self.conditions.boxes[control].0),
                Row::Upper { control } => bound(&self.conditions.boxes[control].1),
                Row::Mixed { .. } => f64::NAN,
            })
            .collect()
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

    /// Sets the value of constant `index` (order of the layout; callers go through
    /// `Indirect::set_constant`, which finds the index by name).
    pub(crate) fn set_constant(&mut self, index: usize, value: f64) {
        self.constant_values[index] = value;
    }

    /// Whether the control law uses the closed form (see [`LawSettings::closed_form`]).
    #[must_use]
    pub fn uses_closed_form(&self) -> bool {
        self.law.uses_closed_form()
    }

    /// The settings.
    #[must_use]
    pub fn settings(&self) -> &LawSettings {
        &self.settings
    }

    /// Number of BVP components and parameters.
    #[must_use]
    pub fn dims(&self) -> (usize, usize) {
        (self.ny, self.np)
    }

    /// Fills `V` with `t`, `y`, `p`, the constants and `c`.
    fn load(&self, w: &mut LawWorkspace, t: f64, y: &[f64], p: &[f64]) {
        let l = &self.conditions.layout;
        let v = w.inputs_mut();
        v[0] = t;
        v[l.off_x()..l.off_x() + self.ny].copy_from_slice(&y[..self.ny]);
        v[l.off_b()..l.off_b() + self.np].copy_from_slice(&p[..self.np]);
        let oc = l.off_const();
        v[oc..oc + self.constant_values.len()].copy_from_slice(&self.constant_values);
        v[l.off_c()] = self.c;
    }

    fn load_bc(&self, w: &mut SolveState, ya: &[f64], yb: &[f64], p: &[f64]) {
        let (ny, np) = (self.ny, self.np);
        w.bc_in[..ny].copy_from_slice(&ya[..ny]);
        w.bc_in[ny..2 * ny].copy_from_slice(&yb[..ny]);
        w.bc_in[2 * ny..2 * ny + np].copy_from_slice(&p[..np]);
        let k = self.constant_values.len();
        w.bc_in[2 * ny + np..2 * ny + np + k].copy_from_slice(&self.constant_values);
        w.bc_in[2 * ny + np + k] = self.c;
    }
}

/// The mutable part of one solve (see [`SolveView`]).
#[derive(Debug)]
struct SolveState {
    law: LawWorkspace,
    warm: WarmStart,
    jac_out: Vec<f64>,
    s_rhs: TapeScratch,
    s_jac: TapeScratch,
    s_bc: TapeScratch,
    s_bcj: TapeScratch,
    bc_in: Vec<f64>,
    bc_out: Vec<f64>,
    diagnostic: Option<PointDiagnostic>,
    yielded_points: usize,
}

/// One BVP solve's view of an [`IndirectBvp`]: scratch, the control law's warm start, the
/// last pointwise diagnostic and the yielded-point count (interior mutability: the
/// [`BvpProblem`] trait takes `&self`). Create one per solve with [`IndirectBvp::solve_view`].
#[derive(Debug)]
pub struct SolveView<'a> {
    bvp: &'a IndirectBvp,
    state: RefCell<SolveState>,
}

impl SolveView<'_> {
    /// The compiled problem.
    #[must_use]
    pub fn problem(&self) -> &IndirectBvp {
        self.bvp
    }

    /// The last pointwise failure of this solve view.
    #[must_use]
    pub fn last_diagnostic(&self) -> Option<PointDiagnostic> {
        self.state.borrow().diagnostic.clone()
    }

    /// Number of point evaluations at which a box bound yielded to a mixed constraint.
    #[must_use]
    pub fn yielded_points(&self) -> usize {
        self.state.borrow().yielded_points
    }

    /// Resets the warm start (active set and previous control).
    pub fn reset_warm_start(&self) {
        self.state.borrow_mut().warm.reset();
    }

    /// The control law at one point, from the view's warm start: `u*`, the row
    /// multipliers and the active set.
    ///
    /// # Errors
    /// The pointwise diagnostic.
    pub fn point(&self, t: f64, y: &[f64], p: &[f64]) -> Result<PointSolution, PointDiagnostic> {
        let b = self.bvp;
        let mut guard = self.state.borrow_mut();
        let w = &mut *guard;
        b.load(&mut w.law, t, y, p);
        if b.law.solve(&mut w.law, &mut w.warm, t)?.yielded {
            w.yielded_points += 1;
        }
        Ok(PointSolution {
            u: b.law.controls(&w.law).collect(),
            mu_rows: w.law.multipliers().to_vec(),
            active: w.law.active().to_vec(),
            inputs: w.law.inputs().to_vec(),
        })
    }

    /// The control law at one point (as [`SolveView::point`]) and its minimum condition
    /// checked on a grid over the control set ([`crate::indirect::law::ControlLaw::minimum_gap`]).
    ///
    /// # Errors
    /// The pointwise diagnostic.
    pub fn minimum_gap(&self, t: f64, y: &[f64], p: &[f64]) -> Result<Option<crate::indirect::law::MinimumGap>, PointDiagnostic> {
        let b = self.bvp;
        let mut guard = self.state.borrow_mut();
        let w = &mut *guard;
        b.load(&mut w.law, t, y, p);
        b.law.solve(&mut w.law, &mut w.warm, t)?;
        Ok(b.law.minimum_gap(&mut w.law))
    }

    /// Runs the control law at `(t, y, p)`; on failure stores the diagnostic, resets the
    /// warm start (the next point starts afresh) and returns false.
    fn law_at(&self, w: &mut SolveState, t: f64, y: &[f64], p: &[f64]) -> bool {
        let b = self.bvp;
        b.load(&mut w.law, t, y, p);
        if y[..b.ny].iter().chain(&p[..b.np]).any(|v| !v.is_finite()) {
            return false;
        }
        match b.law.solve(&mut w.law, &mut w.warm, t) {
            Ok(outcome) => {
                if outcome.yielded {
                    w.yielded_points += 1;
                }
                true
            }
            Err(d) => {
                w.diagnostic = Some(d);
                w.warm.reset();
                false
            }
        }
    }
}

impl BvpProblem for SolveView<'_> {
    fn n_states(&self) -> usize {
        self.bvp.ny
    }

    fn n_params(&self) -> usize {
        self.bvp.np
    }

    fn rhs(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        let mut w = self.state.borrow_mut();
        if !self.law_at(&mut w, t, y, p) {
            dy[..self.bvp.ny].fill(f64::NAN);
            return;
        }
        let SolveState { law, s_rhs, .. } = &mut *w;
        self.bvp.t_rhs.eval(law.inputs(), &mut dy[..self.bvp.ny], s_rhs);
    }

    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) {
        let mut w = self.state.borrow_mut();
        self.bvp.load_bc(&mut w, ya, yb, p);
        let SolveState { bc_in, s_bc, .. } = &mut *w;
        self.bvp.t_bc.eval(bc_in, &mut res[..self.bvp.nbc], s_bc);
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
        if self.bvp.settings.jacobian == JacobianMode::FiniteDifference {
            return false;
        }
        let b = self.bvp;
        let (ny, np, nz, r, n) = (b.ny, b.np, b.nz, b.r, b.n);
        let mut w = self.state.borrow_mut();
        dfdy[..ny * ny].fill(0.0);
        dfdp[..ny * np].fill(0.0);
        if !self.law_at(&mut w, t, y, p) {
            dfdy[..ny * ny].fill(f64::NAN);
            return true;
        }
        {
            let SolveState {
                law, jac_out, s_jac, ..
            } = &mut *w;
            b.t_jac.eval(law.inputs(), jac_out, s_jac);
        }
        let nh = b.nh;
        let o_fu = ny * nz;
        let o_fmu = o_fu + ny * r;
        let o_luz = o_fmu + ny * nh;
        let o_hz = o_luz + r * nz;
        let a = w.law.active.len();
        let d = r + a;
        // IFT: factor the scaled KKT matrix at the solution.
        let have_ift = r > 0 && {
            b.law.assemble_kkt(&mut w.law);
            let LawWorkspace { kkt, piv, .. } = &mut w.law;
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
                let SolveState { law, jac_out, .. } = &mut *w;
                for i in 0..r {
                    law.rhs[i] = -jac_out[o_luz + i * nz + k];
                }
                for q in 0..a {
                    let j = law.active[q];
                    law.rhs[r + q] = match b.law.rows[j] {
                        Row::Mixed { index } => -jac_out[o_hz + index * nz + k] * law.scale[j],
                        _ => 0.0,
                    };
                }
                let LawWorkspace { kkt, piv, rhs, .. } = law;
                lu_solve(kkt, d, piv, &mut rhs[..d]);
            }
            for i in 0..ny {
                let mut val = w.jac_out[i * nz + k];
                if have_ift {
                    for q in 0..r {
                        val += w.jac_out[o_fu + i * r + q] * w.law.rhs[q];
                    }
                    for q in 0..a {
                        let j = w.law.active[q];
                        if let Row::Mixed { index } = b.law.rows[j] {
                            val += w.jac_out[o_fmu + i * nh + index] * w.law.rhs[r + q] * w.law.scale[j];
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
        let (ny, np, nbc) = (self.bvp.ny, self.bvp.np, self.bvp.nbc);
        let mut w = self.state.borrow_mut();
        self.bvp.load_bc(&mut w, ya, yb, p);
        let SolveState {
            bc_in,
            bc_out,
            s_bcj,
            ..
        } = &mut *w;
        self.bvp.t_bcj.eval(bc_in, bc_out, s_bcj);
        dya[..nbc * ny].copy_from_slice(&bc_out[..nbc * ny]);
        dyb[..nbc * ny].copy_from_slice(&bc_out[nbc * ny..2 * nbc * ny]);
        dp[..nbc * np].copy_from_slice(&bc_out[2 * nbc * ny..2 * nbc * ny + nbc * np]);
        true
    }
}

