//! SCOP, the sequential constraint-free optimal control problem (the paper's sec. 4.2 and
//! its refs 35, 39; Keulen et al.): a baseline for state constraints `g(x, b, t) <= 0`
//! declared with `method = "scop"`.
//!
//! 1. Solve the problem without the SCOP constraints (its continuation schedule).
//! 2. Sample `g` on a fine grid; on every arc where `g > tol` take the farthest violation
//!    point `t_k` (the arc's maximum, refined by a parabola through the samples).
//! 3. Add interior point conditions there (Bryson & Ho, *Applied Optimal Control*, sec. 3.5,
//!    interior point constraints): with an unknown multiplier `nu_k` per point,
//!    ```text
//!      x(t_k+) = x(t_k-),   g(x(t_k), b, t_k) = 0,
//!      lambda(t_k-) = lambda(t_k+) + nu_k g_x,     m(t_k-) = m(t_k+) + nu_k g_b
//!    ```
//!    (the brief's `lambda(t_k+) = lambda(t_k-) + nu g_x` up to the sign of `nu`; with this
//!    sign `nu_k >= 0` at a touch point of an inequality). The multipoint BVP solves it on
//!    a mesh split at every `t_k`, `nu` among the BVP parameters.
//! 4. Re-solve warm-started from the last solution; a new point starts from its current
//!    value `g_k0 = g(t_k)` as the target, `g(t_k) = (1 - s) g_k0`, and `s` is continued
//!    0 -> 1 by [`crate::homotopy::StepControl`] (first trying `s = 1` at once).
//! 5. Repeat until `max g <= tol`, or no new point can be placed, or the iteration limit.
//!
//! Between the points the trajectory may still bulge over the bound: the "oscillating
//! behaviour" of the paper's Fig. 6. Points are in the BVP's independent variable (physical
//! time for a fixed horizon; `tau` in `[0, 1]` when `tf` is free).

use std::cell::RefCell;

use super::pipeline::{check_stages, find_schedule, run_stages, InertStage, RunStatus};
use super::problem::SolveView;
use super::steps::StepRecord;
use super::settings::{ScheduleChoice, SolveSettings};
use super::{Indirect, IndirectError, OcpSolution};
use crate::bvp::{BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStatus};
use crate::expr::{gradient, hessian, Expr, Tape, TapeScratch};
use crate::homotopy::{self, Family, FamilySolution, FixedSchedule};

/// Steps of the `s`-continuation of a new point's target (step 4), tried in turn: at once,
/// then in 4 and 16 equal steps (one-link needs 1).
const S_SUBDIVISIONS: [usize; 3] = [1, 4, 16];
use crate::ocp::{self, FinalTime, Ocp, StateConstraintMethod};

/// How many points an iteration adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointRule {
    /// The farthest violation point of every violating arc (default).
    #[default]
    ArcMaxima,
    /// Only the single farthest violation point.
    Farthest,
}

/// Default SCOP feasibility tolerance, `max g <= 1e-3` ([`ScopSettings::tol`], the knob
/// `scop_tol`).
pub const DEFAULT_SCOP_TOL: f64 = 1e-3;

/// Settings of the SCOP loop, the part [`SolveSettings::scop`] of the settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ScopSettings {
    /// Feasibility tolerance on `max g`. Default [`DEFAULT_SCOP_TOL`] (1e-3); the knob
    /// `scop_tol` of a problem file's `[solver]` and of `--scop-tol`.
    pub tol: f64,
    /// Iteration limit (re-solves with new points). Default 30.
    pub max_iterations: usize,
    /// Samples of `g` per mesh interval when searching the violation. Default 8.
    pub samples_per_interval: usize,
    /// A new point closer than this fraction of the horizon to an existing one is not
    /// placed. Default 1e-3.
    pub min_separation: f64,
    /// Which points an iteration adds.
    pub rule: PointRule,
}

impl Default for ScopSettings {
    fn default() -> Self {
        ScopSettings {
            tol: DEFAULT_SCOP_TOL,
            max_iterations: 30,
            samples_per_interval: 8,
            min_separation: 1e-3,
            rule: PointRule::ArcMaxima,
        }
    }
}

/// How a SCOP run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ScopStatus {
    /// `max g <= tol` for every SCOP constraint.
    Feasible,
    /// The iteration limit was reached while still violated.
    MaxIterations,
    /// Still violated, but every violation lies closer than `min_separation` to a point.
    Stalled,
    /// The unconstrained problem (step 1) did not solve.
    UnconstrainedStopped(RunStatus),
    /// The re-solve of iteration `iteration` failed (the run keeps the last good solution).
    Failed {
        /// The SCOP iteration whose re-solve failed (from 0).
        iteration: usize,
        /// How that BVP solve ended.
        status: BvpStatus,
        /// The control law's diagnostic, if any.
        diagnostic: Option<String>,
    },
}

/// One SCOP iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ScopIteration {
    /// Points added in this iteration.
    pub added: Vec<f64>,
    /// All points after it.
    pub points: Vec<f64>,
    /// `max(0, max g)` of the solution after it (NaN if it failed).
    pub max_violation: f64,
    /// Converged BVP solves of the `s`-continuation (step 4).
    pub solves: usize,
    /// Mesh nodes of the solution.
    pub nodes: usize,
}

/// The result of [`solve_scop`].
#[derive(Debug, Clone)]
#[must_use]
pub struct ScopRun {
    /// How the SCOP loop ended.
    pub status: ScopStatus,
    /// Converged continuation steps of the unconstrained solve (step 1).
    pub unconstrained_steps: usize,
    /// `max(0, max g)` of the unconstrained solution, then after every iteration.
    pub violation_history: Vec<f64>,
    /// The iterations, in order.
    pub iterations: Vec<ScopIteration>,
    /// The interior points `t_k` of the final solution, increasing.
    pub points: Vec<f64>,
    /// The constraint of each point: an index into the SCOP constraints, in file order.
    pub point_constraint: Vec<usize>,
    /// The multiplier `nu_k` of each point's interior condition `g(x(t_k)) = 0`.
    pub nu: Vec<f64>,
    /// Names of the SCOP constraints.
    pub constraint_names: Vec<String>,
    /// The final (or last good) solution; its `constraints` include the SCOP constraints.
    pub solution: Option<OcpSolution>,
    /// The last good multipoint BVP solution (parameters: the problem's, then `nu`).
    pub bvp: Option<BvpSolution>,
}

impl ScopRun {
    /// The last measured violation.
    #[must_use]
    pub fn max_violation(&self) -> f64 {
        self.violation_history.last().copied().unwrap_or(f64::NAN)
    }
}

/// Errors of [`solve_scop`]: the problem can never run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScopError {
    /// The derivation of the conditions failed.
    #[error(transparent)]
    Setup(#[from] IndirectError),
    /// The BVP solver refused its inputs.
    #[error(transparent)]
    Bvp(#[from] BvpSetupError),
    /// No state constraint has `method = "scop"`.
    #[error("the problem has no state constraint with method = \"scop\"")]
    NoScopConstraint,
    /// No schedule of that name.
    #[error("the problem has no homotopy schedule named `{0}`")]
    UnknownSchedule(String),
    /// A stage of the step 1 schedule on a constant that cannot act.
    #[error(transparent)]
    InertStage(#[from] InertStage),
    /// The settings are invalid ([`SolveSettings::validate`]).
    #[error("invalid solver settings: {0}")]
    Settings(#[from] crate::ocp::SettingsError),
}

/// One interior point: BVP time, SCOP constraint index, offset target `g0` (step 4).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point {
    t: f64,
    constraint: usize,
    g0: f64,
}

/// `g`, `g_z` and `g_zz` (`z = (x, b)`) of each SCOP constraint as one tape on the layout's
/// input vector `V` (with `u = mu = 0`).
#[derive(Debug)]
struct ConstraintTape {
    tape: Tape,
    /// Number of SCOP constraints.
    count: usize,
    /// `n + n_b`.
    nz: usize,
    /// Offsets in `V`.
    off_b: usize,
    len: usize,
    off_const: usize,
    off_c: usize,
    np_inner: usize,
    scratch: RefCell<(Vec<f64>, Vec<f64>, TapeScratch)>,
}

impl ConstraintTape {
    fn new(ind: &Indirect, gs: &[Expr]) -> Result<Self, IndirectError> {
        let l = &ind.bvp.conditions.layout;
        // The user's symbols -> the BVP layout: the chain's substitutions in order (as the
        // output tapes of the solution map do).
        let mut subs: Vec<(Expr, Expr)> = Vec::new();
        for rec in &ind.chain.records {
            match rec {
                StepRecord::ParamSubstitution { original, value, .. } => subs.push((original.clone(), value.clone())),
                StepRecord::TimeScaling { t0, duration, .. } => {
                    subs.push((ind.chain.original.time.clone(), *t0 + duration * &l.t));
                }
                _ => {}
            }
        }
        let mut z: Vec<Expr> = l.x.clone();
        z.extend(l.b.iter().cloned());
        let mut out = Vec::new();
        for g in gs {
            let g = subs
                .iter()
                .fold(g.clone(), |acc, p| acc.substitute(std::slice::from_ref(p)));
            out.push(g.clone());
            out.extend(gradient(&g, &z));
            out.extend(hessian(&g, &z).into_iter().flatten());
        }
        let tape = Tape::compile(&out, &l.inputs()).map_err(|source| IndirectError::Compile {
            what: "the SCOP constraint functions",
            source,
        })?;
        let scratch = RefCell::new((vec![0.0; l.len()], vec![0.0; out.len()], tape.scratch()));
        Ok(ConstraintTape {
            count: gs.len(),
            nz: z.len(),
            off_b: l.off_b(),
            len: l.len(),
            off_const: l.off_const(),
            off_c: l.off_c(),
            np_inner: l.np(),
            tape,
            scratch,
        })
    }

    /// Evaluates constraint `j` at `(t, y, p)`: calls `f(g, g_z, g_zz)`.
    fn eval<R>(
        &self,
        ind: &Indirect,
        j: usize,
        t: f64,
        y: &[f64],
        p: &[f64],
        f: impl FnOnce(f64, &[f64], &[f64]) -> R,
    ) -> R {
        let mut s = self.scratch.borrow_mut();
        let (v, out, sc) = &mut *s;
        v.fill(0.0);
        v[0] = t;
        v[1..1 + y.len()].copy_from_slice(y);
        v[self.off_b..self.off_b + self.np_inner].copy_from_slice(&p[..self.np_inner]);
        let k = ind.bvp.constant_values.len();
        v[self.off_const..self.off_const + k].copy_from_slice(&ind.bvp.constant_values);
        v[self.off_c] = ind.bvp.c();
        debug_assert_eq!(v.len(), self.len);
        self.tape.eval(v, out, sc);
        let per = 1 + self.nz + self.nz * self.nz;
        let o = &out[j * per..(j + 1) * per];
        f(o[0], &o[1..1 + self.nz], &o[1 + self.nz..])
    }
}

/// The multipoint BVP of SCOP: the unconstrained indirect BVP in every region, its boundary
/// conditions at the two ends, and per point `t_k` (after the inner conditions, `ny + 1`
/// rows each): `x(t_k-) - x(t_k+)`, `lambda(t_k-) - lambda(t_k+) - nu_k g_x`,
/// `m(t_k-) - m(t_k+) - nu_k g_b`, `g(t_k-) - (1 - s) g0_k`. Parameters: the inner ones,
/// then `nu_1..nu_K`.
/// One solve's view of a [`ScopFamily`] (the indirect BVP's [`SolveView`] inside).
struct ScopBvp<'a> {
    fam: &'a ScopFamily<'a>,
    view: SolveView<'a>,
    jac: RefCell<Vec<f64>>,
}

impl ScopBvp<'_> {
    fn np_inner(&self) -> usize {
        self.fam.ind.bvp.dims().1
    }
}

impl BvpProblem for ScopBvp<'_> {
    fn n_states(&self) -> usize {
        self.fam.ind.bvp.dims().0
    }
    fn n_params(&self) -> usize {
        self.np_inner() + self.fam.points.len()
    }
    fn interfaces(&self) -> &[f64] {
        &self.fam.times
    }
    fn rhs(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dy: &mut [f64]) {
        self.view.rhs(t, 0, y, &p[..self.np_inner()], dy);
    }
    fn rhs_jac(&self, t: f64, _region: usize, y: &[f64], p: &[f64], dfdy: &mut [f64], dfdp: &mut [f64]) -> bool {
        let (ny, npi, np) = (self.n_states(), self.np_inner(), self.n_params());
        let mut scratch = self.jac.borrow_mut();
        scratch.resize(ny * npi.max(1), 0.0);
        if !self.view.rhs_jac(t, 0, y, &p[..npi], dfdy, &mut scratch[..ny * npi]) {
            return false;
        }
        for i in 0..ny {
            for k in 0..np {
                dfdp[i * np + k] = if k < npi { scratch[i * npi + k] } else { 0.0 };
            }
        }
        true
    }
    fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) {
        let (ny, npi) = (self.n_states(), self.np_inner());
        let r_last = self.fam.points.len();
        let nbc_inner = ny + npi;
        self.view.bc(
            &ya[..ny],
            &yb[r_last * ny..(r_last + 1) * ny],
            &p[..npi],
            &mut res[..nbc_inner],
        );
        let n = self.fam.ind.bvp.conditions.layout.n();
        let s = self.fam.s;
        for (k, pt) in self.fam.points.iter().enumerate() {
            let left = &yb[k * ny..(k + 1) * ny];
            let right = &ya[(k + 1) * ny..(k + 2) * ny];
            let nu = p[npi + k];
            let row = &mut res[nbc_inner + k * (ny + 1)..nbc_inner + (k + 1) * (ny + 1)];
            self.fam.g.eval(self.fam.ind, pt.constraint, pt.t, left, p, |g, gz, _| {
                for i in 0..n {
                    row[i] = left[i] - right[i];
                    row[n + i] = left[n + i] - right[n + i] - nu * gz[i];
                }
                for i in 2 * n..ny {
                    row[i] = left[i] - right[i] - nu * gz[i - n];
                }
                row[ny] = g - (1.0 - s) * pt.g0;
            });
        }
    }
    fn bc_jac(&self, ya: &[f64], yb: &[f64], p: &[f64], dya: &mut [f64], dyb: &mut [f64], dp: &mut [f64]) -> bool {
        let (ny, npi, np) = (self.n_states(), self.np_inner(), self.n_params());
        let rr = self.fam.points.len() + 1;
        let cols = rr * ny;
        let nbc_inner = ny + npi;
        let nbc = ny * rr + np;
        dya[..nbc * cols].fill(0.0);
        dyb[..nbc * cols].fill(0.0);
        dp[..nbc * np].fill(0.0);
        let r_last = rr - 1;
        let (mut a, mut b, mut q) = (
            vec![0.0; nbc_inner * ny],
            vec![0.0; nbc_inner * ny],
            vec![0.0; nbc_inner * npi],
        );
        if !self
            .view
            .bc_jac(&ya[..ny], &yb[r_last * ny..], &p[..npi], &mut a, &mut b, &mut q)
        {
            return false;
        }
        for m in 0..nbc_inner {
            for j in 0..ny {
                dya[m * cols + j] = a[m * ny + j];
                dyb[m * cols + r_last * ny + j] = b[m * ny + j];
            }
            for k in 0..npi {
                dp[m * np + k] = q[m * npi + k];
            }
        }
        let n = self.fam.ind.bvp.conditions.layout.n();
        let nz = self.fam.g.nz;
        // z index -> y index (x: 0..n; b: the adjoint rows use z = n.. for m).
        for (k, pt) in self.fam.points.iter().enumerate() {
            let left = &yb[k * ny..(k + 1) * ny];
            let nu = p[npi + k];
            let base = nbc_inner + k * (ny + 1);
            self.fam.g.eval(self.fam.ind, pt.constraint, pt.t, left, p, |_, gz, gzz| {
                // Rows of x, lambda, m: left - right - nu * (0 | g_x | g_b).
                for i in 0..ny {
                    let m = base + i;
                    dyb[m * cols + k * ny + i] = 1.0;
                    dya[m * cols + (k + 1) * ny + i] = -1.0;
                    // lambda_j (y index n + j) pairs with z = x_j, m_j (2n + j) with z = b_j:
                    // both at z index i - n.
                    if i >= n {
                        let zi = i - n;
                        for zj in 0..nz {
                            let d = -nu * gzz[zi * nz + zj];
                            if zj < n {
                                dyb[m * cols + k * ny + zj] += d;
                            } else {
                                dp[m * np + (zj - n)] += d;
                            }
                        }
                        dp[m * np + npi + k] = -gz[zi];
                    }
                }
                // The g row.
                let m = base + ny;
                for zj in 0..nz {
                    if zj < n {
                        dyb[m * cols + k * ny + zj] = gz[zj];
                    } else {
                        dp[m * np + (zj - n)] = gz[zj];
                    }
                }
            });
        }
        true
    }
}

/// The `s` family of step 4: the point set, the constraint targets `(1 - s) g0_k`.
struct ScopFamily<'a> {
    ind: &'a Indirect,
    g: &'a ConstraintTape,
    points: Vec<Point>,
    times: Vec<f64>,
    s: f64,
}

impl ScopFamily<'_> {
    /// A fresh per-solve BVP of the family at the current `s`.
    fn bvp(&self) -> ScopBvp<'_> {
        ScopBvp {
            fam: self,
            view: self.ind.bvp.solve_view(),
            jac: RefCell::new(Vec::new()),
        }
    }
}

impl Family for ScopFamily<'_> {
    fn set_c(&mut self, c: f64) {
        self.s = c;
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn BvpObserver>,
    ) -> Result<FamilySolution, BvpSetupError> {
        let problem = self.bvp();
        let solution = crate::bvp::solve(&problem, guess, settings, observer)?;
        let diagnostic = problem.view.last_diagnostic().map(|d| d.to_string());
        Ok(FamilySolution { solution, diagnostic })
    }
}

/// Samples of every SCOP constraint on the fine grid of `sol`: `(t, region, g_j)` per sample.
fn sample(ind: &Indirect, g: &ConstraintTape, sol: &BvpSolution, per: usize) -> Vec<(f64, usize, Vec<f64>)> {
    let mut out = Vec::new();
    let mut y = vec![0.0; sol.n];
    let per = per.max(2);
    for r in 0..sol.n_regions() {
        for k in sol.region_start[r]..sol.region_start[r + 1] - 1 {
            let (a, b) = (sol.mesh[k], sol.mesh[k + 1]);
            let last = k + 2 == sol.region_start[r + 1];
            for j in 0..(if last { per + 1 } else { per }) {
                let t = a + (b - a) * j as f64 / per as f64;
                sol.eval_in_region(t, r, &mut y, false);
                let vals = (0..g.count)
                    .map(|q| g.eval(ind, q, t, &y, &sol.p, |v, _, _| v))
                    .collect();
                out.push((t, r, vals));
            }
        }
    }
    out
}

/// `max(0, max g)` over all SCOP constraints and samples.
fn max_violation(samples: &[(f64, usize, Vec<f64>)]) -> f64 {
    samples.iter().flat_map(|s| s.2.iter().copied()).fold(0.0, f64::max)
}

/// Step 2: the farthest violation point of every arc with `g_j > tol`: `(t, j, g)`; the
/// arc's sample maximum refined by the vertex of the parabola through it and its neighbours.
fn violation_points(samples: &[(f64, usize, Vec<f64>)], count: usize, tol: f64) -> Vec<(f64, usize, f64)> {
    let mut out = Vec::new();
    for j in 0..count {
        let mut best: Option<usize> = None;
        for i in 0..=samples.len() {
            let v = samples.get(i).map_or(f64::NEG_INFINITY, |s| s.2[j]);
            if v > tol {
                if best.is_none_or(|b| v > samples[b].2[j]) {
                    best = Some(i);
                }
            } else if let Some(b) = best.take() {
                out.push(refine(samples, j, b));
            }
        }
    }
    out
}

fn refine(samples: &[(f64, usize, Vec<f64>)], j: usize, b: usize) -> (f64, usize, f64) {
    let (t1, g1) = (samples[b].0, samples[b].2[j]);
    if b == 0 || b + 1 == samples.len() {
        return (t1, j, g1);
    }
    let (t0, g0, t2, g2) = (
        samples[b - 1].0,
        samples[b - 1].2[j],
        samples[b + 1].0,
        samples[b + 1].2[j],
    );
    let den = (t1 - t0) * (g1 - g2) - (t1 - t2) * (g1 - g0);
    if t0 >= t1 || t2 <= t1 || den == 0.0 {
        return (t1, j, g1);
    }
    let num = (t1 - t0).powi(2) * (g1 - g2) - (t1 - t2).powi(2) * (g1 - g0);
    let t = (t1 - 0.5 * num / den).clamp(t0, t2);
    (t, j, g1)
}

/// The warm start on the mesh split at `times`: the old solution's nodes (minus those
/// within `gap` of a new point), values from its interpolant on the correct side of an old
/// interface; parameters `p_old` extended by `nu_new`.
fn split_guess(sol: &BvpSolution, times: &[f64], p: Vec<f64>, gap: f64) -> BvpGuess {
    let (a, b) = (sol.mesh[0], *sol.mesh.last().unwrap_or(&sol.mesh[0]));
    let mut uniq: Vec<f64> = sol.mesh.clone();
    uniq.dedup();
    let mut bounds = vec![a];
    bounds.extend_from_slice(times);
    bounds.push(b);
    let n = sol.n;
    let mut mesh = Vec::new();
    let mut y = Vec::new();
    let mut v = vec![0.0; n];
    for w in bounds.windows(2) {
        let mut ts = vec![w[0]];
        ts.extend(uniq.iter().copied().filter(|&t| t > w[0] + gap && t < w[1] - gap));
        ts.push(w[1]);
        let last = ts.len() - 1;
        for (i, &t) in ts.iter().enumerate() {
            let mut r = sol.region_of(t);
            if i == last && r > 0 && t <= sol.mesh[sol.region_start[r]] {
                r -= 1; // the left limit at an old interface
            }
            sol.eval_in_region(t, r, &mut v, false);
            mesh.push(t);
            y.extend_from_slice(&v);
        }
    }
    BvpGuess::new(mesh, y, p)
}

/// The failed value, status and diagnostic of a continuation that did not complete.
fn failure(s: homotopy::ContinuationStatus) -> Option<(f64, BvpStatus, Option<String>)> {
    match s {
        homotopy::ContinuationStatus::Completed => None,
        homotopy::ContinuationStatus::Failed { c, status, diagnostic }
        | homotopy::ContinuationStatus::GaveUp {
            c, status, diagnostic, ..
        } => Some((c, status, diagnostic)),
    }
}

/// Step 1: the problem's continuation schedule on `ind` (run by [`super::pipeline`]'s shared
/// stage loop, `Automatic` stages tuned by `ind.settings.steps`), keeping the BVP solutions:
/// `(status, converged steps, last solution)`.
fn run_schedule(
    ind: &mut Indirect,
    ocp: &Ocp,
    schedule: &ScheduleChoice,
) -> Result<(RunStatus, usize, Option<BvpSolution>), ScopError> {
    let sched = find_schedule(ocp, schedule).map_err(ScopError::UnknownSchedule)?;
    check_stages(ind, sched)?;
    let mut count = 0;
    let mut out = run_stages(ind, sched, None, None, &mut |_, _, _, _, _| count += 1)?;
    let in_c = matches!(&out.status, RunStatus::Stopped { parameter, .. } if parameter == "c");
    if in_c && sched.is_some() && ind.settings.steps.loosens(&ind.settings.bvp) {
        // Stopped on the path: once more with every step at tol (as `solve_ocp`).
        let keep = ind.settings.steps.path_tol;
        ind.settings.steps.path_tol = crate::homotopy::StepSettings::every_step_at_tol(&ind.settings.bvp);
        count = 0;
        let again = run_stages(ind, sched, None, None, &mut |_, _, _, _, _| count += 1);
        ind.settings.steps.path_tol = keep;
        out = again?;
    }
    Ok((out.status, count, out.last))
}

/// Solves `ocp` with its `method = "scop"` state constraints by SCOP (module doc) with
/// `settings` (validated first; the loop's own part is `settings.scop`); the other
/// constraints keep their methods. Step 1 runs the declared schedule that `schedule` picks
/// (the problem's default: its first declared one, or one solve at `c = 1` when it declares
/// none), its `Automatic` stages tuned by `settings.steps`.
///
/// # Errors
/// [`ScopError`] when the settings or the problem can never run (no SCOP constraint, setup
/// errors).
pub fn solve_scop(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
) -> Result<ScopRun, ScopError> {
    settings.validate()?;
    let scop = &settings.scop;
    let mut free = ocp.clone();
    let (scops, rest): (Vec<_>, Vec<_>) = free
        .state_constraints
        .drain(..)
        .partition(|s| s.method == StateConstraintMethod::Scop);
    free.state_constraints = rest;
    if scops.is_empty() {
        return Err(ScopError::NoScopConstraint);
    }
    free.drop_unused_stages();
    let mut ind = Indirect::from_ocp(&free, settings)?;
    // g with t0 and a fixed tf as numbers (as the normal form does).
    let mut pairs = vec![(ocp::initial_time(), Expr::constant(ocp.horizon.t0))];
    if let FinalTime::Fixed(tf) = ocp.horizon.tf {
        pairs.push((ocp::final_time(), Expr::constant(tf)));
    }
    let gs: Vec<Expr> = scops.iter().map(|s| s.g.substitute(&pairs)).collect();
    let names: Vec<String> = scops.iter().map(|s| s.name.clone()).collect();
    let tape = ConstraintTape::new(&ind, &gs)?;
    let (ustatus, usteps, first) = run_schedule(&mut ind, &free, schedule)?;
    let mut run = ScopRun {
        status: ScopStatus::Feasible,
        unconstrained_steps: usteps,
        violation_history: Vec::new(),
        iterations: Vec::new(),
        points: Vec::new(),
        point_constraint: Vec::new(),
        nu: Vec::new(),
        constraint_names: names,
        solution: None,
        bvp: None,
    };
    let Some(mut sol) = first.filter(|_| ustatus == RunStatus::Solved) else {
        run.status = ScopStatus::UnconstrainedStopped(ustatus);
        return Ok(run);
    };
    let (a, b) = ind.interval();
    let gap = scop.min_separation * (b - a);
    let mut points: Vec<Point> = Vec::new();
    let npi = ind.bvp.dims().1;
    let mut samples = sample(&ind, &tape, &sol, scop.samples_per_interval);
    run.violation_history.push(max_violation(&samples));
    let mut iteration = 0;
    while run.max_violation() > scop.tol {
        if iteration == scop.max_iterations {
            run.status = ScopStatus::MaxIterations;
            break;
        }
        iteration += 1;
        // Step 2: new points, away from the old ones.
        let mut cand = violation_points(&samples, tape.count, scop.tol);
        if scop.rule == PointRule::Farthest {
            cand.sort_by(|x, y| y.2.total_cmp(&x.2));
            cand.truncate(1);
        }
        cand.retain(|c| c.0 > a + gap && c.0 < b - gap && points.iter().all(|p| (p.t - c.0).abs() > gap));
        if cand.is_empty() {
            run.status = ScopStatus::Stalled;
            break;
        }
        // Step 3: the new point set; each new point's target starts at its current g.
        let mut y = vec![0.0; sol.n];
        let mut new_points: Vec<(Point, f64)> = points
            .iter()
            .zip(&sol.p[npi..])
            .map(|(p, &nu)| (Point { g0: 0.0, ..*p }, nu))
            .collect();
        for c in &cand {
            sol.eval_in_region(c.0, sol.region_of(c.0), &mut y, false);
            let g0 = tape.eval(&ind, c.1, c.0, &y, &sol.p, |v, _, _| v);
            new_points.push((
                Point {
                    t: c.0,
                    constraint: c.1,
                    g0,
                },
                0.0,
            ));
        }
        new_points.sort_by(|x, y| x.0.t.total_cmp(&y.0.t));
        let mut p = sol.p[..npi].to_vec();
        p.extend(new_points.iter().map(|x| x.1));
        let pts: Vec<Point> = new_points.iter().map(|x| x.0).collect();
        let times: Vec<f64> = pts.iter().map(|p| p.t).collect();
        let guess = split_guess(&sol, &times, p, gap.min(1e-9 * (b - a)).max(1e-12 * (b - a)));
        let mut family = ScopFamily {
            ind: &ind,
            g: &tape,
            points: pts.clone(),
            times: times.clone(),
            s: 0.0,
        };
        // Step 4: g(t_k) = (1 - s) g0, s: 0 -> 1 in 1, then 4, then 16 equal steps.
        let mut cont = None;
        for m in S_SUBDIVISIONS {
            let values: Vec<f64> = (0..=m).map(|i| i as f64 / m as f64).collect();
            let c = homotopy::run(
                &mut family,
                &mut FixedSchedule::new(&values),
                &guess,
                &ind.settings.bvp,
                None,
                None,
            )?;
            let done = c.status == homotopy::ContinuationStatus::Completed;
            cont = Some(c);
            if done {
                break;
            }
        }
        let Some(cont) = cont else { break };
        let ok = cont.status == homotopy::ContinuationStatus::Completed && cont.c_reached() == Some(1.0);
        let solves = cont.steps.len();
        if !ok {
            let (_, status, diagnostic) = failure(cont.status).unwrap_or((1.0, BvpStatus::NotConverged, None));
            run.iterations.push(ScopIteration {
                added: cand.iter().map(|c| c.0).collect(),
                points: times,
                max_violation: f64::NAN,
                solves,
                nodes: 0,
            });
            run.status = ScopStatus::Failed {
                iteration,
                status,
                diagnostic,
            };
            break;
        }
        let Some(last) = cont.steps.into_iter().last() else {
            break;
        };
        sol = last.solution;
        points = pts;
        samples = sample(&ind, &tape, &sol, scop.samples_per_interval);
        run.violation_history.push(max_violation(&samples));
        run.iterations.push(ScopIteration {
            added: cand.iter().map(|c| c.0).collect(),
            points: times,
            max_violation: run.max_violation(),
            solves,
            nodes: sol.n_nodes(),
        });
    }
    if run.status == ScopStatus::Feasible && run.max_violation() > scop.tol {
        run.status = ScopStatus::MaxIterations;
    }
    run.points = points.iter().map(|p| p.t).collect();
    run.point_constraint = points.iter().map(|p| p.constraint).collect();
    run.nu = sol.p[npi..].to_vec();
    let mut inner = sol.clone();
    inner.p.truncate(npi);
    let mut out = ind.solution(&inner);
    for (j, name) in run.constraint_names.iter().enumerate() {
        let max_value = samples.iter().map(|s| s.2[j]).fold(f64::NEG_INFINITY, f64::max);
        out.constraints.push(super::ConstraintReport {
            name: name.clone(),
            kind: super::ConstraintKind::State,
            max_violation: max_value.max(0.0),
            max_value,
            active_arcs: points
                .iter()
                .filter(|p| p.constraint == j)
                .map(|p| (p.t, p.t))
                .collect(),
        });
    }
    run.solution = Some(out);
    run.bvp = Some(sol);
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocp::read_ocp_file;

    /// The analytic boundary-condition Jacobian of the multipoint SCOP BVP against central
    /// differences, at a point with nonzero `nu` (so the `nu g_xx` terms count; for
    /// one_link's linear `g` they vanish, so a nonlinear `g` is used).
    #[test]
    fn scop_bc_jacobian_matches_differences() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml");
        let Ok(o) = read_ocp_file(path) else { panic!("{path}") };
        let mut free = o.clone();
        free.state_constraints.clear();
        let ind = Indirect::from_ocp(&free, &SolveSettings::default()).unwrap();
        let (x1, x2) = (Expr::symbol("x1"), Expr::symbol("x2"));
        let g = &x2 * &x2 + 0.3 * &x1 * &x2 - 0.16;
        let tape = ConstraintTape::new(&ind, &[g]).unwrap();
        let points = vec![
            Point {
                t: 0.5,
                constraint: 0,
                g0: 0.1,
            },
            Point {
                t: 1.2,
                constraint: 0,
                g0: 0.0,
            },
        ];
        let family = ScopFamily {
            ind: &ind,
            g: &tape,
            times: points.iter().map(|p| p.t).collect(),
            points,
            s: 0.3,
        };
        let problem = family.bvp();
        let (ny, np) = (problem.n_states(), problem.n_params());
        let rr = 3;
        let nbc = ny * rr + np;
        let ya: Vec<f64> = (0..rr * ny).map(|i| 0.1 + 0.37 * (i as f64).sin()).collect();
        let yb: Vec<f64> = (0..rr * ny).map(|i| -0.2 + 0.41 * (i as f64 * 1.3).cos()).collect();
        let p = vec![0.7, -1.3];
        let (mut da, mut db, mut dp) = (vec![0.0; nbc * rr * ny], vec![0.0; nbc * rr * ny], vec![0.0; nbc * np]);
        assert!(problem.bc_jac(&ya, &yb, &p, &mut da, &mut db, &mut dp));
        let res = |ya: &[f64], yb: &[f64], p: &[f64]| {
            let mut r = vec![0.0; nbc];
            problem.bc(ya, yb, p, &mut r);
            r
        };
        let h = 1e-6;
        let mut worst = 0.0_f64;
        for j in 0..rr * ny {
            for (which, jac) in [(0, &da), (1, &db)] {
                let (mut a1, mut b1, mut a2, mut b2) = (ya.clone(), yb.clone(), ya.clone(), yb.clone());
                if which == 0 {
                    a1[j] += h;
                    a2[j] -= h;
                } else {
                    b1[j] += h;
                    b2[j] -= h;
                }
                let (r1, r2) = (res(&a1, &b1, &p), res(&a2, &b2, &p));
                for m in 0..nbc {
                    worst = worst.max(((r1[m] - r2[m]) / (2.0 * h) - jac[m * rr * ny + j]).abs());
                }
            }
        }
        for k in 0..np {
            let (mut p1, mut p2) = (p.clone(), p.clone());
            p1[k] += h;
            p2[k] -= h;
            let (r1, r2) = (res(&ya, &yb, &p1), res(&ya, &yb, &p2));
            for m in 0..nbc {
                worst = worst.max(((r1[m] - r2[m]) / (2.0 * h) - dp[m * np + k]).abs());
            }
        }
        assert!(worst < 1e-7, "max |analytic - FD| = {worst}");
        // The g row of the first point: g(left) - (1 - s) g0.
        let r = res(&ya, &yb, &p);
        let left = &yb[..ny];
        let gv = left[1] * left[1] + 0.3 * left[0] * left[1] - 0.16;
        assert!((r[ny + ny] - (gv - 0.7 * 0.1)).abs() < 1e-14);
    }
}
