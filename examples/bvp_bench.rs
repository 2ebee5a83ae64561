//! Benchmark driver for `bench/bvp_vs_scipy.py`: solves one named problem repeatedly and
//! prints one JSON line (median CPU time per solve, nodes, max nodal error vs closed form).
//!
//! Usage: `cargo run --release --example bvp_bench -- <problem> [tol] [min_seconds]`
//! with `<problem>` one of `shock`, `bratu_lower`, `bratu_upper`, `chain20`, `dense20`, `sturm`,
//! `periodic`. The problems, meshes and guesses are the ones of the Python script.
//! With `BVP_BENCH_TRACE=1` one extra solve prints its mesh sequence and Newton iterations
//! to stderr first. With `BVP_BENCH_FACTOR=1` it times only the factorization and solve of
//! the final Newton matrix instead (see `factor_only`). With `BVP_BENCH_COUNT=N` it runs
//! exactly `N` solves and prints nothing (instruction counts: `valgrind --tool=callgrind`).

use std::time::Instant;

use pontryagin::bvp::bench::{assemble_and_factor, AbdFactor, BcJacobian, Collocation, Counters, JacobianWork, Mesh};
use pontryagin::bvp::models::{max_node_error, Bratu, ClosedForm, LinearChain, Periodic, ShockLayer, SturmLiouville};
use pontryagin::bvp::{solve, BvpGuess, BvpObserver, BvpProblem, BvpSettings, BvpSolution, MeshInfo, NewtonInfo};

/// Prints the run's progress to stderr (`BVP_BENCH_TRACE=1`): the mesh sequence and the
/// Newton iterations, for profiling (how many meshes and factorizations a problem takes).
struct Trace;

impl BvpObserver for Trace {
    fn on_newton_iteration(&mut self, i: &NewtonInfo) {
        eprintln!(
            "  mesh {} ({} nodes) it {}: |dx| {:.2e} alpha {} reused {} |bc| {:.1e}",
            i.mesh_index, i.nodes, i.iteration, i.step_norm, i.alpha, i.jacobian_reused, i.bc_residual
        );
    }
    fn on_mesh_refinement(&mut self, m: &MeshInfo) {
        eprintln!(
            "mesh {}: {} -> {} nodes (max rho {:.2e}; +1 x{}, +2 x{}, -{})",
            m.mesh_index, m.nodes_before, m.nodes_after, m.max_residual, m.refined_once, m.refined_twice, m.removed
        );
    }
    fn on_finish(&mut self, s: &BvpSolution) {
        eprintln!("finish: {:?}, {} nodes, stats {:?}", s.status, s.n_nodes(), s.stats);
    }
}

fn run<M: ClosedForm>(name: &str, m: &M, guess: &BvpGuess, tol: f64, min_seconds: f64) {
    let settings = BvpSettings::default().with_tol(tol).with_max_nodes(100_000);
    let solve_once = || -> BvpSolution {
        match solve(m, guess, &settings, None) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("setup error: {e}");
                std::process::exit(2);
            }
        }
    };
    if std::env::var_os("BVP_BENCH_TRACE").is_some() {
        let _ = solve(m, guess, &settings, Some(&mut Trace));
    }
    if let Some(count) = std::env::var("BVP_BENCH_COUNT").ok().and_then(|v| v.parse::<usize>().ok()) {
        // A fixed number of solves and nothing else (for instruction counts under callgrind).
        for _ in 0..count {
            std::hint::black_box(solve_once());
        }
        return;
    }
    if std::env::var_os("BVP_BENCH_FACTOR").is_some() {
        factor_only(m, &solve_once());
        return;
    }
    let sol = solve_once(); // warm-up
                            // Batches of `batch` solves lasting about 0.1 s each; per-solve CPU time of each batch.
    let t0 = Instant::now();
    std::hint::black_box(solve_once());
    let one = t0.elapsed().as_secs_f64().max(1e-7);
    let batch = ((0.1 / one).ceil() as usize).max(1);
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || start.elapsed().as_secs_f64() < min_seconds {
        let c0 = cpu_seconds();
        for _ in 0..batch {
            std::hint::black_box(solve_once());
        }
        times.push((cpu_seconds() - c0) / batch as f64);
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "{{\"problem\": \"{name}\", \"tol\": {tol:e}, \"status\": \"{:?}\", \"time\": {median:e}, \"min_time\": {:e}, \"repeats\": {}, \"nodes\": {}, \"max_error\": {:e}, \"newton_iterations\": {}, \"factorizations\": {}, \"p\": {:?}}}",
        sol.status,
        times[0],
        times.len() * batch,
        sol.n_nodes(),
        max_node_error(m, &sol),
        sol.stats.newton_iterations,
        sol.stats.jacobian_factorizations,
        sol.p,
    );
}

/// `BVP_BENCH_FACTOR=1`: the Newton matrix at the final mesh and solution assembled and
/// factored (`assemble_and_factor`) and solved once, in 200 bursts of 20; prints the
/// fastest burst's time per assembly + factorization + solve and per node (a load-robust
/// measure of the linear algebra alone).
fn factor_only(m: &dyn BvpProblem, sol: &BvpSolution) {
    let mesh = Mesh { t: sol.mesh.clone(), region_start: sol.region_start.clone() };
    let x: Vec<f64> = sol.y.iter().chain(&sol.p).copied().collect();
    let mut col = Collocation::default();
    let mut cnt = Counters::default();
    col.evaluate(m, &mesh, &x, &mut cnt).expect("finite");
    let (mut bc, mut jw) = (BcJacobian::default(), JacobianWork::default());
    let mut f = AbdFactor::empty();
    let mut best = f64::INFINITY;
    for _ in 0..200 {
        let c0 = cpu_seconds();
        for _ in 0..20 {
            let r = assemble_and_factor(m, &mesh, &x, &col, 1e-8, &mut bc, &mut f, &mut jw, &mut cnt);
            r.expect("finite").expect("nonsingular");
            let mut r = col.res.clone();
            f.solve_in_place(&mut r);
            std::hint::black_box(&r);
        }
        best = best.min((cpu_seconds() - c0) / 20.0);
    }
    println!(
        "factor+solve at {} nodes: {:.1} us, {:.3} us per node",
        mesh.n_nodes(),
        best * 1e6,
        best * 1e6 / mesh.n_nodes() as f64
    );
}

/// CPU time of this thread in seconds (the machine is shared, so wall time is noisy):
/// the first field of `/proc/thread-self/schedstat` (nanoseconds on CPU); wall time where
/// that file does not exist.
fn cpu_seconds() -> f64 {
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse::<f64>().ok()))
        .map_or_else(|| START.get_or_init(Instant::now).elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

/// `n` equally spaced nodes on `[a, b]`.
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| if k + 1 == n { b } else { a + (b - a) * k as f64 / (n - 1) as f64 }).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("shock", String::as_str);
    let tol: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let min_seconds: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    match name {
        "shock" => {
            let m = ShockLayer { eps: 1e-4, analytic: true };
            let x = linspace(-1.0, 1.0, 21);
            let y = x.iter().flat_map(|&t| [t, 1.0]).collect();
            run(name, &m, &BvpGuess::new(x, y, vec![]), tol, min_seconds);
        }
        "bratu_lower" | "bratu_upper" => {
            let upper = name == "bratu_upper";
            let amp = if upper { 3.0 } else { 0.1 };
            let m = Bratu { lambda: 1.0, upper, analytic: true };
            let x = linspace(0.0, 1.0, 10);
            let y = x.iter().flat_map(|&t| [amp * 4.0 * t * (1.0 - t), amp * 4.0 * (1.0 - 2.0 * t)]).collect();
            run(name, &m, &BvpGuess::new(x, y, vec![]), tol, min_seconds);
        }
        "chain20" | "dense20" => {
            let m = LinearChain::new(10, 3.0, 10.0, name == "dense20", true);
            let x = linspace(0.0, 10.0, 11);
            let y = vec![0.0; 11 * 20];
            run(name, &m, &BvpGuess::new(x, y, vec![]), tol, min_seconds);
        }
        "sturm" => {
            let m = SturmLiouville { k: 2, analytic: true };
            let x = linspace(0.0, std::f64::consts::PI, 20);
            let y = x.iter().flat_map(|&t| [1.1 * (2.0 * t).sin() / 2.0, (2.0 * t).cos()]).collect();
            run(name, &m, &BvpGuess::new(x, y, vec![3.2]), tol, min_seconds);
        }
        "periodic" => {
            let m = Periodic { analytic: true };
            let x = linspace(0.0, 2.0 * std::f64::consts::PI, 10);
            run(name, &m, &BvpGuess::new(x, vec![0.0; 20], vec![]), tol, min_seconds);
        }
        other => {
            eprintln!("unknown problem `{other}`");
            std::process::exit(2);
        }
    }
}
