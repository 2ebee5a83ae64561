//! `BvpModel` from a file: analytic Jacobians against finite differences, multipoint
//! problems through interior points, tabulated guesses.

use pontryagin::bvp::{self, BvpProblem};
use pontryagin::problem_file::{parse_problem, BvpFile, Problem};

fn bvp_file(text: &str) -> BvpFile {
    match parse_problem("t.toml", text).unwrap_or_else(|e| panic!("{e}")) {
        Problem::Bvp(b) => *b,
        Problem::Ocp(_) => panic!("not a BVP"),
    }
}

const PENDULUM: &str = r#"
[bvp]
interval = [0.0, 2.0]
interior = [0.7]
tolerance = 1e-8

[constants]
w = 1.5

[variables]
y = { guess = "t" }
yp = { guess = 0.5 }

[parameters]
a = { guess = 0.3 }

[ode]
y = "yp"
yp = "-w^2*sin(y)*a"

[[boundary_condition]]
equation = "y_a = 0"

[[boundary_condition]]
equation = "y_b = 1"

[[boundary_condition]]
equation = "yp_l1 = a"
"#;

#[test]
fn jacobians_match_finite_differences() {
    let f = bvp_file(PENDULUM);
    let m = &f.model;
    let (n, np) = (m.n_states(), m.n_params());
    assert_eq!((n, np, m.interfaces().len()), (2, 1, 1));
    let (t, y, p) = (0.3, [0.4, -0.2], [0.7]);
    let mut dfdy = vec![0.0; n * n];
    let mut dfdp = vec![0.0; n * np];
    assert!(m.rhs_jac(t, 0, &y, &p, &mut dfdy, &mut dfdp));
    let h = 1e-6;
    let f_at = |y: &[f64], p: &[f64]| {
        let mut out = vec![0.0; n];
        m.rhs(t, 0, y, p, &mut out);
        out
    };
    for j in 0..n {
        let (mut yp, mut ym) = (y, y);
        yp[j] += h;
        ym[j] -= h;
        let (fp, fm) = (f_at(&yp, &p), f_at(&ym, &p));
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!((dfdy[i * n + j] - fd).abs() < 1e-8, "dF{i}/dy{j}: {} vs {fd}", dfdy[i * n + j]);
        }
    }
    let (fp, fm) = (f_at(&y, &[p[0] + h]), f_at(&y, &[p[0] - h]));
    for i in 0..n {
        assert!((dfdp[i] - (fp[i] - fm[i]) / (2.0 * h)).abs() < 1e-8);
    }
    // exact values: dF1/dy0 = -w^2 cos(y0) a
    assert!((dfdy[2] - (-2.25 * 0.4f64.cos() * 0.7)).abs() < 1e-14);

    // boundary conditions: 2 regions -> ya, yb have 4 entries; 3 user bcs + 2 continuity
    let nbc = bvp::n_bc(m);
    assert_eq!(nbc, 5);
    let ya = [0.1, 0.2, 0.3, 0.4];
    let yb = [0.5, 0.6, 0.7, 0.8];
    let mut res = vec![0.0; nbc];
    m.bc(&ya, &yb, &p, &mut res);
    // continuity y(0.7-) - y(0.7+) comes first, then the user's conditions in file order
    let expect = [0.5 - 0.3, 0.6 - 0.4, 0.1, 0.7 - 1.0, 0.6 - 0.7];
    for (r, e) in res.iter().zip(expect) {
        assert!((r - e).abs() < 1e-15, "{res:?}");
    }
    let (mut da, mut db, mut dp) = (vec![0.0; nbc * 4], vec![0.0; nbc * 4], vec![0.0; nbc]);
    assert!(m.bc_jac(&ya, &yb, &p, &mut da, &mut db, &mut dp));
    // row 4 (yp_l1 - a): d/d yb[1] = 1 (yb region 0, component 1), d/dp = -1
    assert_eq!(&db[4 * 4..5 * 4], &[0.0, 1.0, 0.0, 0.0]);
    assert_eq!(dp[4], -1.0);
    // row 0 (y_l1 - y_r1): +1 on yb[0], -1 on ya[2] (region 1, component 0)
    assert_eq!(&db[0..4], &[1.0, 0.0, 0.0, 0.0]);
    assert_eq!(&da[0..4], &[0.0, 0.0, -1.0, 0.0]);
}

#[test]
fn multipoint_problem_solves_like_the_two_point_one() {
    // y'' = -y on [0, pi/2] with y(0) = 0, y(pi/2) = 1: y = sin t, split at t = 0.5
    let text = r#"
[bvp]
interval = [0.0, "pi/2"]
interior = [0.5]
tolerance = 1e-8
[variables]
y = { guess = "2*t/pi" }
yp = { guess = 0.6 }
[ode]
y = "yp"
yp = "-y"
[[boundary_condition]]
equation = "y_a = 0"
[[boundary_condition]]
equation = "y_b = 1"
"#;
    let f = bvp_file(text);
    let guess = f.model.initial_guess();
    // the interface appears twice in the guess mesh
    assert_eq!(guess.mesh.iter().filter(|&&t| t == 0.5).count(), 2);
    let sol = bvp::solve(&f.model, &guess, &f.settings, None).unwrap();
    assert!(sol.status.is_converged(), "{:?}", sol.status);
    for t in [0.1, 0.5, 1.0, 1.5] {
        let y = sol.eval(t);
        assert!((y[0] - t.sin()).abs() < 1e-7, "y({t}) = {} vs {}", y[0], t.sin());
    }
}

#[test]
fn tabulated_guess_is_used() {
    let text = r#"
[bvp]
interval = [0.0, 1.0]
[variables]
y = {}
yp = {}
[ode]
y = "yp"
yp = "-exp(y)"
[[boundary_condition]]
equation = "y_a = 0"
[[boundary_condition]]
equation = "y_b = 0"
[guess_table]
t = [0.0, 0.5, 1.0]
y = [0.0, 0.1, 0.0]
"#;
    let f = bvp_file(text);
    let g = f.model.initial_guess();
    assert_eq!(g.mesh, vec![0.0, 0.5, 1.0]);
    assert_eq!(g.y, vec![0.0, 0.0, 0.1, 0.0, 0.0, 0.0]);
    let sol = bvp::solve(&f.model, &g, &f.settings, None).unwrap();
    assert!(sol.status.is_converged());
}
