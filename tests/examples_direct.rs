//! Every example file except the two-link ones solved by our direct method
//! (Hermite–Simpson + IPOPT on uniform meshes) and by the indirect method, with the
//! costs compared to a tolerance justified by the mesh:
//!
//! - one_link*, van_der_pol* and abb_irb6400*: first, the direct cost of the FILE on the uniform mesh of
//!   250 intervals equals CasADi's on the same mesh (bench/reference/direct_reference.json,
//!   `uniform`; the same NLP, so to the IPOPT tolerance: 1e-10), which ties each file to
//!   the reference problem and gives the discretization error of that mesh,
//!   `e_250 = |J_250 - J*|`, from the reference's optimum `J*`. Then
//!   `|J_indirect - J_direct(250)| <= e_250 + tol_indirect + err(J*)`. The direct method
//!   imposes a state constraint itself (at every collocation point), while the indirect
//!   FDA solves `g(x + f dt) <= 0`; so FDA files are compared twice: with the FDA mixed
//!   constraint given to the direct method (`fda_as_mixed`, reference `<problem>_fda`),
//!   and with the true constraint (reference `<problem>`), where the FDA offset
//!   `J*(fda) - J*(true)` (3.2e-7 one-link, 1.9e-9 Van der Pol) is added.
//! - ABB: the same against bench/reference/abb_reference.json (bench/reference/
//!   abb_reference.py, the transcription of direct_reference.py on the files) on N = 100;
//!   the FDA file only against the FDA form (the reference has no true-constraint entry).
//!
//! Penalty and SCOP files: the direct method ignores the indirect method of a state
//! constraint, so it solves the true problem; the penalty's offset and SCOP's relaxation
//! are asserted against that direct cost.
#![cfg(feature = "ipopt")]

#[path = "examples_common/mod.rs"]
mod common;

use common::*;
use pontryagin::direct::{DirectSolution, NlpSettings, Scheme, Transcription};
use pontryagin::indirect::scop::{solve_scop, ScopStatus};
use pontryagin::indirect::{RunStatus, SolveSettings};
use pontryagin::ScheduleChoice;
use pontryagin::ocp::Ocp;

/// The mesh of the reference comparison (the coarsest uniform mesh of direct_reference.json).
const N_REF: usize = 250;
/// The same for the ABB arm (the coarsest uniform mesh of abb_reference.json).
const N_REF_ABB: usize = 100;

/// IPOPT options of bench/reference/direct_reference.py (`IPOPT_OPTIONS`): tol 1e-12, no
/// acceptable termination, no bound relaxation.
fn reference_settings() -> NlpSettings {
    NlpSettings {
        tol: 1e-12,
        acceptable_tol: 1e-12,
        constr_viol_tol: 1e-12,
        bound_relax_factor: 0.0,
        ..NlpSettings::default()
    }
}

/// Hermite–Simpson on `n` uniform intervals at c = 1; IPOPT must succeed and the solution
/// satisfy every constraint of the NLP (bounds exact, path constraints at all points).
fn direct(ocp: &Ocp, n: usize) -> DirectSolution {
    let tr = Transcription::uniform(ocp, n, Scheme::HermiteSimpson, 1.0).unwrap();
    let s = tr.solve(&reference_settings()).unwrap();
    assert!(s.status.is_success(), "{} (N = {n}): {}", ocp.name, s.status);
    assert!(s.max_violation <= 1e-10, "{} (N = {n}): NLP violation {:e}", ocp.name, s.max_violation);
    s
}

/// The indirect cost of `file` as `pontryagin solve` computes it.
fn indirect_cost(ocp: &Ocp) -> f64 {
    let run = solve_like_cli(ocp);
    assert_eq!(run.status, RunStatus::Solved, "{}: {:?}", ocp.name, run.status);
    run.solution.unwrap().cost
}

/// The direct cost of `ocp` on the reference mesh equals CasADi's (`problem`, uniform
/// N_REF; N_REF_ABB for the arm) to 1e-10; returns it and the mesh's discretization
/// error `|J_N - J*|`.
fn direct_matches_reference(ocp: &Ocp, problem: &str) -> (f64, f64) {
    let n = if problem.starts_with("abb") { N_REF_ABB } else { N_REF };
    let ours = direct(ocp, n).cost;
    let theirs = reference_uniform(problem, n as u64);
    let (best, _) = reference_best(problem);
    eprintln!("{problem}: direct N = {n} {ours:.13}, CasADi {theirs:.13}, diff {:.1e}", ours - theirs);
    assert!((ours - theirs).abs() < 1e-10, "{}: ours {ours}, CasADi {theirs} ({problem})", ocp.name);
    (ours, (theirs - best).abs())
}

/// `|J_indirect - J_direct| <= e_mesh + tol_indirect + err(J*) + offset`.
fn assert_agree(what: &str, indirect: f64, direct: f64, e_mesh: f64, tol: f64) {
    eprintln!("{what}: indirect {indirect:.13}, direct {direct:.13}, diff {:.2e}, tolerance {tol:.2e} (mesh {e_mesh:.1e})", indirect - direct);
    assert!((indirect - direct).abs() <= tol, "{what}: indirect {indirect}, direct {direct}, tolerance {tol:e}");
}

/// An FDA file against the direct method twice: the same FDA problem, and the true state
/// constraint plus the FDA offset.
fn fda_file(file: &str, problem: &str) {
    let ocp = load_ocp(file);
    let ind = indirect_cost(&ocp);
    let tol_ind = indirect_cost_tol(file);
    let fda = format!("{problem}_fda");
    let (j_fda, e_fda) = direct_matches_reference(&fda_as_mixed(&ocp), &fda);
    let (_, err_fda) = reference_best(&fda);
    assert_agree(&format!("{file} vs direct FDA"), ind, j_fda, e_fda, e_fda + tol_ind + err_fda);
    let (j_true, e_true) = direct_matches_reference(&ocp, problem);
    let (best_true, err_true) = reference_best(problem);
    let offset = reference_best(&fda).0 - best_true;
    assert!(offset > 0.0, "the FDA is a restriction: J*(fda) - J*(true) = {offset}");
    assert_agree(
        &format!("{file} vs direct, true constraint"),
        ind,
        j_true,
        e_true,
        e_true + offset + tol_ind + err_fda + err_true,
    );
}

/// A file without state constraints.
fn plain_file(file: &str, problem: &str) {
    let ocp = load_ocp(file);
    assert!(ocp.state_constraints.is_empty());
    let ind = indirect_cost(&ocp);
    let (j, e) = direct_matches_reference(&ocp, problem);
    let (_, err) = reference_best(problem);
    assert_agree(file, ind, j, e, e + indirect_cost_tol(file) + err);
}

/// Measured: indirect - direct FDA(250) = +1.32e-6 (e_250 = 1.30e-6: the FDA boundary
/// layer of width dt = 0.001 is not resolved by h = 0.008; tolerance 1.35e-6), indirect -
/// direct true(250) = -7.0e-8 (e_250 = 4.1e-7, offset 3.2e-7; tolerance 7.8e-7).
#[test]
fn one_link_direct() {
    fda_file("one_link.toml", "one_link");
}

/// Measured: indirect - direct(250) = +4.1e-10 (e_250 = 2.7e-11, tolerance 2.0e-9).
#[test]
fn one_link_unconstrained_direct() {
    plain_file("one_link_unconstrained.toml", "one_link_unconstrained");
}

/// Measured: indirect - direct FDA(250) = -7.7e-8 (e_250 = 8.1e-8, tolerance 1.0e-7);
/// indirect - direct true(250) = -1.15e-7 (e_250 = 1.2e-7, tolerance 1.4e-7).
#[test]
fn van_der_pol_direct() {
    fda_file("van_der_pol.toml", "van_der_pol");
}

/// Measured: indirect - direct(250) = -1.75e-7 (e_250 = 1.8e-7: u saturates, kinks inside
/// intervals; tolerance 2.0e-7).
#[test]
fn van_der_pol_unconstrained_direct() {
    plain_file("van_der_pol_unconstrained.toml", "van_der_pol_unconstrained");
}

/// The direct method solves the penalty file's true problem (x2 <= 0.4 at every point):
/// its cost is one_link's on the reference mesh. The penalty's own cost (the reported cost,
/// without the penalty integral) lies above it by the offset of the penalty, measured
/// +0.0617 (tests/examples_indirect.rs); the direct mesh error (4e-7) is negligible.
#[test]
fn one_link_penalty_direct() {
    let ocp = load_ocp("one_link_penalty.toml");
    let (j_direct, _) = direct_matches_reference(&ocp, "one_link");
    let run = solve_like_cli(&ocp);
    assert_eq!(run.status, RunStatus::Solved);
    let sol = run.solution.unwrap();
    // The reported cost is the problem's own (the penalty integral excluded).
    let offset = sol.cost - j_direct;
    eprintln!("penalty: J - J_direct = {offset:.4e}");
    assert!(offset > 0.055 && offset < 0.07, "offset {offset}");
}

/// SCOP's solution satisfies the constraint only at its points (max g 7.4e-4 between them),
/// a relaxation: its cost lies below the direct optimum of the true problem (measured
/// -3.28e-3, asserted within +-10 %; the mesh error 4e-7 is negligible).
#[test]
fn one_link_scop_direct() {
    let ocp = load_ocp("one_link_scop.toml");
    let (j_direct, _) = direct_matches_reference(&ocp, "one_link");
    let run = solve_scop(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault).unwrap();
    assert_eq!(run.status, ScopStatus::Feasible);
    let dj = run.solution.unwrap().cost - j_direct;
    eprintln!("scop: J - J_direct = {dj:.4e}");
    assert!(dj < -3.0e-3 && dj > -3.6e-3, "J - J_direct = {dj}");
}

/// The unconstrained ABB arm: the file against abb_reference.json (N = 100), then the
/// indirect cost within e_100; and the problem is smooth (no torque saturates), so the
/// direct costs converge at order 4 (measured cost differences 2.48e-8, 1.55e-9 between
/// N = 50, 100, 200: ratio 16.0).
#[test]
fn abb_irb6400_direct() {
    plain_file("abb_irb6400.toml", "abb_irb6400");
    let ocp = load_ocp("abb_irb6400.toml");
    let j: Vec<f64> = [50, 100, 200].iter().map(|&n| direct(&ocp, n).cost).collect();
    let ratio = (j[0] - j[1]) / (j[1] - j[2]);
    eprintln!("abb: direct {j:?}, difference ratio {ratio:.2}");
    assert!(ratio > 12.0 && ratio < 20.0, "order 4 expected (ratio 16): {ratio}");
}

/// The speed-limited ABB arm against the direct FDA problem (abb_reference.json
/// `abb_irb6400_fda`, N = 100): same rule as the other FDA files (no true-constraint
/// reference for the arm).
#[test]
fn abb_irb6400_constrained_direct() {
    let file = "abb_irb6400_constrained.toml";
    let ocp = load_ocp(file);
    let ind = indirect_cost(&ocp);
    let (j, e) = direct_matches_reference(&fda_as_mixed(&ocp), "abb_irb6400_fda");
    let (_, err) = reference_best("abb_irb6400_fda");
    assert_agree(&format!("{file} vs direct FDA"), ind, j, e, e + indirect_cost_tol(file) + err);
}
