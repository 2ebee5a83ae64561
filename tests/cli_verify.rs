//! `pontryagin verify FILE`: indirect vs direct solution, `verify.json` and the plots.
//!
//! Reference optima (bench/reference/direct_reference.json, CasADi + IPOPT, Hermite–Simpson
//! on meshes up to 4000 intervals, extrapolated): one_link_unconstrained 0.0687827112998,
//! one_link with the true state constraint x2 <= 0.4 2.1212365605905, and with the FDA
//! (dt = 1e-3) 2.1212368823308: the FDA optimum lies 3.2e-7 above the true one. The
//! indirect method solves the FDA problem, the direct method the true state constraint
//! (at every collocation point), so on one_link their costs differ by the direct
//! discretization error minus that offset.

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::{Path, PathBuf};
use std::process::Output;

fn out_dir(test: &str) -> PathBuf {
    cli_common::out_dir("cli-verify", test)
}

fn verify(file: &str, out: &Path, extra: &[&str]) -> Output {
    cli_common::subcommand("verify", file, out, extra)
}

#[cfg(not(feature = "ipopt"))]
#[test]
fn without_ipopt_verify_asks_for_the_feature() {
    let out = out_dir("no-ipopt");
    let o = verify("one_link_unconstrained.toml", &out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("rebuild with --features ipopt"), "{err}");
    assert!(!out.join("verify.json").exists());
}

#[cfg(feature = "ipopt")]
mod with_ipopt {
    use super::*;
    use cli_common::num;
    use serde_json::Value;

    /// bench/reference/direct_reference.json: `best_cost` of each problem.
    const UNCONSTRAINED_OPTIMUM: f64 = 0.068_782_711_299_87;
    const STATE_CONSTRAINED_OPTIMUM: f64 = 2.121_236_560_590_536;
    const FDA_OPTIMUM: f64 = 2.121_236_882_330_758;

    /// Runs verify, checks the exit code and the files, returns verify.json.
    fn run_ok(file: &str, test: &str, extra: &[&str]) -> (Value, PathBuf) {
        let out = out_dir(test);
        let o = verify(file, &out, extra);
        assert!(o.status.success(), "{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        let json = cli_common::read_json(&out.join("verify.json"));
        for svg in ["sq_error.svg", "trajectories.svg"] {
            let text = std::fs::read_to_string(out.join(svg)).unwrap();
            assert!(text.contains("<polyline") || text.contains("<path"), "{svg} has no curve");
        }
        let traj = std::fs::read_to_string(out.join("trajectories.svg")).unwrap();
        for label in ["x1 indirect", "x1 direct", "x2 indirect", "x2 direct", "u indirect", "u direct"] {
            assert!(traj.contains(label), "trajectories.svg lacks {label}");
        }
        // states x1, x2 and control u, two curves each
        assert!(traj.matches("<polyline").count() >= 6, "trajectories.svg: too few curves");
        // Both solutions as CSV: the indirect one with solve's columns, the direct one with
        // a row per collocation point.
        let ind = std::fs::read_to_string(out.join("indirect.csv")).unwrap();
        assert!(ind.starts_with("t,x1,x2,u,lambda_x1,lambda_x2,"), "{}", ind.lines().next().unwrap());
        assert_eq!(ind.lines().count() as u64, json["indirect_nodes"].as_u64().unwrap() + 1);
        let dir = std::fs::read_to_string(out.join("direct.csv")).unwrap();
        assert!(dir.starts_with("t,x1,x2,u,lambda_x1,lambda_x2\n"), "{}", dir.lines().next().unwrap());
        assert_eq!(dir.lines().count() as u64, json["direct_points"].as_u64().unwrap() + 1);
        (json, out)
    }

    fn common(v: &Value, intervals: u64) {
        assert_eq!(v["indirect_status"], "solved", "{v}");
        assert_eq!(v["direct_status"], "Solved", "{v}");
        assert_eq!(v["intervals"], intervals);
        // (serde_json's default float parsing may move the last bit)
        let diff = num(v, "direct_cost") - num(v, "indirect_cost");
        assert!((num(v, "cost_difference") - diff).abs() <= 1e-15 * num(v, "direct_cost").abs(), "{v}");
        assert!(num(v, "direct_max_violation") <= 1e-8, "{v}");
        assert!(num(v, "direct_wall_time_s") > 0.0 && num(v, "indirect_wall_time_s") > 0.0);
    }

    #[test]
    fn one_link_unconstrained_agrees_to_the_discretization_error() {
        let (v, out) = run_ok("one_link_unconstrained.toml", "unconstrained", &["--quiet"]);
        common(&v, 200);
        assert_eq!(v["scheme"], "HermiteSimpson");
        assert_eq!(v["direct_points"], 401);
        // Measured: direct 0.068782711366 (6.6e-11 above the optimum, the reference's
        // N = 200 value to 1e-13), indirect 0.068782711730 (4.3e-10 above: the BVP
        // tolerance 1e-6), cost_difference -3.6e-10, int |dx|^2 dt = 8.9e-15,
        // max |dx| = 1.6e-7 (the Hermite–Simpson interpolant between points, order 3).
        assert!((num(&v, "direct_cost") - UNCONSTRAINED_OPTIMUM).abs() < 2e-10, "{v}");
        assert!(num(&v, "cost_difference").abs() < 5e-9, "{v}");
        assert!(num(&v, "trajectory_sq_error") < 1e-13, "{v}");
        assert!(num(&v, "max_state_difference") < 1e-6, "{v}");
        // The verdict: the direct cost on N = 100 moves by about 1e-9 (Hermite-Simpson,
        // order 4), so the bound is the 1e-7 floor.
        assert_eq!(v["verdict"], "agree", "{v}");
        assert!(num(&v, "direct_mesh_error") < 1e-8, "{v}");
        let _ = std::fs::remove_dir_all(out);
    }

    #[test]
    fn one_link_differs_by_the_direct_error_minus_the_fda_offset() {
        let (v, out) = run_ok("one_link.toml", "one-link", &["--quiet"]);
        common(&v, 200);
        // Measured at N = 200 (uniform mesh; the state constraint's junctions fall inside
        // intervals, so the direct cost converges at order 1-3 only): direct 2.1212380936
        // (+1.53e-6 above the state-constrained optimum), indirect 2.1212368958 (+1.3e-8
        // above the FDA optimum), cost_difference 1.198e-6 = 1.53e-6 - 3.2e-7 - 1.3e-8;
        // int |dx|^2 dt = 2.1e-11, max |dx| = 2.5e-5.
        let direct_error = num(&v, "direct_cost") - STATE_CONSTRAINED_OPTIMUM;
        assert!(direct_error > 0.0 && direct_error < 2.5e-6, "{v}");
        assert!((num(&v, "indirect_cost") - FDA_OPTIMUM).abs() < 5e-8, "{v}");
        assert!(num(&v, "cost_difference").abs() < 2e-6, "{v}");
        assert!(num(&v, "trajectory_sq_error") < 1e-10, "{v}");
        assert!(num(&v, "max_state_difference") < 1e-4, "{v}");
        // The indirect solution satisfies the FDA constraint, hence x2 <= 0.4 to 1e-6.
        assert!(num(&v, "indirect_max_violation") < 1e-6, "{v}");
        let _ = std::fs::remove_dir_all(out);
    }

    #[test]
    fn one_link_on_a_fine_mesh_differs_by_the_fda_offset() {
        let (v, out) = run_ok("one_link.toml", "one-link-800", &["--quiet", "--nodes", "800"]);
        common(&v, 800);
        // Measured: cost_difference -3.211e-7 against the offset -3.217e-7 (direct error
        // 1.4e-8, indirect error 1.3e-8); the state difference no longer falls with N
        // (max |dx| 5.8e-6 at N = 400 and 800): it is the FDA's, not the mesh's.
        let offset = FDA_OPTIMUM - STATE_CONSTRAINED_OPTIMUM;
        assert!((num(&v, "cost_difference") + offset).abs() < 3e-8, "{v}");
        assert!(num(&v, "trajectory_sq_error") < 1e-12, "{v}");
        let _ = std::fs::remove_dir_all(out);
    }

    #[test]
    fn trapezoidal_cost_error_falls_like_h_squared() {
        let mut diffs = Vec::new();
        for n in ["100", "200"] {
            let (v, out) = run_ok(
                "one_link_unconstrained.toml",
                &format!("trap-{n}"),
                &["--scheme", "trapezoidal", "--nodes", n, "--quiet"],
            );
            assert_eq!(v["scheme"], "Trapezoidal");
            common(&v, n.parse().unwrap());
            diffs.push(num(&v, "cost_difference"));
            let _ = std::fs::remove_dir_all(out);
        }
        // Measured: 6.2e-5 at N = 200.
        let ratio = diffs[0] / diffs[1];
        assert!(diffs[1] > 1e-5 && diffs[1] < 1e-4, "{diffs:?}");
        assert!((3.5..4.5).contains(&ratio), "order 2 expected: {diffs:?}");
    }

    /// Runs verify on a problem given as text (written to a fresh folder); returns the
    /// output and verify.json, and removes both folders.
    fn verify_text(tag: &str, text: &str, extra: &[&str]) -> (Output, Value) {
        let dir = out_dir(&format!("{tag}-file"));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(format!("{tag}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = out_dir(tag);
        let o = verify(file.to_str().unwrap(), &out, extra);
        let v = cli_common::read_json(&out.join("verify.json"));
        let _ = std::fs::remove_dir_all(out);
        let _ = std::fs::remove_dir_all(dir);
        (o, v)
    }

    #[test]
    fn the_verdict_agrees_within_the_direct_mesh_error_and_reports_the_parameters() {
        // The bounded parameter: x' = p u, x(0) = 0, x(1) = 1, min int u^2 + p^2 dt,
        // 0.5 <= p <= 2: p = 1, J = 2 (a guess of 0.6 once gave p = 0.5, J = 4.25 and exit 0).
        let (o, v) = verify_text(
            "param",
            "[ocp]\nname = \"scaled_control\"\nt0 = 0.0\ntf = 1.0\n[parameters]\np = { guess = 0.6, lower = 0.5, upper = 2.0 }\n\
             [states]\nx = { initial = 0.0, final = 1.0 }\n[controls]\nu = {}\n[dynamics]\nx = \"p*u\"\n\
             [cost]\nrunning = \"u^2 + p^2\"\n",
            &["--quiet"],
        );
        assert!(o.status.success(), "{}", cli_common::stderr(&o));
        assert_eq!(v["verdict"], "agree", "{v}");
        assert!((v["indirect_parameters"]["p"].as_f64().unwrap() - 1.0).abs() < 1e-7, "{v}");
        assert!((v["direct_parameters"]["p"].as_f64().unwrap() - 1.0).abs() < 1e-6, "{v}");
        // (the BVP tolerance 1e-6 puts J within about 2e-8)
        assert!((num(&v, "indirect_cost") - 2.0).abs() < 5e-8, "{v}");
        // The bound: twice |J_N - J_N/2| plus 1e-6 (1 + |J|) (no regularization here).
        let bound = 2.0 * num(&v, "direct_mesh_error") + 1e-6 * (1.0 + num(&v, "direct_cost").abs());
        assert!((num(&v, "agreement_bound") - bound).abs() <= 1e-15, "{v}");
        assert!(num(&v, "cost_difference").abs() <= bound, "{v}");
    }

    #[test]
    fn a_refuted_indirect_result_is_inconclusive_and_exits_non_zero() {
        // tests/certificate.rs: the BVP converges at u = 0, which is no minimum of H (a
        // narrow deeper well at u ~ 0.93); the direct method finds the well.
        let (o, v) = verify_text(
            "well",
            "[ocp]\nname = \"narrow_well\"\nt0 = 0.0\ntf = 1.0\n[states]\nx = { initial = 0.0 }\n\
             [controls]\nu = { lower = -1.0, upper = 1.0 }\n[dynamics]\nx = \"u\"\n\
             [cost]\nrunning = \"u^2 - 2*exp(-((u - 0.93)/0.01)^2)\"\n",
            &[],
        );
        assert!(!o.status.success());
        assert_eq!(v["verdict"], "inconclusive", "{v}");
        assert!(v["verdict_reason"].as_str().unwrap().contains("certificate"), "{v}");
        assert!(cli_common::stderr(&o).contains("verdict: INCONCLUSIVE"), "{}", cli_common::stderr(&o));
    }

    #[test]
    fn json_flag_prints_verify_json_and_the_table_is_the_default() {
        let out = out_dir("json");
        let o = verify("one_link_unconstrained.toml", &out, &["--json"]);
        assert!(o.status.success());
        let printed: Value = serde_json::from_slice(&o.stdout).unwrap();
        let written = cli_common::read_json(&out.join("verify.json"));
        assert_eq!(printed, written);
        let o = verify("one_link_unconstrained.toml", &out, &[]);
        let table = String::from_utf8(o.stdout).unwrap();
        assert!(table.contains("cost difference (direct - indirect)") && table.contains("verify.json"), "{table}");
        let o = verify("one_link_unconstrained.toml", &out, &["--quiet"]);
        assert!(o.status.success() && o.stdout.is_empty());
        let _ = std::fs::remove_dir_all(out);
    }
}
