//! Lobatto IIIA (Simpson) collocation: residuals and their analytic Jacobian blocks.
//!
//! On an interval `[t_k, t_{k+1}]`, `h = t_{k+1} - t_k`, with `f_k = F(t_k, y_k, p)`:
//!
//! ```text
//!   y_m   = (y_k + y_{k+1}) / 2 - h/8 (f_{k+1} - f_k),     f_m = F(t_k + h/2, y_m, p)
//!   Phi_i = y_{k+1} - y_k - h/6 (f_k + 4 f_m + f_{k+1})
//! ```
//!
//! (the 3-stage Lobatto IIIA method; `y_m` is the value of the cubic Hermite interpolant at
//! the midpoint; Kierzenka and Shampine 2001, sec. 2). With `J = dF/dy`, `K = dF/dp` at the
//! nodes and `J_m`, `K_m` at the midpoint, the chain rule through `y_m` gives
//!
//! ```text
//!   dPhi/dy_k     = -I - h/6 J_k     - h/3 J_m - h^2/12 J_m J_k
//!   dPhi/dy_{k+1} =  I - h/6 J_{k+1} - h/3 J_m + h^2/12 J_m J_{k+1}
//!   dPhi/dp       = -h/6 (K_k + 4 K_m + K_{k+1}) + h^2/12 J_m (K_{k+1} - K_k)
//! ```
//!
//! These are the blocks `A_i`, `B_i`, `C_i` of [`crate::bvp::abd::AbdMatrix`].

use super::abd::{max_abs, AbdFactor, AbdMatrix, BcBlocks, BlockSource, IntervalRows, SingularMatrix};
use super::kernels::{axpy, have_fma, matmul};
use super::mesh::{KnownValues, Mesh};
use super::{BvpProblem, EvalSource};

/// A non-finite model value: where and in which function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFiniteAt {
    /// Time of the evaluation (`a` for the boundary conditions).
    pub t: f64,
    /// Index of the first non-finite entry of the value written.
    pub component: usize,
    /// The model function that wrote it.
    pub source: EvalSource,
}

/// Work counters filled by the evaluation routines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Calls of `BvpProblem::rhs`.
    pub rhs: usize,
    /// Calls of `BvpProblem::rhs_jac` that returned `true`.
    pub rhs_jac: usize,
    /// Calls of `BvpProblem::bc`.
    pub bc: usize,
}

/// Returns the first non-finite entry of `v` as `Err`.
fn check(v: &[f64], t: f64, source: EvalSource) -> Result<(), NonFiniteAt> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(component) => Err(NonFiniteAt { t, component, source }),
    }
}

/// The model evaluated on a mesh at an iterate `x = [y_0, ..., y_{M-1}, p]`.
#[derive(Debug, Clone, Default)]
pub struct Collocation {
    /// `f_k` at the nodes, node-major (`M n`).
    pub f: Vec<f64>,
    /// `y_m` per interval (`(M - R) n`).
    pub y_mid: Vec<f64>,
    /// `f_m` per interval.
    pub f_mid: Vec<f64>,
    /// Residual in the global row order: `Phi_i` interval by interval, then `bc` (`n_bc`).
    pub res: Vec<f64>,
    /// `ya[r] = y(tau_r^+)` gathered from the iterate, region-major (`R n`).
    pub ya: Vec<f64>,
    /// `yb[r] = y(tau_{r+1}^-)` gathered from the iterate, region-major (`R n`).
    pub yb: Vec<f64>,
}

impl Collocation {
    /// Evaluates `f`, `y_m`, `f_m`, `Phi` and `bc` at `x`.
    pub fn evaluate(
        &mut self,
        problem: &dyn BvpProblem,
        mesh: &Mesh,
        x: &[f64],
        cnt: &mut Counters,
    ) -> Result<(), NonFiniteAt> {
        self.evaluate_reusing(problem, mesh, x, None, cnt)
    }

    /// [`Collocation::evaluate`], taking the model values in `known` (which must be the
    /// model's values at `x` on `mesh`, see [`crate::bvp::mesh::carry_over`]) instead of
    /// calling the model again.
    pub fn evaluate_reusing(
        &mut self,
        problem: &dyn BvpProblem,
        mesh: &Mesh,
        x: &[f64],
        known: Option<&KnownValues>,
        cnt: &mut Counters,
    ) -> Result<(), NonFiniteAt> {
        let n = problem.n_states();
        let mm = mesh.n_nodes();
        let rr = mesh.n_regions();
        let n_int = mm - rr;
        let p = &x[mm * n..];
        // NaN-filled, so that a failed evaluation leaves no values of an earlier iterate.
        for (v, len) in [
            (&mut self.f, mm * n),
            (&mut self.y_mid, n_int * n),
            (&mut self.f_mid, n_int * n),
            (&mut self.res, n_int * n + n * rr + p.len()),
        ] {
            v.clear();
            v.resize(len, f64::NAN);
        }
        for r in 0..rr {
            for k in mesh.region_start[r]..mesh.region_start[r + 1] {
                let fk = &mut self.f[k * n..(k + 1) * n];
                if let Some(kv) = known.filter(|kv| kv.node_known[k]) {
                    fk.copy_from_slice(&kv.f[k * n..(k + 1) * n]);
                    continue;
                }
                problem.rhs(mesh.t[k], r, &x[k * n..(k + 1) * n], p, fk);
                cnt.rhs += 1;
                check(fk, mesh.t[k], EvalSource::Rhs)?;
            }
        }
        for (i, k, r) in mesh.intervals() {
            let h = mesh.t[k + 1] - mesh.t[k];
            let (y0, y1) = (&x[k * n..(k + 1) * n], &x[(k + 1) * n..(k + 2) * n]);
            let (f0, f1) = (&self.f[k * n..(k + 1) * n], &self.f[(k + 1) * n..(k + 2) * n]);
            let ym = &mut self.y_mid[i * n..(i + 1) * n];
            for j in 0..n {
                ym[j] = 0.5 * (y0[j] + y1[j]) - h / 8.0 * (f1[j] - f0[j]);
            }
            let tm = mesh.t[k] + 0.5 * h;
            let fm = &mut self.f_mid[i * n..(i + 1) * n];
            if let Some(kv) = known.filter(|kv| kv.mid_known[i]) {
                fm.copy_from_slice(&kv.f_mid[i * n..(i + 1) * n]);
            } else {
                problem.rhs(tm, r, ym, p, fm);
                cnt.rhs += 1;
                check(fm, tm, EvalSource::Rhs)?;
            }
            let phi = &mut self.res[i * n..(i + 1) * n];
            for j in 0..n {
                phi[j] = y1[j] - y0[j] - h / 6.0 * (f0[j] + 4.0 * fm[j] + f1[j]);
            }
        }
        gather_ends(mesh, n, x, &mut self.ya, &mut self.yb);
        let bc = &mut self.res[n_int * n..];
        problem.bc(&self.ya, &self.yb, p, bc);
        cnt.bc += 1;
        check(bc, mesh.t[0], EvalSource::Bc)?;
        Ok(())
    }
}

/// `ya[r] = y_{s_r}`, `yb[r] = y_{e_r}` (first and last node of each region).
pub fn gather_ends(mesh: &Mesh, n: usize, x: &[f64], ya: &mut Vec<f64>, yb: &mut Vec<f64>) {
    let rr = mesh.n_regions();
    ya.resize(rr * n, 0.0);
    yb.resize(rr * n, 0.0);
    for r in 0..rr {
        let (s, e) = (mesh.region_start[r], mesh.region_start[r + 1] - 1);
        ya[r * n..(r + 1) * n].copy_from_slice(&x[s * n..(s + 1) * n]);
        yb[r * n..(r + 1) * n].copy_from_slice(&x[e * n..(e + 1) * n]);
    }
}

/// `dF/dy` (`n x n`) and `dF/dp` (`n x n_p`) at one point, analytic when the problem
/// provides them, else forward differences `(F(y + d e_j) - F(y)) / d`,
/// `d = fd_step * max(1, |y_j|)`; `f0 = F(t, y, p)` is given.
#[allow(clippy::too_many_arguments)]
pub fn rhs_jacobian(
    problem: &dyn BvpProblem,
    t: f64,
    region: usize,
    y: &[f64],
    p: &[f64],
    f0: &[f64],
    fd_step: f64,
    dfdy: &mut [f64],
    dfdp: &mut [f64],
    scratch: &mut Vec<f64>,
    cnt: &mut Counters,
) -> Result<(), NonFiniteAt> {
    let (n, np) = (y.len(), p.len());
    if problem.rhs_jac(t, region, y, p, dfdy, dfdp) {
        cnt.rhs_jac += 1;
    } else {
        scratch.resize(2 * n + np, 0.0);
        let (fp, rest) = scratch.split_at_mut(n);
        let (yp, pp) = rest.split_at_mut(n);
        yp.copy_from_slice(y);
        pp.copy_from_slice(p);
        for j in 0..n {
            let d = fd_step * y[j].abs().max(1.0);
            yp[j] = y[j] + d;
            let d = yp[j] - y[j]; // exactly representable step
            problem.rhs(t, region, yp, p, fp);
            cnt.rhs += 1;
            for i in 0..n {
                dfdy[i * n + j] = (fp[i] - f0[i]) / d;
            }
            yp[j] = y[j];
        }
        for k in 0..np {
            let d = fd_step * p[k].abs().max(1.0);
            pp[k] = p[k] + d;
            let d = pp[k] - p[k];
            problem.rhs(t, region, y, pp, fp);
            cnt.rhs += 1;
            for i in 0..n {
                dfdp[i * np + k] = (fp[i] - f0[i]) / d;
            }
            pp[k] = p[k];
        }
    }
    check(dfdy, t, EvalSource::RhsJacobian).map_err(|e| NonFiniteAt { component: e.component / n.max(1), ..e })?;
    check(dfdp, t, EvalSource::RhsJacobian).map_err(|e| NonFiniteAt { component: e.component / np.max(1), ..e })?;
    Ok(())
}

/// `d bc / d(ya, yb, p)` into `da`, `db`, `dp` (layout of [`AbdMatrix`]'s `bc_ya`,
/// `bc_yb`, `bc_p`; zeroed by the caller), analytic or by forward
/// differences (step as in [`rhs_jacobian`]); `bc0 = bc(ya, yb, p)` is given.
#[allow(clippy::too_many_arguments)]
pub fn bc_jacobian(
    problem: &dyn BvpProblem,
    ya: &[f64],
    yb: &[f64],
    p: &[f64],
    bc0: &[f64],
    fd_step: f64,
    t_a: f64,
    (da, db, dp): (&mut [f64], &mut [f64], &mut [f64]),
    cnt: &mut Counters,
) -> Result<(), NonFiniteAt> {
    let nb = bc0.len();
    let w = ya.len();
    let np = p.len();
    if !problem.bc_jac(ya, yb, p, da, db, dp) {
        let mut r = vec![0.0; nb];
        let mut yap = ya.to_vec();
        let mut ybp = yb.to_vec();
        let mut pp = p.to_vec();
        for j in 0..w {
            let d = fd_step * ya[j].abs().max(1.0);
            yap[j] = ya[j] + d;
            let d = yap[j] - ya[j];
            problem.bc(&yap, yb, p, &mut r);
            cnt.bc += 1;
            for m in 0..nb {
                da[m * w + j] = (r[m] - bc0[m]) / d;
            }
            yap[j] = ya[j];
            let d = fd_step * yb[j].abs().max(1.0);
            ybp[j] = yb[j] + d;
            let d = ybp[j] - yb[j];
            problem.bc(ya, &ybp, p, &mut r);
            cnt.bc += 1;
            for m in 0..nb {
                db[m * w + j] = (r[m] - bc0[m]) / d;
            }
            ybp[j] = yb[j];
        }
        for k in 0..np {
            let d = fd_step * p[k].abs().max(1.0);
            pp[k] = p[k] + d;
            let d = pp[k] - p[k];
            problem.bc(ya, yb, &pp, &mut r);
            cnt.bc += 1;
            for m in 0..nb {
                dp[m * np + k] = (r[m] - bc0[m]) / d;
            }
            pp[k] = p[k];
        }
    }
    for v in [&*da, &*db] {
        check(v, t_a, EvalSource::BcJacobian).map_err(|e| NonFiniteAt { component: e.component / w.max(1), ..e })?;
    }
    check(dp, t_a, EvalSource::BcJacobian).map_err(|e| NonFiniteAt { component: e.component / np.max(1), ..e })?;
    Ok(())
}

/// Reusable storage of [`assemble_jacobian`] (node Jacobians, finite-difference scratch).
#[derive(Debug, Clone, Default)]
pub struct JacobianWork {
    jn: Vec<f64>,
    kn: Vec<f64>,
    scratch: Vec<f64>,
    /// `J_m`, `K_m`, `K_{k+1} - K_k`, `J_m (K_{k+1} - K_k)` of one interval.
    mid: Vec<f64>,
}

impl JacobianWork {
    /// The first-order rounding scale of `F` at every node from the node Jacobians of the
    /// last assembly: `s_k,i = sum_j |dF_i/dy_j| |y_k,j| + sum_q |dF_i/dp_q| |p_q|`, so that
    /// rounding `y` and `p` to working precision moves `F_i` by up to `eps s_k,i` (the
    /// componentwise condition of evaluating `F`; Higham, "Accuracy and Stability of
    /// Numerical Algorithms", 2002, sec. 1.6). `x` is the assembled iterate; `out` gets
    /// `M n` values, or is left empty when no Jacobian of this mesh is stored.
    pub fn rounding_scale(&self, n: usize, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let nn = n * n;
        if n == 0 || !self.jn.len().is_multiple_of(nn) {
            return;
        }
        let mm = self.jn.len() / nn;
        if x.len() < mm * n {
            return;
        }
        let p = &x[mm * n..];
        let np = p.len();
        if self.kn.len() != mm * n * np {
            return;
        }
        out.reserve(mm * n);
        for k in 0..mm {
            let y = &x[k * n..(k + 1) * n];
            for i in 0..n {
                let row = &self.jn[k * nn + i * n..k * nn + (i + 1) * n];
                let mut s: f64 = row.iter().zip(y).map(|(a, b)| (a * b).abs()).sum();
                let krow = &self.kn[(k * n + i) * np..(k * n + i + 1) * np];
                s += krow.iter().zip(p).map(|(a, b)| (a * b).abs()).sum::<f64>();
                out.push(s);
            }
        }
    }
}

/// The node Jacobians `J_k = dF/dy (t_k, y_k, p)` and `K_k = dF/dp (t_k, y_k, p)` of every
/// node, region by region, into `work.jn` (`M n^2`) and `work.kn` (`M n n_p`); analytic, or by
/// finite differences of step `fd_step` (see [`rhs_jacobian`]). `x` holds the nodes' states
/// then the parameters; `col.f` the model values at the nodes.
fn node_jacobians(
    problem: &dyn BvpProblem,
    mesh: &Mesh,
    x: &[f64],
    col: &Collocation,
    fd_step: f64,
    work: &mut JacobianWork,
    cnt: &mut Counters,
) -> Result<(), NonFiniteAt> {
    let n = problem.n_states();
    let mm = mesh.n_nodes();
    let p = &x[mm * n..];
    let (nn, nnp) = (n * n, n * p.len());
    let JacobianWork { jn, kn, scratch, .. } = work;
    jn.resize(mm * nn, 0.0);
    kn.resize(mm * nnp, 0.0);
    for r in 0..mesh.n_regions() {
        for k in mesh.region_start[r]..mesh.region_start[r + 1] {
            rhs_jacobian(
                problem,
                mesh.t[k],
                r,
                &x[k * n..(k + 1) * n],
                p,
                &col.f[k * n..(k + 1) * n],
                fd_step,
                &mut jn[k * nn..(k + 1) * nn],
                &mut kn[k * nnp..(k + 1) * nnp],
                scratch,
                cnt,
            )?;
        }
    }
    Ok(())
}

/// Assembles the Newton matrix at the iterate `x` whose model values `col` were computed by
/// [`Collocation::evaluate`] (formulas in the module documentation).
#[allow(clippy::too_many_arguments)]
pub fn assemble_jacobian(
    problem: &dyn BvpProblem,
    mesh: &Mesh,
    x: &[f64],
    col: &Collocation,
    fd_step: f64,
    mat: &mut AbdMatrix,
    work: &mut JacobianWork,
    cnt: &mut Counters,
) -> Result<(), NonFiniteAt> {
    let n = problem.n_states();
    let mm = mesh.n_nodes();
    let np = x.len() - mm * n;
    let p = &x[mm * n..];
    let (nn, nnp) = (n * n, n * np);
    node_jacobians(problem, mesh, x, col, fd_step, work, cnt)?;
    let JacobianWork { jn, kn, scratch, .. } = work;
    let mut jm = vec![0.0; nn];
    let mut km = vec![0.0; nnp];
    let mut prod = vec![0.0; nnp];
    let mut dk = vec![0.0; nnp];
    for (i, k, r) in mesh.intervals() {
        let h = mesh.t[k + 1] - mesh.t[k];
        let tm = mesh.t[k] + 0.5 * h;
        rhs_jacobian(
            problem,
            tm,
            r,
            &col.y_mid[i * n..(i + 1) * n],
            p,
            &col.f_mid[i * n..(i + 1) * n],
            fd_step,
            &mut jm,
            &mut km,
            scratch,
            cnt,
        )?;
        let (j0, j1) = (&jn[k * nn..(k + 1) * nn], &jn[(k + 1) * nn..(k + 2) * nn]);
        node_blocks(n, h, &jm, j0, j1, &mut mat.a[i * nn..(i + 1) * nn], &mut mat.b[i * nn..(i + 1) * nn]);
        if np > 0 {
            // C = -h/6 (K_k + 4 K_m + K_{k+1}) + h^2/12 J_m (K_{k+1} - K_k)
            let (k0, k1) = (&kn[k * nnp..(k + 1) * nnp], &kn[(k + 1) * nnp..(k + 2) * nnp]);
            for e in 0..nnp {
                dk[e] = k1[e] - k0[e];
            }
            matmul(&jm, &dk, n, np, &mut prod);
            let (h6, h12) = (h / 6.0, h * h / 12.0);
            let c = &mut mat.c[i * nnp..(i + 1) * nnp];
            for e in 0..nnp {
                c[e] = -h6 * (k0[e] + 4.0 * km[e] + k1[e]) + h12 * prod[e];
            }
        }
    }
    let n_int = mm - mesh.n_regions();
    let bc = (&mut mat.bc_ya[..], &mut mat.bc_yb[..], &mut mat.bc_p[..]);
    bc_jacobian(problem, &col.ya, &col.yb, p, &col.res[n_int * n..], fd_step, mesh.t[0], bc, cnt)
}

/// The node blocks of one interval (module documentation), row by row without forming the
/// products separately:
///
/// ```text
///   A = -I - h/6 J_k     - h/3 J_m - h^2/12 J_m J_k
///   B =  I - h/6 J_{k+1} - h/3 J_m + h^2/12 J_m J_{k+1}
/// ```
///
/// Row `r` of both products is `sum_l (J_m)_rl (row l of J_k | J_{k+1})`, accumulated over
/// the nonzero `(J_m)_rl` only (Jacobians of ODE systems are often sparse: `[0 I; K 0]` for
/// second-order systems). Dispatches at run time to an AVX2+FMA build.
fn node_blocks(n: usize, h: f64, jm: &[f64], j0: &[f64], j1: &[f64], a: &mut [f64], b: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if n >= 4 && have_fma() {
            // SAFETY: the features enabled on `node_blocks_fma` were detected at run time.
            return unsafe { node_blocks_fma(n, h, jm, j0, j1, a, b) };
        }
    }
    node_blocks_impl::<false>(n, h, jm, j0, j1, a, b);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn node_blocks_fma(n: usize, h: f64, jm: &[f64], j0: &[f64], j1: &[f64], a: &mut [f64], b: &mut [f64]) {
    node_blocks_impl::<true>(n, h, jm, j0, j1, a, b);
}

#[inline(always)]
fn node_blocks_impl<const FMA: bool>(
    n: usize,
    h: f64,
    jm: &[f64],
    j0: &[f64],
    j1: &[f64],
    a: &mut [f64],
    b: &mut [f64],
) {
    for r in 0..n {
        let row = r * n..(r + 1) * n;
        node_block_row::<FMA>(n, h, r, jm, j0, j1, &mut a[row.clone()], &mut b[row]);
    }
}

/// Largest `n` for which [`node_block_row`] lists a row's nonzeros on the stack.
const NZ_LIST: usize = 64;

/// Row `r` of both node blocks (see [`node_blocks`]) into `ar`, `br` (`n` each).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn node_block_row<const FMA: bool>(
    n: usize,
    h: f64,
    r: usize,
    jm: &[f64],
    j0: &[f64],
    j1: &[f64],
    ar: &mut [f64],
    br: &mut [f64],
) {
    let (h6, h3, h12) = (h / 6.0, h / 3.0, h * h / 12.0);
    let row = r * n..(r + 1) * n;
    let mr = &jm[row.clone()];
    for ((ae, be), ((&x0, &x1), &xm)) in
        ar.iter_mut().zip(br.iter_mut()).zip(j0[row.clone()].iter().zip(&j1[row]).zip(mr))
    {
        *ae = -h6 * x0 - h3 * xm;
        *be = -h6 * x1 - h3 * xm;
    }
    let mut add = |l: usize, ml: f64| {
        axpy::<FMA>(ar, &j0[l * n..(l + 1) * n], -h12 * ml);
        axpy::<FMA>(br, &j1[l * n..(l + 1) * n], h12 * ml);
    };
    if n <= NZ_LIST {
        // The nonzeros of the row first, without branches (a test per entry mispredicts on
        // sparse Jacobians), then their updates in the same order.
        let mut idx = [0u16; NZ_LIST];
        let mut cnt = 0;
        for (l, &ml) in mr.iter().enumerate() {
            idx[cnt] = l as u16;
            cnt += usize::from(ml != 0.0);
        }
        for &l in &idx[..cnt] {
            add(usize::from(l), mr[usize::from(l)]);
        }
    } else {
        for (l, &ml) in mr.iter().enumerate() {
            if ml != 0.0 {
                add(l, ml);
            }
        }
    }
    ar[r] -= 1.0;
    br[r] += 1.0;
}

/// The block row `[A_i | B_i | C_i]` of one interval straight into the factorization's
/// working rows; returns the largest magnitude written. `prod` is `J_m (K_{k+1} - K_k)`.
#[allow(clippy::too_many_arguments)]
fn interval_rows(
    n: usize,
    h: f64,
    jm: &[f64],
    j0: &[f64],
    j1: &[f64],
    cblk: (&[f64], &[f64], &[f64], &[f64]),
    rows: &mut IntervalRows<'_>,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if n >= 4 && have_fma() {
            // SAFETY: the features enabled on `interval_rows_fma` were detected at run time.
            return unsafe { interval_rows_fma(n, h, jm, j0, j1, cblk, rows) };
        }
    }
    interval_rows_impl::<false>(n, h, jm, j0, j1, cblk, rows)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn interval_rows_fma(
    n: usize,
    h: f64,
    jm: &[f64],
    j0: &[f64],
    j1: &[f64],
    cblk: (&[f64], &[f64], &[f64], &[f64]),
    rows: &mut IntervalRows<'_>,
) -> f64 {
    interval_rows_impl::<true>(n, h, jm, j0, j1, cblk, rows)
}

#[inline(always)]
fn interval_rows_impl<const FMA: bool>(
    n: usize,
    h: f64,
    jm: &[f64],
    j0: &[f64],
    j1: &[f64],
    cblk: (&[f64], &[f64], &[f64], &[f64]),
    rows: &mut IntervalRows<'_>,
) -> f64 {
    let (k0, km, k1, prod) = cblk;
    let np = k0.len().checked_div(n).unwrap_or(0);
    let (h6, h12) = (h / 6.0, h * h / 12.0);
    let mut amax = 0.0_f64;
    for r in 0..n {
        let (ab, c) = rows.row(r);
        let (ar, br) = ab.split_at_mut(n);
        node_block_row::<FMA>(n, h, r, jm, j0, j1, ar, br);
        // C = -h/6 (K_k + 4 K_m + K_{k+1}) + h^2/12 J_m (K_{k+1} - K_k), as in `assemble_jacobian`.
        for (e, ce) in (r * np..(r + 1) * np).zip(c.iter_mut()) {
            *ce = -h6 * (k0[e] + 4.0 * km[e] + k1[e]) + h12 * prod[e];
        }
        amax = amax.max(max_abs(ab)).max(max_abs(c));
    }
    amax
}

/// Storage of [`assemble_and_factor`]: the bc Jacobian blocks.
#[derive(Debug, Clone, Default)]
pub struct BcJacobian {
    ya: Vec<f64>,
    yb: Vec<f64>,
    p: Vec<f64>,
}

/// [`BlockSource`] that forms each interval's blocks from the model when the factorization
/// asks for them: the midpoint Jacobian, then the rows from it and the node Jacobians
/// (computed beforehand, all nodes first, as [`assemble_jacobian`] orders the model calls:
/// some models warm-start from their previous call, so the order is kept), so that the
/// blocks `A_i`, `B_i`, `C_i` are never stored.
struct ModelBlocks<'a> {
    problem: &'a dyn BvpProblem,
    mesh: &'a Mesh,
    x: &'a [f64],
    col: &'a Collocation,
    fd_step: f64,
    work: &'a mut JacobianWork,
    cnt: &'a mut Counters,
}

impl BlockSource for ModelBlocks<'_> {
    type Error = NonFiniteAt;
    fn fill(&mut self, i: usize, k: usize, r: usize, rows: &mut IntervalRows<'_>) -> Result<f64, NonFiniteAt> {
        let n = self.problem.n_states();
        let mm = self.mesh.n_nodes();
        let p = &self.x[mm * n..];
        let np = p.len();
        let (nn, nnp) = (n * n, n * np);
        let h = self.mesh.t[k + 1] - self.mesh.t[k];
        let tm = self.mesh.t[k] + 0.5 * h;
        let JacobianWork { jn, kn, scratch, mid } = &mut *self.work;
        mid.resize(2 * nn + 3 * nnp, 0.0);
        let (jm, rest) = mid.split_at_mut(nn);
        let (km, rest) = rest.split_at_mut(nnp);
        let (dk, prod) = rest.split_at_mut(nnp);
        rhs_jacobian(
            self.problem,
            tm,
            r,
            &self.col.y_mid[i * n..(i + 1) * n],
            p,
            &self.col.f_mid[i * n..(i + 1) * n],
            self.fd_step,
            jm,
            km,
            scratch,
            self.cnt,
        )?;
        let (j0, j1) = (&jn[k * nn..(k + 1) * nn], &jn[(k + 1) * nn..(k + 2) * nn]);
        let (k0, k1) = (&kn[k * nnp..(k + 1) * nnp], &kn[(k + 1) * nnp..(k + 2) * nnp]);
        if np > 0 {
            for e in 0..nnp {
                dk[e] = k1[e] - k0[e];
            }
            matmul(jm, dk, n, np, &mut prod[..nnp]);
        }
        Ok(interval_rows(n, h, jm, j0, j1, (k0, km, k1, &prod[..nnp]), rows))
    }
}

/// [`assemble_jacobian`] and [`AbdFactor::refactor`] in one pass: each interval's blocks are
/// formed straight into the elimination's working rows just before their elimination step (the same values, the same factorization; see `AbdFactor::factor_with`),
/// so that the `2 (M - R) n^2` block entries are never written out and read back.
///
/// `Err` if the model returns a non-finite value (the first in the order: node and midpoint
/// Jacobians interval by interval, then the bc Jacobian); `Ok(Err)` if the matrix is singular.
#[allow(clippy::too_many_arguments)]
pub fn assemble_and_factor(
    problem: &dyn BvpProblem,
    mesh: &Mesh,
    x: &[f64],
    col: &Collocation,
    fd_step: f64,
    bc: &mut BcJacobian,
    factor: &mut AbdFactor,
    work: &mut JacobianWork,
    cnt: &mut Counters,
) -> Result<Result<(), SingularMatrix>, NonFiniteAt> {
    let n = problem.n_states();
    let mm = mesh.n_nodes();
    let rr = mesh.n_regions();
    let p = &x[mm * n..];
    let np = p.len();
    let n_bc = n * rr + np;
    for (v, len) in [(&mut bc.ya, n_bc * rr * n), (&mut bc.yb, n_bc * rr * n), (&mut bc.p, n_bc * np)] {
        v.clear();
        v.resize(len, 0.0);
    }
    // Node Jacobians first (the model-call order of `assemble_jacobian`).
    node_jacobians(problem, mesh, x, col, fd_step, work, cnt)?;
    // The bc Jacobian is needed before the midpoint ones (its rows enter at step 0); a
    // non-finite value in it is reported after theirs, as `assemble_jacobian` orders them.
    let n_int = mm - rr;
    let bc_res = bc_jacobian(
        problem,
        &col.ya,
        &col.yb,
        p,
        &col.res[n_int * n..],
        fd_step,
        mesh.t[0],
        (&mut bc.ya, &mut bc.yb, &mut bc.p),
        cnt,
    );
    let blocks = BcBlocks { ya: &bc.ya, yb: &bc.yb, p: &bc.p };
    let mut src = ModelBlocks { problem, mesh, x, col, fd_step, work, cnt };
    let out = factor.factor_with(n, np, &mesh.region_start, blocks, None, &mut src)?;
    bc_res?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvp::mesh::{carry_over, refine, NodeOrigin};
    use crate::bvp::models::{Bratu, LinearChain, Periodic, SturmLiouville, TwoRegion};
    use crate::bvp::BvpSettings;

    /// A mesh on `[a, b]` with `m` nodes per region (interfaces doubled) and a smooth,
    /// nonzero iterate (so that nonlinear models give nonconstant Jacobians).
    fn setup(problem: &dyn BvpProblem, a: f64, b: f64, m: usize) -> (Mesh, Vec<f64>) {
        let n = problem.n_states();
        let mut cuts = vec![a];
        cuts.extend_from_slice(problem.interfaces());
        cuts.push(b);
        let mut t = Vec::new();
        let mut region_start = Vec::new();
        for w in cuts.windows(2) {
            region_start.push(t.len());
            // Unequal steps: t = w0 + (w1 - w0) s^1.3.
            t.extend((0..m).map(|q| w[0] + (w[1] - w[0]) * (q as f64 / (m - 1) as f64).powf(1.3)));
        }
        region_start.push(t.len());
        let mut x: Vec<f64> = t.iter().flat_map(|&tk| (0..n).map(move |j| 0.3 * (1.7 * tk + j as f64).sin())).collect();
        x.extend((0..problem.n_params()).map(|q| 3.5 + q as f64));
        (Mesh { t, region_start }, x)
    }

    fn problems() -> Vec<(Box<dyn BvpProblem>, f64, f64)> {
        vec![
            (Box::new(LinearChain::new(10, 3.0, 10.0, true, true)), 0.0, 10.0),
            (Box::new(LinearChain::new(3, 3.0, 10.0, false, false)), 0.0, 10.0), // finite differences
            (Box::new(SturmLiouville { k: 2, analytic: true }), 0.0, std::f64::consts::PI), // parameter
            (Box::new(SturmLiouville { k: 2, analytic: false }), 0.0, std::f64::consts::PI),
            (Box::new(TwoRegion { analytic: true }), 0.0, 2.0), // interface
            (Box::new(Periodic { analytic: true }), 0.0, 6.0),  // non-separated bcs
            (Box::new(Bratu { lambda: 1.0, upper: false, analytic: true }), 0.0, 1.0),
        ]
    }

    /// The fused assembly + factorization gives the same factors (bit for bit: the same
    /// solution of a right-hand side) as `assemble_jacobian` followed by `AbdFactor::new`,
    /// with analytic and finite-difference Jacobians, parameters, interfaces and periodic
    /// conditions, and it makes the same model calls.
    #[test]
    fn fused_factorization_equals_assembled_one() {
        for (problem, a, b) in problems() {
            let problem = &*problem;
            let (mesh, x) = setup(problem, a, b, 9);
            let (n, np) = (problem.n_states(), problem.n_params());
            let mut col = Collocation::default();
            let mut cnt = Counters::default();
            col.evaluate(problem, &mesh, &x, &mut cnt).unwrap();
            let mut mat = AbdMatrix::zeros(n, np, &mesh.region_start);
            let mut c1 = Counters::default();
            assemble_jacobian(problem, &mesh, &x, &col, 1e-7, &mut mat, &mut JacobianWork::default(), &mut c1).unwrap();
            let reference = AbdFactor::new(&mat).expect("nonsingular");
            let (mut bc, mut work, mut fused) = (BcJacobian::default(), JacobianWork::default(), AbdFactor::empty());
            let mut c2 = Counters::default();
            // Twice, the second time reusing the storage of the first.
            for _ in 0..2 {
                assemble_and_factor(problem, &mesh, &x, &col, 1e-7, &mut bc, &mut fused, &mut work, &mut c2)
                    .unwrap()
                    .unwrap();
            }
            assert_eq!((c2.rhs, c2.rhs_jac, c2.bc), (2 * c1.rhs, 2 * c1.rhs_jac, 2 * c1.bc));
            let rhs: Vec<f64> = (0..mat.dim()).map(|q| ((q * 7 % 11) as f64 - 5.0) / 3.0).collect();
            let (mut xr, mut xf) = (rhs.clone(), rhs.clone());
            reference.solve_in_place(&mut xr);
            fused.solve_in_place(&mut xf);
            assert_eq!(xr, xf);
            // And it solves the system.
            let back = mat.mul_vec(&xf);
            for (q, (u, v)) in back.iter().zip(&rhs).enumerate() {
                assert!((u - v).abs() < 1e-9 * (1.0 + v.abs()), "row {q}: {u} vs {v}");
            }
        }
    }

    /// A singular Newton matrix (bc rows zero) is reported as such by the fused path.
    #[test]
    fn fused_factorization_detects_singular_matrix() {
        struct NoBc;
        impl BvpProblem for NoBc {
            fn n_states(&self) -> usize {
                2
            }
            fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
                dy[0] = y[1];
                dy[1] = -y[0];
            }
            fn bc(&self, _ya: &[f64], _yb: &[f64], _p: &[f64], res: &mut [f64]) {
                res.fill(0.0);
            }
        }
        let (mesh, x) = setup(&NoBc, 0.0, 1.0, 6);
        let mut col = Collocation::default();
        let mut cnt = Counters::default();
        col.evaluate(&NoBc, &mesh, &x, &mut cnt).unwrap();
        let (mut bc, mut work, mut f) = (BcJacobian::default(), JacobianWork::default(), AbdFactor::empty());
        let r = assemble_and_factor(&NoBc, &mesh, &x, &col, 1e-7, &mut bc, &mut f, &mut work, &mut cnt).unwrap();
        assert!(r.is_err());
    }

    /// After a refinement, the model values carried over equal fresh evaluations at the
    /// carried-over iterate bit for bit, with fewer model calls; the carried-over values at
    /// old nodes are the old ones, at single inserted nodes the collocation midpoints.
    #[test]
    fn carried_over_values_equal_fresh_evaluation() {
        for (problem, a, b) in problems() {
            let problem = &*problem;
            let (mesh, x) = setup(problem, a, b, 9);
            let n = problem.n_states();
            let mut col = Collocation::default();
            let mut cnt = Counters::default();
            col.evaluate(problem, &mesh, &x, &mut cnt).unwrap();
            // Residuals that refine some intervals once, some twice, leave others alone.
            let rho: Vec<f64> = (0..mesh.n_intervals()).map(|i| [2e-3, 0.5, 1e-5][i % 3]).collect();
            let refined = refine(&mesh, &rho, &BvpSettings::default().with_tol(1e-3));
            let (xn, known) = carry_over(&mesh, n, &x, &col, &refined);
            let (mut fresh, mut reused) = (Collocation::default(), Collocation::default());
            let (mut c_fresh, mut c_reused) = (Counters::default(), Counters::default());
            fresh.evaluate(problem, &refined.mesh, &xn, &mut c_fresh).unwrap();
            reused.evaluate_reusing(problem, &refined.mesh, &xn, Some(&known), &mut c_reused).unwrap();
            assert_eq!(fresh.f, reused.f);
            assert_eq!(fresh.f_mid, reused.f_mid);
            assert_eq!(fresh.res, reused.res);
            let skipped = known.node_known.iter().chain(&known.mid_known).filter(|&&k| k).count();
            assert!(skipped > mesh.n_nodes());
            assert_eq!(c_fresh.rhs - c_reused.rhs, skipped);
            for (q, o) in refined.origin.iter().enumerate() {
                match *o {
                    NodeOrigin::Old(k) => assert_eq!(xn[q * n..(q + 1) * n], x[k * n..(k + 1) * n]),
                    NodeOrigin::Mid(i) => {
                        assert_eq!(xn[q * n..(q + 1) * n], col.y_mid[i * n..(i + 1) * n])
                    }
                    NodeOrigin::New => {}
                }
            }
        }
    }
}
