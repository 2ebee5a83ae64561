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

/// Large and small numbers print in exponent form (not 300 digits), as in formulas.
#[test]
fn huge_constants_print_in_exponent_form() {
    let dir = cli_common::out_dir("cli-check", "huge");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("huge.toml");
    std::fs::write(
        &file,
        "[ocp]\nname = \"huge\"\ntf = 1e-5\n\n[constants]\nk = 1e300\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\n\
         [controls]\nu = {}\n\n[dynamics]\nx = \"u + 1e-300*k*x\"\n\n[cost]\nrunning = \"u^2\"\n",
    )
    .unwrap();
    let out = cli_common::run(["check".as_ref(), file.as_os_str()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("  k = 1e300\n") && text.contains("horizon: t in [0, 1e-5]"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
