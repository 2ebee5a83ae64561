//! `pontryagin compare FILE`: every state-constraint method on one problem, compare.json,
//! the plots, the table.
//!
//! References (bench/reference/direct_reference.json): one_link with the true constraint
//! x2 <= 0.4: J_opt = 2.1212365605905; with the FDA (dt = 1e-3): 2.1212368823308.
//! The numbers asserted below are those measured (docs/compare.md, "Method comparison").

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use std::path::{Path, PathBuf};
use std::process::Output;

use cli_common::num;

const J_OPT: f64 = 2.1212365605905;
const J_FDA: f64 = 2.1212368823308;

fn out_dir(test: &str) -> PathBuf {
    cli_common::out_dir("cli-compare", test)
}

fn compare(file: &str, out: &Path, extra: &[&str]) -> Output {
    cli_common::subcommand("compare", file, out, extra)
}

fn read_json(out: &Path) -> serde_json::Value {
    cli_common::read_json(&out.join("compare.json"))
}

fn row<'a>(j: &'a serde_json::Value, method: &str) -> &'a serde_json::Value {
    j["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == method)
        .unwrap()
}

/// The indirect rows, as measured on one_link (the FDA with the paper's schedule).
fn check_indirect_rows(j: &serde_json::Value) {
    let fda = row(j, "fda");
    assert_eq!(fda["status"], "solved");
    assert!((num(fda, "cost") - J_FDA).abs() < 1e-5, "{fda}");
    assert!(num(fda, "max_violation") < 1e-9, "{fda}"); // measured 1.5e-12
    assert_eq!(fda["homotopy_steps"], 7);
    let pen = row(j, "penalty");
    assert_eq!(pen["status"], "solved");
    assert_eq!(num(pen, "max_violation"), 0.0);
    let offset = num(pen, "max_g"); // measured -2.845e-3
    assert!(offset < -2e-3 && offset > -4e-3, "{pen}");
    let dj = num(pen, "cost") - J_OPT; // measured +0.0617
    assert!(dj > 0.055 && dj < 0.07, "{pen}");
    let scop = row(j, "scop");
    assert_eq!(scop["status"], "solved");
    let v = num(scop, "max_violation"); // measured 7.40e-4 (tol 1e-3)
    assert!(v > 1e-4 && v <= 1e-3, "{scop}");
    assert_eq!(scop["scop_iterations"], 5);
    let dj = num(scop, "cost") - J_OPT; // measured -3.28e-3
    assert!(dj < 0.0 && dj > -4e-3, "{scop}");
}

#[cfg(feature = "ipopt")]
#[test]
fn compare_one_link_all_methods() {
    let out = out_dir("all");
    let o = compare("one_link.toml", &out, &["--schedule", "paper", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty());
    let j = read_json(&out);
    assert_eq!(j["problem"], "one_link");
    assert_eq!(j["direct_intervals"], 200);
    check_indirect_rows(&j);
    let d = row(&j, "direct");
    assert_eq!(d["status"], "solved");
    assert!((num(d, "cost") - J_OPT).abs() < 1e-5, "{d}"); // measured +1.5e-6
                                                           // The direct solution holds g <= 0 at its collocation points; its interpolant
                                                           // overshoots between them: measured 2.49e-5.
    assert!(num(d, "max_violation") < 1e-4, "{d}");
    assert_eq!(num(d, "sq_error_to_direct"), 0.0);
    // int |x - x_direct|^2 dt, measured: fda 2.1e-11, scop 2.0e-7, penalty 1.9e-5.
    assert!(num(row(&j, "fda"), "sq_error_to_direct") < 1e-9);
    let s = num(row(&j, "scop"), "sq_error_to_direct");
    assert!(s > 5e-8 && s < 1e-6, "{s}");
    let p = num(row(&j, "penalty"), "sq_error_to_direct");
    assert!(p > 5e-6 && p < 5e-5, "{p}");
    assert!((num(row(&j, "fda"), "cost_minus_direct")).abs() < 1e-5);
    for f in ["compare_phase.svg", "compare_sq_error.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("scop") && svg.contains("penalty"),
            "{f}"
        );
    }
}

#[cfg(feature = "ipopt")]
#[test]
fn compare_prints_the_table_and_json() {
    let out = out_dir("table");
    let o = compare(
        "one_link.toml",
        &out,
        &["--schedule", "paper", "--methods", "fda,direct"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("fda      solved") && text.contains("direct   solved"),
        "{text}"
    );
    assert!(!text.contains("scop"), "{text}");
    let o = compare(
        "one_link.toml",
        &out,
        &["--schedule", "paper", "--methods", "fda", "--json"],
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["rows"].as_array().unwrap().len(), 1);
    assert!((num(row(&j, "fda"), "cost") - J_FDA).abs() < 1e-5);
}

#[cfg(not(feature = "ipopt"))]
#[test]
fn compare_without_ipopt_reports_the_direct_row_unavailable() {
    let out = out_dir("no-ipopt");
    let o = compare("one_link.toml", &out, &["--schedule", "paper"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j = read_json(&out);
    check_indirect_rows(&j);
    let d = row(&j, "direct");
    assert_eq!(d["status"], "unavailable");
    assert!(d["message"].as_str().unwrap().contains("--features ipopt"), "{d}");
    assert!(d["cost"].is_null() && row(&j, "fda")["sq_error_to_direct"].is_null());
    assert!(out.join("compare_phase.svg").exists());
    assert!(!out.join("compare_sq_error.svg").exists());
    assert!(String::from_utf8_lossy(&o.stdout).contains("direct   unavailable"));
}

#[test]
fn compare_refuses_a_problem_without_state_constraints() {
    let out = out_dir("unconstrained");
    let o = compare("one_link_unconstrained.toml", &out, &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no state constraint"), "{err}");
}

#[test]
fn compare_rejects_an_unknown_method() {
    let out = out_dir("bad-method");
    let o = compare("one_link.toml", &out, &["--methods", "fda,simplex"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("simplex"));
}
