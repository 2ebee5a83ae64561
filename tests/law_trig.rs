//! The globalized control law (no BVP): pointwise problems whose `Lag_uu` depends on `u`
//! (controls inside sin/cos) with several stationary points in the box, against their
//! closed-form global minimizers, from cold, warm and bad starts.

use std::f64::consts::PI;

use pontryagin::expr::{Expr, Func1};
use pontryagin::indirect::law::{ControlLaw, LawProblem, LawSettings, WarmStart};

fn sym(s: &str) -> Expr {
    Expr::symbol(s)
}

fn cos(e: &Expr) -> Expr {
    Expr::call1(Func1::Cos, e)
}

fn sin(e: &Expr) -> Expr {
    Expr::call1(Func1::Sin, e)
}

/// `u*` at the parameters `params`, starting from `start`.
fn solve_from(law: &ControlLaw, params: &[f64], start: f64) -> f64 {
    let mut ws = law.workspace();
    let mut warm = WarmStart::new(law);
    warm.u[0] = start;
    ws.inputs_mut()[..params.len()].copy_from_slice(params);
    law.solve(&mut ws, &mut warm, 0.0).unwrap_or_else(|d| panic!("{params:?} from {start}: {d}"));
    let u = law.controls(&ws).next().unwrap();
    u
}

/// `min a cos u + b sin u` on `-pi <= u <= pi`: `H = R cos(u - atan2(b, a))`, one minimum
/// `u* = atan2(-b, -a)` and one maximum in the box (and `H_uu = -H` changes sign), found
/// from the cold start, from the maximum itself (where `H_u = 0`), and from the previous
/// angle's solution (the warm start of a sweep).
#[test]
fn sinusoid_over_a_box_has_its_atan2_minimizer() {
    let u = sym("u");
    let h = sym("a") * cos(&u) + sym("b") * sin(&u);
    let controls = [("u", Some(Expr::constant(-PI)), Some(Expr::constant(PI)))];
    let p = LawProblem::from_hamiltonian(&h, &controls, &[], &[sym("a"), sym("b")]);
    let law = ControlLaw::new(&p, LawSettings::default()).unwrap();
    let mut previous = 0.0;
    for k in 0..24 {
        let alpha = -PI + (f64::from(k) + 0.5) * PI / 12.0;
        let (a, b) = (2.0 * alpha.cos(), 2.0 * alpha.sin());
        let expected = (-b).atan2(-a);
        let maximum = b.atan2(a);
        for start in [0.0, maximum, previous] {
            let got = solve_from(&law, &[a, b], start);
            assert!((got - expected).abs() <= 1e-12, "alpha {alpha}, start {start}: u* = {got} vs {expected}");
        }
        previous = expected;
    }
}

/// `min cos u + c u` on `-7 <= u <= 7` (more than two periods), `c = 0.1`: the local minima
/// are `u_k = pi - asin(c) + 2 pi k`, of values `-sqrt(1 - c^2) + c u_k`, and the lower end
/// `u = -7`; the global one is `u_-1 = -pi - asin(c)`. A warm start in the basin of `u_0`
/// (a local, not global, minimum) still gives `u_-1`.
#[test]
fn the_global_minimizer_is_taken_over_a_local_one() {
    let u = sym("u");
    let c = 0.1_f64;
    let h = cos(&u) + c * u.clone();
    let controls = [("u", Some(Expr::constant(-7.0)), Some(Expr::constant(7.0)))];
    let p = LawProblem::from_hamiltonian(&h, &controls, &[], &[]);
    let law = ControlLaw::new(&p, LawSettings::default()).unwrap();
    let global = -PI - c.asin();
    for start in [3.0, PI - c.asin(), 0.0, 7.0, -7.0] {
        let got = solve_from(&law, &[], start);
        assert!((got - global).abs() <= 1e-12, "from {start}: u* = {got} vs {global}");
    }
}

/// The certificate's minimum condition (`ControlLaw::minimum_gap`) on `min cos u + c u`,
/// `-7 <= u <= 7`, `c = 0.1`: at the local minimizer `u_0 = pi - asin(c)` a grid point
/// near the global one `u_-1 = u_0 - 2 pi` is lower by about `2 pi c`; at `u_-1` none is.
/// With the hard row `-u <= 0` the lower basin is infeasible and `u_0` passes.
#[test]
fn the_minimum_gap_finds_the_lower_basin_and_respects_a_hard_row() {
    let u = sym("u");
    let c = 0.1_f64;
    let h = cos(&u) + c * u.clone();
    let controls = [("u", Some(Expr::constant(-7.0)), Some(Expr::constant(7.0)))];
    let value = |x: f64| x.cos() + c * x;
    let (local, global) = (PI - c.asin(), -PI - c.asin());
    let gap_at = |law: &ControlLaw, at: f64| {
        let mut ws = law.workspace();
        ws.inputs_mut()[0] = at;
        law.minimum_gap(&mut ws).expect("a control")
    };
    let law = ControlLaw::new(&LawProblem::from_hamiltonian(&h, &controls, &[], &[]), LawSettings::default()).unwrap();
    let g = gap_at(&law, local);
    assert!((g.at_minimizer - value(local)).abs() < 1e-14);
    let exact = value(local) - value(global);
    // The grid (33 points, spacing 0.4375) lands within 0.22 of u_-1: H'' = 1 there.
    assert!(g.at_minimizer - g.sampled > exact - 0.5 * 0.22_f64.powi(2) && g.at_minimizer - g.sampled <= exact + 1e-12, "{g:?}");
    assert!((g.u[0] - global).abs() <= 0.22, "{g:?}");
    let g = gap_at(&law, global);
    assert_eq!(g.sampled, g.at_minimizer, "{g:?}");
    let rows = [("u >= 0", -u.clone(), Expr::constant(0.0))];
    let law = ControlLaw::new(&LawProblem::from_hamiltonian(&h, &controls, &rows, &[]), LawSettings::default()).unwrap();
    let g = gap_at(&law, local);
    assert_eq!(g.sampled, g.at_minimizer, "{g:?}");
}
