//! `pontryagin bvp` and `pontryagin check` end to end: run the binary, read its files,
//! compare with closed-form solutions.

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::{Path, PathBuf};

use cli_common::{bin, example, read_json};

fn out_dir(name: &str) -> PathBuf {
    cli_common::out_dir("cli-bvp", name)
}

/// erf(x) = 2/sqrt(pi) exp(-x^2) sum_{n>=0} 2^n x^(2n+1) / (1 3 5 ... (2n+1))
/// (Abramowitz and Stegun 7.1.6: all terms positive, no cancellation); for x > 6,
/// 1 - erf(x) < 2e-17, so erf = 1 in double precision.
fn erf(x: f64) -> f64 {
    if x < 0.0 {
        return -erf(-x);
    }
    if x > 6.0 {
        return 1.0;
    }
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    while term > 1e-17 * sum {
        n += 1.0;
        term *= 2.0 * x * x / (2.0 * n + 1.0);
        sum += term;
    }
    2.0 / std::f64::consts::PI.sqrt() * (-x * x).exp() * sum
}

/// Columns of solution.csv by name.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn run_bvp(file: &str) -> (std::process::Output, PathBuf, serde_json::Value) {
    let out = out_dir(file);
    let output = bin().arg("bvp").arg(example(file)).arg("--out").arg(&out).output().unwrap();
    let summary = read_json(&out.join("summary.json"));
    (output, out, summary)
}

#[test]
fn shock_layer_matches_erf() {
    let (output, out, summary) = run_bvp("bvp_shock.toml");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    assert_eq!(summary["status"], "converged");
    assert!(summary["max_residual"].as_f64().unwrap() <= 1e-6);
    let nodes = summary["nodes"].as_u64().unwrap() as usize;
    let (header, rows) = read_csv(&out.join("solution.csv"));
    assert_eq!(header, ["t", "y", "yp", "dy/dt", "dyp/dt"]);
    assert_eq!(rows.len(), nodes);
    let eps: f64 = 1e-4;
    let s = (2.0 * eps).sqrt();
    let mut max_err: f64 = 0.0;
    for r in &rows {
        let exact = erf(r[0] / s) / erf(1.0 / s);
        max_err = max_err.max((r[1] - exact).abs());
        // the csv's derivative column is F(t, y): y' = yp
        assert!((r[3] - r[2]).abs() <= 1e-12 * (1.0 + r[2].abs()));
    }
    assert!(max_err < 1e-8, "max |y - erf solution| = {max_err:e} on {nodes} nodes");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn bratu_matches_closed_form() {
    let (output, out, summary) = run_bvp("bvp_bratu.toml");
    assert!(output.status.success());
    assert_eq!(summary["status"], "converged");
    // theta = sqrt(2) cosh(theta/4), lower root, by Newton
    let mut th: f64 = 1.5;
    for _ in 0..50 {
        let f = th - 2f64.sqrt() * (th / 4.0).cosh();
        let df = 1.0 - 2f64.sqrt() * (th / 4.0).sinh() / 4.0;
        th -= f / df;
    }
    assert!((th - 1.517_164_599_050_754).abs() < 1e-12);
    let (_, rows) = read_csv(&out.join("solution.csv"));
    let max_err = rows
        .iter()
        .map(|r| {
            let exact = -2.0 * (((r[0] - 0.5) * th / 2.0).cosh() / (th / 4.0).cosh()).ln();
            (r[1] - exact).abs()
        })
        .fold(0.0, f64::max);
    assert!(max_err < 1e-8, "max error {max_err:e}");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn eigenvalue_parameter_is_pi() {
    let (output, out, summary) = run_bvp("bvp_eigenvalue.toml");
    assert!(output.status.success());
    let k = summary["parameters"]["k"].as_f64().unwrap();
    assert!((k - std::f64::consts::PI).abs() < 1e-7, "k = {k}");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn failed_solve_exits_nonzero_and_says_why() {
    let src = std::fs::read_to_string(example("bvp_shock.toml")).unwrap();
    let dir = out_dir("maxnodes");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("shock_small.toml");
    std::fs::write(&file, src.replace("max_nodes = 20000", "max_nodes = 40")).unwrap();
    let output = bin().arg("bvp").arg(&file).arg("--out").arg(dir.join("out")).output().unwrap();
    assert!(!output.status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "max_nodes");
    assert!(String::from_utf8_lossy(&output.stderr).contains("max_nodes"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn check_prints_the_model() {
    let output = bin().arg("check").arg(example("one_link.toml")).output().unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.contains("sizes: 2 states, 1 control, 0 parameters, 5 constants"), "{text}");
    assert!(text.contains("speed: x2 - 0.4 <= 0   [FDA, dt = dt]"), "{text}");
    assert!(text.contains("c: values [0, 0.0415, 0.071, 0.12, 0.194, 0.3999, 1]"), "{text}");
    assert!(text.contains("u in [-10, 10]"), "{text}");
}

#[test]
fn check_reports_errors_with_location_and_fails() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    let src = std::fs::read_to_string(example("one_link.toml")).unwrap();
    std::fs::write(&file, src.replace("x1 = \"x2\"", "x1 = \"x3\"")).unwrap();
    let output = bin().arg("check").arg(&file).output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    let err = String::from_utf8(output.stderr).unwrap();
    assert!(err.contains("error: unknown symbol `x3` in the dynamics of `x1`"), "{err}");
    assert!(err.contains("bad.toml:30:7"), "{err}");
    assert!(err.contains("did you mean"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bvp_refuses_an_ocp_file() {
    let output = bin().arg("bvp").arg(example("one_link.toml")).arg("--out").arg(out_dir("refuse")).output().unwrap();
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("optimal control problem"));
}

/// A boundary condition that is NaN at the guess: `non_finite` naming the condition, and the
/// bc residual NaN (null in JSON), not the largest of the finite ones.
#[test]
fn a_nan_boundary_condition_is_no_small_residual() {
    let dir = out_dir("nan-bc");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("nanbc.toml");
    std::fs::write(
        &file,
        "[bvp]\nname = \"nanbc\"\ninterval = [0.0, 1.0]\n\n[variables]\ny = { guess = 0.0 }\nyp = { guess = 0.0 }\n\n\
         [ode]\ny = \"yp\"\nyp = \"-y\"\n\n[[boundary_condition]]\nequation = \"y_a = sqrt(-1 - yp_a^2)\"\n\n\
         [[boundary_condition]]\nequation = \"y_b = 1\"\n",
    )
    .unwrap();
    let out = bin().args(["bvp", "--out"]).arg(dir.join("out")).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bc residual NaN") && err.contains("the boundary condition is not finite at t = 0 in condition 1"), "{err}");
    let s = read_json(&dir.join("out").join("summary.json"));
    assert_eq!(s["status"], "non_finite");
    assert!(s["bc_residual"].is_null(), "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}
