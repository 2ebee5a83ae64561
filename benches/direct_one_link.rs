//! Benchmark: our direct solve (transcription + IPOPT through the FFI) of the paper's
//! one-link problem, against CasADi + IPOPT on the same transcription and mesh
//! (bench/casadi_one_link.py; run both with bench/direct_vs_casadi.sh).
//!
//! Timing: the whole transcription build (symbolic derivatives, tape compilation) plus
//! the IPOPT solve, best of `REPEATS`, from the same naive guess as the CasADi script
//! (straight line between the boundary values, u = 0) and the same IPOPT options.
//!
//! A plain `fn main()` bench (`harness = false`, `required-features = ["ipopt"]` in
//! Cargo.toml) that prints one line per problem. Run:
//! `cargo bench --features ipopt --bench direct_one_link [-- N]` (N intervals, default
//! `INTERVALS`).

use std::time::Instant;

use pontryagin::direct::{NlpSettings, Scheme, Transcription};
use pontryagin::test_models::one_link;

/// The one-link problem, with the speed limit `x2 <= 0.4` (FDA, dt = 0.001) or without.
fn one_link_model(constrained: bool) -> pontryagin::ocp::Ocp {
    one_link(constrained.then(|| pontryagin::ocp::StateConstraintMethod::fda(1e-3)))
}

/// Repetitions; the best time is reported (as in bench/casadi_one_link.py).
const REPEATS: usize = 5;
/// Mesh of bench/casadi_one_link.py (`DEFAULT_N`): the coarsest uniform N within 1e-5 of
/// the reference optimum. A number on the command line replaces it.
const INTERVALS: usize = 150;

/// The IPOPT options of bench/reference/direct_reference.py.
fn settings() -> NlpSettings {
    NlpSettings {
        tol: 1e-12,
        acceptable_tol: 1e-12,
        constr_viol_tol: 1e-12,
        bound_relax_factor: 0.0,
        ..NlpSettings::default()
    }
}

fn main() {
    // `cargo bench` passes `--bench`; the first argument that is a number is N.
    let intervals = std::env::args().skip(1).find_map(|a| a.parse::<usize>().ok()).unwrap_or(INTERVALS);
    for (name, constrained) in [("one_link_unconstrained", false), ("one_link", true)] {
        let ocp = one_link_model(constrained);
        let (mut best_total, mut best_build, mut best_solve) = (f64::MAX, f64::MAX, f64::MAX);
        let mut last = None;
        for _ in 0..REPEATS {
            let start = Instant::now();
            let tr = Transcription::uniform(&ocp, intervals, Scheme::HermiteSimpson, 1.0).unwrap();
            let built = start.elapsed().as_secs_f64();
            let sol = tr.solve(&settings()).unwrap();
            let total = start.elapsed().as_secs_f64();
            best_total = best_total.min(total);
            best_build = best_build.min(built);
            best_solve = best_solve.min(sol.nlp.stats.wall_time_s);
            last = Some(sol);
        }
        let s = last.unwrap();
        println!(
            "pontryagin {name} N={intervals} cost={:.10} ipopt_iter={} status={:?} \
             best total {:.3} s (build {:.3} s, IpoptSolve {:.3} s) of {REPEATS}; evals f/g/jac/h {}/{}/{}/{}",
            s.cost,
            s.nlp.stats.iterations,
            s.status,
            best_total,
            best_build,
            best_solve,
            s.nlp.stats.n_eval_f,
            s.nlp.stats.n_eval_g,
            s.nlp.stats.n_eval_jac_g,
            s.nlp.stats.n_eval_h,
        );
    }
}
