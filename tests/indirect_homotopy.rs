//! The fixed-schedule continuation (src/homotopy): warm starts, kept steps, and the last
//! converged solution with the c reached when a step fails.

use pontryagin::bvp::{BvpGuess, BvpProblem, BvpSettings, BvpStatus};
use pontryagin::homotopy::{run, ContinuationStatus, Family, FixedSchedule};

/// A family with a known answer: y1' = y2, y2' = 0, y1(0) = 0, y1(1) = c, so
/// y1 = c t; the right-hand side is NaN for c > 0.6 (an "unsolvable" member).
struct Toy {
    c: f64,
}

impl BvpProblem for Toy {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if self.c > 0.6 { f64::NAN } else { 0.0 };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0] - self.c;
    }
}

impl Family for Toy {
    fn set_c(&mut self, c: f64) {
        self.c = c;
    }
    fn problem(&self) -> &dyn BvpProblem {
        self
    }
    fn diagnostic(&self) -> Option<String> {
        Some(format!("toy fails at c = {}", self.c))
    }
}

#[test]
fn fixed_schedule_keeps_steps_and_stops_at_the_first_failure() {
    let mut toy = Toy { c: 0.0 };
    let guess = BvpGuess::constant(&toy, 0.0, 1.0, 5, &[0.0, 0.0], &[]);
    let mut sched = FixedSchedule::new(&[0.0, 0.3, 0.6, 0.9, 1.0]);
    let cont = run(
        &mut toy,
        &mut sched,
        &guess,
        &BvpSettings::default().with_tol(1e-8),
        None,
        None,
    )
    .unwrap();
    assert_eq!(cont.steps.len(), 3);
    assert_eq!(cont.c_reached(), Some(0.6));
    match &cont.status {
        ContinuationStatus::Failed {
            c,
            status,
            diagnostic,
        } => {
            assert_eq!(*c, 0.9);
            assert!(matches!(status, BvpStatus::NonFinite { .. }), "{status:?}");
            assert_eq!(diagnostic.as_deref(), Some("toy fails at c = 0.9"));
        }
        s => panic!("expected a failure, got {s:?}"),
    }
    // Every kept step is the exact solution y1 = c t; the family is left at c = 0.6.
    for s in &cont.steps {
        for k in 0..s.solution.n_nodes() {
            assert!((s.solution.y_at(k)[0] - s.c * s.solution.mesh[k]).abs() < 1e-12);
        }
    }
    assert_eq!(toy.c, 0.6);
}
