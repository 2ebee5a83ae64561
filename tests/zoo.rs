//! The problem zoo (`examples/zoo/`, issue #15): classic problems written plainly, solved as
//! `pontryagin solve FILE` does (default settings, no flags), one test per file.
//!
//! A file in [`SOLVES`] must end `converged`, with its first-order certificate holding
//! (`indirect::certificate`), and its cost within [`ZOO_TOLERANCE`]
//! (relative to `max(1, |J_ref|)`) of an independent reference: the analytic value where
//! there is one, else the direct value of `bench/reference/zoo_reference.json`
//! (`bench/reference/zoo_reference.py`), or the references quoted in [`OTHER_REFERENCES`].

mod zoo_common;

use std::path::PathBuf;

use pontryagin::indirect::RunStatus;
use zoo_common::{load, zoo_entry};

/// The acceptance tolerance of issue #15 (relative to `max(1, |J_ref|)`).
const ZOO_TOLERANCE: f64 = 1e-5;

/// References not in zoo_reference.json, with their source.
const OTHER_REFERENCES: &[(&str, f64, &str)] = &[
    // bench/reference/direct_reference.json `one_link_fda` (+-4.5e-10), the FDA row as written.
    ("one_link_plain", 2.121_236_882_330_758_4, "direct_reference.json one_link_fda"),
    // bench/reference/direct_reference.json `van_der_pol_fda` (+-2.1e-10).
    ("van_der_pol_plain", 2.953_878_357_919_995_4, "direct_reference.json van_der_pol_fda"),
    // docs/robots.md "Direct solutions": Hermite-Simpson N = 800, bang-bang limit (+-1e-6 s).
    ("two_link_tocp_plain", 1.254_467_323, "docs/robots.md"),
    ("two_link_tocp_constrained_plain", 1.327_282_785, "docs/robots.md"),
    // Sager et al., benchmark library of mixed-integer OCPs (2012): the relaxed optimum
    // to the six digits given (examples/zoo/lotka_volterra_fishing.toml).
    ("lotka_volterra_fishing", 1.344_08, "Sager 2005/2012"),
];

/// The reference cost of `name`: the analytic value if the JSON has one, else its direct
/// value, else [`OTHER_REFERENCES`].
fn reference(name: &str) -> f64 {
    let e = zoo_entry(name);
    if let Some(v) = e["analytic"].as_f64().or_else(|| e["value"].as_f64()) {
        return v;
    }
    OTHER_REFERENCES
        .iter()
        .find(|(n, ..)| *n == name)
        .map(|&(_, v, _)| v)
        .unwrap_or_else(|| panic!("{name}: no reference"))
}

/// Solves `name` with the defaults; `(status, cost of the last converged solution, error)`.
/// Status, cost, relative error and the certificate's failure (if any) of `name`.
fn solve(name: &str) -> (RunStatus, Option<f64>, Option<f64>, Option<String>) {
    let run = zoo_common::solve(&load(&format!("zoo/{name}.toml")));
    let r = reference(name);
    let cost = run.solution.as_ref().map(|s| s.cost);
    let err = cost.map(|j| (j - r).abs() / r.abs().max(1.0));
    let refuted = match run.solution.as_ref().map(|s| s.certificate.as_ref()) {
        Some(Some(c)) => c.failure.as_ref().map(ToString::to_string),
        _ => Some("no certificate".into()),
    };
    (run.status, cost, err, refuted)
}

fn assert_solves(name: &str) {
    let (status, cost, err, refuted) = solve(name);
    assert_eq!(status, RunStatus::Solved, "{name}: {status:?} (J = {cost:?})");
    let err = err.unwrap();
    assert!(err <= ZOO_TOLERANCE, "{name}: J = {cost:?} vs {}: relative error {err:e}", reference(name));
    assert_eq!(refuted, None, "{name}: the first-order certificate");
}

/// Declares one test per zoo file: each must converge to its reference.
macro_rules! zoo {
    (solves: $($s:ident),* $(,)?) => {
        /// The zoo files, each solved to its reference.
        const SOLVES: &[&str] = &[$(stringify!($s)),*];
        $( #[test] fn $s() { assert_solves(stringify!($s)); } )*
    };
}

zoo! {
    solves:
        brachistochrone,
        brachistochrone_constrained,
        bryson_denham_arc,
        bryson_denham_touch,
        cartpole_swing_up,
        double_integrator_min_fuel,
        double_integrator_min_time,
        double_integrator_speed_limit,
        goddard,
        isoperimetric_dido,
        lotka_volterra_fishing,
        moon_landing,
        one_link_min_time,
        one_link_plain,
        orbit_raising,
        rayleigh_bounded,
        rayleigh_mixed,
        two_link_tocp_constrained_plain,
        two_link_tocp_plain,
        van_der_pol_plain,
        zermelo,
}

#[test]
fn every_zoo_file_has_a_test() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/zoo");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".toml").map(str::to_owned))
        .collect();
    files.sort();
    let mut tested: Vec<String> = SOLVES.iter().map(|s| (*s).to_owned()).collect();
    tested.sort();
    assert_eq!(files, tested);
    // Every file has a reference.
    for f in &files {
        assert!(reference(f).is_finite(), "{f}");
    }
}
