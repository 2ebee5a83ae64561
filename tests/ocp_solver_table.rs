//! The `[solver]` table of OCP files (docs/problem-format.md): the options read next to the
//! problem, the tolerance and step limits a solve actually uses, command-line flags over
//! the file, and the errors (insta snapshots, a public interface like tests/ocp_errors.rs).

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::{Path, PathBuf};

use cli_common::{bin, example, num, read_json, stderr};
use pontryagin::problem_file::{parse_problem, parse_problem_with_solver, ProblemFile};
use pontryagin::{SettingsOverlay, SolveSettings};

/// bench/reference/direct_reference.json "van_der_pol_unconstrained".best_cost.
const VDP_UNCONSTRAINED: f64 = 2.867261045221875;

/// examples/van_der_pol_unconstrained.toml with `solver` appended (a `[solver]` table).
fn vdp_with(solver: &str) -> String {
    let text = std::fs::read_to_string(example("van_der_pol_unconstrained.toml")).unwrap();
    format!("{text}\n{solver}")
}

/// Writes `text` to a fresh file and returns (file, output folder).
fn write_case(tag: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = cli_common::out_dir("solver-table", tag);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("problem.toml");
    std::fs::write(&file, text).unwrap();
    (file, dir.join("out"))
}

/// `pontryagin solve --json` of `file` with `flags`: summary.json.
fn solve(file: &Path, out: &Path, flags: &[&str]) -> serde_json::Value {
    let o = bin().args(["solve", "--quiet", "--json", "--out"]).arg(out).args(flags).arg(file).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    read_json(&out.join("summary.json"))
}

/// `text` read with its `[solver]` table checked over the default settings.
fn read(text: &str) -> ProblemFile {
    parse_problem_with_solver("vdp.toml", text, &SolveSettings::check_overlay).unwrap()
}

#[test]
fn options_are_read_next_to_the_problem() {
    let text = vdp_with(
        "[solver]\ntol = 1e-7\nbc_tol = 1e-8\nmax_nodes = 5000\nmax_newton_iterations = 30\n\
         max_newton_failures = 7\njump_width = 1e-2\ninitial_step = 0.05\nmin_step = 1e-6\nmax_step = 0.5\nmax_steps = 100\npath_tol = 1e-4\nscop_tol = 1e-4\n",
    );
    let f = read(&text);
    let want = SettingsOverlay {
        tol: Some(1e-7),
        bc_tol: Some(1e-8),
        max_nodes: Some(5000),
        max_newton_iterations: Some(30),
        max_newton_failures: Some(7),
        jump_width: Some(1e-2),
        initial_step: Some(0.05),
        min_step: Some(1e-6),
        max_step: Some(0.5),
        max_steps: Some(100),
        path_tol: Some(1e-4),
        scop_tol: Some(1e-4),
    };
    assert_eq!(f.solver, want);
    // the problem is the same as without the table
    let plain = parse_problem("vdp.toml", &vdp_with("")).unwrap();
    assert_eq!(format!("{:?}", f.problem), format!("{plain:?}"));
    // without the table: nothing set
    assert_eq!(read(&vdp_with("")).solver, SettingsOverlay::default());
    // applied to the settings
    let s = SolveSettings::default().overlaid(&want);
    let bvp = &s.bvp;
    assert_eq!((bvp.tol, bvp.bc_tol, bvp.max_nodes, bvp.max_newton_iterations), (1e-7, 1e-8, 5000, 30));
    assert_eq!(bvp.max_newton_failures, 7);
    assert_eq!(bvp.jump_width, 1e-2);
    let steps = &s.steps;
    assert_eq!((steps.initial_step, steps.min_step, steps.max_step, steps.max_steps), (0.05, 1e-6, 0.5, 100));
    assert_eq!(steps.path_tol, 1e-4);
    assert_eq!(s.scop.tol, 1e-4);
    // and read back knob by knob
    assert_eq!(s.knob_values(), want);
}

#[test]
fn tol_alone_sets_bc_tol_and_numbers_may_use_constants() {
    let text = vdp_with("[solver]\ntol = \"tight\"\n").replace("[states]", "[constants]\ntight = 1e-7\n\n[states]");
    let f = read(&text);
    assert_eq!(f.solver.tol, Some(1e-7));
    let bvp = SolveSettings::default().overlaid(&f.solver).bvp;
    assert_eq!((bvp.tol, bvp.bc_tol), (1e-7, 1e-7));
}

/// The file's tolerance is the one the solve uses: with `tol = 1e-7` the residual is below
/// 1e-7 and the cost within 1e-9 of the reference; the default tolerance (1e-6) misses
/// that, and `tol = 1e-4` lands on a coarser mesh with a residual above 1e-6.
#[test]
fn file_tolerance_is_used() {
    let (file, out) = write_case("tight", &vdp_with("[solver]\ntol = 1e-7\n"));
    let tight = solve(&file, &out, &[]);
    let (file, out) = write_case("default", &vdp_with(""));
    let default = solve(&file, &out, &[]);
    let (file, out) = write_case("loose", &vdp_with("[solver]\ntol = 1e-4\n"));
    let loose = solve(&file, &out, &[]);
    for s in [&tight, &default, &loose] {
        assert_eq!(s["status"], "converged");
    }
    assert!(num(&tight, "max_residual") <= 1e-7, "{}", tight["max_residual"]);
    assert!((num(&tight, "cost") - VDP_UNCONSTRAINED).abs() < 1e-9, "{}", tight["cost"]);
    assert!(num(&default, "max_residual") <= 1e-6 && num(&default, "max_residual") > 1e-7);
    assert!((num(&default, "cost") - VDP_UNCONSTRAINED).abs() > 1e-9, "{}", default["cost"]);
    assert!(num(&loose, "max_residual") > 1e-6 && num(&loose, "max_residual") <= 1e-4);
    let nodes = |s: &serde_json::Value| num(s, "mesh_nodes");
    assert!(nodes(&loose) < nodes(&default) && nodes(&default) < nodes(&tight));
}

/// `--tol` wins over the file's `tol`: the file with `tol = 1e-4` solved with `--tol 1e-7`
/// is exactly the solve of the file with `tol = 1e-7` (same mesh, same cost), keys the
/// flags do not give stay the file's (`max_step = 0.1`: at least 10 converged steps over c in [0, 1], 5 by default).
#[test]
fn flags_override_the_file() {
    let (file, out) = write_case("flag-tight", &vdp_with("[solver]\ntol = 1e-4\nmax_step = 0.1\n"));
    let by_flag = solve(&file, &out, &["--tol", "1e-7"]);
    let (file, out) = write_case("file-tight", &vdp_with("[solver]\ntol = 1e-7\nmax_step = 0.1\n"));
    let by_file = solve(&file, &out, &[]);
    assert_eq!(by_flag["mesh_nodes"], by_file["mesh_nodes"]);
    assert_eq!(by_flag["cost"], by_file["cost"]);
    assert!(num(&by_flag, "max_residual") <= 1e-7);
    assert!(num(&by_flag, "homotopy_steps") >= 10.0, "{}", by_flag["homotopy_steps"]);
    // and --max-step over the file's max_step: the default schedule's fewer steps
    let (file, out) = write_case("flag-step", &vdp_with("[solver]\nmax_step = 0.1\n"));
    let free = solve(&file, &out, &["--max-step", "1"]);
    assert!(num(&free, "homotopy_steps") < 10.0, "{}", free["homotopy_steps"]);
}

/// A flag that conflicts with the file's value is an error naming both.
#[test]
fn conflicting_flag_and_file_is_an_error() {
    let (file, out) = write_case("conflict", &vdp_with("[solver]\nmin_step = 0.01\n"));
    let o = bin().args(["solve", "--quiet", "--out"]).arg(&out).args(["--max-step", "0.001"]).arg(&file).output().unwrap();
    assert!(!o.status.success());
    insta::assert_snapshot!(stderr(&o).trim_end());
}

/// The error of the file with `solver` appended, its `[solver]` checked over the defaults.
fn error_of(solver: &str) -> String {
    match parse_problem_with_solver("problem.toml", &vdp_with(solver), &SolveSettings::check_overlay) {
        Ok(p) => panic!("expected an error, got {:?}", p.problem),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_key() {
    insta::assert_snapshot!(error_of("[solver]\nmax_node = 5000\n"));
}

#[test]
fn wrong_type() {
    insta::assert_snapshot!(error_of("[solver]\nmax_nodes = 1.5e3\n"));
}

#[test]
fn not_a_number() {
    insta::assert_snapshot!(error_of("[solver]\ntol = \"small\"\n"));
}

#[test]
fn nonpositive_tolerance() {
    insta::assert_snapshot!(error_of("[solver]\ntol = 0\n"));
}

#[test]
fn too_few_nodes() {
    insta::assert_snapshot!(error_of("[solver]\nmax_nodes = 5\n"));
}

#[test]
fn negative_count() {
    insta::assert_snapshot!(error_of("[solver]\nmax_steps = -3\n"));
}

#[test]
fn min_step_above_max_step() {
    insta::assert_snapshot!(error_of("[solver]\nmin_step = 0.5\nmax_step = 0.1\n"));
}

#[test]
fn max_step_below_default_min_step() {
    insta::assert_snapshot!(error_of("[solver]\nmax_step = 1e-5\n"));
}

#[test]
fn several_errors_in_file_order() {
    insta::assert_snapshot!(error_of("[solver]\ntol = 2\nbc_tol = -1\nmax_newton_iterations = 0\n"));
}

#[test]
fn bvp_files_have_no_solver_table() {
    let text = std::fs::read_to_string(example("bvp_bratu.toml")).unwrap();
    let e = match parse_problem("bratu.toml", &format!("{text}\n[solver]\ntol = 1e-5\n")) {
        Ok(p) => panic!("expected an error, got {p:?}"),
        Err(e) => e.to_string(),
    };
    insta::assert_snapshot!(e);
}

/// `scop_tol` of the file is SCOP's stopping tolerance (`max g <= scop_tol`), and
/// `--scop-tol` wins over it: examples/one_link_scop.toml stops at max g = 1.5e-3 with the
/// file's 2e-3, and goes on to max g < 1e-4 with the flag's 1e-4.
#[test]
fn scop_tol_from_the_file_and_the_flag() {
    let text = std::fs::read_to_string(example("one_link_scop.toml")).unwrap();
    let (file, out) = write_case("scop-file", &format!("{text}\n[solver]\nscop_tol = 2e-3\n"));
    let by_file = solve(&file, &out, &[]);
    let (file, out) = write_case("scop-flag", &format!("{text}\n[solver]\nscop_tol = 2e-3\n"));
    let by_flag = solve(&file, &out, &["--scop-tol", "1e-4"]);
    let last = |s: &serde_json::Value| {
        let h = s["scop"]["violation_history"].as_array().unwrap();
        (h.len(), h[h.len() - 1].as_f64().unwrap())
    };
    assert_eq!(num(&by_file["scop"], "tol"), 2e-3);
    assert_eq!(num(&by_flag["scop"], "tol"), 1e-4);
    let ((n_file, g_file), (n_flag, g_flag)) = (last(&by_file), last(&by_flag));
    assert!(g_file <= 2e-3 && g_file > 1e-4, "{g_file}");
    assert!(g_flag <= 1e-4, "{g_flag}");
    assert!(n_flag > n_file);
}

/// `verify` solves the indirect side with the file's `[solver]` too (and its flags over
/// it): the same mesh as `solve` of the same file.
#[cfg(feature = "ipopt")]
#[test]
fn verify_uses_the_file_and_the_flags() {
    let (file, out) = write_case("verify", &vdp_with("[solver]\ntol = 1e-7\n"));
    let solved = solve(&file, &out, &[]);
    let verify = |flags: &[&str], tag: &str| {
        let dir = out.with_file_name(tag);
        let o = bin().args(["verify", "--quiet", "--json", "--nodes", "50", "--out"]).arg(&dir).args(flags).arg(&file).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        read_json(&dir.join("verify.json"))
    };
    let by_file = verify(&[], "verify-file");
    assert_eq!(by_file["indirect_nodes"], solved["mesh_nodes"]);
    assert_eq!(by_file["indirect_cost"], solved["cost"]);
    let by_flag = verify(&["--tol", "1e-4"], "verify-flag");
    assert!(num(&by_flag, "indirect_nodes") < num(&by_file, "indirect_nodes"));
}

#[test]
fn jump_width_must_be_finite_and_not_negative() {
    let e = error_of("[solver]\njump_width = -1e-3\n");
    assert!(e.contains("`jump_width` must be finite and >= 0"), "{e}");
    assert!(e.contains("jump_width = -1e-3"), "the message shows the line: {e}");
}

#[test]
fn max_newton_failures_must_be_at_least_one() {
    let e = error_of("[solver]\nmax_newton_failures = 0\n");
    assert!(e.contains("`max_newton_failures` must be at least 1"), "{e}");
    assert!(e.contains("max_newton_failures = 0"), "the message shows the line: {e}");
}

/// The defaults of the one settings tree are the numbers the solves always used: BVP
/// tol = bc_tol = 1e-6, 100000 nodes, 20 Newton iterations, 10 failures, the BVP core's
/// own defaults otherwise; the control law's, the step control's and SCOP's defaults.
#[test]
fn defaults_are_the_old_numbers() {
    use pontryagin::bvp::MeshControl;
    use pontryagin::homotopy::Predictor;
    use pontryagin::indirect::scop::PointRule;
    use pontryagin::indirect::{InfeasiblePolicy, JacobianMode, MultiplierHomotopy};
    let s = SolveSettings::default();
    let b = &s.bvp;
    assert_eq!((b.tol, b.bc_tol, b.max_nodes, b.max_newton_iterations, b.max_newton_failures), (1e-6, 1e-6, 100_000, 20, 10));
    assert_eq!((b.newton_tol_fraction, b.armijo_sigma, b.backtrack_factor, b.max_backtracks), (0.05, 0.2, 0.5, 4));
    assert_eq!((b.jacobian_reuse_contraction, b.coarsen, b.coarsen_fraction), (0.5, true, 0.05));
    assert_eq!((b.fd_step, b.max_refinements, b.mesh_control, b.jump_width), (f64::EPSILON.sqrt(), 100, MeshControl::Adaptive, 1e-3));
    let l = &s.law;
    assert_eq!((l.infeasible, l.jacobian), (InfeasiblePolicy::MixedOverBoxes, JacobianMode::Analytic));
    assert_eq!((l.max_active_set_changes, l.max_newton_iterations, l.newton_tol), (50, 30, 1e-13));
    assert_eq!((l.feasibility_tol, l.multiplier_tol, l.closed_form, l.enumerate_dependent), (1e-11, 1e-11, true, true));
    assert!(!s.chain.cost_state);
    assert_eq!(s.multiplier_homotopy, MultiplierHomotopy::None);
    let st = &s.steps;
    assert_eq!((st.initial_step, st.min_step, st.max_step, st.grow, st.shrink), (0.2, 1.0 / 8192.0, 1.0, 2.0, 0.5));
    assert_eq!((st.fast_iterations, st.slow_iterations, st.max_steps, st.predictor), (8, 16, 400, Predictor::Secant));
    let sc = &s.scop;
    assert_eq!((sc.tol, sc.max_iterations, sc.samples_per_interval, sc.min_separation, sc.rule), (1e-3, 30, 8, 1e-3, PointRule::ArcMaxima));
    assert_eq!((s.fine_grid_per_interval, s.active_tol), (8, 1e-6));
    assert_eq!(s.validate(), Ok(()));
    // every knob reads back its default
    let k = s.knob_values();
    assert_eq!((k.tol, k.bc_tol, k.max_nodes, k.scop_tol, k.min_step), (Some(1e-6), Some(1e-6), Some(100_000), Some(1e-3), Some(1.0 / 8192.0)));
    assert_eq!(k.given(), SettingsOverlay::KEYS);
}

/// Key by key: a flag over the file, the file over the default; `tol` alone sets `bc_tol`
/// too, a `bc_tol` of a lower source stays (it is its own key).
#[test]
fn precedence_flag_over_file_over_default() {
    let file = read(&vdp_with("[solver]\ntol = 1e-7\nbc_tol = 1e-9\nmax_step = 0.1\nmax_steps = 50\n")).solver;
    let flags = SettingsOverlay { tol: Some(1e-5), max_step: Some(0.5), ..SettingsOverlay::default() };
    let s = SolveSettings::default().overlaid(&flags.or(&file));
    assert_eq!((s.bvp.tol, s.bvp.bc_tol), (1e-5, 1e-9));
    assert_eq!((s.steps.max_step, s.steps.max_steps), (0.5, 50));
    assert_eq!((s.steps.min_step, s.bvp.max_nodes, s.scop.tol), (1.0 / 8192.0, 100_000, 1e-3));
    // only the file: its values
    let s = SolveSettings::default().overlaid(&file);
    assert_eq!((s.bvp.tol, s.bvp.bc_tol, s.steps.max_step), (1e-7, 1e-9, 0.1));
    // only the flags: tol sets bc_tol
    let s = SolveSettings::default().overlaid(&flags);
    assert_eq!((s.bvp.tol, s.bvp.bc_tol), (1e-5, 1e-5));
}

/// The one validation refuses settings built in Rust too, and the solve checks them first.
#[test]
fn invalid_settings_are_refused_by_the_solve() {
    use pontryagin::indirect::SolveOcpError;
    let mut s = SolveSettings::default();
    s.steps.min_step = 0.5;
    s.steps.max_step = 0.25;
    s.bvp.max_nodes = 10;
    let e = s.validate().unwrap_err();
    let keys: Vec<&str> = e.problems.iter().map(|p| p.keys[0]).collect();
    assert_eq!(keys, ["max_nodes", "max_step"]);
    let ocp = match parse_problem("vdp.toml", &vdp_with("")).unwrap() {
        pontryagin::problem_file::Problem::Ocp(o) => *o,
        pontryagin::problem_file::Problem::Bvp(_) => unreachable!(),
    };
    match pontryagin::Solver::new(&ocp).settings(s).solve() {
        Err(SolveOcpError::Settings(err)) => assert_eq!(err, e),
        other => panic!("expected a settings error, got {other:?}"),
    }
    // a BVP setting that is no knob, by its field name
    let mut s = SolveSettings::default();
    s.bvp.armijo_sigma = 0.7;
    let e = s.validate().unwrap_err();
    assert_eq!(e.problems[0].keys, ["armijo_sigma"]);
    assert!(e.to_string().contains("`bvp.armijo_sigma` must be in (0, 0.5), got 0.7"), "{e}");
}

/// Every flag of `solve --help`'s solver heading is a `[solver]` key and every key is a
/// flag (both come from `pontryagin::solver_knobs!`).
#[test]
fn every_key_is_a_flag_and_every_flag_a_key() {
    let o = bin().args(["solve", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    let section = help.split("Solver (override the file's [solver]):").nth(1).expect("the solver heading");
    let flags: Vec<String> = section
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("--"))
        .map(|l| l.split_whitespace().next().unwrap_or("").replace('-', "_"))
        .collect();
    assert_eq!(flags, SettingsOverlay::KEYS);
}
