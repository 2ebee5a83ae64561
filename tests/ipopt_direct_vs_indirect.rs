//! The direct solution against the indirect one (issue 6): cost, states and the costate
//! estimates from the NLP multipliers, on problems the indirect method solves at c = 1.
#![cfg(feature = "ipopt")]

use pontryagin::ScheduleChoice;
use pontryagin::direct::{NlpSettings, Scheme, Transcription};
use pontryagin::indirect::{solve_ocp, SolveSettings, RunStatus};
use pontryagin::test_models::one_link;

/// The one-link problem, with the speed limit `x2 <= 0.4` (FDA, dt = 0.001) or without.
fn one_link_model(constrained: bool) -> pontryagin::ocp::Ocp {
    one_link(constrained.then(|| pontryagin::ocp::StateConstraintMethod::fda(1e-3)))
}

#[test]
fn one_link_direct_costates_match_indirect() {
    let ocp = one_link_model(false);
    let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
    assert!(matches!(run.status, RunStatus::Solved), "indirect: {:?}", run.status);
    let ind = run.solution.unwrap();
    let settings = NlpSettings { tol: 1e-12, ..NlpSettings::default() };
    let mut errs = Vec::new();
    for n in [20, 40, 80] {
        let tr = Transcription::uniform(&ocp, n, Scheme::HermiteSimpson, 1.0).unwrap();
        let d = tr.solve(&settings).unwrap();
        assert!(d.status.is_success());
        let (mut ex, mut el) = (0.0_f64, 0.0_f64);
        for (k, &t) in ind.t.iter().enumerate() {
            let (x, l) = (d.state_at(t), d.costate_at(t));
            for i in 0..2 {
                ex = ex.max((x[i] - ind.states[k][i]).abs());
                el = el.max((l[i] - ind.costates[k][i]).abs());
            }
        }
        let scale = ind.costates.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
        eprintln!(
            "N={n}: cost direct {:.10} indirect {:.10}; max |dx| {ex:.2e}, max |dlambda| {el:.2e} (|lambda| <= {scale:.2})",
            d.cost, ind.cost
        );
        errs.push((d.cost - ind.cost, ex, el / scale));
    }
    // Measured (N = 20, 40, 80): cost differences 7.0e-7, 4.2e-8, 2.2e-9 (order 4); max
    // state differences 1.7e-4, 2.1e-5, 2.6e-6 (the interpolant between points, order 3);
    // max costate differences 3.1e-2, 7.8e-3, 2.0e-3 (order 2, relative to max |lambda| =
    // 2.27).
    assert!(errs[2].0.abs() < 1e-8, "{errs:?}");
    assert!(errs[2].1 < 1e-5, "{errs:?}");
    assert!(errs[2].2 < 2e-3, "{errs:?}");
    for w in errs.windows(2) {
        assert!(w[0].2 / w[1].2 > 3.5, "costate error must fall like h^2: {errs:?}");
    }
}
