//! The derivation itself: costate equations against finite differences of the Lagrangian,
//! the analytic BVP Jacobians (implicit function theorem on the active set) against finite
//! differences away from kinks, and the FD-Jacobian fallback against the analytic one.

use crate::bvp::{BvpGuess, BvpProblem, BvpSolution};
use crate::expr::{sin, Expr};
use crate::indirect::conditions::derive_conditions;
use crate::indirect::normal::NormalOcp;
use crate::indirect::steps::run_chain;
use crate::indirect::{ChainOptions, Indirect, SolveSettings, JacobianMode, LawSettings, MultiplierHomotopy};
use crate::ocp::{Ocp, Parameter, StateConstraintMethod};
use crate::test_models::{one_link, van_der_pol};

/// Deterministic pseudo-random numbers in [-1, 1] (a linear congruential generator).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// lambda' = -(H_x + c mu^T h_x) and m' = -(H_b + ...) against central differences of
/// H + c mu^T h, evaluated with the reference evaluator at random points.
#[test]
fn costate_rhs_matches_finite_differences_of_the_lagrangian() {
    let mut p = one_link(Some(StateConstraintMethod::fda(1e-3)));
    // A parameter so that m' = -Lag_b is exercised too: a drag coefficient b on x2.
    p.parameters.push(Parameter { name: "b".into(), guess: 0.1, lower: None, upper: None });
    let (b, x2) = (Expr::symbol("b"), Expr::symbol("x2"));
    p.dynamics[1] = &p.dynamics[1] - &b * x2.powi(3);
    let chain = run_chain(&NormalOcp::from_ocp(&p).unwrap(), ChainOptions::default()).unwrap();
    let c = derive_conditions(&chain.transformed, MultiplierHomotopy::FactorC);
    let l = &c.layout;
    let lag = &c.hamiltonian + &l.c * c.h.iter().zip(&l.mu).map(|(h, m)| h * m).sum::<Expr>();
    let inputs = l.inputs();
    let mut seed = 7u64;
    for _ in 0..20 {
        let vals: Vec<f64> = inputs.iter().map(|_| lcg(&mut seed)).collect();
        let consts: Vec<(String, f64)> = chain
            .transformed
            .constants
            .iter()
            .map(|(s, v)| (s.as_symbol().unwrap().to_owned(), *v))
            .collect();
        let at = |shift: Option<(usize, f64)>| {
            let vals = vals.clone();
            let consts = consts.clone();
            let inputs = inputs.clone();
            move |name: &str| -> Option<f64> {
                if let Some((_, v)) = consts.iter().find(|(n, _)| n == name) {
                    return Some(*v);
                }
                let i = inputs.iter().position(|s| s.as_symbol() == Some(name))?;
                Some(vals[i] + shift.filter(|(j, _)| *j == i).map_or(0.0, |(_, d)| d))
            }
        };
        let h = 1e-6;
        let n = l.n();
        let vars: Vec<(usize, usize)> = (0..n)
            .map(|i| (n + i, 1 + i))
            .chain((0..l.b.len()).map(|k| (2 * n + k, l.off_b() + k)))
            .collect();
        for (row, var) in vars {
            let plus = lag.eval(&at(Some((var, h)))).unwrap();
            let minus = lag.eval(&at(Some((var, -h)))).unwrap();
            let fd = -(plus - minus) / (2.0 * h);
            let an = c.rhs[row].eval(&at(None)).unwrap();
            assert!(
                (fd - an).abs() <= 1e-6 * (1.0 + an.abs()),
                "row {row}: fd {fd} vs {an}"
            );
        }
    }
}

/// Central-difference Jacobian of `rhs` at (t, y, p) with step `delta`.
fn fd_rhs_jac(
    prob: &dyn BvpProblem,
    t: f64,
    y: &[f64],
    p: &[f64],
    delta: f64,
) -> (Vec<f64>, Vec<f64>) {
    let (n, np) = (prob.n_states(), prob.n_params());
    let mut dfdy = vec![0.0; n * n];
    let mut dfdp = vec![0.0; n * np];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n + np {
        let (mut yp, mut ym, mut pp, mut pm) = (y.to_vec(), y.to_vec(), p.to_vec(), p.to_vec());
        let d = delta * (1.0 + if j < n { y[j].abs() } else { p[j - n].abs() });
        if j < n {
            yp[j] += d;
            ym[j] -= d;
        } else {
            pp[j - n] += d;
            pm[j - n] -= d;
        }
        prob.rhs(t, 0, &yp, &pp, &mut fp);
        prob.rhs(t, 0, &ym, &pm, &mut fm);
        for i in 0..n {
            let v = (fp[i] - fm[i]) / (2.0 * d);
            if j < n {
                dfdy[i * n + j] = v;
            } else {
                dfdp[i * np + j - n] = v;
            }
        }
    }
    (dfdy, dfdp)
}

/// Compares analytic and FD Jacobians of F and of the BCs at the given times of `sol`.
fn check_jacobians(ind: &Indirect, sol: &BvpSolution, times: &[f64]) {
    let prob = &ind.bvp.solve_view();
    let (n, np) = (prob.n_states(), prob.n_params());
    let mut y = vec![0.0; n];
    for &t in times {
        sol.eval_in_region(t, 0, &mut y, false);
        let mut dfdy = vec![0.0; n * n];
        let mut dfdp = vec![0.0; n * np];
        assert!(prob.rhs_jac(t, 0, &y, &sol.p, &mut dfdy, &mut dfdp));
        let (fy, fp) = fd_rhs_jac(prob, t, &y, &sol.p, 1e-7);
        let scale = dfdy
            .iter()
            .chain(&dfdp)
            .fold(1.0_f64, |m, v| m.max(v.abs()));
        for (k, (a, f)) in dfdy.iter().zip(&fy).chain(dfdp.iter().zip(&fp)).enumerate() {
            assert!(
                (a - f).abs() <= 1e-5 * scale,
                "t = {t}: entry {k}: analytic {a} vs fd {f}"
            );
        }
    }
    // Boundary conditions.
    let nbc = n + np;
    let (ya, yb) = (sol.y_at(0).to_vec(), sol.y_at(sol.n_nodes() - 1).to_vec());
    let (mut da, mut db, mut dp) = (vec![0.0; nbc * n], vec![0.0; nbc * n], vec![0.0; nbc * np]);
    assert!(prob.bc_jac(&ya, &yb, &sol.p, &mut da, &mut db, &mut dp));
    let (mut rp, mut rm) = (vec![0.0; nbc], vec![0.0; nbc]);
    for j in 0..2 * n + np {
        let d = 1e-6;
        let (mut a1, mut a2, mut b1, mut b2, mut p1, mut p2) = (
            ya.clone(),
            ya.clone(),
            yb.clone(),
            yb.clone(),
            sol.p.clone(),
            sol.p.clone(),
        );
        if j < n {
            a1[j] += d;
            a2[j] -= d;
        } else if j < 2 * n {
            b1[j - n] += d;
            b2[j - n] -= d;
        } else {
            p1[j - 2 * n] += d;
            p2[j - 2 * n] -= d;
        }
        prob.bc(&a1, &b1, &p1, &mut rp);
        prob.bc(&a2, &b2, &p2, &mut rm);
        for m in 0..nbc {
            let fd = (rp[m] - rm[m]) / (2.0 * d);
            let an = if j < n {
                da[m * n + j]
            } else if j < 2 * n {
                db[m * n + j - n]
            } else {
                dp[m * np + j - 2 * n]
            };
            assert!(
                (fd - an).abs() < 1e-6 * (1.0 + an.abs()),
                "bc {m} / var {j}: {an} vs {fd}"
            );
        }
    }
}

/// One-link FDA at c = 1: off the arc (t = 0.1, 1.5) and on it (t = 0.5), where u* is the
/// FDA bound and mu > 0 (the IFT terms matter).
#[test]
fn analytic_jacobian_matches_fd_one_link_fda() {
    let p = one_link(Some(StateConstraintMethod::fda(1e-3)));
    let settings = SolveSettings {
        multiplier_homotopy: MultiplierHomotopy::FactorC,
        ..Default::default()
    };
    let mut ind = Indirect::from_ocp(&p, &settings).unwrap();
    let cont = super::paper_schedule(&mut ind);
    let sol = cont.last().unwrap().clone();
    // On the arc the constraint row is active:
    let mut y = vec![0.0; 4];
    sol.eval_in_region(0.5, 0, &mut y, false);
    let pt = ind.bvp.solve_view().point(0.5, &y, &sol.p).unwrap();
    assert_eq!(pt.active.len(), 1);
    assert!(pt.mu_rows.iter().any(|&m| m > 1.0));
    check_jacobians(&ind, &sol, &[0.1, 0.5, 1.5]);
}

/// Van der Pol: on the arcs of the lower / upper bound (t = 0.02, 1.2) and off them.
#[test]
fn analytic_jacobian_matches_fd_van_der_pol() {
    let ind = Indirect::from_ocp(&van_der_pol(None), &SolveSettings::default()).unwrap();
    let run = ind.solve(&ind.zero_guess(15), None).unwrap();
    assert!(run.bvp.status.is_converged());
    check_jacobians(&ind, &run.bvp, &[0.02, 0.5, 1.2, 3.0]);
}

/// Free final time with a parameter: dF/dp (the T column) is exercised.
#[test]
fn analytic_jacobian_matches_fd_free_time_with_nonlinear_control() {
    let mut p = Ocp::builder("zermelo-like");
    let x = p.state("x");
    let y = p.state("y");
    let th = p.control("theta");
    p.bounds(&th, -1.0, 1.0);
    p.initial(&x, 0.0).terminal(&x, 1.0).initial(&y, 0.0);
    // H is not quadratic in theta: Newton iterations inside the control law.
    p.dynamics(&x, sin(&th) + 0.5 * &y);
    p.dynamics(&y, th.clone() + 0.2 * th.powi(3));
    p.running_cost(1.0 + th.powi(2) + 0.1 * th.powi(4));
    p.free_final_time(0.0, 1.0, None, None);
    let ind = Indirect::from_ocp(&p.build().unwrap(), &SolveSettings::default()).unwrap();
    let guess = BvpGuess::from_fn(&ind.bvp.solve_view(), 0.0, 1.0, 11, &ind.param_guess(), |t, _, y| {
        y.fill(0.0);
        y[0] = t;
        y[2] = -1.0;
    });
    let run = ind.solve(&guess, None).unwrap();
    assert!(run.bvp.status.is_converged(), "{:?}", run.bvp.status);
    check_jacobians(&ind, &run.bvp, &[0.1, 0.4, 0.8]);
}

/// The finite-difference fallback converges to the same solution as the analytic Jacobian.
#[test]
fn fd_jacobian_fallback_gives_the_same_solution() {
    let analytic = Indirect::from_ocp(&van_der_pol(None), &SolveSettings::default()).unwrap();
    let s = SolveSettings {
        law: LawSettings {
            jacobian: JacobianMode::FiniteDifference,
            ..Default::default()
        },
        ..Default::default()
    };
    let fd = Indirect::from_ocp(&van_der_pol(None), &s).unwrap();
    let ra = analytic.solve(&analytic.zero_guess(15), None).unwrap();
    let rf = fd.solve(&fd.zero_guess(15), None).unwrap();
    assert!(ra.bvp.status.is_converged() && rf.bvp.status.is_converged());
    assert!(ra.bvp.stats.rhs_jacobian_evaluations > 0);
    assert_eq!(rf.bvp.stats.rhs_jacobian_evaluations, 0);
    let (ja, jf) = (analytic.solution(&ra.bvp).cost, fd.solution(&rf.bvp).cost);
    assert!((ja - jf).abs() < 1e-8, "{ja} vs {jf}");
}

/// The closed form (H quadratic in u, boxes only: solve H_u = 0 and saturate, eqs 21-22) and
/// the general active-set method give the same solution; the closed form is chosen only
/// where it is exact.
#[test]
fn closed_form_and_active_set_agree() {
    let closed = Indirect::from_ocp(&van_der_pol(None), &SolveSettings::default()).unwrap();
    assert!(closed.bvp.uses_closed_form());
    let s = SolveSettings {
        law: LawSettings {
            closed_form: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let general = Indirect::from_ocp(&van_der_pol(None), &s).unwrap();
    assert!(!general.bvp.uses_closed_form());
    let fda = Indirect::from_ocp(
        &one_link(Some(StateConstraintMethod::fda(1e-3))),
        &SolveSettings::default(),
    )
    .unwrap();
    assert!(!fda.bvp.uses_closed_form());
    let (rc, rg) = (
        closed.solve(&closed.zero_guess(15), None).unwrap(),
        general.solve(&general.zero_guess(15), None).unwrap(),
    );
    assert!(rc.bvp.status.is_converged() && rg.bvp.status.is_converged());
    let (sc, sg) = (closed.solution(&rc.bvp), general.solution(&rg.bvp));
    assert!(
        (sc.cost - sg.cost).abs() < 1e-10,
        "{} vs {}",
        sc.cost,
        sg.cost
    );
    // Pointwise: the same u*, multipliers and active set at points on and off the bounds.
    let mut y = vec![0.0; 4];
    let (closed_s, general_s) = (closed.bvp.solve_view(), general.bvp.solve_view());
    for t in [0.02, 0.5, 1.2, 3.0] {
        rc.bvp.eval_in_region(t, 0, &mut y, false);
        let (a, b) = (
            closed_s.point(t, &y, &[]).unwrap(),
            general_s.point(t, &y, &[]).unwrap(),
        );
        assert!((a.u[0] - b.u[0]).abs() < 1e-12, "t = {t}");
        assert_eq!(a.active, b.active, "t = {t}");
        for (m1, m2) in a.mu_rows.iter().zip(&b.mu_rows) {
            assert!((m1 - m2).abs() < 1e-10, "t = {t}: {m1} vs {m2}");
        }
    }
}
