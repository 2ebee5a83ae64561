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

use super::abd::AbdMatrix;
use super::kernels::{axpy, have_fma, matmul};
use super::mesh::Mesh;
use super::{BvpProblem, EvalSource};

/// A non-finite model value: where and in which function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFiniteAt {
    pub t: f64,
    pub component: usize,
    pub source: EvalSource,
}

/// Work counters filled by the evaluation routines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    pub rhs: usize,
    pub rhs_jac: usize,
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
    /// `ya`, `yb` gathered from the iterate (`R n` each).
    pub ya: Vec<f64>,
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
        let n = problem.n_states();
        let mm = mesh.n_nodes();
        let rr = mesh.n_regions();
        let n_int = mm - rr;
        let p = &x[mm * n..];
        // NaN-filled, so that a failed evaluation leaves no values of an earlier iterate.
        for (v, len) in [(&mut self.f, mm * n), (&mut self.y_mid, n_int * n), (&mut self.f_mid, n_int * n), (&mut self.res, n_int * n + n * rr + p.len())] {
            v.clear();
            v.resize(len, f64::NAN);
        }
        for r in 0..rr {
            for k in mesh.region_start[r]..mesh.region_start[r + 1] {
                let fk = &mut self.f[k * n..(k + 1) * n];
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
            problem.rhs(tm, r, ym, p, fm);
            cnt.rhs += 1;
            check(fm, tm, EvalSource::Rhs)?;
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

/// `d bc / d(ya, yb, p)` into `mat.bc_ya`, `mat.bc_yb`, `mat.bc_p`, analytic or by forward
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
    mat: &mut AbdMatrix,
    cnt: &mut Counters,
) -> Result<(), NonFiniteAt> {
    let nb = bc0.len();
    let w = ya.len();
    let np = p.len();
    if !problem.bc_jac(ya, yb, p, &mut mat.bc_ya, &mut mat.bc_yb, &mut mat.bc_p) {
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
                mat.bc_ya[m * w + j] = (r[m] - bc0[m]) / d;
            }
            yap[j] = ya[j];
            let d = fd_step * yb[j].abs().max(1.0);
            ybp[j] = yb[j] + d;
            let d = ybp[j] - yb[j];
            problem.bc(ya, &ybp, p, &mut r);
            cnt.bc += 1;
            for m in 0..nb {
                mat.bc_yb[m * w + j] = (r[m] - bc0[m]) / d;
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
                mat.bc_p[m * np + k] = (r[m] - bc0[m]) / d;
            }
            pp[k] = p[k];
        }
    }
    for v in [&mat.bc_ya, &mat.bc_yb] {
        check(v, t_a, EvalSource::BcJacobian).map_err(|e| NonFiniteAt { component: e.component / w.max(1), ..e })?;
    }
    check(&mat.bc_p, t_a, EvalSource::BcJacobian).map_err(|e| NonFiniteAt { component: e.component / np.max(1), ..e })?;
    Ok(())
}

/// Reusable storage of [`assemble_jacobian`] (node Jacobians, finite-difference scratch).
#[derive(Debug, Clone, Default)]
pub struct JacobianWork {
    jn: Vec<f64>,
    kn: Vec<f64>,
    scratch: Vec<f64>,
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
    // Node Jacobians J_k, K_k.
    let JacobianWork { jn, kn, scratch } = work;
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
    bc_jacobian(problem, &col.ya, &col.yb, p, &col.res[n_int * n..], fd_step, mesh.t[0], mat, cnt)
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
fn node_blocks_impl<const FMA: bool>(n: usize, h: f64, jm: &[f64], j0: &[f64], j1: &[f64], a: &mut [f64], b: &mut [f64]) {
    let (h6, h3, h12) = (h / 6.0, h / 3.0, h * h / 12.0);
    for r in 0..n {
        let row = r * n..(r + 1) * n;
        let (ar, br, mr) = (&mut a[row.clone()], &mut b[row.clone()], &jm[row.clone()]);
        for ((ae, be), ((&x0, &x1), &xm)) in ar.iter_mut().zip(br.iter_mut()).zip(j0[row.clone()].iter().zip(&j1[row]).zip(mr)) {
            *ae = -h6 * x0 - h3 * xm;
            *be = -h6 * x1 - h3 * xm;
        }
        for (l, &ml) in mr.iter().enumerate() {
            if ml != 0.0 {
                axpy::<FMA>(ar, &j0[l * n..(l + 1) * n], -h12 * ml);
                axpy::<FMA>(br, &j1[l * n..(l + 1) * n], h12 * ml);
            }
        }
        ar[r] -= 1.0;
        br[r] += 1.0;
    }
}
