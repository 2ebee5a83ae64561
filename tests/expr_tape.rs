//! expr: compiled tapes against the reference evaluator, batch evaluation, compile errors,
//! and common-subexpression sharing on the two-link manipulator.

mod expr_common;

use expr_common::{any_constant, arb_expr, eval_at, nice_constant, vars};
use pontryagin::test_models::two_link;
use pontryagin::expr::{
    cos, dag_size, hessian, jacobian, sin, tree_size, CompileError, Expr, Tape,
};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_0005),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Same value, or both NaN.
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// The tape computes exactly (bit for bit, NaN for NaN) what the reference evaluator
/// computes, for random expressions (raw domains: NaN and infinities occur) and points;
/// several outputs in one tape, evaluated singly and in a batch (blocks of `LANES` points
/// and the remainder).
#[test]
fn tape_matches_reference_evaluator() {
    for constants in [nice_constant(), any_constant(true)] {
        let strategy = (
            prop::collection::vec(arb_expr(constants, false), 1..4),
            prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), 1..20), // > LANES: block path too
        );
        TestRunner::new(config(500))
            .run(&strategy, |(es, points)| {
                let tape = Tape::compile(&es, &vars()).unwrap();
                let mut scratch = tape.scratch();
                let n_out = es.len();
                let flat: Vec<f64> = points.iter().flatten().copied().collect();
                let mut batch = vec![0.0; points.len() * n_out];
                tape.eval_batch(&flat, &mut batch, &mut scratch);
                let mut out = vec![0.0; n_out];
                for (k, p) in points.iter().enumerate() {
                    tape.eval(p, &mut out, &mut scratch);
                    for (i, e) in es.iter().enumerate() {
                        let r = eval_at(e, p);
                        prop_assert!(same(out[i], r), "{} at {:?}: tape {} vs reference {}", e, p, out[i], r);
                        prop_assert!(same(batch[k * n_out + i], r));
                    }
                }
                Ok(())
            })
            .unwrap();
    }
}

/// Awkward arguments for the fused instructions: large (sin/cos argument reduction),
/// subnormal, signed zeros, infinities, NaN, and ordinary values.
const AWKWARD: [f64; 12] = [0.3, -1.7, 2.5e6, -1.0e22, 7.0e300, 4.9e-324, -2.2e-308, 0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];

/// Every point of `AWKWARD^3` (1728 points).
fn awkward_points() -> Vec<[f64; 3]> {
    let mut points = Vec::new();
    for &x in &AWKWARD {
        for &y in &AWKWARD {
            for &z in &AWKWARD {
                points.push([x, y, z]);
            }
        }
    }
    points
}

/// Same bits (so signed zeros count), or both NaN.
fn identical(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The tape's results at `points`, singly and in a batch, equal the reference evaluator's
/// bit for bit (NaN for NaN).
fn assert_bit_exact(es: &[Expr], points: &[[f64; 3]]) {
    let tape = Tape::compile(es, &vars()).unwrap();
    let mut scratch = tape.scratch();
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    let mut batch = vec![0.0; points.len() * es.len()];
    tape.eval_batch(&flat, &mut batch, &mut scratch);
    let mut out = vec![0.0; es.len()];
    for (k, p) in points.iter().enumerate() {
        tape.eval(p, &mut out, &mut scratch);
        for (i, e) in es.iter().enumerate() {
            let r = eval_at(e, p);
            assert!(identical(out[i], r), "{e} at {p:?}: tape {} vs reference {r}", out[i]);
            assert!(identical(batch[k * es.len() + i], r), "{e} at {p:?} (batch)");
        }
    }
}

/// `sin(a)` and `cos(a)` of one argument are one `SinCos` instruction (one `sin_cos`
/// call), and give the same bits as the reference evaluator's separate `sin` and `cos`.
#[test]
fn sin_and_cos_of_one_argument_are_one_instruction_bit_for_bit() {
    let (x, y, z) = (Expr::symbol("x"), Expr::symbol("y"), Expr::symbol("z"));
    let xy = &x * &y;
    let es = [sin(&xy), cos(&xy), cos(&x), sin(&x) + cos(&y), cos(&z) * sin(&z)];
    // x*y, SinCos(xy), SinCos(x), Cos(y), Add, SinCos(z), Mul.
    assert_eq!(Tape::compile(&es, &vars()).unwrap().n_instructions(), 7);
    let mut points = awkward_points();
    // Plus many ordinary points (argument reduction over several periods).
    points.extend((0..2000).map(|k| {
        let t = f64::from(k) * 0.0137 - 13.0;
        [t, 1.0 / (t + 0.5), t * t * 1e3]
    }));
    assert_bit_exact(&es, &points);
}

/// A sum, difference or product used only by a division is computed inside it, and a
/// quotient used only by a negation inside that: one instruction each, same bits.
#[test]
fn divisions_fuse_their_numerators_bit_for_bit() {
    let (x, y, z) = (Expr::symbol("x"), Expr::symbol("y"), Expr::symbol("z"));
    let es = [
        (&x * &y - &z * &x) / &y,
        (&x * &y + &z * &y) / &x,
        (&x * &y + &z) / &x,
        (&x * &y - &z) / &x,
        (&z - &x * &y) / &y,
        (&x + &y) / &z,
        (&x - &y) / &z,
        (&x * &y) / &z,
        -(&x / &z),
    ];
    for e in &es {
        let tape = Tape::compile(std::slice::from_ref(e), &vars()).unwrap();
        assert_eq!(tape.n_instructions(), 1, "{e}:\n{}", tape.listing());
    }
    assert_bit_exact(&es, &awkward_points());
    // A numerator used twice is computed once, not fused.
    let n = &x * &y + &z;
    let shared = Tape::compile(&[&n / &x, n.clone()], &vars()).unwrap();
    assert_eq!(shared.n_instructions(), 2);
}

#[test]
fn tape_shares_common_subexpressions_and_handles_leaf_outputs() {
    let (x, y) = (Expr::symbol("x"), Expr::symbol("y"));
    let s = sin(&x * &y);
    // sin(xy) is computed once for both outputs: x*y, sin, +1, *2 = 4 instructions.
    let tape = Tape::compile(&[&s + 1.0, 2.0 * &s, x.clone(), Expr::constant(7.5)], &[x.clone(), y.clone()]).unwrap();
    assert_eq!(tape.n_instructions(), 4);
    assert_eq!((tape.n_inputs(), tape.n_outputs()), (2, 4));
    let mut out = [0.0; 4];
    tape.eval(&[0.5, 3.0], &mut out, &mut tape.scratch());
    assert_eq!(out, [1.5f64.sin() + 1.0, 2.0 * 1.5f64.sin(), 0.5, 7.5]);
    // An input the outputs do not use is fine.
    let t = Tape::compile(std::slice::from_ref(&x), &[y.clone(), x.clone()]).unwrap();
    let mut o = [0.0];
    t.eval(&[1.0, 2.0], &mut o, &mut t.scratch());
    assert_eq!(o, [2.0]);
}

#[test]
fn compile_errors_name_the_symbol() {
    let (x, y) = (Expr::symbol("x"), Expr::symbol("y"));
    let err = Tape::compile(&[x.clone(), &x + &y], std::slice::from_ref(&x)).unwrap_err();
    assert_eq!(err, CompileError::UnboundSymbol { name: "y".into(), output: 1 });
    assert_eq!(err.to_string(), "symbol `y` is used by output 1 but is not an input");
    let err = Tape::compile(std::slice::from_ref(&x), &[x.clone(), &x + 1.0]).unwrap_err();
    assert_eq!(err, CompileError::InputNotSymbol { index: 1, text: "x + 1".into() });
    let err = Tape::compile(std::slice::from_ref(&x), &[x.clone(), x.clone()]).unwrap_err();
    assert_eq!(err, CompileError::DuplicateInput { name: "x".into() });
}

#[test]
#[should_panic(expected = "scratch belongs to another tape")]
fn scratch_of_another_tape_is_rejected() {
    let x = Expr::symbol("x");
    let a = Tape::compile(&[&x + 1.0], std::slice::from_ref(&x)).unwrap();
    let b = Tape::compile(&[&x + 2.0], std::slice::from_ref(&x)).unwrap();
    let mut out = [0.0];
    a.eval(&[1.0], &mut out, &mut b.scratch());
}

/// Deterministic sample points for the two-link model.
fn two_link_points() -> Vec<([f64; 4], [f64; 2])> {
    (0..20)
        .map(|k| {
            let t = f64::from(k);
            ([0.3 * t - 2.0, (0.7 * t).sin() * 3.0, (1.3 * t).cos() * 2.0, 0.1 * t - 1.0], [5.0 * (0.9 * t).sin(), -3.0 + 0.4 * t])
        })
        .collect()
}

fn z(x: &[f64; 4], u: &[f64; 2]) -> [f64; 6] {
    [x[0], x[1], x[2], x[3], u[0], u[1]]
}

#[test]
fn two_link_tape_matches_hand_written_dynamics_and_jacobian() {
    let (xs, us) = two_link::symbols();
    let inputs: Vec<Expr> = xs.iter().chain(&us).cloned().collect();
    let f = two_link::dynamics();
    let jac: Vec<Expr> = jacobian(&f, &inputs).into_iter().flatten().collect();
    let tf = Tape::compile(&f, &inputs).unwrap();
    let tj = Tape::compile(&jac, &inputs).unwrap();
    let (mut sf, mut sj) = (tf.scratch(), tj.scratch());
    let (mut of, mut oj) = ([0.0; 4], [0.0; 24]);
    for (x, u) in two_link_points() {
        tf.eval(&z(&x, &u), &mut of, &mut sf);
        tj.eval(&z(&x, &u), &mut oj, &mut sj);
        let hf = two_link::hand_dynamics(&x, &u);
        let hj = two_link::hand_jacobian(&x, &u);
        for i in 0..4 {
            assert!((of[i] - hf[i]).abs() <= 1e-12 * (1.0 + hf[i].abs()), "f[{i}] at {x:?} {u:?}: {} vs {}", of[i], hf[i]);
            for j in 0..6 {
                let (a, b) = (oj[i * 6 + j], hj[i][j]);
                assert!((a - b).abs() <= 1e-11 * (1.0 + b.abs()), "J[{i}][{j}] at {x:?} {u:?}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn two_link_hand_jacobian_matches_central_differences() {
    for (x, u) in two_link_points() {
        let hj = two_link::hand_jacobian(&x, &u);
        let z0 = z(&x, &u);
        for j in 0..6 {
            let h = 1e-6 * (1.0 + z0[j].abs());
            let (mut zp, mut zm) = (z0, z0);
            zp[j] += h;
            zm[j] -= h;
            let f = |z: &[f64; 6]| two_link::hand_dynamics(&[z[0], z[1], z[2], z[3]], &[z[4], z[5]]);
            let (fp, fm) = (f(&zp), f(&zm));
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!((fd - hj[i][j]).abs() <= 1e-6 * (1.0 + fd.abs()), "J[{i}][{j}]: {} vs FD {fd}", hj[i][j]);
            }
        }
    }
}

/// The CSE measurement quoted in the docs: the tapes of the two-link dynamics f, of their
/// Jacobian J, and of the Hessian of the Hamiltonian-like scalar `lambda . f` w.r.t.
/// (x, u) (what the indirect method differentiates), vs the sizes of the same expressions
/// expanded as trees.
#[test]
fn two_link_tapes_are_far_smaller_than_the_trees() {
    let (xs, us) = two_link::symbols();
    let inputs: Vec<Expr> = xs.iter().chain(&us).cloned().collect();
    let f = two_link::dynamics();
    let jac: Vec<Expr> = jacobian(&f, &inputs).into_iter().flatten().collect();
    let both: Vec<Expr> = f.iter().chain(&jac).cloned().collect();
    let lam: Vec<Expr> = (1..=4).map(|i| Expr::symbol(&format!("lam{i}"))).collect();
    let ham: Expr = lam.iter().zip(&f).map(|(l, fi)| l * fi).sum();
    let hess: Vec<Expr> = hessian(&ham, &inputs).into_iter().flatten().collect();
    let with_lam: Vec<Expr> = inputs.iter().chain(&lam).cloned().collect();
    let mut report = Vec::new();
    let mut ratios = Vec::new();
    for (name, outs, ins) in [("f", &f, &inputs), ("J", &jac, &inputs), ("f+J", &both, &inputs), ("Hess(lam.f)", &hess, &with_lam)] {
        let tape = Tape::compile(outs, ins).unwrap();
        let (tree, dag, instr) = (tree_size(outs), dag_size(outs), tape.n_instructions());
        report.push(format!("{name}: tree {tree} nodes, DAG {dag} nodes, tape {instr} instructions"));
        ratios.push(tree as f64 / instr as f64);
    }
    let report = report.join("; ");
    eprintln!("two-link CSE: {report}");
    // Measured (tree nodes / tape instructions): f 109/14, J 564/43, f+J 673/43,
    // Hessian 2856/101, i.e. ratios 7.8, 13.1, 15.7, 28.3 at the time of writing (before
    // the sin/cos and division fusions: 17, 53, 53, 122).
    for (ratio, min) in ratios.iter().zip([4.0, 8.0, 8.0, 15.0]) {
        assert!(*ratio > min, "tree/tape ratio {ratio:.1} below {min}: {report}");
    }
}

#[test]
fn handles_are_send_and_sync() {
    fn check<T: Send + Sync + Clone>() {}
    check::<Expr>();
    check::<Tape>();
    // Tapes evaluate in parallel threads, each with its own scratch.
    let x = Expr::symbol("x");
    let tape = Tape::compile(&[sin(&x) * 2.0], std::slice::from_ref(&x)).unwrap();
    let results: Vec<f64> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4)
            .map(|k| {
                let tape = &tape;
                s.spawn(move || {
                    let mut out = [0.0];
                    tape.eval(&[f64::from(k)], &mut out, &mut tape.scratch());
                    out[0]
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(results, (0..4).map(|k| 2.0 * f64::from(k).sin()).collect::<Vec<_>>());
}
