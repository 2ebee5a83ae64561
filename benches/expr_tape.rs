//! Tape evaluation of the two-link manipulator's dynamics and their Jacobian against the
//! same functions written by hand (`pontryagin::expr::models::two_link`).
//!
//! Run: `cargo bench --bench expr_tape`. Target (issue 3): the tape within 3x of the
//! hand-written code.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pontryagin::expr::models::two_link;
use pontryagin::expr::{jacobian, Expr, Tape};

/// A fixed point (x, u) away from singular configurations.
const X: [f64; 4] = [0.3, 1.1, -0.7, 0.4];
const U: [f64; 2] = [2.5, -1.5];
/// Points per batch in the batch benchmark.
const BATCH: usize = 1024;

fn inputs() -> Vec<Expr> {
    let (x, u) = two_link::symbols();
    x.into_iter().chain(u).collect()
}

fn bench(c: &mut Criterion) {
    let vars = inputs();
    let f = two_link::dynamics();
    let jac: Vec<Expr> = jacobian(&f, &vars).into_iter().flatten().collect();
    let tf = Tape::compile(&f, &vars).expect("two-link dynamics compile");
    let tj = Tape::compile(&jac, &vars).expect("two-link Jacobian compiles");
    let z = [X[0], X[1], X[2], X[3], U[0], U[1]];

    let mut g = c.benchmark_group("two_link_dynamics");
    g.bench_function("hand", |b| b.iter(|| two_link::hand_dynamics(black_box(&X), black_box(&U))));
    let mut s = tf.scratch();
    let mut out = [0.0; 4];
    g.bench_function("tape", |b| {
        b.iter(|| {
            tf.eval(black_box(&z), &mut out, &mut s);
            out
        })
    });
    g.finish();

    let mut g = c.benchmark_group("two_link_jacobian");
    g.bench_function("hand", |b| b.iter(|| two_link::hand_jacobian(black_box(&X), black_box(&U))));
    let mut s = tj.scratch();
    let mut out = [0.0; 24];
    g.bench_function("tape", |b| {
        b.iter(|| {
            tj.eval(black_box(&z), &mut out, &mut s);
            out
        })
    });
    g.finish();

    // Batches: BATCH points, per-point cost comparable to the single-point numbers.
    let points: Vec<f64> = (0..BATCH)
        .flat_map(|k| {
            let t = k as f64 / BATCH as f64;
            [X[0] + t, X[1] - t, X[2] + 0.5 * t, X[3], U[0] * t, U[1]]
        })
        .collect();
    let mut g = c.benchmark_group("two_link_jacobian_batch");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("hand", |b| {
        let mut out = vec![[[0.0; 6]; 4]; BATCH];
        b.iter(|| {
            for (o, p) in out.iter_mut().zip(black_box(&points).chunks_exact(6)) {
                *o = two_link::hand_jacobian(&[p[0], p[1], p[2], p[3]], &[p[4], p[5]]);
            }
        })
    });
    let mut s = tj.scratch();
    let mut out = vec![0.0; 24 * BATCH];
    g.bench_function("tape", |b| b.iter(|| tj.eval_batch(black_box(&points), &mut out, &mut s)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
