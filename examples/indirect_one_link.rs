//! The paper's one-link manipulator with x2 <= 0.4 by the FDA, solved by the indirect
//! method from a zero guess with the paper's homotopy schedule; prints every step and the
//! result against the direct reference (bench/reference/direct_reference.json).
//!
//! `cargo run --release --example indirect_one_link [schedule]` (default `paper`).

use std::time::Instant;

use pontryagin::indirect::{solve_ocp, RunStatus, ScheduleChoice, SolveSettings};

/// direct_reference.json: "one_link_fda".best_cost and "one_link".best_cost.
const DIRECT_FDA: f64 = 2.1212368823307584;
const TRUE_CONSTRAINED: f64 = 2.1212365605905363;

fn main() {
    let schedule = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "paper".to_owned());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml");
    let ocp = match pontryagin::ocp::read_ocp_file(path) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let start = Instant::now();
    let run = match solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::named(schedule.as_str()), None) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let wall = start.elapsed();
    println!("{:>8} {:>16} {:>7} {:>7}", "c", "J", "nodes", "newton");
    for s in &run.steps {
        println!(
            "{:>8} {:>16.10} {:>7} {:>7}",
            s.value, s.solution.cost, s.solution.nodes, s.solution.stats.newton_iterations
        );
    }
    let Some(sol) = run.solution else {
        println!("no converged step: {:?}", run.status);
        std::process::exit(1);
    };
    println!("status: {:?}", run.status);
    println!(
        "J = {:.12}  (direct FDA optimum {DIRECT_FDA:.12}, diff {:.2e})",
        sol.cost,
        sol.cost - DIRECT_FDA
    );
    println!(
        "true constrained optimum {TRUE_CONSTRAINED:.12}: FDA - true = {:.2e}",
        sol.cost - TRUE_CONSTRAINED
    );
    for c in &sol.constraints {
        println!(
            "{:>12}: max value {:+.3e}, active {:?}",
            c.name, c.max_value, c.active_arcs
        );
    }
    println!(
        "wall time (solve_ocp, all steps and mapping): {:.3} s",
        wall.as_secs_f64()
    );
    if run.status != RunStatus::Solved {
        std::process::exit(1);
    }
}
