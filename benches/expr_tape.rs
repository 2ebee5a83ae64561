//! Tape evaluation of the two-link manipulator's dynamics and their Jacobian against the
//! same functions written by hand (`pontryagin::test_models::two_link`).
//!
//! Run: `cargo bench --bench expr_tape`. Target (issue 3): the tape within 3x of the
//! hand-written code.
//!
//! Instruction counts (insensitive to the machine's load): with `EXPR_TAPE_COUNT=N` and
//! `EXPR_TAPE_KERNEL=K` (K one of `hand_dynamics`, `tape_dynamics`, `hand_jacobian`,
//! `tape_jacobian`) the binary skips criterion and runs kernel K N times; the difference of
//! the total instruction counts (`valgrind --tool=callgrind`) for N and for N = 0, divided
//! by N, is the count per call (bench/README.md, "expr tape").
//!
//! Load-robust timing: with `EXPR_TAPE_MIN_ROUNDS=R` the binary alternates short bursts of
//! the hand-written and the tape kernels, R rounds, and prints each kernel's fastest burst
//! (ns per call): the minimum over interleaved bursts is far less sensitive to other
//! processes than criterion's sequential means.

use std::hint::black_box;

use criterion::{criterion_group, Criterion, Throughput};
use pontryagin::test_models::two_link;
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

/// Kernels run by the instruction-count mode (the argument is the iteration count).
#[inline(never)]
fn count_hand_dynamics(n: usize) -> f64 {
    // black_box on the whole result: all outputs computed, as in the tape.
    (0..n).map(|_| black_box(two_link::hand_dynamics(black_box(&X), black_box(&U)))[2]).sum()
}

#[inline(never)]
fn count_hand_jacobian(n: usize) -> f64 {
    (0..n).map(|_| black_box(two_link::hand_jacobian(black_box(&X), black_box(&U)))[3][1]).sum()
}

#[inline(never)]
fn count_tape(n: usize, tape: &Tape, out: &mut [f64]) -> f64 {
    let z = [X[0], X[1], X[2], X[3], U[0], U[1]];
    let mut s = tape.scratch();
    (0..n)
        .map(|_| {
            tape.eval(black_box(&z), out, &mut s);
            out[out.len() - 1]
        })
        .sum()
}

#[inline(never)]
fn count_tape_dynamics(n: usize, tape: &Tape) -> f64 {
    count_tape(n, tape, &mut [0.0; 4])
}

#[inline(never)]
fn count_tape_jacobian(n: usize, tape: &Tape) -> f64 {
    count_tape(n, tape, &mut [0.0; 24])
}

/// The instruction-count mode (module doc): `n` evaluations of `kernel`.
fn count(n: usize, kernel: &str) {
    let vars = inputs();
    let f = two_link::dynamics();
    let jac: Vec<Expr> = jacobian(&f, &vars).into_iter().flatten().collect();
    let tf = Tape::compile(&f, &vars).expect("two-link dynamics compile");
    let tj = Tape::compile(&jac, &vars).expect("two-link Jacobian compiles");
    let sum = match kernel {
        "hand_dynamics" => count_hand_dynamics(n),
        "tape_dynamics" => count_tape_dynamics(n, &tf),
        "hand_jacobian" => count_hand_jacobian(n),
        "tape_jacobian" => count_tape_jacobian(n, &tj),
        other => panic!("EXPR_TAPE_KERNEL: unknown kernel `{other}`"),
    };
    if std::env::var_os("EXPR_TAPE_LISTING").is_some() {
        println!("dynamics tape:\n{}\nJacobian tape:\n{}", tf.listing(), tj.listing());
    }
    println!("{n} evaluations of {kernel} (checksum {sum}); tape sizes f {}, J {}", tf.n_instructions(), tj.n_instructions());
}

/// Calls per burst of the load-robust timing mode (about 10-50 µs per burst).
const BURST: usize = 500;

/// Fastest of `rounds` bursts of `BURST` calls of each kernel, interleaved, in ns per call.
fn min_times(rounds: usize, kernels: &mut [&mut dyn FnMut() -> f64]) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; kernels.len()];
    for _ in 0..rounds {
        for (k, kernel) in kernels.iter_mut().enumerate() {
            let t = std::time::Instant::now();
            for _ in 0..BURST {
                black_box(kernel());
            }
            best[k] = best[k].min(t.elapsed().as_secs_f64() * 1e9 / BURST as f64);
        }
    }
    best
}

/// The load-robust timing mode (module doc).
fn min_timing(rounds: usize) {
    let vars = inputs();
    let f = two_link::dynamics();
    let jac: Vec<Expr> = jacobian(&f, &vars).into_iter().flatten().collect();
    let tf = Tape::compile(&f, &vars).expect("two-link dynamics compile");
    let tj = Tape::compile(&jac, &vars).expect("two-link Jacobian compiles");
    let z = [X[0], X[1], X[2], X[3], U[0], U[1]];
    let (mut sf, mut sj) = (tf.scratch(), tj.scratch());
    let (mut of, mut oj) = ([0.0; 4], [0.0; 24]);
    let t = min_times(
        rounds,
        &mut [
            // black_box on the whole result: all outputs computed, as in the tape.
            &mut || black_box(two_link::hand_dynamics(black_box(&X), black_box(&U)))[2],
            &mut || {
                tf.eval(black_box(&z), &mut of, &mut sf);
                of[2]
            },
            &mut || black_box(two_link::hand_jacobian(black_box(&X), black_box(&U)))[3][1],
            &mut || {
                tj.eval(black_box(&z), &mut oj, &mut sj);
                oj[19]
            },
        ],
    );
    println!("fastest of {rounds} interleaved bursts of {BURST} calls (ns/call):");
    println!("dynamics: hand {:.1}, tape {:.1}, ratio {:.2}", t[0], t[1], t[1] / t[0]);
    println!("Jacobian: hand {:.1}, tape {:.1}, ratio {:.2}", t[2], t[3], t[3] / t[2]);
}

criterion_group!(benches, bench);

fn main() {
    let env = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<usize>().ok());
    match (env("EXPR_TAPE_COUNT"), env("EXPR_TAPE_MIN_ROUNDS")) {
        (Some(n), _) => count(n, &std::env::var("EXPR_TAPE_KERNEL").unwrap_or_else(|_| "tape_jacobian".into())),
        (None, Some(rounds)) => min_timing(rounds),
        (None, None) => {
            benches();
            Criterion::default().configure_from_args().final_summary();
        }
    }
}
