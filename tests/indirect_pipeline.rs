//! `solve_ocp` on the example problem files: their declared schedules (fixed values, the
//! minimal step control, a continuation in the FDA dt), against the direct references of
//! bench/reference/direct_reference.json (best_cost, see tests/indirect_one_link.rs).

use pontryagin::ScheduleChoice;
use pontryagin::bvp::BvpSolution;
use pontryagin::indirect::{solve_ocp, SolveSettings, RunStatus, SolveObserver};

fn example(name: &str) -> pontryagin::ocp::Ocp {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    pontryagin::ocp::read_ocp_file(path).unwrap()
}

struct Log(Vec<(usize, String, f64, bool)>);
impl SolveObserver for Log {
    fn on_step(&mut self, stage: usize, parameter: &str, value: f64, bvp: &BvpSolution) {
        self.0.push((
            stage,
            parameter.to_owned(),
            value,
            bvp.status.is_converged(),
        ));
    }
}

#[test]
fn one_link_file_paper_and_auto_schedules() {
    let ocp = example("one_link.toml");
    for schedule in ["paper", "auto"] {
        let mut log = Log(Vec::new());
        let run = solve_ocp(
            &ocp,
            &SolveSettings::default(),
            &ScheduleChoice::named(schedule),
            Some(&mut log),
        )
        .unwrap();
        eprintln!("{schedule}: {:?}", log.0);
        assert_eq!(run.status, RunStatus::Solved, "{schedule}");
        let sol = run.solution.unwrap();
        assert!(
            (sol.cost - 2.1212368823307584).abs() < 1e-5,
            "{schedule}: J = {}",
            sol.cost
        );
        assert!(sol.constraint("speed").unwrap().max_value <= 1e-6);
        assert_eq!(run.steps.last().unwrap().value, 1.0);
        if schedule == "paper" {
            assert_eq!(run.steps.len(), 7);
        }
        // Every kept step is a converged solution at its c.
        assert!(run.steps.iter().all(|s| s.solution.status.is_converged()));
    }
}

#[test]
fn unconstrained_files_without_state_constraints() {
    for (file, reference) in [
        ("one_link_unconstrained.toml", 0.06878271129987919),
        ("van_der_pol_unconstrained.toml", 2.867261045221875),
    ] {
        let run = solve_ocp(&example(file), &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).unwrap();
        assert_eq!(run.status, RunStatus::Solved, "{file}");
        let sol = run.solution.unwrap();
        assert!(
            (sol.cost - reference).abs() < 1e-7,
            "{file}: J = {}",
            sol.cost
        );
    }
}

/// Van der Pol with x1 >= -0.4 by the FDA: c from 0 to 1 at dt = 0.1, then dt from 0.1 to
/// 0.001 (logarithmic steps), the file's default schedule. Reference:
/// direct_reference.json "van_der_pol_fda".best_cost (error estimate 2.1e-10).
#[test]
fn van_der_pol_file_c_then_dt_continuation() {
    let mut log = Log(Vec::new());
    let run = solve_ocp(
        &example("van_der_pol.toml"),
        &SolveSettings::default(),
        &ScheduleChoice::ProblemDefault,
        Some(&mut log),
    )
    .unwrap();
    assert_eq!(run.status, RunStatus::Solved, "{:?}", log.0);
    assert!(log
        .0
        .iter()
        .any(|(stage, p, _, _)| *stage == 1 && p == "dt"));
    let sol = run.solution.unwrap();
    assert!(
        (sol.cost - 2.9538783579199954).abs() < 1e-6,
        "J = {}",
        sol.cost
    );
    let floor = sol.constraint("floor").unwrap();
    assert!(
        floor.max_value <= 1e-6,
        "max(-0.4 - x1) = {}",
        floor.max_value
    );
    assert_eq!(floor.active_arcs.len(), 1, "{:?}", floor.active_arcs);
}

/// A failed solve's last iterate keeps its time grid (issue #16, item 13): where the control
/// law fails (a bang-bang problem without regularization: `Lag_uu = 0`) the outputs are NaN,
/// but the physical time is the mesh's (fixed horizon) or `t0 + tau T` (free `tf`).
#[test]
fn a_failed_iterate_keeps_its_physical_times() {
    for (tf, lo_hi) in [("3.0", (0.0, 3.0)), ("{ guess = 2.5, lower = 1.0, upper = 4.0 }", (0.5, 3.0))] {
        let text = format!(
            "[ocp]\nname = \"bang\"\nt0 = 0.5\ntf = {tf}\n[states]\nx = {{ initial = 1.0, final = 0.0 }}\n\
             v = {{ initial = 0.0, final = 0.0 }}\n[controls]\nu = {{ lower = -1.0, upper = 1.0 }}\n\
             [dynamics]\nx = \"v\"\nv = \"u\"\n[cost]\nrunning = \"u\"\n"
        );
        let ocp = pontryagin::ocp::parse_ocp("bang.toml", &text).unwrap();
        let ind = pontryagin::indirect::Indirect::from_ocp(&ocp, &SolveSettings::default()).unwrap();
        let run = ind.solve(&ind.line_guess(15), None).unwrap();
        assert!(!run.bvp.status.is_converged(), "{:?}", run.bvp.status);
        let sol = ind.solution(&run.bvp);
        assert!(sol.t.iter().all(|t| t.is_finite()), "{:?}", sol.t);
        let (t0, tf) = (sol.t[0], *sol.t.last().unwrap());
        assert_eq!(t0, 0.5, "tf = {tf}");
        let want_tf = if lo_hi.0 == 0.0 { 3.0 } else { 2.5 };
        assert!((tf - want_tf).abs() < 1e-12, "{tf} vs {want_tf}");
        assert_eq!((sol.initial_time, sol.final_time), (t0, tf));
    }
}
