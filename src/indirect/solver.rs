//! [`Solver`]: the solve of an [`Ocp`] as a builder over [`solve_ocp`] and [`solve_scop`].

use super::pipeline::{solve_ocp, OcpRun, SolveObserver, SolveOcpError};
use super::scop::{solve_scop, ScopError, ScopRun};
use super::settings::{ScheduleChoice, SolveSettings};
use crate::ocp::Ocp;

/// A solve of an optimal control problem by the indirect method: the problem, then
/// optionally the settings (default [`SolveSettings::default`]), the schedule (default
/// [`ScheduleChoice::ProblemDefault`]) and an observer of the progress; [`Solver::solve`]
/// runs [`solve_ocp`], [`Solver::solve_scop`] runs [`solve_scop`].
///
/// The minimum-energy double integrator, rest to rest over a unit distance in 1 s, with the
/// control bound `|u| <= 5` (unbounded, `u = 6 - 12 t` would reach 6): the optimal control
/// saturates on `[0, t1]` and `[1 - t1, 1]` and is linear between, with `a = 1/2 - t1`,
/// `a^2 = 3 (1/4 - 1/umax)` from `x(1) = 1`, and the cost `J = umax^2 (1/2 - 2a/3)`.
///
/// ```
/// use pontryagin::{ocp::OcpBuilder, ScheduleChoice, SolveSettings, Solver};
///
/// let umax = 5.0;
/// let mut b = OcpBuilder::new("bounded double integrator");
/// let (x, v, u) = (b.state("x"), b.state("v"), b.control("u"));
/// b.dynamics(&x, &v).dynamics(&v, &u).bounds(&u, -umax, umax);
/// b.running_cost(0.5 * u.powi(2));
/// b.horizon(0.0, 1.0).initial_state([0.0, 0.0]).final_state([1.0, 0.0]);
/// let ocp = b.build().unwrap();
///
/// let mut settings = SolveSettings::default();
/// settings.bvp.tol = 1e-8;
/// let run = Solver::new(&ocp).settings(settings).schedule(ScheduleChoice::SingleSolve).solve().unwrap();
///
/// let a = (3.0 * (0.25 - 1.0 / umax)).sqrt();
/// let cost = run.solution.unwrap().cost;
/// assert!((cost - umax * umax * (0.5 - 2.0 * a / 3.0)).abs() < 1e-6, "{cost}");
/// ```
pub struct Solver<'a, 'o> {
    ocp: &'a Ocp,
    settings: SolveSettings,
    schedule: ScheduleChoice,
    observer: Option<&'o mut dyn SolveObserver>,
}

impl<'a, 'o> Solver<'a, 'o> {
    /// A solve of `ocp` with the default settings and schedule, no observer.
    #[must_use]
    pub fn new(ocp: &'a Ocp) -> Self {
        Solver {
            ocp,
            settings: SolveSettings::default(),
            schedule: ScheduleChoice::default(),
            observer: None,
        }
    }

    /// Solves with `settings` (validated by the solve).
    #[must_use]
    pub fn settings(mut self, settings: SolveSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Runs the schedule `schedule`.
    #[must_use]
    pub fn schedule(mut self, schedule: ScheduleChoice) -> Self {
        self.schedule = schedule;
        self
    }

    /// Reports the progress to `observer` ([`Solver::solve`] only; SCOP reports none).
    #[must_use]
    pub fn observer(mut self, observer: &'o mut dyn SolveObserver) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Runs [`solve_ocp`].
    ///
    /// # Errors
    /// [`SolveOcpError`] when the settings, the problem or the inputs can never run.
    pub fn solve(self) -> Result<OcpRun, SolveOcpError> {
        solve_ocp(self.ocp, &self.settings, &self.schedule, self.observer)
    }

    /// Runs [`solve_scop`] (the problem's `method = "scop"` state constraints by SCOP).
    ///
    /// # Errors
    /// [`ScopError`] when the settings or the problem can never run.
    pub fn solve_scop(self) -> Result<ScopRun, ScopError> {
        solve_scop(self.ocp, &self.settings, &self.schedule)
    }
}
