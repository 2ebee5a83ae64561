//! Closed-form problems, each solved with analytic and with finite-difference Jacobians.

use pontryagin::bvp::models::{max_node_error, Bratu, ClosedForm, Exponential, LinearChain, Periodic, ShockLayer, SturmLiouville, TwoRegion};
use pontryagin::bvp::{solve, BvpGuess, BvpSettings, BvpSolution, BvpStatus};

/// Max error of the dense interpolant against the closed form on a fine grid of each region.
fn dense_error<M: ClosedForm>(model: &M, sol: &BvpSolution) -> f64 {
    let mut e = vec![0.0; sol.n];
    let mut out = vec![0.0; sol.n];
    let mut err = 0.0_f64;
    for r in 0..sol.n_regions() {
        let (a, b) = (sol.mesh[sol.region_start[r]], sol.mesh[sol.region_start[r + 1] - 1]);
        for q in 0..=400 {
            let t = a + (b - a) * f64::from(q) / 400.0;
            model.exact(t, r, &mut e);
            sol.eval_in_region(t, r, &mut out, false);
            for j in 0..sol.n {
                err = err.max((out[j] - e[j]).abs());
            }
        }
    }
    err
}

fn check_converged(sol: &BvpSolution, settings: &BvpSettings) {
    assert_eq!(sol.status, BvpStatus::Converged, "{sol:?}");
    assert!(sol.max_residual <= settings.tol, "max residual {}", sol.max_residual);
    assert!(sol.bc_residual <= settings.bc_tol);
}

#[test]
fn exponential_both_jacobians() {
    let s = BvpSettings::default().with_tol(1e-6);
    for analytic in [true, false] {
        let m = Exponential { k: 4.0, analytic };
        let g = BvpGuess::constant(&m, 0.0, 1.0, 5, &[0.0, 0.0], &[]);
        let sol = solve(&m, &g, &s, None).unwrap();
        check_converged(&sol, &s);
        let err = max_node_error(&m, &sol);
        // Relative residual 1e-6 on a solution of size sinh 4 = 27: nodal error well below 1e-5.
        assert!(err < 1e-5, "analytic={analytic}: err {err}");
        assert!(dense_error(&m, &sol) < 1e-4);
        if analytic {
            assert!(sol.stats.rhs_jacobian_evaluations > 0);
        } else {
            assert_eq!(sol.stats.rhs_jacobian_evaluations, 0);
        }
    }
}

#[test]
fn linear_chain_n20() {
    let s = BvpSettings::default().with_tol(1e-4);
    for (analytic, dense) in [(true, false), (false, false), (true, true), (false, true)] {
        let m = LinearChain::new(10, 3.0, 4.0, dense, analytic);
        let g = BvpGuess::constant(&m, 0.0, 4.0, 11, &[0.0; 20], &[]);
        let sol = solve(&m, &g, &s, None).unwrap();
        check_converged(&sol, &s);
        let err = max_node_error(&m, &sol);
        assert!(err < 1e-3, "analytic={analytic}: err {err} nodes {}", sol.n_nodes());
    }
}

#[test]
fn sturm_liouville_eigenvalues_from_two_guesses() {
    let s = BvpSettings::default().with_tol(1e-6);
    for analytic in [true, false] {
        for k in [1u32, 2] {
            let m = SturmLiouville { k, analytic };
            let kf = f64::from(k);
            // Guess shaped like the k-th mode, eigenvalue guess off by 20 %.
            let g = BvpGuess::from_fn(&m, 0.0, std::f64::consts::PI, 20, &[0.8 * kf * kf], |t, _, y| {
                y[0] = 1.1 * (kf * t).sin() / kf;
                y[1] = (kf * t).cos();
            });
            let sol = solve(&m, &g, &s, None).unwrap();
            check_converged(&sol, &s);
            assert!((sol.p[0] - kf * kf).abs() < 1e-6 * kf * kf, "k={k}: lambda {}", sol.p[0]);
            assert!(max_node_error(&m, &sol) < 1e-6);
        }
    }
}

#[test]
fn shock_layer_erf() {
    let s = BvpSettings::default().with_tol(1e-3);
    for analytic in [true, false] {
        for eps in [1e-2, 1e-4] {
            let m = ShockLayer { eps, analytic };
            let g = BvpGuess::from_fn(&m, -1.0, 1.0, 21, &[], |t, _, y| {
                y[0] = t;
                y[1] = 1.0;
            });
            let sol = solve(&m, &g, &s, None).unwrap();
            check_converged(&sol, &s);
            let err = max_node_error(&m, &sol);
            // The derivative peaks at sqrt(2/(pi eps)) (80 for eps = 1e-4); a residual of 1e-3
            // gives values at the nodes to about 1e-3:
            assert!(err < 5e-3, "eps={eps} analytic={analytic}: err {err}, nodes {}", sol.n_nodes());
        }
    }
}

#[test]
fn bratu_both_solutions() {
    let s = BvpSettings::default().with_tol(1e-6);
    for analytic in [true, false] {
        for (upper, amp) in [(false, 0.1), (true, 3.0)] {
            let m = Bratu { lambda: 1.0, upper, analytic };
            let g = BvpGuess::from_fn(&m, 0.0, 1.0, 10, &[], |t, _, y| {
                y[0] = amp * 4.0 * t * (1.0 - t);
                y[1] = amp * 4.0 * (1.0 - 2.0 * t);
            });
            let sol = solve(&m, &g, &s, None).unwrap();
            check_converged(&sol, &s);
            let mut e = [0.0; 2];
            m.exact(0.5, 0, &mut e);
            let mid = sol.eval(0.5);
            assert!((mid[0] - e[0]).abs() < 1e-5, "upper={upper}: y(1/2) = {} vs {}", mid[0], e[0]);
            assert!(max_node_error(&m, &sol) < 1e-5 * (1.0 + e[0].abs()));
        }
    }
}

#[test]
fn periodic_non_separated() {
    let s = BvpSettings::default().with_tol(1e-6);
    for analytic in [true, false] {
        let m = Periodic { analytic };
        let g = BvpGuess::constant(&m, 0.0, 2.0 * std::f64::consts::PI, 10, &[0.0, 0.0], &[]);
        let sol = solve(&m, &g, &s, None).unwrap();
        check_converged(&sol, &s);
        assert!(max_node_error(&m, &sol) < 1e-6, "err {}", max_node_error(&m, &sol));
    }
}

#[test]
fn multipoint_interface_with_jump() {
    let s = BvpSettings::default().with_tol(1e-6);
    for analytic in [true, false] {
        let m = TwoRegion { analytic };
        let g = BvpGuess::constant(&m, 0.0, 2.0, 6, &[0.0, 0.0], &[]);
        let sol = solve(&m, &g, &s, None).unwrap();
        check_converged(&sol, &s);
        assert_eq!(sol.n_regions(), 2);
        assert!(max_node_error(&m, &sol) < 1e-6, "err {}", max_node_error(&m, &sol));
        assert!(dense_error(&m, &sol) < 1e-5);
        // The derivative jumps by one at t = 1: left limit from region 0, right from region 1.
        let (mut l, mut r) = ([0.0; 2], [0.0; 2]);
        sol.eval_in_region(1.0, 0, &mut l, false);
        sol.eval_in_region(1.0, 1, &mut r, false);
        assert!((r[1] - l[1] - 1.0).abs() < 1e-6);
        assert!((r[0] - l[0]).abs() < 1e-6);
        // eval(t) at the interface picks the right region.
        assert!((sol.eval(1.0)[1] - r[1]).abs() < 1e-12);
    }
}
