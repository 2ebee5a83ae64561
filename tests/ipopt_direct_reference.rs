//! Cross-check against an independent implementation of the same transcription:
//! bench/reference/direct_reference.json (CasADi Opti + IPOPT, Hermite–Simpson separated
//! form, constraints at nodes and midpoints, Simpson cost, tol 1e-12, no bound relaxation).
//! On the same uniform mesh both NLPs are the same, so the costs must agree to the solver
//! tolerance, far below the discretization error (measured at N = 250: differences
//! 0 to 1.5e-12 on all four problems; the reference itself moved by 1.5e-12 between two
//! of its runs, so the test allows 1e-10).
#![cfg(feature = "ipopt")]

use pontryagin::direct::{NlpSettings, Scheme, Transcription};
use pontryagin::expr::sin;
use pontryagin::ocp::{Compare, Ocp, StateConstraintMethod};

/// The reference's IPOPT options (its `IPOPT_OPTIONS`).
fn reference_settings() -> NlpSettings {
    NlpSettings {
        tol: 1e-12,
        acceptable_tol: 1e-12,
        constr_viol_tol: 1e-12,
        bound_relax_factor: 0.0,
        ..NlpSettings::default()
    }
}

/// The reference cost of `problem` on the uniform mesh of `intervals` intervals.
fn reference_cost(problem: &str, intervals: u64) -> f64 {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/bench/reference/direct_reference.json");
    let text = std::fs::read_to_string(path).expect("reference file");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json[problem]["uniform"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["intervals"].as_u64() == Some(intervals))
        .and_then(|e| e["cost"].as_f64())
        .unwrap_or_else(|| panic!("no {problem} entry with {intervals} intervals"))
}

/// One-link (paper section 4): `Plain`, with x2 <= 0.4, or with the FDA mixed constraint
/// x2 + (-9.8 sin x1 - 3 x2 + 0.5 u) 0.001 <= 0.4 (paper eq 36).
#[derive(Clone, Copy)]
enum Variant {
    Plain,
    StateConstraint,
    FdaMixed,
}

fn one_link(v: Variant) -> Ocp {
    let mut b = Ocp::builder("one-link");
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    b.bounds(&u, -10.0, 10.0);
    let f2 = -9.8 * sin(&x1) - 3.0 * &x2 + 0.5 * &u;
    b.dynamics(&x1, x2.clone());
    b.dynamics(&x2, f2.clone());
    b.running_cost(0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2)));
    b.horizon(0.0, 2.0).initial_state([0.0, 0.0]).final_state([0.4, 0.0]);
    match v {
        Variant::Plain => {}
        Variant::StateConstraint => {
            b.state_constraint("x2_max", x2.at_most(0.4), StateConstraintMethod::fda(1e-3));
        }
        Variant::FdaMixed => {
            b.mixed_constraint("x2_fda", (&x2 + f2 * 0.001).at_most(0.4));
        }
    }
    b.build().unwrap()
}

/// Van der Pol (DESIGN 4): x1' = (1 - x2^2) x1 - x2 + u, x2' = x1,
/// J = int_0^5 x1^2 + x2^2 + u^2 dt, -0.3 <= u <= 1, x(0) = (0, 1), x(5) free.
fn van_der_pol() -> Ocp {
    let mut b = Ocp::builder("van-der-pol");
    let x1 = b.state("x1");
    let x2 = b.state("x2");
    let u = b.control("u");
    b.bounds(&u, -0.3, 1.0);
    b.dynamics(&x1, (1.0 - x2.powi(2)) * &x1 - &x2 + &u);
    b.dynamics(&x2, x1.clone());
    b.running_cost(x1.powi(2) + x2.powi(2) + u.powi(2));
    b.horizon(0.0, 5.0).initial_state([0.0, 1.0]);
    b.build().unwrap()
}

fn cost(ocp: &Ocp, intervals: usize) -> f64 {
    let tr = Transcription::uniform(ocp, intervals, Scheme::HermiteSimpson, 1.0).unwrap();
    let s = tr.solve(&reference_settings()).unwrap();
    assert!(s.status.is_success(), "{}", s.status);
    s.cost
}

#[test]
fn one_link_unconstrained_matches_casadi_reference() {
    let (ours, theirs) = (cost(&one_link(Variant::Plain), 250), reference_cost("one_link_unconstrained", 250));
    eprintln!("ours {ours:.15}, reference {theirs:.15}, diff {:.1e}", ours - theirs);
    assert!((ours - theirs).abs() < 1e-10, "ours {ours}, reference {theirs}");
}

#[test]
fn one_link_state_constrained_matches_casadi_reference() {
    let (ours, theirs) = (cost(&one_link(Variant::StateConstraint), 250), reference_cost("one_link", 250));
    eprintln!("ours {ours:.15}, reference {theirs:.15}, diff {:.1e}", ours - theirs);
    assert!((ours - theirs).abs() < 1e-10, "ours {ours}, reference {theirs}");
}

#[test]
fn one_link_fda_mixed_constraint_matches_casadi_reference() {
    let (ours, theirs) = (cost(&one_link(Variant::FdaMixed), 250), reference_cost("one_link_fda", 250));
    eprintln!("ours {ours:.15}, reference {theirs:.15}, diff {:.1e}", ours - theirs);
    assert!((ours - theirs).abs() < 1e-10, "ours {ours}, reference {theirs}");
}

#[test]
fn van_der_pol_free_end_matches_casadi_reference() {
    let (ours, theirs) = (cost(&van_der_pol(), 250), reference_cost("van_der_pol_unconstrained", 250));
    eprintln!("ours {ours:.15}, reference {theirs:.15}, diff {:.1e}", ours - theirs);
    assert!((ours - theirs).abs() < 1e-10, "ours {ours}, reference {theirs}");
}
