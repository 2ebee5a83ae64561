//! The paper's one-link manipulator (eqs 30-32) and Van der Pol (eq 42) against the direct
//! references in bench/reference/direct_reference.json (bench/reference/direct_reference.py:
//! Hermite-Simpson collocation, CasADi 3.8.2 + IPOPT, tol 1e-12, mesh sequences with
//! Richardson / mesh-change error estimates; the numbers below are its "best_cost").

use pontryagin::bvp::BvpSolution;
use pontryagin::homotopy::{run, Continuation, ContinuationStatus, FixedSchedule};
use pontryagin::test_models::{one_link, van_der_pol};
use pontryagin::ocp::StateConstraintMethod;
use pontryagin::indirect::{Indirect, SolveSettings, MultiplierHomotopy, OcpSolution};

/// direct_reference.json "one_link_fda".best_cost (error estimate 4.5e-10): the direct
/// optimum of the FDA problem (mixed constraint x2 + f2 dt <= 0.4, dt = 0.001).
const ONE_LINK_FDA_DIRECT: f64 = 2.1212368823307584;
/// direct_reference.json "one_link".best_cost (error estimate 1e-12): the true optimum with
/// the state constraint x2 <= 0.4.
const ONE_LINK_TRUE: f64 = 2.1212365605905363;
/// direct_reference.json "one_link_unconstrained".best_cost (error estimate 1e-12).
const ONE_LINK_UNCONSTRAINED: f64 = 0.06878271129987919;
/// direct_reference.json "van_der_pol_unconstrained".best_cost (error estimate 1e-12).
const VAN_DER_POL_UNCONSTRAINED: f64 = 2.867261045221875;

fn continue_paper(ind: &mut Indirect, nodes: usize) -> Continuation {
    let guess = ind.zero_guess(nodes);
    let bvp_settings = ind.settings.bvp.clone();
    run(
        ind,
        &mut FixedSchedule::paper_one_link(),
        &guess,
        &bvp_settings,
        None,
        None,
    )
    .unwrap()
}

fn report(sol: &OcpSolution, last: &BvpSolution) {
    eprintln!(
        "J = {:.12}, nodes {}, newton {}",
        sol.cost, sol.nodes, last.stats.newton_iterations
    );
    for c in &sol.constraints {
        eprintln!(
            "  {}: max value {:e}, active arcs {:?}",
            c.name, c.max_value, c.active_arcs
        );
    }
}

/// The headline: FDA (dt = 0.001), the paper's schedule c = 0, 0.0415, ..., 1 with the
/// factor c on the multiplier terms of the costate equations (eq 38), from y = 0 on 15 nodes
/// (as the paper's appendix: nn = 15).
#[test]
fn one_link_fda_paper_schedule_from_zero() {
    let p = one_link(Some(StateConstraintMethod::fda(1e-3)));
    let settings = SolveSettings {
        multiplier_homotopy: MultiplierHomotopy::FactorC,
        ..Default::default()
    };
    let mut ind = Indirect::from_ocp(&p, &settings).unwrap();
    let cont = continue_paper(&mut ind, 15);
    for s in &cont.steps {
        eprintln!(
            "c = {}: nodes {}, newton {}",
            s.c,
            s.solution.n_nodes(),
            s.solution.stats.newton_iterations
        );
    }
    assert_eq!(
        cont.status,
        ContinuationStatus::Completed,
        "{:?}",
        cont.status
    );
    assert_eq!(cont.steps.len(), 7);
    let last = cont.last().unwrap();
    let sol = ind.solution(last);
    report(&sol, last);
    eprintln!(
        "J - direct(FDA) = {:e}; J - true constrained optimum = {:e}",
        sol.cost - ONE_LINK_FDA_DIRECT,
        sol.cost - ONE_LINK_TRUE
    );
    assert!((sol.cost - ONE_LINK_FDA_DIRECT).abs() < 1e-5);
    let x2 = sol.constraint("x2 <= 0.4").unwrap();
    assert!(x2.max_value <= 1e-6, "max x2 - 0.4 = {}", x2.max_value);
    // One boundary arc, where the direct reference has it: [0.2133, 0.7335] (FDA problem).
    assert_eq!(x2.active_arcs.len(), 1, "{:?}", x2.active_arcs);
    let (a, b) = x2.active_arcs[0];
    assert!(
        (a - 0.2133).abs() < 2e-3 && (b - 0.7335).abs() < 2e-3,
        "arc [{a}, {b}]"
    );
    assert_eq!(sol.failed_points, 0);
    assert!(sol.max_violation() <= 1e-6);
}

/// Without the state constraint (|u| <= 10 only), solved directly at c = 1 from zero.
#[test]
fn one_link_unconstrained_matches_direct() {
    let ind = Indirect::from_ocp(&one_link(None), &SolveSettings::default()).unwrap();
    let run = ind.solve(&ind.zero_guess(15), None).unwrap();
    assert!(run.bvp.status.is_converged(), "{:?}", run.bvp.status);
    let sol = ind.solution(&run.bvp);
    report(&sol, &run.bvp);
    assert!(
        (sol.cost - ONE_LINK_UNCONSTRAINED).abs() < 1e-8,
        "J = {}",
        sol.cost
    );
    assert!(sol.max_violation() <= 1e-9);
}

/// Van der Pol with -0.3 <= u <= 1 (the lower bound is active on an arc), free x(5).
#[test]
fn van_der_pol_unconstrained_matches_direct() {
    let ind = Indirect::from_ocp(&van_der_pol(None), &SolveSettings::default()).unwrap();
    let run = ind.solve(&ind.zero_guess(15), None).unwrap();
    assert!(run.bvp.status.is_converged(), "{:?}", run.bvp.status);
    let sol = ind.solution(&run.bvp);
    report(&sol, &run.bvp);
    assert!(
        (sol.cost - VAN_DER_POL_UNCONSTRAINED).abs() < 1e-7,
        "J = {}",
        sol.cost
    );
    assert!(sol.max_violation() <= 1e-9);
    // Transversality: lambda(5) = 0 for the free final states.
    let k = sol.t.len() - 1;
    assert!(sol.costates[k].iter().all(|l| l.abs() < 1e-9));
}
