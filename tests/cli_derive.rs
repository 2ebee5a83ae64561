//! `pontryagin derive FILE [--latex] [--homotopy]`: the printed necessary conditions (snapshots: a change
//! in the derivation shows as a diff to review) and the error paths.

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

use cli_common::run;

fn example(name: &str) -> String {
    cli_common::example(name).display().to_string()
}

fn derive(name: &str, flags: &[&str]) -> String {
    let path = example(name);
    let mut args = vec!["derive", path.as_str()];
    args.extend_from_slice(flags);
    let out = run(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The default: the target problem at c = 1, which for the one-link file are the paper's
/// eqs 38-40 (with the +0.4 of -dL/dx1 that its eq 40 drops; checked by value in
/// tests/indirect_derive_report.rs).
#[test]
fn one_link() {
    let text = derive("one_link.toml", &[]);
    assert!(text.contains("the target problem, c = 1"), "{text}");
    assert!(
        text.contains("lambda_x1' = 0.4 - x1 + lambda_x2 * (g / l * cos(x1)) + mu_1 * "),
        "{text}"
    );
    let body: String = text.lines().skip(1).collect();
    assert!(
        !body.contains(" c ") && !body.contains("(c") && !body.contains("1 - c"),
        "c = 1 substituted:\n{text}"
    );
    insta::assert_snapshot!(text);
}

/// `--homotopy`: the c-family, the FDA multiplier entering the costates with the factor c
/// (the file's multiplier_scale), stated in the title and in Lag_s.
#[test]
fn one_link_homotopy() {
    let text = derive("one_link.toml", &["--homotopy"]);
    assert!(
        text.contains("the multiplier terms scaled by s = c (eqs 38-40)"),
        "{text}"
    );
    assert!(text.contains("Lag_s = ") && text.contains("c * (mu_1 * "), "{text}");
    insta::assert_snapshot!(text);
}

#[test]
fn one_link_latex() {
    let tex = derive("one_link.toml", &["--latex"]);
    assert_eq!(
        tex.matches("\\begin{align*}").count(),
        tex.matches("\\end{align*}").count()
    );
    insta::assert_snapshot!(tex);
}

#[test]
fn one_link_homotopy_latex() {
    insta::assert_snapshot!(derive("one_link.toml", &["--latex", "--homotopy"]));
}

#[test]
fn van_der_pol() {
    insta::assert_snapshot!(derive("van_der_pol.toml", &[]));
}

#[test]
fn a_bvp_file_is_refused_with_a_reason() {
    let out = run(["derive", &example("bvp_bratu.toml")]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("plain BVP file") && err.contains("[ocp]"), "{err}");
}

#[test]
fn a_bad_file_gets_the_check_diagnostics() {
    let dir = cli_common::out_dir("cli-derive", "bad");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[ocp]\nname = \"x\"\nt0 = 0.0\ntf = 1.0\n[states]\nx = { initial = 0.0 }\n",
    )
    .unwrap();
    let path = path.to_str().unwrap();
    let (derive, check) = (run(["derive", path]), run(["check", path]));
    assert!(!derive.status.success());
    assert!(derive.stdout.is_empty());
    let err = String::from_utf8_lossy(&derive.stderr);
    assert!(
        err.contains("missing field `dynamics`") && err.contains("bad.toml:1:1"),
        "{err}"
    );
    assert_eq!(derive.stderr, check.stderr, "derive renders errors as check does");
}

/// A SCOP state constraint is not in the BVP: `derive` prints the conditions SCOP solves
/// between its iterations (no multiplier of the constraint in the Lagrangian) and says what
/// SCOP adds.
#[test]
fn one_link_scop_derives_without_its_scop_constraint() {
    let text = derive("one_link_scop.toml", &[]);
    assert!(text.contains("state constraint `speed` (x2 - 0.4 <= 0) by SCOP"), "{text}");
    assert!(text.contains("lambda(t_k-) = lambda(t_k+) + nu_k g_x"), "{text}");
    let lag = text.lines().find(|l| l.trim_start().starts_with("Lag =")).unwrap();
    assert!(!lag.contains("mu"), "{lag}");
}
