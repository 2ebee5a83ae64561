//! The outer loop: validate, Newton on the mesh, residual control, refine, repeat.

use std::cell::Cell;
use std::time::Instant;

use super::collocation::{Collocation, Counters};
use super::mesh::{carry_over, refine, resolved_residuals, rms_residuals, KnownValues, Mesh};
use super::newton::{converged, NewtonEnd, NewtonRun, NewtonWork};
use super::{
    BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSetupError, BvpSolution, BvpStats, BvpStatus, MeshControl,
    MeshInfo,
};

/// Solves `problem` from `guess` with `settings`.
///
/// Loop (Kierzenka and Shampine 2001, sec. 3): on the current mesh, damped Newton on the
/// collocation equations; then the relative rms residual `rho_i` of the cubic extension on
/// every interval; stop when Newton converged and `max rho_i <= tol`; otherwise refine
/// (1 or 2 nodes per interval with `rho_i > tol`), coarsen over-resolved intervals, carry
/// the iterate over by interpolation and repeat. A Newton failure also leads to a refinement
/// (the residuals of its last iterate), up to `max_newton_failures` times.
///
/// Returns `Err` when the inputs can never run (see [`BvpSetupError`]); otherwise the
/// solution, whose `status` says how the run ended (a failed run carries its last iterate).
#[must_use = "the solution carries the status of the run"]
pub fn solve(
    problem: &dyn BvpProblem,
    guess: &BvpGuess,
    settings: &BvpSettings,
    mut observer: Option<&mut (dyn BvpObserver + '_)>,
) -> Result<BvpSolution, BvpSetupError> {
    let start = Instant::now();
    settings.validate()?;
    let mut mesh = validate_guess(problem, guess, settings)?;
    let n = problem.n_states();
    let mut x: Vec<f64> = guess.y.iter().chain(&guess.p).copied().collect();
    let mut cnt = Counters::default();
    let mut stats = BvpStats::default();
    // Storage from the previous `solve` on this thread, if any (see `Cache`).
    let Cache { mut col, mut work } = CACHE.with(Cell::take).map_or_else(Cache::default, |b| *b);
    let mut rho: Vec<f64> = Vec::new();
    // The jumps of the last residual control (mesh::resolved_residuals).
    let mut jumps: Vec<f64> = Vec::new();
    let mut failures = 0;
    let mut mesh_index = 0;
    // Model values at the carried-over iterate known from the previous mesh.
    let mut known: Option<KnownValues> = None;
    let status = loop {
        let end = NewtonRun {
            problem,
            mesh: &mesh,
            settings,
            mesh_index,
            counters: &mut cnt,
            iterations: &mut stats.newton_iterations,
            factorizations: &mut stats.jacobian_factorizations,
            observer: observer.as_deref_mut(),
            work: &mut work,
            known: known.as_ref(),
        }
        .run(&mut x, &mut col);
        match end {
            NewtonEnd::Singular => break BvpStatus::SingularJacobian,
            NewtonEnd::NonFinite(e) => break BvpStatus::NonFinite { t: e.t, component: e.component, source: e.source },
            NewtonEnd::Converged | NewtonEnd::MaxIterations => {}
        }
        rho = match rms_residuals(problem, &mesh, &x, &col, &mut cnt) {
            Ok(r) => r,
            Err(e) => break BvpStatus::NonFinite { t: e.t, component: e.component, source: e.source },
        };
        // `rho` as the mesh decisions see it: intervals at their round-off level or
        // narrower than the jump floor meet tol.
        let (rho_dec, found) = resolved_residuals(&mesh, n, &x, &col, &rho, settings, work.rounding());
        jumps = found;
        let max_rho = rho_dec.iter().fold(0.0_f64, |m, &v| m.max(v));
        let newton_ok = end == NewtonEnd::Converged;
        let (c_ok, b_ok) = converged(&col, &mesh, &mesh.widths(), n, settings, work.rounding());
        let failed_status = if c_ok && !b_ok { BvpStatus::BcNotMet } else { BvpStatus::NotConverged };
        if newton_ok && (max_rho <= settings.tol || settings.mesh_control == MeshControl::Fixed) {
            break BvpStatus::Converged;
        }
        if observer.as_deref().is_some_and(BvpObserver::interrupted) {
            break BvpStatus::NotConverged;
        }
        if settings.mesh_control == MeshControl::Fixed {
            break failed_status;
        }
        if !newton_ok {
            failures += 1;
            if failures >= settings.max_newton_failures {
                break failed_status;
            }
        }
        let refined = refine(&mesh, &rho_dec, settings);
        if refined.refined_once + refined.refined_twice == 0 {
            // Residuals are small but Newton did not converge: more nodes will not help.
            break failed_status;
        }
        if refined.mesh.n_nodes() > settings.max_nodes || stats.mesh_refinements >= settings.max_refinements {
            break BvpStatus::MaxNodes;
        }
        let (xn, kv) = carry_over(&mesh, n, &x, &col, &refined);
        x = xn;
        known = Some(kv);
        stats.mesh_refinements += 1;
        mesh_index += 1;
        if let Some(obs) = observer.as_deref_mut() {
            obs.on_mesh_refinement(&MeshInfo {
                mesh_index,
                nodes_before: mesh.n_nodes(),
                nodes_after: refined.mesh.n_nodes(),
                max_residual: max_rho,
                refined_once: refined.refined_once,
                refined_twice: refined.refined_twice,
                removed: refined.removed,
            });
        }
        mesh = refined.mesh;
        rho.clear();
        jumps.clear();
    };
    stats.rhs_evaluations = cnt.rhs;
    stats.rhs_jacobian_evaluations = cnt.rhs_jac;
    stats.bc_evaluations = cnt.bc;
    let mm = mesh.n_nodes();
    // `col` holds the model at `x` unless evaluation failed part-way (NonFinite).
    let mut yp = col.f.clone();
    yp.resize(mm * n, f64::NAN);
    let n_int = mesh.n_intervals();
    // NaN-propagating (`f64::max` drops a NaN): a condition that did not evaluate is no
    // small residual.
    let bc_residual = col
        .res
        .get(n_int * n..)
        .map_or(f64::NAN, |r| r.iter().fold(0.0_f64, |m, v| if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v.abs()) }));
    let max_residual = rho.iter().fold(if rho.is_empty() { f64::NAN } else { 0.0 }, |m, &v| m.max(v));
    stats.wall_time = start.elapsed();
    let sol = BvpSolution {
        status,
        n,
        y: x[..mm * n].to_vec(),
        p: x[mm * n..].to_vec(),
        mesh: mesh.t,
        region_start: mesh.region_start,
        yp,
        rms_residual: rho,
        max_residual,
        jumps,
        bc_residual,
        stats,
    };
    if let Some(obs) = observer {
        obs.on_finish(&sol);
    }
    CACHE.with(|c| c.set(Some(Box::new(Cache { col, work }))));
    Ok(sol)
}

/// Work storage kept between calls of [`solve`] on one thread, so that repeated solves
/// (continuation, benchmarks) do not allocate and page-fault their megabytes of factors
/// again. Taken at the start of `solve` and put back at the end: a nested `solve` (from
/// inside a model) finds it empty and allocates its own. Results do not depend on it.
#[derive(Default)]
struct Cache {
    col: Collocation,
    work: NewtonWork,
}

thread_local! {
    static CACHE: Cell<Option<Box<Cache>>> = const { Cell::new(None) };
}

/// Checks sizes, finiteness, the mesh order and the interfaces; returns the region split.
fn validate_guess(problem: &dyn BvpProblem, g: &BvpGuess, s: &BvpSettings) -> Result<Mesh, BvpSetupError> {
    let n = problem.n_states();
    if n == 0 {
        return Err(BvpSetupError::NoStates);
    }
    let np = problem.n_params();
    let m = g.mesh.len();
    if m < 2 {
        return Err(BvpSetupError::RegionTooShort { region: 0, nodes: m });
    }
    if g.y.len() != m * n {
        return Err(BvpSetupError::WrongSize { what: "guess.y (mesh.len() * n)", expected: m * n, got: g.y.len() });
    }
    if g.p.len() != np {
        return Err(BvpSetupError::WrongSize { what: "guess.p (n_params)", expected: np, got: g.p.len() });
    }
    if m > s.max_nodes {
        return Err(BvpSetupError::TooManyNodes { nodes: m, max_nodes: s.max_nodes });
    }
    if let Some(index) = g.mesh.iter().position(|t| !t.is_finite()) {
        return Err(BvpSetupError::NonFiniteMesh { index, t: g.mesh[index] });
    }
    let (a, b) = (g.mesh[0], g.mesh[m - 1]);
    let tau = problem.interfaces();
    for (index, &t) in tau.iter().enumerate() {
        let prev = if index == 0 { a } else { tau[index - 1] };
        if !(t > prev && t < b) {
            return Err(BvpSetupError::InterfaceOutside { index, t, a, b });
        }
    }
    let mut region_start = vec![0];
    for k in 1..m {
        let (tp, t) = (g.mesh[k - 1], g.mesh[k]);
        let r = region_start.len() - 1; // current region
        if t > tp {
            if r < tau.len() && t > tau[r] && tp < tau[r] || r < tau.len() && tp == tau[r] {
                // Stepped over interface r (or reached it only once).
                return Err(BvpSetupError::InterfaceNotInMesh { index: r, t: tau[r] });
            }
        } else if t == tp && r < tau.len() && t == tau[r] {
            region_start.push(k);
        } else {
            return Err(BvpSetupError::MeshNotIncreasing { index: k, t_prev: tp, t });
        }
    }
    if region_start.len() - 1 < tau.len() {
        let r = region_start.len() - 1;
        return Err(BvpSetupError::InterfaceNotInMesh { index: r, t: tau[r] });
    }
    region_start.push(m);
    for (r, w) in region_start.windows(2).enumerate() {
        if w[1] - w[0] < 2 {
            return Err(BvpSetupError::RegionTooShort { region: r, nodes: w[1] - w[0] });
        }
    }
    for (idx, v) in g.y.iter().enumerate() {
        if !v.is_finite() {
            let node = idx / n;
            return Err(BvpSetupError::NonFiniteGuess { node, t: g.mesh[node], component: idx % n, value: *v });
        }
    }
    if let Some(component) = g.p.iter().position(|v| !v.is_finite()) {
        return Err(BvpSetupError::NonFiniteParam { component, value: g.p[component] });
    }
    Ok(Mesh { t: g.mesh.clone(), region_start })
}
