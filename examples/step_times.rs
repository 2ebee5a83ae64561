//! The wall time, mesh and Newton iterations of every continuation step of a solve (each
//! BVP solve the continuation makes, in order), for profiling a file's path.
//!
//! `cargo run --release --example step_times -- FILE [PATH_TOL]`
//! (PATH_TOL: the `path_tol` setting; default the solver's.)

use pontryagin::homotopy::StepReport;
use pontryagin::indirect::{solve_ocp, SolveObserver, SolveSettings};
use pontryagin::problem_file::{read_problem_file, Problem};
use pontryagin::ScheduleChoice;
use std::time::Instant;

/// Prints each report with the time since the previous one.
struct Timer(Instant);

impl SolveObserver for Timer {
    fn on_report(&mut self, stage: usize, parameter: &str, r: &StepReport) {
        let ms = self.0.elapsed().as_secs_f64() * 1e3;
        println!(
            "{ms:9.1} ms  stage {stage} {parameter} = {:<12.6e} nodes {:>6}  newton {:>4} (first mesh {:>2})  {:?}",
            r.value, r.nodes, r.newton_iterations, r.first_mesh_iterations, r.status
        );
        self.0 = Instant::now();
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(file) = args.get(1) else {
        eprintln!("usage: step_times FILE [PATH_TOL]");
        std::process::exit(2);
    };
    let ocp = match read_problem_file(file) {
        Ok(Problem::Ocp(ocp)) => ocp,
        Ok(_) => {
            eprintln!("{file}: not an OCP file");
            std::process::exit(2);
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut settings = SolveSettings::default();
    if let Some(p) = args.get(2) {
        settings.steps.path_tol = p.parse().unwrap_or_else(|_| {
            eprintln!("PATH_TOL: a number, got {p}");
            std::process::exit(2);
        });
    }
    let start = Instant::now();
    match solve_ocp(&ocp, &settings, &ScheduleChoice::ProblemDefault, Some(&mut Timer(Instant::now()))) {
        Ok(run) => println!(
            "{:?}, {:.1} ms, J = {:?}",
            run.status,
            start.elapsed().as_secs_f64() * 1e3,
            run.solution.map(|s| s.cost)
        ),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
