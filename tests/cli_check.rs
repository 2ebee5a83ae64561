//! `pontryagin check` output for every shipped example (snapshots: the printed model is
//! what users read to confirm the file means what they think).

// The binary these tests run needs the `cli` feature.
#![cfg(feature = "cli")]

mod cli_common;

fn check(name: &str) -> String {
    let path = cli_common::example(name).display().to_string();
    let out = cli_common::run(["check", path.as_str()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // the path differs between machines
    String::from_utf8(out.stdout).unwrap().replace(&path, &format!("examples/{name}"))
}

#[test]
fn one_link() {
    insta::assert_snapshot!(check("one_link.toml"));
}

#[test]
fn one_link_unconstrained() {
    insta::assert_snapshot!(check("one_link_unconstrained.toml"));
}

#[test]
fn van_der_pol() {
    insta::assert_snapshot!(check("van_der_pol.toml"));
}

#[test]
fn van_der_pol_unconstrained() {
    insta::assert_snapshot!(check("van_der_pol_unconstrained.toml"));
}

#[test]
fn bvp_shock() {
    insta::assert_snapshot!(check("bvp_shock.toml"));
}

#[test]
fn bvp_bratu() {
    insta::assert_snapshot!(check("bvp_bratu.toml"));
}

#[test]
fn bvp_eigenvalue() {
    insta::assert_snapshot!(check("bvp_eigenvalue.toml"));
}
