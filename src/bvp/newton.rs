//! Damped Newton on a fixed mesh: natural-level (affine-invariant) Armijo test, backtracking,
//! Jacobian reuse after full steps (Deuflhard, "Newton Methods for Nonlinear Problems",
//! 2004, sec. 3.3 and 8.3; scipy's `solve_bvp` uses the same test with `sigma = 0.2`).

use super::abd::AbdFactor;
use super::collocation::{assemble_and_factor, BcJacobian, Collocation, Counters, JacobianWork, NonFiniteAt};
use super::mesh::{KnownValues, Mesh};
use super::{BvpObserver, BvpProblem, BvpSettings, NewtonInfo};

/// How Newton ended on a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NewtonEnd {
    /// The stopping test (see [`converged`]) holds.
    Converged,
    /// `max_newton_iterations` reached.
    MaxIterations,
    /// The Newton matrix is singular.
    Singular,
    /// The model returned NaN/inf at the current iterate (or at every trial point).
    NonFinite(NonFiniteAt),
}

/// Round-off floor of the collocation residual, in units of `eps (1 + |y_m|)`:
/// `Phi_i = y_{i+1} - y_i - h_i/6 (f_i + 4 f_m + f_{i+1})` is a difference of values of the
/// size of `y`, so it cannot be computed more accurately than a few ulps of `|y|` however
/// small `h_i` is (on the narrow intervals of [`BvpSettings::jump_width`] the test
/// `fraction * tol * h_i` would otherwise ask for less than one ulp).
pub const ROUNDOFF_FLOOR: f64 = 32.0;

/// Weight of the jump term of [`converged`] on narrow intervals: Simpson's weights
/// `(1, 4, 1)/6` put `2/3` on the midpoint, the most a jump between node and midpoint moves.
pub const JUMP_SLACK: f64 = 2.0 / 3.0;

/// Stopping test on the iterate evaluated in `col`:
/// `|Phi_ij| <= fraction * tol * h_i * (1 + |f_m,ij|) + ROUNDOFF_FLOOR * eps * (1 + |y_m,ij| + h_i s_ij)`
/// for every interval `i` and component `j`, and `|bc_m| <= bc_tol`, with `s_ij` the larger
/// rounding scale of `F_j` at the interval's nodes (`rounding`, from
/// `JacobianWork::rounding_scale`; empty: 0): where `F` has a gain `G` on a state of size
/// `Y` (a look-ahead row at a small `dt`: `4/dt^4`), `h F` carries rounding `eps h G Y`
/// that no iterate removes. On an interval no
/// wider than `mesh.jump_floor(settings)` (see `BvpSettings::jump_width`: where `F` may
/// jump) the first term gets `+ JUMP_SLACK h_i (|f_i,j - f_m,ij| + |f_m,ij - f_i+1,j|)`:
/// where `F` jumps by `J` inside the interval, Simpson's rule misses the integral by up to
/// `2/3 h_i |J|` whichever side of the jump the midpoint falls on, and the Newton iterates
/// would otherwise cycle between the two sides; where `F` is smooth the extra term is
/// `O(h_i^2)`.
/// Returns `(collocation_ok, bc_ok)`.
#[must_use]
pub fn converged(
    col: &Collocation,
    mesh: &Mesh,
    h: &[f64],
    n: usize,
    settings: &BvpSettings,
    rounding: &[f64],
) -> (bool, bool) {
    let thr = settings.newton_tol_fraction * settings.tol;
    let ulp = ROUNDOFF_FLOOR * f64::EPSILON;
    let floor = mesh.jump_floor(settings);
    let n_int = h.len();
    let rounding = if rounding.len() == mesh.n_nodes() * n { rounding } else { &[] };
    // Plain loops over the regions' intervals: this test runs after every Newton step, and
    // even the `Mesh::intervals` cursor costs 1.3 % more instructions per shock-layer solve
    // (callgrind, `BVP_BENCH_COUNT=3 bvp_bench shock`) than these loops.
    let mut colloc = true;
    'regions: for r in 0..mesh.n_regions() {
        for k in mesh.region_start[r]..mesh.region_start[r + 1] - 1 {
            let i = k - r;
            let (hi, narrow) = (h[i], h[i] <= floor);
            for j in 0..n {
                let q = i * n + j;
                let fm = col.f_mid[q];
                let mut scale = thr * (1.0 + fm.abs());
                if narrow {
                    scale += JUMP_SLACK * ((col.f[k * n + j] - fm).abs() + (fm - col.f[(k + 1) * n + j]).abs());
                }
                let (r, base) = (col.res[q].abs(), scale * hi + ulp * (1.0 + col.y_mid[q].abs()));
                // The rounding floor only where the plain test fails (the common case skips it).
                let within = r <= base
                    || (!rounding.is_empty() && r <= base + ulp * hi * rounding[k * n + j].max(rounding[(k + 1) * n + j]));
                if !within {
                    // (a NaN residual fails too)
                    colloc = false;
                    break 'regions;
                }
            }
        }
    }
    let bc = col.res[n_int * n..].iter().all(|v| v.abs() <= settings.bc_tol);
    (colloc, bc)
}

/// Scaled norm `sqrt(mean((d_j / (1 + |x_j|))^2))` of a correction `d` at the iterate `x`.
fn scaled_norm(d: &[f64], x: &[f64]) -> f64 {
    let s: f64 = d.iter().zip(x).map(|(di, xi)| (di / (1.0 + xi.abs())).powi(2)).sum();
    (s / d.len().max(1) as f64).sqrt()
}

/// Storage reused across Newton iterations and meshes.
pub struct NewtonWork {
    bc: BcJacobian,
    factor: AbdFactor,
    jac: JacobianWork,
    trial: Collocation,
    /// `JacobianWork::rounding_scale` at the last assembly of the current Newton run (per
    /// node and component; empty before it).
    rounding: Vec<f64>,
}

impl NewtonWork {
    /// The rounding scale of `F` at the nodes of the last assembled mesh (see
    /// [`converged`]); its length is `M n` for that mesh, else it is empty.
    #[must_use]
    pub fn rounding(&self) -> &[f64] {
        &self.rounding
    }
}

impl Default for NewtonWork {
    fn default() -> Self {
        NewtonWork {
            bc: BcJacobian::default(),
            factor: AbdFactor::empty(),
            jac: JacobianWork::default(),
            trial: Collocation::default(),
            rounding: Vec::new(),
        }
    }
}

/// Newton state shared with the caller.
pub struct NewtonRun<'a, 'o> {
    /// The BVP being solved.
    pub problem: &'a dyn BvpProblem,
    /// The mesh the collocation equations are solved on.
    pub mesh: &'a Mesh,
    /// Tolerances, iteration limits and line-search constants.
    pub settings: &'a BvpSettings,
    /// Index of `mesh` in the run (0 for the guess mesh), reported to the observer.
    pub mesh_index: usize,
    /// Model-call counters of the whole run, incremented here.
    pub counters: &'a mut Counters,
    /// Newton iterations of the whole run, incremented here.
    pub iterations: &'a mut usize,
    /// Jacobian assemblies (= ABD factorizations) of the whole run, incremented here.
    pub factorizations: &'a mut usize,
    /// Receives one `NewtonInfo` per iteration.
    pub observer: Option<&'a mut (dyn BvpObserver + 'o)>,
    /// Buffers reused across iterations and meshes.
    pub work: &'a mut NewtonWork,
    /// Model values at the starting iterate already known from the previous mesh.
    pub known: Option<&'a KnownValues>,
}

impl NewtonRun<'_, '_> {
    /// Iterates from `x` (updated in place); `col` holds the model at the final `x`.
    pub fn run(&mut self, x: &mut Vec<f64>, col: &mut Collocation) -> NewtonEnd {
        let n = self.problem.n_states();
        let h = self.mesh.widths();
        let s = self.settings;
        if let Err(e) = col.evaluate_reusing(self.problem, self.mesh, x, self.known, self.counters) {
            return NewtonEnd::NonFinite(e);
        }
        let NewtonWork { bc, factor, jac: jwork, trial, rounding } = &mut *self.work;
        // A scale of another mesh (or solve) does not apply here, even of the same length.
        rounding.clear();
        // A simplified-Newton correction computed with a kept factorization.
        let mut reuse_step: Option<Vec<f64>> = None;
        let mut it = 0;
        while it < s.max_newton_iterations {
            let (c_ok, b_ok) = converged(col, self.mesh, &h, n, s, rounding);
            if c_ok && b_ok {
                return NewtonEnd::Converged;
            }
            it += 1;
            *self.iterations += 1;
            let reused = reuse_step.is_some();
            let dx = match reuse_step.take() {
                Some(d) => d,
                None => {
                    // Assembly and factorization in one pass (collocation::assemble_and_factor).
                    match assemble_and_factor(
                        self.problem,
                        self.mesh,
                        x,
                        col,
                        s.fd_step,
                        bc,
                        factor,
                        jwork,
                        self.counters,
                    ) {
                        Err(e) => return NewtonEnd::NonFinite(e),
                        Ok(Err(_)) => {
                            *self.factorizations += 1;
                            return NewtonEnd::Singular;
                        }
                        Ok(Ok(())) => {
                            *self.factorizations += 1;
                            jwork.rounding_scale(n, x, rounding);
                        }
                    }
                    let mut d = col.res.clone();
                    factor.solve_in_place(&mut d);
                    d.iter_mut().for_each(|v| *v = -*v);
                    d
                }
            };
            let fac = &*factor;
            let norm0 = scaled_norm(&dx, x);
            if !norm0.is_finite() {
                return NewtonEnd::Singular;
            }
            // Armijo backtracking on the natural level ||J^-1 r(x + alpha dx)||.
            let mut alpha = 1.0;
            let mut accepted: Option<(Vec<f64>, Vec<f64>, f64)> = None;
            let mut last_err = None;
            for b in 0..=s.max_backtracks {
                let xt: Vec<f64> = x.iter().zip(&dx).map(|(xi, di)| xi + alpha * di).collect();
                match trial.evaluate(self.problem, self.mesh, &xt, self.counters) {
                    Ok(()) => {
                        if converged(trial, self.mesh, &h, n, s, rounding) == (true, true) {
                            // The trial point passes the stopping test: accept it without the
                            // simplified-Newton solve of the Armijo test.
                            accepted = Some((xt, vec![0.0; dx.len()], 0.0));
                            break;
                        }
                        let mut dt = trial.res.clone();
                        fac.solve_in_place(&mut dt);
                        dt.iter_mut().for_each(|v| *v = -*v);
                        let normt = scaled_norm(&dt, x);
                        let ok = normt * normt <= (1.0 - 2.0 * alpha * s.armijo_sigma) * norm0 * norm0;
                        if ok || b == s.max_backtracks {
                            accepted = Some((xt, dt, normt));
                            break;
                        }
                        if reused && b == 0 {
                            // A stale factorization did not give a good full step: refactor.
                            break;
                        }
                    }
                    Err(e) => {
                        if reused && b == 0 {
                            break;
                        }
                        last_err = Some(e);
                    }
                }
                alpha *= s.backtrack_factor;
            }
            let Some((xt, dt, normt)) = accepted else {
                if reused && last_err.is_none() {
                    // Redo this iteration with a fresh Jacobian at x.
                    it -= 1;
                    *self.iterations -= 1;
                    continue;
                }
                return NewtonEnd::NonFinite(last_err.expect("a trial failed"));
            };
            *x = xt;
            std::mem::swap(col, trial);
            let full = alpha == 1.0;
            if full && s.jacobian_reuse_contraction > 0.0 && normt <= s.jacobian_reuse_contraction * norm0 {
                reuse_step = Some(dt);
            }
            if let Some(obs) = self.observer.as_deref_mut() {
                let n_int = h.len();
                let bc_res = col.res[n_int * n..].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                obs.on_newton_iteration(&NewtonInfo {
                    mesh_index: self.mesh_index,
                    iteration: it,
                    nodes: self.mesh.n_nodes(),
                    step_norm: norm0,
                    alpha,
                    jacobian_reused: reused,
                    bc_residual: bc_res,
                });
            }
        }
        let (c_ok, b_ok) = converged(col, self.mesh, &h, n, s, rounding);
        if c_ok && b_ok {
            NewtonEnd::Converged
        } else {
            NewtonEnd::MaxIterations
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvp::collocation::Counters;

    /// `y0' = 0`, `y1' = G (y0 - c)`: a gain `G` on a state of size `c`, without stiffness
    /// (the Jacobian is nilpotent).
    struct Gain;
    const G: f64 = 1e12;
    const C: f64 = 0.1;
    impl BvpProblem for Gain {
        fn n_states(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
            dy[0] = 0.0;
            dy[1] = G * (y[0] - C);
        }
        fn bc(&self, ya: &[f64], _yb: &[f64], _p: &[f64], res: &mut [f64]) {
            res[0] = ya[0] - C;
            res[1] = ya[1];
        }
    }

    /// The iterate `y0 = c (1 + delta eps)`, `y1 = 0` on 11 nodes: collocation residuals
    /// of the rounding level `h G c eps` in `y1`, far above `tol h (1 + |f|)`.
    fn residuals_at(delta: f64) -> (Collocation, Mesh, Vec<f64>) {
        let mesh = Mesh { t: (0..=10).map(|k| f64::from(k) / 10.0).collect(), region_start: vec![0, 11] };
        let x: Vec<f64> = (0..11)
            .flat_map(|_| [C * (1.0 + delta * f64::EPSILON), 0.0])
            .collect();
        let mut col = Collocation::default();
        col.evaluate(&Gain, &mesh, &x, &mut Counters::default()).unwrap();
        (col, mesh, x)
    }

    /// The stopping test accepts residuals at the rounding level of `F` (the Jacobian's
    /// `sum_j |J_ij| |y_j|`) and refuses ten times more than the floor allows.
    #[test]
    fn stopping_test_has_the_rounding_floor_of_a_high_gain_rhs() {
        let s = BvpSettings::default().with_tol(1e-6);
        let (col, mesh, x) = residuals_at(1.0);
        let h = mesh.widths();
        let (mut bc, mut work, mut f) = (BcJacobian::default(), JacobianWork::default(), AbdFactor::empty());
        let mut cnt = Counters::default();
        assert!(assemble_and_factor(&Gain, &mesh, &x, &col, 1e-7, &mut bc, &mut f, &mut work, &mut cnt).unwrap().is_ok());
        let mut rounding = Vec::new();
        work.rounding_scale(2, &x, &mut rounding);
        // s_k,1 = |G| |y0| (the finite-difference Jacobian of G (y0 - c)).
        assert!((rounding[1] - G * C).abs() <= 1e-5 * G * C, "{}", rounding[1]);
        assert_eq!(converged(&col, &mesh, &h, 2, &s, &[]), (false, true), "without the floor");
        assert_eq!(converged(&col, &mesh, &h, 2, &s, &rounding), (true, true), "with the floor");
        // A scale of another mesh is ignored.
        assert_eq!(converged(&col, &mesh, &h, 2, &s, &rounding[..4]), (false, true));
        // 10 x ROUNDOFF_FLOOR ulps is an error, not rounding.
        let (col, mesh, x) = residuals_at(10.0 * ROUNDOFF_FLOOR);
        work.rounding_scale(2, &x, &mut rounding);
        assert_eq!(converged(&col, &mesh, &h, 2, &s, &rounding), (false, true));
    }
}
