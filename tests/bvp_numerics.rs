//! Numerical properties: observed order 4 on fixed meshes, the Jacobian's sparsity pattern,
//! analytic vs finite-difference Jacobian blocks, the ABD solver against faer's sparse LU
//! and a dense LU.

use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use pontryagin::bvp::bench::{assemble_jacobian, AbdFactor, AbdMatrix, Collocation, Counters, JacobianWork, Mesh};
use pontryagin::bvp::models::{max_node_error, Bratu, ClosedForm, Exponential, ShockLayer, SturmLiouville, TwoRegion};
use pontryagin::bvp::{solve, BvpGuess, BvpProblem, BvpSettings, BvpStatus, MeshControl};

/// Least-squares slope of `log(err)` against `log(h)`.
fn fitted_order(h: &[f64], err: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / x.len() as f64, y.iter().sum::<f64>() / y.len() as f64);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// Errors at the nodes of uniform meshes with `intervals` intervals (fixed mesh, tight Newton).
fn errors_on_fixed_meshes<M: ClosedForm>(model: &M, a: f64, b: f64, intervals: &[usize], y0: impl Fn(f64) -> [f64; 2]) -> (Vec<f64>, Vec<f64>) {
    let s = BvpSettings::default().with_tol(1e-12).with_mesh_control(MeshControl::Fixed).with_max_newton_iterations(30);
    let mut hs = Vec::new();
    let mut es = Vec::new();
    for &m in intervals {
        let g = BvpGuess::from_fn(model, a, b, m + 1, &[], |t, _, y| y.copy_from_slice(&y0(t)));
        let sol = solve(model, &g, &s, None).unwrap();
        assert_eq!(sol.status, BvpStatus::Converged);
        assert_eq!(sol.n_nodes(), m + 1, "fixed mesh must not change");
        hs.push((b - a) / m as f64);
        es.push(max_node_error(model, &sol));
    }
    (hs, es)
}

#[test]
fn observed_order_is_four_linear_and_nonlinear() {
    let ints = [8, 16, 32, 64];
    let (h, e) = errors_on_fixed_meshes(&Exponential { k: 4.0, analytic: true }, 0.0, 1.0, &ints, |_| [0.0, 0.0]);
    let p = fitted_order(&h, &e);
    assert!((3.6..=4.4).contains(&p), "exponential: order {p}, errors {e:?}");
    let (h, e) = errors_on_fixed_meshes(&Bratu { lambda: 1.0, upper: false, analytic: true }, 0.0, 1.0, &ints, |_| [0.0, 0.0]);
    let p = fitted_order(&h, &e);
    assert!((3.6..=4.4).contains(&p), "bratu: order {p}, errors {e:?}");
    // Moderate layer, resolved by the finest meshes only: still fourth order asymptotically.
    let (h, e) = errors_on_fixed_meshes(&ShockLayer { eps: 0.05, analytic: false }, -1.0, 1.0, &[32, 64, 128, 256], |t| [t, 1.0]);
    let p = fitted_order(&h, &e);
    assert!((3.6..=4.4).contains(&p), "shock: order {p}, errors {e:?}");
}

/// The Newton matrix of `problem` at a (non-solution) iterate on `mesh`.
fn jacobian(problem: &dyn BvpProblem, mesh: &Mesh, fd: bool) -> AbdMatrix {
    let n = problem.n_states();
    let np = problem.n_params();
    let mut x: Vec<f64> = mesh.t.iter().flat_map(|&t| (0..n).map(move |j| 0.3 + 0.7 * t + 0.2 * j as f64)).collect();
    x.extend((0..np).map(|k| 1.3 + k as f64));
    let mut col = Collocation::default();
    let mut cnt = Counters::default();
    col.evaluate(problem, mesh, &x, &mut cnt).unwrap();
    let mut mat = AbdMatrix::zeros(n, np, &mesh.region_start);
    struct NoJac<'a>(&'a dyn BvpProblem);
    impl BvpProblem for NoJac<'_> {
        fn n_states(&self) -> usize { self.0.n_states() }
        fn n_params(&self) -> usize { self.0.n_params() }
        fn interfaces(&self) -> &[f64] { self.0.interfaces() }
        fn rhs(&self, t: f64, r: usize, y: &[f64], p: &[f64], dy: &mut [f64]) { self.0.rhs(t, r, y, p, dy) }
        fn bc(&self, ya: &[f64], yb: &[f64], p: &[f64], res: &mut [f64]) { self.0.bc(ya, yb, p, res) }
    }
    if fd {
        assemble_jacobian(&NoJac(problem), mesh, &x, &col, f64::EPSILON.sqrt(), &mut mat, &mut JacobianWork::default(), &mut cnt).unwrap();
    } else {
        assemble_jacobian(problem, mesh, &x, &col, f64::EPSILON.sqrt(), &mut mat, &mut JacobianWork::default(), &mut cnt).unwrap();
    }
    mat
}

/// `X` where the dense matrix has a nonzero, `.` elsewhere, one string per row.
fn pattern(mat: &AbdMatrix) -> Vec<String> {
    let d = mat.dim();
    let dense = mat.to_dense();
    (0..d).map(|i| (0..d).map(|j| if dense[i * d + j] != 0.0 { 'X' } else { '.' }).collect()).collect()
}

#[test]
fn sparsity_pattern_two_point_with_parameter() {
    // Sturm-Liouville: n = 2, one parameter, 4 nodes. Columns x0 x1 x2 x3 p.
    let mesh = Mesh { t: vec![0.0, 0.5, 1.0, 1.5], region_start: vec![0, 4] };
    let got = pattern(&jacobian(&SturmLiouville { k: 1, analytic: true }, &mesh, false));
    let want = [
        "XXXX....X", // interval 0
        "XXXX....X",
        "..XXXX..X", // interval 1
        "..XXXX..X",
        "....XXXXX", // interval 2
        "....XXXXX",
        "X........", // y(0) = 0
        "......X..", // y(b) = 0
        ".X.......", // y'(0) = 1
    ];
    assert_eq!(got, want);
}

#[test]
fn sparsity_pattern_multipoint() {
    // Two regions of 3 nodes each, interface at t = 1 (nodes 2 and 3 coincide).
    let mesh = Mesh { t: vec![0.0, 0.5, 1.0, 1.0, 1.5, 2.0], region_start: vec![0, 3, 6] };
    let got = pattern(&jacobian(&TwoRegion { analytic: true }, &mesh, false));
    let want = [
        "XXXX........", // region 0, interval (0,1)
        "XXXX........",
        "..XXXX......", // region 0, interval (1,2)
        "..XXXX......",
        "......XXXX..", // region 1, interval (3,4): no row couples nodes 2 and 3
        "......XXXX..",
        "........XXXX", // region 1, interval (4,5)
        "........XXXX",
        "X...........", // y(0) = 0
        "..........X.", // y(2) = 1
        "....X.X.....", // y(1+) - y(1-) = 0
        ".....X.X....", // y'(1+) - y'(1-) = 1
    ];
    assert_eq!(got, want);
}

#[test]
fn analytic_and_fd_jacobians_agree() {
    let mesh2 = Mesh { t: vec![0.0, 0.3, 0.7, 1.0, 1.6], region_start: vec![0, 5] };
    let mesh_mp = Mesh { t: vec![0.0, 0.4, 1.0, 1.0, 1.3, 2.0], region_start: vec![0, 3, 6] };
    let problems: Vec<(&dyn BvpProblem, &Mesh)> = vec![
        (&Bratu { lambda: 2.0, upper: false, analytic: true }, &mesh2),
        (&SturmLiouville { k: 1, analytic: true }, &mesh2),
        (&ShockLayer { eps: 0.1, analytic: true }, &mesh2),
        (&TwoRegion { analytic: true }, &mesh_mp),
    ];
    for (pi, (p, mesh)) in problems.into_iter().enumerate() {
        let a = jacobian(p, mesh, false).to_dense();
        let f = jacobian(p, mesh, true).to_dense();
        for (j, (x, y)) in a.iter().zip(&f).enumerate() {
            assert!((x - y).abs() < 1e-6 * (1.0 + x.abs()), "problem {pi}, entry {j}: analytic {x} vs fd {y}");
        }
    }
}

/// Deterministic pseudo-random numbers in [-1, 1) (splitmix64).
fn rng(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// A random ABD matrix shaped like a collocation Jacobian: `A ~ -I`, `B ~ I` plus random
/// perturbations of size `h`-ish, random dense bc rows.
fn random_abd(n: usize, np: usize, region_start: &[usize], seed: u64) -> AbdMatrix {
    let mut s = seed;
    let mut m = AbdMatrix::zeros(n, np, region_start);
    for v in [&mut m.a, &mut m.b, &mut m.c] {
        for x in v.iter_mut() {
            *x = 0.3 * rng(&mut s);
        }
    }
    for v in [&mut m.bc_ya, &mut m.bc_yb, &mut m.bc_p] {
        for x in v.iter_mut() {
            *x = rng(&mut s);
        }
    }
    for i in 0..m.n_intervals() {
        for j in 0..n {
            m.a[i * n * n + j * n + j] -= 1.0;
            m.b[i * n * n + j * n + j] += 1.0;
        }
    }
    m
}

#[test]
fn abd_solve_matches_faer_sparse_lu_and_dense_lu() {
    let cases: Vec<(usize, usize, Vec<usize>)> = vec![
        (1, 0, vec![0, 10]),
        (2, 1, vec![0, 7]),
        (4, 2, vec![0, 30]),
        (20, 0, vec![0, 60]),
        (3, 1, vec![0, 5, 9, 20]),
        (5, 3, vec![0, 2, 4]),
    ];
    // Every case twice: dense (non-separated) bc rows, and separated ones (the first rows
    // touch only the left ends, the others only the right ends, the last one only p), which
    // enter the elimination late.
    let cases: Vec<(usize, usize, Vec<usize>, bool)> =
        cases.into_iter().flat_map(|(n, np, rs)| [(n, np, rs.clone(), false), (n, np, rs, true)]).collect();
    for (ci, (n, np, rs, separated)) in cases.into_iter().enumerate() {
        let mut m = random_abd(n, np, &rs, 1000 + ci as u64);
        if separated {
            let (nb, w) = (m.n_bc(), m.bc_ya.len() / m.n_bc());
            for row in 0..nb {
                let (left, p_only) = (row < nb / 2, np > 0 && row == nb - 1);
                for c in 0..w {
                    if !left || p_only {
                        m.bc_ya[row * w + c] = 0.0;
                    }
                    if left || p_only {
                        m.bc_yb[row * w + c] = 0.0;
                    }
                }
            }
        }
        let d = m.dim();
        let mut s = 77 + ci as u64;
        let b: Vec<f64> = (0..d).map(|_| rng(&mut s)).collect();
        // Ours.
        let mut x = b.clone();
        AbdFactor::new(&m).expect("well conditioned").solve_in_place(&mut x);
        // faer sparse LU.
        let trip: Vec<Triplet<usize, usize, f64>> = m.triplets().into_iter().map(|(i, j, v)| Triplet::new(i, j, v)).collect();
        let sp = SparseColMat::<usize, f64>::try_new_from_triplets(d, d, &trip).unwrap();
        let rhs = Col::<f64>::from_fn(d, |i| b[i]);
        let xs = sp.sp_lu().expect("sparse LU").solve(&rhs);
        // faer dense LU.
        let dense = m.to_dense();
        let a = Mat::<f64>::from_fn(d, d, |i, j| dense[i * d + j]);
        let xd = a.partial_piv_lu().solve(&rhs);
        let scale = (0..d).fold(0.0_f64, |acc, i| acc.max(xd[i].abs()));
        for i in 0..d {
            assert!((x[i] - xs[i]).abs() <= 1e-10 * scale, "case {ci}, unknown {i}: abd {} vs sparse {}", x[i], xs[i]);
            assert!((x[i] - xd[i]).abs() <= 1e-10 * scale, "case {ci}, unknown {i}: abd {} vs dense {}", x[i], xd[i]);
        }
        // Residual of ours.
        let r = m.mul_vec(&x);
        for i in 0..d {
            assert!((r[i] - b[i]).abs() < 1e-11 * (1.0 + scale), "case {ci}: residual row {i}");
        }
    }
}

#[test]
fn abd_factorization_reused_for_several_right_hand_sides() {
    let m = random_abd(3, 1, &[0, 12], 5);
    let f = AbdFactor::new(&m).unwrap();
    let d = m.dim();
    for k in 0..3 {
        let mut s = 900 + k;
        let b: Vec<f64> = (0..d).map(|_| rng(&mut s)).collect();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        let r = m.mul_vec(&x);
        for i in 0..d {
            assert!((r[i] - b[i]).abs() < 1e-11);
        }
    }
}

#[test]
fn coarsening_removes_nodes_without_losing_accuracy() {
    let m = ShockLayer { eps: 1e-4, analytic: true };
    let g = BvpGuess::from_fn(&m, -1.0, 1.0, 21, &[], |t, _, y| {
        y[0] = t;
        y[1] = 1.0;
    });
    let s = BvpSettings::default();
    let with = solve(&m, &g, &s, None).unwrap();
    let without = solve(&m, &g, &s.clone().with_coarsen(false), None).unwrap();
    assert!(with.status.is_converged() && without.status.is_converged());
    // Without coarsening the mesh sequence is the one of scipy's solve_bvp (1.17.1 also ends
    // with 251 nodes on this problem, same initial mesh and tolerance: bench/bvp_vs_scipy.py).
    assert_eq!(without.n_nodes(), 251);
    assert!(with.n_nodes() < 120, "coarsened mesh has {} nodes", with.n_nodes());
    let (ew, eo) = (max_node_error(&m, &with), max_node_error(&m, &without));
    assert!(ew < 1.5 * eo && ew < 2e-3, "errors {ew} vs {eo}");
}
