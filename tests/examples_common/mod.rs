//! Shared helpers of `tests/examples_indirect.rs` and `tests/examples_direct.rs`: read an
//! example file, solve it as `pontryagin solve` does, read the CasADi reference costs of
//! bench/reference/direct_reference.json, and check a solution independently of the
//! library's own report (constraints on a fine grid of the cubic Hermite interpolant,
//! boundary values, constancy of the Hamiltonian).
#![allow(dead_code)]

use std::path::PathBuf;

use pontryagin::expr::Expr;
use pontryagin::indirect::solve_ocp;
use pontryagin::indirect::{OcpRun, OcpSolution};
use pontryagin::ocp::{self, Ocp, SettingsOverlay, StateConstraintMethod};
use pontryagin::problem_file::{read_problem_file, read_problem_file_with_solver, BvpFile, Problem};
use pontryagin::{ScheduleChoice, SolveSettings};

/// Sub-intervals per mesh interval of the fine grid of [`fine_grid_max_g`] (the library's
/// own report uses 8, `SolveSettings::fine_grid_per_interval`; a different grid makes
/// the check independent of it).
pub const FINE_SUB: usize = 10;

/// Path of a file in `examples/`.
#[must_use]
pub fn example_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples").join(file)
}

/// Reads `examples/<file>` as an OCP; panics with the rendered diagnostics otherwise.
#[must_use]
pub fn load_ocp(file: &str) -> Ocp {
    match read_problem_file(example_path(file)) {
        Ok(Problem::Ocp(o)) => *o,
        Ok(Problem::Bvp(_)) => panic!("{file} is a plain BVP file, expected an OCP"),
        Err(e) => panic!("{file} does not parse:\n{e}"),
    }
}

/// Reads `examples/<file>` as a plain BVP file.
#[must_use]
pub fn load_bvp(file: &str) -> BvpFile {
    match read_problem_file(example_path(file)) {
        Ok(Problem::Bvp(b)) => *b,
        Ok(Problem::Ocp(_)) => panic!("{file} is an OCP file, expected a plain BVP"),
        Err(e) => panic!("{file} does not parse:\n{e}"),
    }
}

/// The `[solver]` table of `examples/<file>` (none given: all `None`).
#[must_use]
pub fn solver_options(file: &str) -> SettingsOverlay {
    match read_problem_file_with_solver(example_path(file), &SolveSettings::check_overlay) {
        Ok(f) => f.solver,
        Err(e) => panic!("{file} does not parse:\n{e}"),
    }
}

/// The indirect solve of `pontryagin solve FILE` (src/cli/solve.rs): default settings with
/// the `[solver]` table of the example file the problem comes from
/// (`examples/<ocp.name>.toml`, every OCP example is named after its file), the file's
/// default schedule, zero guess.
pub fn solve_like_cli(ocp: &Ocp) -> OcpRun {
    let file = format!("{}.toml", ocp.name);
    assert!(example_path(&file).exists(), "{}: no example file {file}", ocp.name);
    let settings = SolveSettings::default().overlaid(&solver_options(&file));
    solve_ocp(ocp, &settings, &ScheduleChoice::ProblemDefault, None)
        .unwrap_or_else(|e| panic!("{}: solve_ocp refused the problem: {e}", ocp.name))
}

/// bench/reference/direct_reference.json, parsed.
#[must_use]
pub fn reference_json() -> serde_json::Value {
    read_json("direct_reference.json")
}

/// bench/reference/`file`, parsed.
#[must_use]
pub fn read_json(file: &str) -> serde_json::Value {
    let path = format!("{}/bench/reference/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The reference file of `problem`: bench/reference/abb_reference.json for the ABB arm
/// (bench/reference/abb_reference.py), else direct_reference.json (direct_reference.py).
#[must_use]
pub fn reference_for(problem: &str) -> serde_json::Value {
    if problem.starts_with("abb") {
        read_json("abb_reference.json")
    } else {
        reference_json()
    }
}

/// `best_cost` and `error_estimate` of `problem` in its reference file.
#[must_use]
pub fn reference_best(problem: &str) -> (f64, f64) {
    let json = reference_for(problem);
    let entry = &json[problem];
    let best = entry["best_cost"].as_f64().unwrap_or_else(|| panic!("direct_reference.json: no {problem}.best_cost"));
    let err = entry["error_estimate"].as_f64().unwrap_or_else(|| panic!("no {problem}.error_estimate"));
    (best, err)
}

/// The reference cost of `problem` on its uniform mesh of `intervals` intervals.
#[must_use]
pub fn reference_uniform(problem: &str, intervals: u64) -> f64 {
    reference_for(problem)[problem]["uniform"]
        .as_array()
        .unwrap_or_else(|| panic!("direct_reference.json: no {problem}.uniform"))
        .iter()
        .find(|e| e["intervals"].as_u64() == Some(intervals))
        .and_then(|e| e["cost"].as_f64())
        .unwrap_or_else(|| panic!("direct_reference.json: no {problem} uniform entry with {intervals} intervals"))
}

/// Evaluates `e` at time `t`, states `x`, controls `u`, parameters `b`, with the file's
/// constants and `c = 1` (the real problem).
pub fn eval(ocp: &Ocp, e: &Expr, t: f64, x: &[f64], u: &[f64], b: &[f64]) -> f64 {
    let lookup = |name: &str| {
        if let Some(i) = ocp.states.iter().position(|s| s.name == name) {
            return Some(x[i]);
        }
        if let Some(j) = ocp.controls.iter().position(|s| s.name == name) {
            return Some(u[j]);
        }
        if let Some(k) = ocp.parameters.iter().position(|s| s.name == name) {
            return Some(b[k]);
        }
        match name {
            ocp::HOMOTOPY => Some(1.0),
            ocp::TIME => Some(t),
            ocp::INITIAL_TIME => Some(ocp.horizon.t0),
            _ => ocp.constant_value(name),
        }
    };
    e.eval(&lookup).unwrap_or_else(|err| panic!("{}: cannot evaluate {e:?}: {err}", ocp.name))
}

/// `f(x, u, b, t)` of the file.
pub fn dynamics(ocp: &Ocp, t: f64, x: &[f64], u: &[f64], b: &[f64]) -> Vec<f64> {
    ocp.dynamics.iter().map(|f| eval(ocp, f, t, x, u, b)).collect()
}

/// The cubic Hermite interpolant on `[t_a, t_b]` with values `xa, xb` and slopes `fa, fb`,
/// at `s` in `[0, 1]`: `h00 xa + h10 h fa + h01 xb + h11 h fb` with
/// `h00 = 2s^3 - 3s^2 + 1`, `h10 = s^3 - 2s^2 + s`, `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2`.
/// The BVP solver's continuous extension is this cubic (ARCHITECTURE.md, bvp/).
fn hermite(h: f64, s: f64, xa: &[f64], fa: &[f64], xb: &[f64], fb: &[f64]) -> Vec<f64> {
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
    (0..xa.len()).map(|i| h00 * xa[i] + h10 * h * fa[i] + h01 * xb[i] + h11 * h * fb[i]).collect()
}

/// Largest value of every state constraint function `g` (the `g <= 0` form, the original
/// constraint, not its FDA form) of `ocp` over a fine grid: [`FINE_SUB`] sub-intervals per
/// mesh interval of `sol`, the states given by the cubic Hermite interpolant through the
/// node values with slopes `f(x_k, u_k)` computed here from the file's dynamics. In the
/// order of `ocp.state_constraints`.
#[must_use]
pub fn fine_grid_max_g(ocp: &Ocp, sol: &OcpSolution) -> Vec<f64> {
    let b = &sol.parameters;
    let slopes: Vec<Vec<f64>> =
        (0..sol.t.len()).map(|k| dynamics(ocp, sol.t[k], &sol.states[k], &sol.controls[k], b)).collect();
    let mut max = vec![f64::NEG_INFINITY; ocp.state_constraints.len()];
    let mut check = |t: f64, x: &[f64]| {
        for (m, sc) in max.iter_mut().zip(&ocp.state_constraints) {
            *m = m.max(eval(ocp, &sc.g, t, x, &[], b));
        }
    };
    for k in 0..sol.t.len() - 1 {
        let h = sol.t[k + 1] - sol.t[k];
        if h <= 0.0 {
            // a multipoint interface (SCOP): the node is repeated
            continue;
        }
        for j in 0..FINE_SUB {
            let s = j as f64 / FINE_SUB as f64;
            let x = hermite(h, s, &sol.states[k], &slopes[k], &sol.states[k + 1], &slopes[k + 1]);
            check(sol.t[k] + s * h, &x);
        }
    }
    let last = sol.t.len() - 1;
    check(sol.t[last], &sol.states[last]);
    max
}

/// Largest violation of the control bounds at the mesh nodes, `max(lo - u, u - hi, 0)`
/// (bounds evaluated from the file at c = 1).
#[must_use]
pub fn node_control_violation(ocp: &Ocp, sol: &OcpSolution) -> f64 {
    let mut worst: f64 = 0.0;
    for (j, c) in ocp.controls.iter().enumerate() {
        let lo = c.lower.as_ref().map(|e| ocp.eval_value(e, 1.0).unwrap());
        let hi = c.upper.as_ref().map(|e| ocp.eval_value(e, 1.0).unwrap());
        for u in &sol.controls {
            if let Some(lo) = lo {
                worst = worst.max(lo - u[j]);
            }
            if let Some(hi) = hi {
                worst = worst.max(u[j] - hi);
            }
        }
    }
    worst
}

/// Largest `|x_i(end) - fixed value|` over the fixed initial and final states.
#[must_use]
pub fn boundary_error(ocp: &Ocp, sol: &OcpSolution) -> f64 {
    let (first, last) = (&sol.states[0], &sol.states[sol.states.len() - 1]);
    let mut worst: f64 = 0.0;
    for (i, s) in ocp.states.iter().enumerate() {
        if let Some(v) = s.initial.value() {
            worst = worst.max((first[i] - ocp.eval_value(v, 1.0).unwrap()).abs());
        }
        if let Some(v) = s.terminal.value() {
            worst = worst.max((last[i] - ocp.eval_value(v, 1.0).unwrap()).abs());
        }
    }
    worst
}

/// `max H - min H` over the mesh nodes: zero along an extremal of an autonomous problem
/// with fixed final time (H is a first integral: dH/dt = dH/dt|explicit = 0).
#[must_use]
pub fn hamiltonian_spread(sol: &OcpSolution) -> f64 {
    let (lo, hi) = sol
        .hamiltonian
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)));
    hi - lo
}

/// The names the library's report must list for `ocp`: `u >= lo` / `u <= hi` for every
/// finite control bound (as printed by the library, e.g. `u >= -10`) and the name of every
/// state constraint (the penalty ones too: the chain folds them into L, and the report
/// still lists them with their max g).
#[must_use]
pub fn expected_constraint_names(ocp: &Ocp) -> Vec<String> {
    let mut names = Vec::new();
    for c in &ocp.controls {
        if let Some(lo) = &c.lower {
            names.push(format!("{} >= {}", c.name, ocp.eval_value(lo, 1.0).unwrap()));
        }
        if let Some(hi) = &c.upper {
            names.push(format!("{} <= {}", c.name, ocp.eval_value(hi, 1.0).unwrap()));
        }
    }
    names.extend(ocp.state_constraints.iter().map(|s| s.name.clone()));
    names
}

/// `ocp` with every FDA state constraint `g(x, t) <= 0` replaced by the mixed constraint
/// the indirect chain actually solves, `g(x + f(x, u) dt, t + dt) + kappa <= 0`
/// (`StateConstraintMethod::Fda`, the paper's eq 25), so that a direct method solves the
/// same problem as the indirect FDA. Other state constraints are kept.
#[must_use]
pub fn fda_as_mixed(ocp: &Ocp) -> Ocp {
    let mut out = ocp.clone();
    let mut kept = Vec::new();
    for sc in &ocp.state_constraints {
        match &sc.method {
            // The softness only changes how the indirect control law enforces the row.
            StateConstraintMethod::Fda { dt, kappa, .. } => {
                let mut pairs: Vec<(Expr, Expr)> = ocp
                    .states
                    .iter()
                    .zip(&ocp.dynamics)
                    .map(|(s, f)| {
                        let x = Expr::symbol(&s.name);
                        (x.clone(), &x + f * dt)
                    })
                    .collect();
                pairs.push((ocp::time(), ocp::time() + dt));
                out.mixed_constraints
                    .push(ocp::MixedConstraint { name: format!("{}_fda", sc.name), h: sc.g.substitute(&pairs) + kappa, softness: Expr::zero() });
            }
            _ => kept.push(sc.clone()),
        }
    }
    out.state_constraints = kept;
    out
}

/// `int_{t0}^{tf} v(t, x(t)) dt` by the composite Simpson rule on the fine grid of
/// [`fine_grid_max_g`] ([`FINE_SUB`] = 10 sub-intervals, even, per mesh interval; x the
/// cubic Hermite interpolant of the node values).
pub fn fine_grid_integral(ocp: &Ocp, sol: &OcpSolution, v: &dyn Fn(f64, &[f64]) -> f64) -> f64 {
    let b = &sol.parameters;
    let slopes: Vec<Vec<f64>> =
        (0..sol.t.len()).map(|k| dynamics(ocp, sol.t[k], &sol.states[k], &sol.controls[k], b)).collect();
    let mut total = 0.0;
    for k in 0..sol.t.len() - 1 {
        let h = sol.t[k + 1] - sol.t[k];
        if h <= 0.0 {
            continue;
        }
        let d = h / FINE_SUB as f64;
        for j in 0..=FINE_SUB {
            let s = j as f64 / FINE_SUB as f64;
            let x = hermite(h, s, &sol.states[k], &slopes[k], &sol.states[k + 1], &slopes[k + 1]);
            let w = if j == 0 || j == FINE_SUB { 1.0 } else if j % 2 == 1 { 4.0 } else { 2.0 };
            total += w * d / 3.0 * v(sol.t[k] + s * h, &x);
        }
    }
    total
}

/// Allowed error of the indirect cost (BVP tolerance 1e-6 on the collocation residual) per
/// example, about 3-4x the measured error against the reference optimum: one_link 1.4e-8,
/// one_link_unconstrained 4.4e-10, van_der_pol 4.7e-9, van_der_pol_unconstrained 5.6e-9;
/// abb_irb6400 1.4e-10 and abb_irb6400_constrained 3.8e-10 (below the FDA optimum) against
/// bench/reference/abb_reference.json.
#[must_use]
pub fn indirect_cost_tol(file: &str) -> f64 {
    match file {
        "one_link.toml" => 5e-8,
        "one_link_unconstrained.toml" => 2e-9,
        "van_der_pol.toml" | "van_der_pol_unconstrained.toml" => 2e-8,
        "abb_irb6400.toml" => 1e-9,
        "abb_irb6400_constrained.toml" => 2e-9,
        _ => panic!("no indirect cost tolerance for {file}"),
    }
}
