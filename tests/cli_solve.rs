//! `pontryagin solve`: the examples from a zero guess with automatic steps (costs against
//! bench/reference/direct_reference.json), the output folder, --json/--quiet, and a
//! continuation that cannot reach c = 1.

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::Path;

use cli_common::{bin, example, num as f, read_json};

/// direct_reference.json "one_link_fda".best_cost (the same FDA problem, dt = 0.001).
const ONE_LINK_FDA: f64 = 2.1212368823308;
/// direct_reference.json "one_link".best_cost (x2 <= 0.4 exactly): the FDA's own offset.
const ONE_LINK_TRUE: f64 = 2.1212365605905;
/// direct_reference.json "van_der_pol_fda".best_cost.
const VDP_FDA: f64 = 2.9538783579200;
/// `pontryagin compare examples/one_link.toml`, SCOP row (docs/compare.md): tol 1e-3, 24
/// interior points.
const ONE_LINK_SCOP: f64 = 2.1179548197;
/// The same, penalty row (eps = 1e-3): the cost without the penalty integral 0.0191.
const ONE_LINK_PENALTY: f64 = 2.1829676171;

fn out_dir(tag: &str) -> std::path::PathBuf {
    cli_common::out_dir("cli-solve", tag)
}

fn summary(dir: &Path) -> serde_json::Value {
    read_json(&dir.join("summary.json"))
}

#[test]
fn one_link_from_zero_guess() {
    let dir = out_dir("one-link");
    let out =
        bin().args(["solve", "--quiet", "--json", "--out"]).arg(&dir).arg(example("one_link.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = summary(&dir);
    assert_eq!(printed, s);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - ONE_LINK_FDA).abs() <= 1e-5, "J = {cost}");
    // The FDA (dt = 0.001) optimum lies above the true constrained optimum by ~3.2e-7.
    assert!(cost - ONE_LINK_TRUE > 0.0 && cost - ONE_LINK_TRUE < 1e-5, "gap {}", cost - ONE_LINK_TRUE);
    assert_eq!(f(&s, "final_time"), 2.0);
    assert!(s["parameters"].as_object().unwrap().is_empty());
    let speed = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "speed").unwrap();
    assert!(f(speed, "max_value") <= 1e-6, "max(x2) - 0.4 = {}", speed["max_value"]);
    assert!(f(&s, "max_violation") <= 1e-6);
    // One active arc of x2 <= 0.4, around t in [0.21, 0.73] (paper Fig. 4).
    let arcs = speed["active_arcs"].as_array().unwrap();
    assert_eq!(arcs.len(), 1, "{arcs:?}");
    assert!((arcs[0][0].as_f64().unwrap() - 0.21).abs() < 0.02, "{arcs:?}");
    assert!((arcs[0][1].as_f64().unwrap() - 0.73).abs() < 0.02, "{arcs:?}");
    assert_eq!(f(&s, "c"), 1.0);
    let steps = s["homotopy_steps"].as_u64().unwrap() as usize;
    assert!((2..=12).contains(&steps), "{steps} steps");
    let nodes = s["mesh_nodes"].as_u64().unwrap() as usize;
    assert!((100..2000).contains(&nodes), "{nodes} nodes");
    assert!(f(&s, "wall_time_s") > 0.0);
    assert!(s.get("message").is_none());
    // The one-link law (one control, a box and the FDA row) is continuous: no jumps.
    assert_eq!(s["jumps"].as_array().map(Vec::len), Some(0), "{}", s["jumps"]);
    assert!(s.get("penalized_cost").is_none() && s.get("penalty_integral").is_none() && s.get("scop").is_none());
    // Files: solution.csv columns and rows, one CSV per converged step, the plots.
    let csv = std::fs::read_to_string(dir.join("solution.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,x1,x2,u,lambda_x1,lambda_x2,mu["), "{header}");
    assert!(header.ends_with(",H"), "{header}");
    assert_eq!(csv.lines().count(), nodes + 1);
    let step_files = std::fs::read_dir(dir.join("homotopy"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("step_"))
        .count();
    assert_eq!(step_files, steps);
    for p in ["states.svg", "controls.svg", "costates.svg", "phase.svg"] {
        let svg = std::fs::read_to_string(dir.join(p)).unwrap();
        assert!(svg.contains("<svg"), "{p}");
        if p != "costates.svg" {
            assert!(svg.contains("rgb(200,200,200)") || svg.contains("#C8C8C8"), "{p}: no grey intermediates");
        }
    }
    assert!(std::fs::read_to_string(dir.join("states.svg")).unwrap().contains("x2 &lt;= 0.4"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn van_der_pol_from_zero_guess_c_then_dt() {
    let dir = out_dir("vdp");
    let out = bin().args(["solve", "--quiet", "--out"]).arg(&dir).arg(example("van_der_pol.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty() && out.stderr.is_empty(), "--quiet printed something");
    let s = summary(&dir);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - VDP_FDA).abs() <= 1e-5, "J = {cost}");
    let floor = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "floor").unwrap();
    assert!(f(floor, "max_value") <= 1e-6);
    assert!(std::fs::read_to_string(dir.join("phase.svg")).unwrap().contains("x1 &gt;= -0.4"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Minimum effort double integrator whose dynamics are NaN beyond c = 0.55 (sqrt of a
/// negative number): the continuation cannot reach c = 1. The `1e-300 x^2`, far below
/// round-off, makes the formula depend on the state, so that `check` cannot see the NaN of
/// the real problem and only the continuation meets it.
const UNREACHABLE: &str = r#"
[ocp]
name = "unreachable"
t0 = 0.0
tf = 1.0

[states]
x = { initial = 0.0, final = 1.0 }
v = { initial = 0.0, final = 0.0 }

[controls]
u = {}

[dynamics]
x = "v"
v = "u + sqrt(0.55 - c + 1e-300*x^2) - sqrt(0.55)"

[cost]
running = "0.5*u^2"

[homotopy.schedules]
auto = [ { parameter = "c", from = 0.0, to = 1.0 } ]
"#;

#[test]
fn continuation_that_cannot_reach_one_reports_the_last_converged_step() {
    let dir = out_dir("unreachable");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("unreachable.toml");
    std::fs::write(&file, UNREACHABLE).unwrap();
    let out = bin().args(["solve", "--json", "--out"]).arg(dir.join("out")).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s, summary(&dir.join("out")));
    assert_eq!(s["status"], "step_below_minimum");
    let reached = s["reached"]["value"].as_f64().unwrap();
    assert!(reached <= 0.55 && reached > 0.55 - 1e-3, "reached c = {reached}");
    assert_eq!(f(&s, "c"), reached);
    assert_eq!(s["reached"]["parameter"], "c");
    assert_eq!(s["reached"]["bvp_status"], "non_finite");
    let message = s["message"].as_str().unwrap();
    assert!(message.contains("minimum") && message.contains("non_finite"), "{message}");
    // The reported solution is the one at `reached`: x'' = u + sqrt(0.55 - c) - sqrt(0.55)
    // with minimum effort, rest to rest over x = 1: J = 6 + d^2/2, d = sqrt(0.55 - c) - sqrt(0.55)
    // (a constant force is absorbed by u = u0 - d with u0 = 6 - 12t, and int (u0 - d)^2/2 dt).
    let d = (0.55 - reached).sqrt() - 0.55f64.sqrt();
    let expected = 6.0 + 0.5 * d * d;
    assert!((f(&s, "cost") - expected).abs() < 1e-6, "J = {} vs {expected}", s["cost"]);
    let steps = s["homotopy_steps"].as_u64().unwrap() as usize;
    assert!(s["homotopy_attempts"].as_u64().unwrap() as usize > steps);
    let step_files = std::fs::read_dir(dir.join("out").join("homotopy")).unwrap().count();
    assert_eq!(step_files, steps + 1, "step files + steps.csv");
    assert!(dir.join("out").join("solution.csv").exists() && dir.join("out").join("states.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_first_step_that_fails_is_a_readable_error() {
    let dir = out_dir("no-step");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("never.toml");
    // NaN dynamics for every c: not even c = 0 converges.
    std::fs::write(&file, UNREACHABLE.replace("sqrt(0.55 - c + 1e-300*x^2) - sqrt(0.55)", "sqrt(-1 - c - x^2)")).unwrap();
    let out = bin().args(["solve", "--quiet", "--out"]).arg(dir.join("out")).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no continuation step converged: stage 0 in `c` failed at c = 0 with non_finite"),
        "{err}"
    );
    // where: the time and the variable
    assert!(err.contains("with non_finite: the right-hand side is not finite at t = 0 in `v'`"), "{err}");
    assert!(!err.contains("Stopped {"), "a Debug dump: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A Hamiltonian that is not convex in an unbounded control (here `-u^2` in the cost): the
/// run fails at once with the law's diagnosis (where, and what to add), printed as the run's
/// message, and the plots are this run's (a stale one of an earlier run is removed; those
/// with no finite data are left out), not reported instead of it.
#[test]
fn a_nonconvex_hamiltonian_is_reported_with_its_place() {
    let dir = out_dir("nonconvex");
    let out_path = dir.join("out");
    std::fs::create_dir_all(&out_path).unwrap();
    std::fs::write(out_path.join("states.svg"), "<svg>stale</svg>").unwrap();
    let file = dir.join("nonconvex.toml");
    let text = "[ocp]\nname = \"nonconvex\"\ntf = 1.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\n\
                [controls]\nu = {}\n\n[dynamics]\nx = \"u\"\n\n[cost]\nrunning = \"x^2 - u^2\"\n";
    std::fs::write(&file, text).unwrap();
    let out = bin().args(["solve", "--out"]).arg(&out_path).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nonconvex: value_failed"), "{err}");
    assert!(err.contains("at t = 0: the Hamiltonian is not strictly convex in the controls"), "{err}");
    assert!(err.contains("Add the regularization"), "{err}");
    assert!(!err.contains("no finite data"), "{err}");
    assert!(err.contains("(no step converged: the values above are those of the last iterate)"), "{err}");
    assert_eq!(read_json(&out_path.join("summary.json"))["status"], "value_failed");
    // The iterate's states and times are finite (the time grid is known even where the law
    // fails), so states.svg is this run's; the stale one is gone either way.
    let states = std::fs::read_to_string(out_path.join("states.svg")).unwrap_or_default();
    assert!(!states.contains("stale"), "a stale plot was left in place");
    assert!(out_path.join("solution.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_schedule_is_a_clear_error() {
    let out = bin()
        .args(["solve", "--schedule", "nope", "--out"])
        .arg(out_dir("nope"))
        .arg(example("one_link.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no homotopy schedule named `nope`") && err.contains("auto, paper"), "{err}");
}

/// The row of `method` of `pontryagin compare FILE --methods METHOD`.
fn compare_row(file: &str, method: &str, dir: &Path) -> serde_json::Value {
    let out = bin().args(["compare", "--quiet", "--methods", method, "--out"]).arg(dir).arg(example(file)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    read_json(&dir.join("compare.json"))["rows"][0].clone()
}

#[test]
fn scop_constraints_are_solved_by_scop_with_the_compare_cost() {
    let dir = out_dir("scop");
    let out = bin().args(["solve", "--quiet", "--out"]).arg(&dir).arg(example("one_link_scop.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&dir);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - ONE_LINK_SCOP).abs() < 1e-9, "J = {cost}");
    // The same solve as compare's SCOP row.
    let row = compare_row("one_link_scop.toml", "scop", &dir.join("compare"));
    assert_eq!(row["status"], "solved");
    assert!((cost - f(&row, "cost")).abs() < 1e-12, "solve {cost} vs compare {}", row["cost"]);
    // SCOP violates the bound between its points by less than its tolerance 1e-3 (7.4e-4).
    let speed = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "speed").unwrap();
    let v = f(speed, "max_violation");
    assert!(v > 1e-4 && v < 1e-3, "violation {v}");
    assert!((v - f(&row, "max_violation")).abs() < 1e-5, "solve {v} vs compare {}", row["max_violation"]);
    assert_eq!(f(&s, "max_violation"), v);
    let scop = &s["scop"];
    assert_eq!(scop["status"], "feasible");
    assert_eq!(scop["iterations"], 5);
    assert_eq!(scop["points"].as_array().unwrap().len(), 24);
    assert!(scop["point_constraints"].as_array().unwrap().iter().all(|c| c == "speed"));
    let history: Vec<f64> = scop["violation_history"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!((history[0] - 0.281).abs() < 1e-3, "unconstrained violation {}", history[0]);
    assert!(history.windows(2).all(|w| w[1] < w[0]) && history[5] < 1e-3, "{history:?}");
    assert_eq!(s["homotopy_steps"], 14, "unconstrained steps + 2 solves per iteration (as compare)");
    // The FDA's files: solution.csv with x2 over 0.4 by the violation at most, the plots.
    let csv = std::fs::read_to_string(dir.join("solution.csv")).unwrap();
    assert!(csv.lines().next().unwrap().starts_with("t,x1,x2,u,"));
    let max_x2 = csv.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap()).fold(f64::MIN, f64::max);
    assert!(max_x2 > 0.4 && max_x2 <= 0.4 + v + 1e-9, "max x2 = {max_x2}");
    assert!(dir.join("states.svg").exists() && dir.join("homotopy").join("steps.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn penalty_summary_reports_the_problem_cost_and_the_constraint() {
    let dir = out_dir("penalty");
    let out = bin().args(["solve", "--quiet", "--out"]).arg(&dir).arg(example("one_link_penalty.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&dir);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - ONE_LINK_PENALTY).abs() < 1e-9, "J = {cost}");
    let row = compare_row("one_link_penalty.toml", "penalty", &dir.join("compare"));
    assert!((cost - f(&row, "cost")).abs() < 1e-12, "solve {cost} vs compare {}", row["cost"]);
    // The penalized cost the continuation minimized = J + the penalty integral (0.0191).
    let (pj, p) = (f(&s, "penalized_cost"), f(&s, "penalty_integral"));
    assert!((p - 0.0191).abs() < 1e-4, "penalty integral {p}");
    assert!((pj - cost - p).abs() < 1e-12);
    // The penalty keeps x2 2.8e-3 below the bound: in `constraints`, no violation.
    let speed = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "speed").expect("speed listed");
    assert_eq!(speed["kind"], "state");
    let g = f(speed, "max_value");
    assert!((g + 2.84e-3).abs() < 1e-5, "max g = {g}");
    // The library samples g on the mesh's fine grid, compare on 16385 equally spaced
    // times: measured 1.7e-10 apart.
    assert!((g - f(&row, "max_g")).abs() < 1e-9, "max g {g} vs compare {}", row["max_g"]);
    assert_eq!(f(speed, "max_violation"), 0.0);
    assert_eq!(f(&s, "max_violation"), 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `solve FILE --method M` re-declares every state constraint: the FDA file one_link.toml
/// with `--method scop` / `--method penalty` is the same problem as one_link_scop.toml /
/// one_link_penalty.toml (eps = 1e-3, the default `--penalty-eps`), so the costs agree, and
/// they are the compare rows' values.
#[test]
fn method_flag_selects_the_state_constraint_method() {
    for (method, file, expected) in [("scop", "one_link_scop.toml", ONE_LINK_SCOP), ("penalty", "one_link_penalty.toml", ONE_LINK_PENALTY)] {
        let flagged = out_dir(&format!("method-{method}"));
        let out = bin().args(["solve", "--quiet", "--method", method, "--out"]).arg(&flagged).arg(example("one_link.toml")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let declared = out_dir(&format!("method-{method}-file"));
        let out = bin().args(["solve", "--quiet", "--out"]).arg(&declared).arg(example(file)).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let (a, b) = (summary(&flagged), summary(&declared));
        assert_eq!(a["status"], "converged");
        let (ja, jb) = (f(&a, "cost"), f(&b, "cost"));
        assert!((ja - jb).abs() < 1e-10, "{method}: flag {ja} vs file {jb}");
        assert!((ja - expected).abs() < 1e-9, "{method}: J = {ja}, compare gives {expected}");
    }
    // An FDA run of the FDA file is unchanged by `--method fda`.
    let dir = out_dir("method-fda");
    let out = bin().args(["solve", "--quiet", "--method", "fda", "--out"]).arg(&dir).arg(example("one_link.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j = f(&summary(&dir), "cost");
    assert!((j - ONE_LINK_FDA).abs() < 5e-8, "J = {j}");
    // A bad eps is refused with the flag's name.
    let out = bin().args(["solve", "--quiet", "--method", "penalty", "--penalty-eps", "0"]).arg(example("one_link.toml")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--penalty-eps must be positive"));
}

/// `--softness rho` makes the one-link FDA row soft (`h - rho mu = 0` where active): the
/// row is exceeded by rho mu and the cost falls below the hard FDA optimum, both linearly
/// in rho (measured: max(x2) - 0.4 = 5.85e-4 / 6.05e-5, J_FDA - J = 7.46e-3 / 7.54e-4 at
/// rho = 1e-5 / 1e-6, mu ~ 60 on the arc). A negative value is refused.
#[test]
fn softness_flag_relaxes_the_fda_row_linearly() {
    let run = |rho: &str| {
        let dir = out_dir(&format!("softness-{rho}"));
        let out = bin().args(["solve", "--quiet", "--softness", rho, "--out"]).arg(&dir).arg(example("one_link.toml")).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let s = summary(&dir);
        assert_eq!(s["status"], "converged", "rho = {rho}");
        (f(&s, "cost"), f(&s, "max_violation"))
    };
    let (j5, v5) = run("1e-5");
    let (j6, v6) = run("1e-6");
    assert!(v6 > 1e-5 && v5 > v6, "violations {v5:e} {v6:e}");
    assert!((8.0..12.0).contains(&(v5 / v6)), "violation ratio {}", v5 / v6);
    let (d5, d6) = (ONE_LINK_FDA - j5, ONE_LINK_FDA - j6);
    assert!(d6 > 1e-4, "J = {j6} not below the hard FDA optimum {ONE_LINK_FDA}");
    assert!((8.0..12.0).contains(&(d5 / d6)), "cost gap ratio {} ({d5:e}, {d6:e})", d5 / d6);
    let out = bin().args(["solve", "--quiet", "--softness=-1"]).arg(example("one_link.toml")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--softness must be finite and >= 0"));
}

/// `--jump-width` reaches the solver's options (a negative value is refused with the
/// option's name; 0, which turns the rule off, solves one_link to the same cost).
#[test]
fn jump_width_flag_is_checked_and_applied() {
    let out = bin().args(["solve", "--quiet", "--jump-width=-1"]).arg(example("one_link.toml")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("`jump_width` must be finite and >= 0"));
    let dir = out_dir("jump-width-0");
    let out = bin().args(["solve", "--quiet", "--jump-width", "0", "--out"]).arg(&dir).arg(example("one_link.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cost = f(&summary(&dir), "cost");
    assert!((cost - ONE_LINK_FDA).abs() <= 1e-5, "J = {cost}");
}

/// A negative number given to a numeric flag reaches the flag's own check (not clap's
/// "unexpected argument '-1'").
#[test]
fn negative_flag_values_get_the_flags_own_message() {
    for (flag, value, expected) in [
        ("--tol", "-1", "`tol` must be in (0, 1)"),
        ("--jump-width", "-0.5", "`jump_width` must be finite and >= 0"),
        ("--softness", "-1e-3", "--softness must be finite and >= 0"),
        ("--penalty-eps", "-1", "--penalty-eps must be positive"),
    ] {
        let out = bin().args(["solve", flag, value, "--out"]).arg(out_dir("negative")).arg(example("one_link.toml")).output().unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected) && !err.contains("unexpected argument"), "{flag} {value}: {err}");
    }
}

/// A problem without homotopy is one solve at c = 1, recorded as the run's one step (its
/// step file written, `homotopy_steps` 1). The problem has a closed form: min int u^2 with
/// x' = u, x(0) = 0, x(1) = 1 and int x dt = 0.3 gives x = 1.2 t^2 - 0.2 t, J = 1.48.
#[test]
fn a_problem_without_homotopy_is_one_recorded_step() {
    let dir = out_dir("direct-solve");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("integral.toml");
    let text = "[ocp]\nname = \"integral\"\ntf = 1.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\n\
                [controls]\nu = {}\n\n[dynamics]\nx = \"u\"\n\n[cost]\nrunning = \"u^2\"\n\n\
                [[integral_constraint]]\nname = \"mean\"\nintegrand = \"x\"\nvalue = 0.3\n";
    std::fs::write(&file, text).unwrap();
    let out = bin().args(["solve", "--quiet", "--out"]).arg(dir.join("out")).arg(&file).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&dir.join("out"));
    assert_eq!(s["status"], "converged");
    assert!((f(&s, "cost") - 1.48).abs() < 1e-8, "J = {}", s["cost"]);
    assert_eq!((s["homotopy_steps"].as_u64(), s["homotopy_attempts"].as_u64()), (Some(1), Some(1)));
    let steps: Vec<String> = std::fs::read_dir(dir.join("out").join("homotopy"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(steps.iter().any(|n| n.starts_with("step_000_c_1")), "{steps:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
