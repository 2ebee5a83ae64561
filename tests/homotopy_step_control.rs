//! The automatic step control (src/homotopy) on scalar toy families: exact value sequences
//! for scripted outcomes, the minimum step, logarithmic spacing, the secant predictor
//! (exact on a path linear in c), and a continuation that cannot reach c = 1.

mod toy_common;

use pontryagin::bvp::{BvpGuess, BvpSettings, BvpStatus};
use pontryagin::homotopy::{
    run, secant_guess, ContinuationStatus, ContinuationStep, Predictor, Schedule, Spacing, StepControl, StepOutcome,
    StepSettings, StopReason, DEFAULT_MIN_STEP,
};
use toy_common::Toy;

fn ok(value: f64, newton_iterations: usize) -> StepOutcome {
    StepOutcome { value, converged: true, newton_iterations }
}

fn failed(value: f64) -> StepOutcome {
    StepOutcome { value, converged: false, newton_iterations: 20 }
}

/// Drives `sched` with `outcome(value, attempt)` and returns the proposed values.
fn drive(sched: &mut StepControl, outcome: impl Fn(f64, usize) -> StepOutcome) -> Vec<f64> {
    let mut values = Vec::new();
    let mut last = None;
    while let Some(v) = sched.next(last.as_ref()) {
        values.push(v);
        last = Some(outcome(v, values.len() - 1));
        assert!(values.len() < 100, "runaway schedule {values:?}");
    }
    values
}

fn settings() -> StepSettings {
    StepSettings { initial_step: 0.2, fast_iterations: 8, slow_iterations: 16, ..StepSettings::default() }
}

#[test]
fn scripted_outcomes_give_the_exact_values() {
    // start ok; 0.2 fast (3 its) -> step 0.4; 0.6 fails -> 0.2 from 0.2; 0.4 medium (10 its)
    // -> step stays 0.2; 0.6 fast -> 0.4, lands on 1.0; 1.0 ok -> end.
    let script = [ok(0.0, 5), ok(0.2, 3), failed(0.6), ok(0.4, 10), ok(0.6, 3), ok(1.0, 3)];
    let mut sched = StepControl::with_settings(0.0, 1.0, Spacing::Linear, settings());
    let values = drive(&mut sched, |v, k| StepOutcome { value: v, ..script[k] });
    let expected = [0.0, 0.2, 0.6, 0.4, 0.6, 1.0];
    assert_eq!(values.len(), expected.len(), "{values:?}");
    for (v, e) in values.iter().zip(expected) {
        assert!((v - e).abs() < 1e-15, "{values:?}");
    }
    assert_eq!(sched.stop_reason(), None);
}

#[test]
fn slow_steps_shrink_and_the_step_is_capped() {
    // Always slow (17 > 16 iterations): steps 0.2, 0.1, 0.05, ... clamped at min_step.
    let mut sched = StepControl::with_settings(0.0, 1.0, Spacing::Linear, settings());
    let mut values = vec![sched.next(None).unwrap()];
    for _ in 0..14 {
        let last = ok(*values.last().unwrap(), 17);
        values.push(sched.next(Some(&last)).unwrap());
    }
    assert!((values[1] - 0.2).abs() < 1e-15 && (values[2] - 0.3).abs() < 1e-15, "{values:?}");
    assert!((values[3] - 0.35).abs() < 1e-15, "{values:?}");
    let last_steps = (values[14] - values[13], values[13] - values[12]);
    assert!((last_steps.0 - DEFAULT_MIN_STEP).abs() < 1e-15 && (last_steps.1 - DEFAULT_MIN_STEP).abs() < 1e-15);
    // Always fast: 0.2, then 0.4 (to 0.6), then 0.8 reaches 1 -> 4 values in all.
    let mut sched = StepControl::with_settings(0.0, 1.0, Spacing::Linear, settings());
    let values = drive(&mut sched, |v, _| ok(v, 1));
    assert_eq!(values, vec![0.0, 0.2, 0.6000000000000001, 1.0]);
}

#[test]
fn repeated_failures_stop_below_the_minimum_step() {
    // After the start, every step fails: 0.2 * 0.5^k >= 1/8192 for k <= 10, so 1 + 11
    // proposals, then StepBelowMinimum with step 0.2 / 2^11.
    let mut sched = StepControl::with_settings(0.0, 1.0, Spacing::Linear, settings());
    let values = drive(&mut sched, |v, k| if k == 0 { ok(v, 3) } else { failed(v) });
    assert_eq!(values.len(), 12, "{values:?}");
    assert!((values[11] - 0.2 / 1024.0).abs() < 1e-15);
    match sched.stop_reason() {
        Some(StopReason::StepBelowMinimum { step, min_step }) => {
            assert!((step - 0.2 / 2048.0).abs() < 1e-18, "{step}");
            assert_eq!(min_step, DEFAULT_MIN_STEP);
        }
        r => panic!("expected StepBelowMinimum, got {r:?}"),
    }
}

#[test]
fn logarithmic_spacing_steps_in_decades() {
    // dt: 0.1 -> 0.001 is 2 decades; a step of 0.25 of the way is half a decade.
    let s = StepSettings { initial_step: 0.25, ..StepSettings::default() };
    let mut sched = StepControl::with_settings(0.1, 0.001, Spacing::Logarithmic, s);
    let values = drive(&mut sched, |v, _| ok(v, 10));
    let expected = [0.1, 0.1 / 10f64.sqrt(), 0.01, 0.01 / 10f64.sqrt(), 0.001];
    assert_eq!(values.len(), expected.len(), "{values:?}");
    for (v, e) in values.iter().zip(expected) {
        assert!((v / e - 1.0).abs() < 1e-12, "{values:?}");
    }
    assert!((sched.coordinate(0.01) - 0.01f64.ln()).abs() < 1e-15);
}

fn solve_toy(c: f64) -> ContinuationStep {
    let toy = Toy { c, fail_above: 2.0 };
    let guess = BvpGuess::constant(&toy, 0.0, 1.0, 7, &[0.0, 0.0], &[]);
    let solution = pontryagin::bvp::solve(&toy, &guess, &BvpSettings::default().with_tol(1e-10), None).unwrap();
    assert!(solution.status.is_converged());
    ContinuationStep { c, solution }
}

#[test]
fn secant_predictor_is_exact_on_a_linear_path() {
    let (a, b) = (solve_toy(0.1), solve_toy(0.3));
    let g = secant_guess(&a, &b, 0.75, &|v| v);
    assert_eq!(g.mesh, b.solution.mesh);
    for (k, t) in g.mesh.iter().enumerate() {
        assert!((g.y[2 * k] - 0.75 * t).abs() < 1e-12, "y1({t}) = {}", g.y[2 * k]);
        assert!((g.y[2 * k + 1] - 0.75).abs() < 1e-12, "y2({t}) = {}", g.y[2 * k + 1]);
    }
}

#[test]
fn automatic_continuation_that_cannot_reach_one() {
    // NaN beyond c = 0.6: the step control halves down to the minimum step, returns the
    // last converged solution just below 0.6, the BVP status and the family's diagnostic.
    let mut toy = Toy { c: 0.0, fail_above: 0.6 };
    let guess = BvpGuess::constant(&toy, 0.0, 1.0, 5, &[0.0, 0.0], &[]);
    let mut sched = StepControl::new(0.0, 1.0, Spacing::Linear);
    assert_eq!(sched.predictor(), Predictor::Secant);
    let cont = run(&mut toy, &mut sched, &guess, &BvpSettings::default().with_tol(1e-8), None, None).unwrap();
    let reached = cont.c_reached().unwrap();
    assert!(reached <= 0.6 && reached > 0.6 - 2.0 * DEFAULT_MIN_STEP, "reached {reached}");
    match &cont.status {
        ContinuationStatus::GaveUp { c, status, diagnostic, reason } => {
            assert!(*c > 0.6 && *c - reached < 2.0 * DEFAULT_MIN_STEP, "failed at {c}");
            assert!(matches!(status, BvpStatus::NonFinite { .. }), "{status:?}");
            assert_eq!(diagnostic.as_deref(), Some(format!("toy fails at c = {c}").as_str()));
            assert!(matches!(reason, StopReason::StepBelowMinimum { .. }), "{reason:?}");
        }
        s => panic!("expected GaveUp, got {s:?}"),
    }
    // Every kept step is the exact solution y1 = c t; the family is left at `reached`.
    for s in &cont.steps {
        for k in 0..s.solution.n_nodes() {
            assert!((s.solution.y_at(k)[0] - s.c * s.solution.mesh[k]).abs() < 1e-10);
        }
    }
    assert_eq!(toy.c, reached);
    assert!(cont.attempts > cont.steps.len());
}

/// `y1' = y2`, `y2' = 0`, `y1(0) = 0`, `y1(1) = k(c)` with the kinked path
/// `k(c) = min(c, 1 - c)` (a solution path that is only Lipschitz at `c = 1/2`, as where an
/// active arc is born), so `y2 = k(c) <= 1/2` on every solution. The right-hand side is NaN
/// where `y2 > KINK_GUARD`: a secant extrapolated past the kink lands there.
struct Kinked {
    c: f64,
}

const KINK_GUARD: f64 = 0.52;

impl pontryagin::bvp::BvpProblem for Kinked {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, _r: usize, y: &[f64], _p: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = if y[1] > KINK_GUARD { f64::NAN } else { 0.0 };
    }
    fn bc(&self, ya: &[f64], yb: &[f64], _p: &[f64], res: &mut [f64]) {
        res[0] = ya[0];
        res[1] = yb[0] - self.c.min(1.0 - self.c);
    }
}

impl pontryagin::homotopy::Family for Kinked {
    fn set_c(&mut self, c: f64) {
        self.c = c;
    }
    fn solve(
        &self,
        guess: &BvpGuess,
        settings: &BvpSettings,
        observer: Option<&mut dyn pontryagin::bvp::BvpObserver>,
    ) -> Result<pontryagin::homotopy::FamilySolution, pontryagin::bvp::BvpSetupError> {
        pontryagin::homotopy::solve_problem(self, guess, settings, observer)
    }
}

#[test]
fn a_failed_secant_step_is_retried_from_the_last_solution() {
    struct Reports(Vec<(f64, bool)>);
    impl pontryagin::homotopy::ContinuationObserver for Reports {
        fn on_report(&mut self, r: &pontryagin::homotopy::StepReport) {
            self.0.push((r.value, r.converged()));
        }
    }
    let mut fam = Kinked { c: 0.0 };
    let guess = BvpGuess::constant(&fam, 0.0, 1.0, 5, &[0.0, 0.0], &[]);
    let mut sched = StepControl::with_settings(0.0, 1.0, Spacing::Linear, settings());
    let mut reports = Reports(Vec::new());
    let cont = run(&mut fam, &mut sched, &guess, &BvpSettings::default().with_tol(1e-8), Some(&mut reports), None)
        .unwrap();
    assert_eq!(cont.status, ContinuationStatus::Completed);
    // Measured: [(0, ok), (0.2, ok), (0.6, failed), (0.6, ok), (1, failed), (1, ok)]. Every
    // failure is a secant guess past the guard, retried at the same value from the last
    // solution, which converges: no step is shrunk, every proposed value is kept.
    let failures: Vec<usize> = (0..reports.0.len()).filter(|&i| !reports.0[i].1).collect();
    assert!(!failures.is_empty(), "the secant guess must cross the guard once: {:?}", reports.0);
    for &i in &failures {
        let (v, _) = reports.0[i];
        assert!(v > 0.5, "only past the kink: {v}");
        assert_eq!(reports.0[i + 1], (v, true), "{:?}", reports.0);
    }
    assert_eq!(cont.attempts, cont.steps.len() + failures.len());
    let kept: Vec<f64> = cont.steps.iter().map(|s| s.c).collect();
    let proposed: Vec<f64> = reports.0.iter().filter(|r| r.1).map(|r| r.0).collect();
    assert_eq!(kept, proposed);
    // Every kept step is the exact solution y1 = k(c) t.
    for s in &cont.steps {
        let k = s.c.min(1.0 - s.c);
        for q in 0..s.solution.n_nodes() {
            assert!((s.solution.y_at(q)[0] - k * s.solution.mesh[q]).abs() < 1e-10, "c = {}", s.c);
        }
    }
    assert_eq!(cont.steps.last().map(|s| s.c), Some(1.0));
}
