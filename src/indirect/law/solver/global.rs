//! The globalized pointwise minimization for a law whose `Lag_uu` depends on `u` (a control
//! entering through sin/cos or another non-polynomial term), where `Lag` has several
//! stationary points in the control set and Newton from a fixed start can end at a maximum
//! or an indefinite point.
//!
//! Each solve (mixed multipliers at 0, so `Lag = H`):
//! 1. a descent from the warm start (the neighbouring point's control, projected on the
//!    box): projected Newton on the free controls (Bertsekas, "Projected Newton methods for
//!    optimization problems with simple constraints", SIAM J. Control Optim. 20, 1982) with
//!    the Hessian made positive definite by a multiple of the identity (Nocedal & Wright,
//!    Numerical Optimization, 2nd ed., 2006, Algorithm 3.3) and a backtracking Armijo line
//!    search along the projection arc (ibid., Algorithm 3.1 and sec. 16.7);
//! 2. a global check: `Lag` at the points of a grid over the box (one period around the
//!    local minimizer for an unbounded control inside sin/cos); a descent starts from each
//!    of the lowest discrete local minima of the grid outside the first minimizer's cell,
//!    and the lowest minimum is taken. Two minima within [`TIE_REL`] of each other in
//!    value, or differing by whole periods of an unbounded angle: the warm start's is kept
//!    (the control stays continuous in t; a deterministic pick).
//!
//! The minimizer found (with `Lag_uu` reduced to the controls off their bounds positive
//! definite) and its binding bounds start the active-set Newton of [`ControlLaw`], which
//! converges to the same KKT point as for a convex law and gives the multipliers.

use super::{ControlLaw, LawWorkspace, Row, MAX_CONTROLS};
use crate::expr::{hessian, Expr, Func1, Node};
use crate::indirect::linalg::positive_definite;
use crate::indirect::PointDiagnostic;

/// Most iterations of one descent (from a start inside a basin, modified Newton converges
/// quadratically in a few; the rest is the damped phase).
const MAX_DESCENT_ITERATIONS: usize = 60;
/// Sufficient-decrease constant of the Armijo condition (Nocedal & Wright, sec. 3.1: 1e-4).
const ARMIJO_C1: f64 = 1e-4;
/// Most step halvings of one line search (`2^-50` is below rounding of a unit step).
const MAX_BACKTRACKS: usize = 50;
/// A descent ends when a full Newton step on a positive definite reduced Hessian is below
/// `DESCENT_TOL (1 + ||u||_inf)`: the active-set Newton polishes from there.
const DESCENT_TOL: f64 = 1e-10;
/// The smallest identity multiple of the modified Cholesky, relative to the largest
/// diagonal entry (Nocedal & Wright, Algorithm 3.3: beta = 1e-3).
const SHIFT_MIN_REL: f64 = 1e-3;
/// Most points of the global check's grid (one `Lag` evaluation each).
const MAX_SAMPLES: usize = 64;
/// Most grid points per control (16 over a box, or over one period: 22.5 degrees apart).
const MAX_SAMPLES_PER_CONTROL: usize = 16;
/// Most extra descents of the global check (from the lowest discrete minima of the grid).
const MAX_EXTRA_DESCENTS: usize = 3;
/// A start of the global check: `Lag` and the point.
type Start = (f64, [f64; MAX_CONTROLS]);
/// Two minimizers whose unbounded trigonometric controls differ by whole periods and whose
/// other controls agree to `SAME_POINT_REL (1 + |u|)` are the same point of the control set.
const SAME_POINT_REL: f64 = 1e-6;
/// Longest step of one descent iteration in an unbounded trigonometric control: half a
/// period (a longer one only lands on a periodic image; the global check compares those).
const MAX_TRIG_STEP: f64 = std::f64::consts::PI;
/// Two values of `Lag` within `TIE_REL (1 + |Lag|)` count as equal (rounding of `Lag` at
/// a minimum is about machine epsilon times its terms).
const TIE_REL: f64 = 1e-10;

/// Whether `e` is strictly convex in `u` with a constant Hessian: every entry of `e_uu`
/// evaluates with `lookup` (a symbol it cannot resolve makes the answer false) and the
/// matrix passes the Cholesky test. Used on `H` at zero costates, the running cost: true
/// when the model carries a control regularization.
#[must_use]
pub fn is_strictly_convex_in(e: &Expr, u: &[Expr], lookup: &dyn Fn(&str) -> Option<f64>) -> bool {
    let n = u.len();
    if n == 0 {
        return false;
    }
    let mut a = Vec::with_capacity(n * n);
    for entry in hessian(e, u).iter().flatten() {
        match entry.eval(lookup) {
            Ok(v) if v.is_finite() => a.push(v),
            _ => return false,
        }
    }
    let mut work = vec![0.0; n * n];
    positive_definite(&a, n, &mut work).is_ok()
}

/// Whether `u` occurs in `e` inside a sine, cosine or tangent.
pub(super) fn enters_trigonometrically(e: &Expr, u: &Expr) -> bool {
    e.postorder().iter().any(|n| match n.node() {
        Node::Call1(Func1::Sin | Func1::Cos | Func1::Tan, a) => a.depends_on(u),
        _ => false,
    })
}

/// Solves `L L^T x = b` in place with the lower factor `L` of [`positive_definite`]
/// (row-major `d x d`).
fn cholesky_solve(l: &[f64], d: usize, b: &mut [f64]) {
    for i in 0..d {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * d + k] * b[k];
        }
        b[i] = s / l[i * d + i];
    }
    for i in (0..d).rev() {
        let mut s = b[i];
        for k in i + 1..d {
            s -= l[k * d + i] * b[k];
        }
        b[i] = s / l[i * d + i];
    }
}

/// The box of the controls, `[-inf, inf]` on a side without a bound.
struct ControlBox {
    lo: [f64; MAX_CONTROLS],
    hi: [f64; MAX_CONTROLS],
}

impl ControlBox {
    fn project(&self, u: &mut [f64]) {
        for (i, ui) in u.iter_mut().enumerate() {
            *ui = ui.clamp(self.lo[i], self.hi[i]);
        }
    }
}

impl ControlLaw {
    /// The diagnostic of a point where `Lag_uu` is not positive definite; where the pivot
    /// is NaN because a constraint row is not finite, that row's diagnostic.
    pub(super) fn non_convex(&self, w: &LawWorkspace, t: f64, pivot: f64, starts: usize) -> PointDiagnostic {
        if !pivot.is_finite() {
            if let Some(j) = (0..self.rows.len()).find(|&j| !self.row_value(w, j).is_finite()) {
                return PointDiagnostic::NonFiniteRow {
                    t,
                    constraint: self.row_name(w, j),
                    value: self.row_value(w, j),
                };
            }
        }
        PointDiagnostic::NonConvex {
            t,
            pivot,
            regularized: self.regularized,
            starts,
        }
    }

    /// Cholesky test of `Lag_uu` (at the last evaluation) reduced to the controls that no
    /// active box row fixes; with an active mixed row, of the whole `Lag_uu`.
    pub(super) fn reduced_positive_definite(&self, w: &mut LawWorkspace) -> Result<(), f64> {
        let r = self.r;
        let mut free = [0_usize; MAX_CONTROLS];
        let mixed = w.active.iter().any(|&j| matches!(self.rows[j], Row::Mixed { .. }));
        let mut nf = 0;
        for i in 0..r {
            let fixed = !mixed && w.active.iter().any(|&j| match self.rows[j] {
                Row::Lower { control } | Row::Upper { control } => control == i,
                Row::Mixed { .. } => false,
            });
            if !fixed {
                free[nf] = i;
                nf += 1;
            }
        }
        self.free_positive_definite(w, &free[..nf], 0.0)
    }

    /// Cholesky of `Lag_uu[F, F] + shift I` (the last evaluation) into `w.chol`.
    fn free_positive_definite(&self, w: &mut LawWorkspace, free: &[usize], shift: f64) -> Result<(), f64> {
        let (r, nf) = (self.r, free.len());
        if nf == 0 {
            return Ok(());
        }
        for (a, &i) in free.iter().enumerate() {
            for (b, &k) in free.iter().enumerate() {
                let diag = if a == b { shift } else { 0.0 };
                w.kkt[a * nf + b] = w.law_out[r + i * r + k] + diag;
            }
        }
        let LawWorkspace { kkt, chol, .. } = w;
        positive_definite(kkt, nf, chol)
    }

    /// `Lag(u)` (mixed multipliers from `w.mu_rows`).
    fn lag_value(&self, w: &mut LawWorkspace, u: &[f64]) -> f64 {
        for (&k, &ui) in self.u_at.iter().zip(u) {
            w.v[k] = ui;
        }
        for (j, row) in self.rows.iter().enumerate() {
            if let Row::Mixed { index } = row {
                w.v[self.mu_at[*index]] = w.mu_rows[j];
            }
        }
        let LawWorkspace { v, value_out, s_value, .. } = w;
        self.value_tape.eval(v, value_out, s_value);
        value_out[0]
    }

    /// The box at the last evaluation of the law tape.
    fn control_box(&self, w: &LawWorkspace) -> ControlBox {
        let ob = self.off_bounds();
        let mut b = ControlBox {
            lo: [f64::NEG_INFINITY; MAX_CONTROLS],
            hi: [f64::INFINITY; MAX_CONTROLS],
        };
        for (i, &(jl, jh)) in self.box_rows.iter().enumerate() {
            if let Some(j) = jl {
                b.lo[i] = w.law_out[ob + j];
            }
            if let Some(j) = jh {
                b.hi[i] = w.law_out[ob + j];
            }
        }
        b
    }

    /// Descent from `u` (in the box) to a local minimizer of `Lag` over the box (module
    /// documentation, step 1). Returns `Lag` there and the Cholesky test of the reduced
    /// `Lag_uu` (its smallest pivot when not positive definite).
    fn descend(&self, w: &mut LawWorkspace, u: &mut [f64], bx: &ControlBox) -> (f64, Result<(), f64>) {
        let r = self.r;
        let mut f = self.lag_value(w, u);
        let mut g = [0.0_f64; MAX_CONTROLS];
        let mut dir = [0.0_f64; MAX_CONTROLS];
        let mut trial = [0.0_f64; MAX_CONTROLS];
        let mut free = [0_usize; MAX_CONTROLS];
        let mut curvature = Err(f64::NAN);
        for _ in 0..MAX_DESCENT_ITERATIONS {
            self.eval_law(w, u);
            g[..r].copy_from_slice(&w.law_out[..r]);
            if !f.is_finite() || g[..r].iter().any(|v| !v.is_finite()) {
                return (f64::NAN, Err(f64::NAN));
            }
            // Free controls: off their bounds, or on one with the gradient pointing inside.
            let mut nf = 0;
            for i in 0..r {
                let binding = (u[i] <= bx.lo[i] && g[i] > 0.0) || (u[i] >= bx.hi[i] && g[i] < 0.0);
                if !binding {
                    free[nf] = i;
                    nf += 1;
                }
            }
            let free = &free[..nf];
            if nf == 0 {
                // A vertex with the gradient pointing out of the box: a KKT point.
                return (f, Ok(()));
            }
            // Modified Cholesky: Lag_uu[F, F] + tau I positive definite (N&W Alg. 3.3).
            curvature = self.free_positive_definite(w, free, 0.0);
            let mut tau = 0.0;
            if curvature.is_err() {
                let dmax = free.iter().fold(0.0_f64, |m, &i| m.max(w.law_out[r + i * r + i].abs()));
                let dmin = free.iter().fold(f64::INFINITY, |m, &i| m.min(w.law_out[r + i * r + i]));
                let beta = SHIFT_MIN_REL * dmax.max(g[..r].iter().fold(0.0_f64, |m, v| m.max(v.abs()))).max(f64::MIN_POSITIVE);
                tau = if dmin > 0.0 { beta } else { beta - dmin };
                while self.free_positive_definite(w, free, tau).is_err() {
                    tau *= 2.0;
                    if !tau.is_finite() {
                        return (f, curvature);
                    }
                }
            }
            for (a, &i) in free.iter().enumerate() {
                trial[a] = -g[i];
            }
            cholesky_solve(&w.chol, nf, &mut trial[..nf]);
            dir[..r].fill(0.0);
            for (a, &i) in free.iter().enumerate() {
                dir[i] = trial[a];
            }
            // Backtracking along the projection arc P(u + alpha d) (Armijo on Lag), from a
            // step at most MAX_TRIG_STEP long in the unbounded trigonometric controls.
            let trig_step = (0..r)
                .filter(|&i| self.trig[i] && !(bx.lo[i].is_finite() && bx.hi[i].is_finite()))
                .fold(0.0_f64, |m, i| m.max(dir[i].abs()));
            let mut alpha = if trig_step > MAX_TRIG_STEP { MAX_TRIG_STEP / trig_step } else { 1.0 };
            let mut accepted = None;
            for _ in 0..MAX_BACKTRACKS {
                for i in 0..r {
                    trial[i] = u[i] + alpha * dir[i];
                }
                bx.project(&mut trial[..r]);
                let decrease: f64 = (0..r).map(|i| g[i] * (trial[i] - u[i])).sum();
                let ft = self.lag_value(w, &trial[..r]);
                if ft.is_finite() && decrease <= 0.0 && ft <= f + ARMIJO_C1 * decrease {
                    accepted = Some(ft);
                    break;
                }
                alpha *= 0.5;
            }
            let Some(ft) = accepted else {
                // No decrease left at rounding level: a stationary point of the box problem.
                self.eval_law(w, u);
                return (f, curvature);
            };
            let mut step = 0.0_f64;
            let mut size = 0.0_f64;
            for i in 0..r {
                step = step.max((trial[i] - u[i]).abs());
                size = size.max(trial[i].abs());
            }
            u.copy_from_slice(&trial[..r]);
            f = ft;
            if tau == 0.0 && step <= DESCENT_TOL * (1.0 + size) {
                self.eval_law(w, u);
                return (f, curvature);
            }
        }
        self.eval_law(w, u);
        (f, curvature)
    }

    /// The starts of the global check (module documentation, step 2): the points of a grid
    /// over the box (one period centred on `u` for an unbounded trigonometric control) that
    /// are discrete local minima of `Lag` (no axis neighbour lower), lowest first, at most
    /// [`MAX_EXTRA_DESCENTS`], leaving out those within one grid spacing of the local
    /// minimizer `u` (its own basin). Returns how many were written into `out`.
    fn grid_starts(&self, w: &mut LawWorkspace, u: &[f64], bx: &ControlBox, out: &mut [Start; MAX_EXTRA_DESCENTS]) -> usize {
        let r = self.r;
        let bounded = |i: usize| bx.lo[i].is_finite() && bx.hi[i].is_finite() && bx.hi[i] > bx.lo[i];
        let sampled = |i: usize| bounded(i) || self.trig[i];
        let d = (0..r).filter(|&i| sampled(i)).count();
        if d == 0 {
            return 0;
        }
        // Largest k with k^d <= MAX_SAMPLES.
        let mut k = 1_usize;
        while k < MAX_SAMPLES_PER_CONTROL && (k + 1).checked_pow(d as u32).is_some_and(|n| n <= MAX_SAMPLES) {
            k += 1;
        }
        if k < 2 {
            return 0;
        }
        let spacing = |i: usize| {
            if bounded(i) {
                (bx.hi[i] - bx.lo[i]) / (k - 1) as f64
            } else {
                std::f64::consts::TAU / k as f64
            }
        };
        let point_at = |index: usize, point: &mut [f64; MAX_CONTROLS]| {
            let mut rest = index;
            for i in 0..r {
                point[i] = if sampled(i) {
                    let q = rest % k;
                    rest /= k;
                    if bounded(i) {
                        bx.lo[i] + spacing(i) * q as f64
                    } else {
                        u[i] + std::f64::consts::TAU * (q as f64 / k as f64 - 0.5)
                    }
                } else {
                    u[i]
                };
            }
            bx.project(&mut point[..r]);
        };
        let n = k.pow(d as u32);
        let mut values = [f64::NAN; MAX_SAMPLES];
        let mut point = [0.0_f64; MAX_CONTROLS];
        for (index, v) in values.iter_mut().enumerate().take(n) {
            point_at(index, &mut point);
            *v = self.lag_value(w, &point[..r]);
        }
        let mut count = 0;
        for index in 0..n {
            let v = values[index];
            if !v.is_finite() {
                continue;
            }
            // A discrete local minimum: no axis neighbour lower (ties: the lower index wins).
            let mut stride = 1;
            let mut minimum = true;
            for _ in 0..d {
                let q = (index / stride) % k;
                let lower = |m: usize| values[m] < v || (values[m] == v && m < index);
                if (q > 0 && lower(index - stride)) || (q + 1 < k && lower(index + stride)) {
                    minimum = false;
                    break;
                }
                stride *= k;
            }
            if !minimum {
                continue;
            }
            point_at(index, &mut point);
            if (0..r).all(|i| !sampled(i) || (point[i] - u[i]).abs() <= spacing(i)) {
                continue;
            }
            // Insert sorted by value, keeping the lowest MAX_EXTRA_DESCENTS.
            let mut pos = count;
            while pos > 0 && out[pos - 1].0 > v {
                pos -= 1;
            }
            if pos < MAX_EXTRA_DESCENTS {
                let last = count.min(MAX_EXTRA_DESCENTS - 1);
                for m in (pos..last).rev() {
                    out[m + 1] = out[m];
                }
                out[pos] = (v, point);
                count = (count + 1).min(MAX_EXTRA_DESCENTS);
            }
        }
        count
    }

    /// Whether `a` and `b` differ only by whole periods `2 pi k` in the unbounded
    /// trigonometric controls ([`SAME_POINT_REL`]): the same control direction, so the warm
    /// start's representative is kept (the control stays continuous in t; a non-periodic
    /// term such as a regularization `eps u^2` prefers one image by `O(eps)` only).
    fn same_modulo_period(&self, a: &[f64], b: &[f64], bx: &ControlBox) -> bool {
        (0..self.r).all(|i| {
            let tol = SAME_POINT_REL * (1.0 + a[i].abs().max(b[i].abs()));
            let mut d = b[i] - a[i];
            if self.trig[i] && !(bx.lo[i].is_finite() && bx.hi[i].is_finite()) {
                d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
            }
            d.abs() <= tol
        })
    }

    /// The globalized start of a solve (module documentation): the global minimizer of
    /// `Lag` over the box into `w.u_prev`, its binding bounds (and the warm start's mixed
    /// rows) into `w.active`. Mixed multipliers are set to 0.
    ///
    /// # Errors
    /// [`PointDiagnostic::NonConvex`] when no descent ends where the reduced `Lag_uu` is
    /// positive definite.
    pub(super) fn global_start(&self, w: &mut LawWorkspace, t: f64) -> Result<(), PointDiagnostic> {
        let r = self.r;
        w.mu_rows.fill(0.0);
        let mut ua = [0.0_f64; MAX_CONTROLS];
        ua[..r].copy_from_slice(&w.u_prev);
        self.eval_law(w, &ua[..r]);
        let bx = self.control_box(w);
        for (i, ui) in ua[..r].iter_mut().enumerate() {
            if !ui.is_finite() {
                *ui = if bx.lo[i].is_finite() && bx.hi[i].is_finite() { 0.5 * (bx.lo[i] + bx.hi[i]) } else { 0.0 };
            }
        }
        bx.project(&mut ua[..r]);
        let (fa, ca) = self.descend(w, &mut ua[..r], &bx);
        let mut starts = 1;
        let mut chosen = (fa, ca, ua);
        let mut grid = [(0.0, [0.0; MAX_CONTROLS]); MAX_EXTRA_DESCENTS];
        let count = self.grid_starts(w, &ua[..r], &bx, &mut grid);
        for &(_, start) in &grid[..count] {
            let mut ub = start;
            let (fb, cb) = self.descend(w, &mut ub[..r], &bx);
            starts += 1;
            let (fc, cc, _) = chosen;
            let tie = TIE_REL * (1.0 + fc.abs());
            let lower = !fc.is_finite() || fb < fc - tie;
            if cb.is_ok() && (cc.is_err() || (lower && !self.same_modulo_period(&ua[..r], &ub[..r], &bx))) {
                chosen = (fb, cb, ub);
            }
        }
        let (_, curvature, u) = chosen;
        if let Err(pivot) = curvature {
            return Err(self.non_convex(w, t, pivot, starts));
        }
        w.u_prev.copy_from_slice(&u[..r]);
        self.eval_law(w, &u[..r]);
        w.active.retain(|&j| matches!(self.rows[j], Row::Mixed { .. }));
        for (i, &(jl, jh)) in self.box_rows.iter().enumerate() {
            let g = w.law_out[i];
            if let Some(j) = jl.filter(|_| u[i] <= bx.lo[i] && g > 0.0) {
                w.active.push(j);
            }
            if let Some(j) = jh.filter(|_| u[i] >= bx.hi[i] && g < 0.0) {
                w.active.push(j);
            }
        }
        Ok(())
    }
}

/// Points per control of the certificate's grid (`CHECK_SAMPLES_PER_CONTROL^d` points, at
/// most [`CHECK_SAMPLES`]).
const CHECK_SAMPLES_PER_CONTROL: usize = 33;
/// Most points of the certificate's grid (one `H` evaluation each; four times the solve's
/// global check, which runs at every collocation point of every iteration).
const CHECK_SAMPLES: usize = 256;
/// Half-width of the certificate's grid for an unbounded control that enters other than
/// through sin/cos, in units of `1 + |u*|`.
const CHECK_UNBOUNDED_SPAN: f64 = 10.0;

/// How far the law's minimizer may exceed an active hard mixed row (its rounding: the
/// active-set Newton meets the row to about `1e-15` of its terms).
const MINIMIZER_ROW_SLACK: f64 = 1e-9;

/// The sampled minimum condition at one solved point ([`ControlLaw::minimum_gap`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumGap {
    /// The minimized function at the law's minimizer `u*`: `H`, plus `max(h, 0)^2 / (2 rho)`
    /// for each soft mixed row.
    pub at_minimizer: f64,
    /// Its smallest value over the feasible grid points (hard mixed rows `h <= 0`).
    pub sampled: f64,
    /// The grid point of `sampled`.
    pub u: [f64; MAX_CONTROLS],
}

impl ControlLaw {
    /// `H(u) + sum_soft max(h_j(u), 0)^2 / (2 rho_j)` at `u`, or `None` where a hard mixed
    /// row exceeds `slack` or a value is not finite (evaluates the law tape at `u`).
    fn penalized_value(&self, w: &mut LawWorkspace, u: &[f64], slack: f64) -> Option<f64> {
        self.eval_law(w, u);
        let mut extra = 0.0;
        for j in 0..self.rows.len() {
            if !matches!(self.rows[j], Row::Mixed { .. }) {
                continue;
            }
            let (h, rho) = (self.row_value(w, j), self.softness(w, j));
            if !h.is_finite() {
                return None;
            }
            if rho > 0.0 {
                extra += h.max(0.0).powi(2) / (2.0 * rho);
            } else if h > slack {
                return None;
            }
        }
        let f = self.lag_value(w, u) + extra;
        f.is_finite().then_some(f)
    }

    /// The minimum condition at the point of the last successful [`ControlLaw::solve`] in
    /// `w`, checked against a grid over the control set: `H` (mixed multipliers 0) at `u*`
    /// and its smallest value over the grid points where the hard mixed rows hold (soft rows
    /// by their penalty). The grid spans the box, one period centred on `u*` for an unbounded
    /// control inside sin/cos, and `u* +- 10 (1 + |u*|)` for another unbounded control. A
    /// feasible point below `u*` shows that `u*` is not the global minimizer (a point of a
    /// grid cannot show the converse). `None` without controls or where `H(u*)` is not
    /// finite. Leaves `w` evaluated at `u*` with its multipliers.
    pub fn minimum_gap(&self, w: &mut LawWorkspace) -> Option<MinimumGap> {
        let r = self.r;
        if r == 0 {
            return None;
        }
        let mut ustar = [0.0_f64; MAX_CONTROLS];
        for (i, v) in self.controls(w).enumerate() {
            ustar[i] = v;
        }
        let saved = w.mu_rows.clone();
        w.mu_rows.fill(0.0);
        let out = self.sampled_minimum(w, &ustar[..r]);
        w.mu_rows.copy_from_slice(&saved);
        self.eval_law(w, &ustar[..r]);
        out
    }

    /// [`ControlLaw::minimum_gap`] with the mixed multipliers already 0.
    fn sampled_minimum(&self, w: &mut LawWorkspace, ustar: &[f64]) -> Option<MinimumGap> {
        let r = self.r;
        // The law's minimizer meets an active hard row to rounding; grid points must meet
        // them exactly (a slack times a large multiplier would lower H).
        let at = self.penalized_value(w, ustar, MINIMIZER_ROW_SLACK)?;
        let bx = self.control_box(w);
        let bounded = |i: usize| bx.lo[i].is_finite() && bx.hi[i].is_finite() && bx.hi[i] > bx.lo[i];
        let fixed = |i: usize| bx.lo[i].is_finite() && bx.hi[i].is_finite() && bx.hi[i] <= bx.lo[i];
        let d = (0..r).filter(|&i| !fixed(i)).count();
        let mut k = 2_usize;
        while k < CHECK_SAMPLES_PER_CONTROL && (k + 1).checked_pow(d as u32).is_some_and(|n| n <= CHECK_SAMPLES) {
            k += 1;
        }
        let span = |i: usize| -> (f64, f64) {
            if bounded(i) {
                (bx.lo[i], bx.hi[i])
            } else if self.trig[i] {
                ((ustar[i] - std::f64::consts::PI).max(bx.lo[i]), (ustar[i] + std::f64::consts::PI).min(bx.hi[i]))
            } else {
                let h = CHECK_UNBOUNDED_SPAN * (1.0 + ustar[i].abs());
                ((ustar[i] - h).max(bx.lo[i]), (ustar[i] + h).min(bx.hi[i]))
            }
        };
        let mut best = MinimumGap {
            at_minimizer: at,
            sampled: at,
            u: [0.0; MAX_CONTROLS],
        };
        best.u[..r].copy_from_slice(ustar);
        let n = k.pow(d as u32);
        let mut point = [0.0_f64; MAX_CONTROLS];
        for index in 0..n {
            let mut rest = index;
            for (i, pi) in point.iter_mut().enumerate().take(r) {
                *pi = if fixed(i) {
                    bx.lo[i]
                } else {
                    let q = rest % k;
                    rest /= k;
                    let (a, b) = span(i);
                    a + (b - a) * q as f64 / (k - 1) as f64
                };
            }
            // H alone first (the value tape; the penalty only adds): most points stop here.
            let h = self.lag_value(w, &point[..r]);
            // (a NaN value is no lower point)
            if h.partial_cmp(&best.sampled) != Some(std::cmp::Ordering::Less) {
                continue;
            }
            if let Some(f) = self.penalized_value(w, &point[..r], 0.0) {
                if f < best.sampled {
                    best.sampled = f;
                    best.u[..r].copy_from_slice(&point[..r]);
                }
            }
        }
        Some(best)
    }
}
