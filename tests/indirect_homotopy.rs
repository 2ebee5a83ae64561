//! The fixed-schedule continuation (src/homotopy): warm starts, kept steps, and the last
//! converged solution with the c reached when a step fails.

mod toy_common;

use pontryagin::bvp::{BvpGuess, BvpSettings, BvpStatus};
use pontryagin::homotopy::{run, ContinuationStatus, FixedSchedule};
use toy_common::Toy;

#[test]
fn fixed_schedule_keeps_steps_and_stops_at_the_first_failure() {
    // unsolvable for c > 0.6
    let mut toy = Toy { c: 0.0, fail_above: 0.6 };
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
