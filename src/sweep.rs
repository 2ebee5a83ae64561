//! Families of problems that differ in constants, fixed boundary values or a fixed `tf`,
//! solved in parallel, each point warm-started from its nearest solved neighbour.
//!
//! A sweep is a grid: one [`SweepAxis`] per varied name, every combination a point. The
//! points are ordered so that consecutive ones are grid neighbours (a boustrophedon: the
//! faster axis runs back and forth), the order is cut into one contiguous chunk per
//! worker, and each worker solves its chunk in order on a rayon pool: its first point
//! from the problem's own start (the continuation), each next one by
//! [`crate::indirect::solve_ocp_from`] from the last solution it converged (which falls
//! back to the continuation when the guess does not converge). A point that fails, or
//! whose problem is invalid, is recorded with its reason; it never stops the others.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use rayon::prelude::*;

use crate::indirect::{solve_ocp, solve_ocp_from, OcpGuess, OcpRun, ScheduleChoice, SolveSettings};
use crate::ocp::{EndCondition, FinalTime, Ocp};
use crate::expr::Expr;

/// What a sweep name varies.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SweepTarget {
    /// A named constant of the problem.
    Constant(String),
    /// The fixed initial value of state `i` (`x_0` in a boundary condition's notation).
    Initial(usize),
    /// The fixed final value of state `i` (`x_f`).
    Final(usize),
    /// A fixed final time `tf`.
    FinalTime,
}

/// One varied name and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// A constant, `x_0` / `x_f` of a state with a fixed end, or `tf` when it is fixed.
    pub name: String,
    /// The values, in sweep order.
    pub values: Vec<f64>,
}

/// Errors of a sweep's set-up (a point's own failure is in its [`SweepPoint::outcome`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// `--vary` text that is not `NAME=start:stop:count` or `NAME=v1,v2,...`.
    #[error("`{spec}`: {reason} (expected NAME=start:stop:count or NAME=v1,v2,...)")]
    Spec {
        /// The text.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A name the problem does not have (or cannot vary).
    #[error("`{name}` {reason}")]
    Name {
        /// The name.
        name: String,
        /// Why it cannot be varied, with a suggestion.
        reason: String,
    },
    /// No axis, or an axis without values, or a non-finite value.
    #[error("{0}")]
    Values(String),
}

impl SweepAxis {
    /// `count` values evenly spaced from `start` to `stop`, both included (`count = 1`:
    /// `start` alone).
    #[must_use]
    pub fn linspace(name: &str, start: f64, stop: f64, count: usize) -> Self {
        let values = match count {
            0 => Vec::new(),
            1 => vec![start],
            n => (0..n).map(|k| start + (stop - start) * k as f64 / (n - 1) as f64).collect(),
        };
        SweepAxis { name: name.to_owned(), values }
    }

    /// Reads `NAME=start:stop:count` (evenly spaced, both ends included) or
    /// `NAME=v1,v2,...` (the values as listed).
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        let err = |reason: &str| SweepError::Spec { spec: spec.to_owned(), reason: reason.to_owned() };
        let (name, rest) = spec.split_once('=').ok_or_else(|| err("no `=`"))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(err("no name before `=`"));
        }
        let number = |s: &str| -> Result<f64, SweepError> {
            let v: f64 = s.trim().parse().map_err(|_| err(&format!("`{}` is not a number", s.trim())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(&format!("`{}` is not finite", s.trim())))
            }
        };
        let parts: Vec<&str> = rest.split(':').collect();
        match parts.as_slice() {
            [start, stop, count] => {
                let n: usize = count.trim().parse().map_err(|_| err(&format!("the count `{}` is not a whole number", count.trim())))?;
                if n == 0 {
                    return Err(err("the count is 0"));
                }
                Ok(SweepAxis::linspace(name, number(start)?, number(stop)?, n))
            }
            [list] => {
                let values = list.split(',').map(number).collect::<Result<Vec<_>, _>>()?;
                Ok(SweepAxis { name: name.to_owned(), values })
            }
            _ => Err(err("a range has three parts, start:stop:count")),
        }
    }
}

/// How a sweep runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Worker threads; 0: one per core (rayon's default).
    pub workers: usize,
    /// Start each point from its solved neighbour (default); `false`: every point from
    /// the problem's own start, as a single solve would.
    pub warm_start: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions { workers: 0, warm_start: true }
    }
}

/// Progress of a sweep, called from its worker threads.
pub trait SweepObserver: Sync {
    /// After each point.
    fn on_point(&self, _point: &SweepPoint) {}
    /// Checked before each point: `true` leaves the remaining points unsolved
    /// ([`PointOutcome::Skipped`]).
    fn interrupted(&self) -> bool {
        false
    }
}

/// How one point ended.
#[derive(Debug, Clone)]
pub enum PointOutcome {
    /// The solver ran: see the run's status (it may have stopped, or failed its
    /// certificate).
    Ran(Box<OcpRun>),
    /// The point's problem could not be set up or solved (an invalid bound at these values,
    /// a setup error); the message says why.
    Error(String),
    /// Not solved: the sweep was interrupted first.
    Skipped,
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// Its index in the grid, row-major over the axes (the last axis fastest).
    pub index: usize,
    /// Its value on each axis.
    pub values: Vec<f64>,
    /// How it ended.
    pub outcome: PointOutcome,
    /// The index of the point whose solution was its guess (`None`: its own start).
    pub warm_from: Option<usize>,
    /// The worker (chunk) that solved it.
    pub worker: usize,
    /// Wall time of its solve, in seconds.
    pub wall_time_s: f64,
}

impl SweepPoint {
    /// The run, when the solver ran.
    #[must_use]
    pub fn run(&self) -> Option<&OcpRun> {
        match &self.outcome {
            PointOutcome::Ran(run) => Some(run),
            _ => None,
        }
    }
    /// Whether the point solved its problem with a holding certificate.
    #[must_use]
    pub fn solved(&self) -> bool {
        self.run().is_some_and(|r| r.optimum().is_some())
    }
}

/// The result of [`sweep`].
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The axes, as given.
    pub axes: Vec<SweepAxis>,
    /// Every point, by grid index.
    pub points: Vec<SweepPoint>,
    /// The worker threads used.
    pub workers: usize,
    /// Wall time of the whole sweep, in seconds.
    pub wall_time_s: f64,
}

impl Sweep {
    /// The number of points that solved their problem.
    #[must_use]
    pub fn solved(&self) -> usize {
        self.points.iter().filter(|p| p.solved()).count()
    }
}

/// Resolves a sweep name against the problem: a constant first, then `x_0` / `x_f` of a
/// state with that end fixed, then `tf` when it is fixed.
pub fn target(ocp: &Ocp, name: &str) -> Result<SweepTarget, SweepError> {
    if ocp.constants.iter().any(|k| k.name == name) {
        return Ok(SweepTarget::Constant(name.to_owned()));
    }
    let fail = |reason: String| Err(SweepError::Name { name: name.to_owned(), reason });
    for (i, s) in ocp.states.iter().enumerate() {
        for (suffix, end, kind) in [("_0", &s.initial, "initial"), ("_f", &s.terminal, "final")] {
            if name.strip_suffix(suffix) == Some(s.name.as_str()) {
                return match end {
                    EndCondition::Fixed(_) if suffix == "_0" => Ok(SweepTarget::Initial(i)),
                    EndCondition::Fixed(_) => Ok(SweepTarget::Final(i)),
                    EndCondition::Free => fail(format!("is the {kind} value of `{}`, which is free: only a fixed end can be varied", s.name)),
                };
            }
        }
    }
    if name == "tf" {
        return match ocp.horizon.tf {
            FinalTime::Fixed(_) => Ok(SweepTarget::FinalTime),
            FinalTime::Free { .. } => fail("is free in this problem: only a fixed tf can be varied".into()),
        };
    }
    let mut known: Vec<String> = ocp.constants.iter().map(|k| k.name.clone()).collect();
    for s in &ocp.states {
        if s.initial.value().is_some() {
            known.push(format!("{}_0", s.name));
        }
        if s.terminal.value().is_some() {
            known.push(format!("{}_f", s.name));
        }
    }
    if matches!(ocp.horizon.tf, FinalTime::Fixed(_)) {
        known.push("tf".into());
    }
    let hint = crate::ocp::suggest::suggest(name, known.iter().map(String::as_str))
        .map_or_else(String::new, |s| format!("; did you mean `{s}`?"));
    let list = if known.is_empty() { "none".to_owned() } else { known.join(", ") };
    fail(format!("is not a constant or a fixed boundary value of the problem (it has: {list}){hint}"))
}

/// The problem at one point: each target set to its value, then validated.
pub fn apply(ocp: &Ocp, targets: &[SweepTarget], values: &[f64]) -> Result<Ocp, String> {
    let mut o = ocp.clone();
    for (target, &v) in targets.iter().zip(values) {
        match target {
            SweepTarget::Constant(name) => {
                if let Some(k) = o.constants.iter_mut().find(|k| &k.name == name) {
                    k.value = v;
                }
            }
            SweepTarget::Initial(i) => o.states[*i].initial = EndCondition::Fixed(Expr::constant(v)),
            SweepTarget::Final(i) => o.states[*i].terminal = EndCondition::Fixed(Expr::constant(v)),
            SweepTarget::FinalTime => o.horizon.tf = FinalTime::Fixed(v),
        }
    }
    o.validate().map_err(|e| e.to_string())?;
    Ok(o)
}

/// The grid's points in solving order, as grid indices: a boustrophedon, in which axis `i`
/// runs backwards when the digits of the slower axes (as visited) sum to an odd number, so
/// that consecutive points differ by one step on one axis.
#[must_use]
pub fn snake_order(sizes: &[usize]) -> Vec<usize> {
    let total: usize = sizes.iter().product();
    let mut order = Vec::with_capacity(total);
    let mut raw = vec![0usize; sizes.len()];
    for k in 0..total {
        let mut rest = k;
        for i in (0..sizes.len()).rev() {
            raw[i] = rest % sizes[i];
            rest /= sizes[i];
        }
        let (mut index, mut parity) = (0usize, 0usize);
        for (i, &n) in sizes.iter().enumerate() {
            let d = if parity % 2 == 1 { n - 1 - raw[i] } else { raw[i] };
            parity += d;
            index = index * n + d;
        }
        order.push(index);
    }
    order
}

/// The values of grid point `index` (row-major, last axis fastest).
fn point_values(axes: &[SweepAxis], mut index: usize) -> Vec<f64> {
    let mut v = vec![0.0; axes.len()];
    for (i, a) in axes.iter().enumerate().rev() {
        v[i] = a.values[index % a.values.len()];
        index /= a.values.len();
    }
    v
}

/// Resolves the axes' names (see [`target`]) after checking the problem and the values:
/// no SCOP constraint, at least one axis, each with finite values, no name twice. (What
/// [`sweep`] checks before it solves anything; a caller that spreads the points over other
/// processes checks the same first.)
pub fn targets(ocp: &Ocp, axes: &[SweepAxis]) -> Result<Vec<SweepTarget>, SweepError> {
    if let Some(s) = ocp.state_constraints.iter().find(|s| s.method == crate::ocp::StateConstraintMethod::Scop) {
        return Err(SweepError::Values(format!(
            "the state constraint `{}` has method = \"scop\", which a sweep does not run (its points solve by the continuation); use fda, taylor or penalty",
            s.name
        )));
    }
    if axes.is_empty() {
        return Err(SweepError::Values("a sweep needs at least one axis".into()));
    }
    let mut targets = Vec::with_capacity(axes.len());
    for (i, a) in axes.iter().enumerate() {
        if a.values.is_empty() {
            return Err(SweepError::Values(format!("the axis `{}` has no values", a.name)));
        }
        if let Some(v) = a.values.iter().find(|v| !v.is_finite()) {
            return Err(SweepError::Values(format!("the axis `{}` has the value {v}, which is not finite", a.name)));
        }
        if axes[..i].iter().any(|b| b.name == a.name) {
            return Err(SweepError::Values(format!("`{}` is varied twice", a.name)));
        }
        targets.push(target(ocp, &a.name)?);
    }
    Ok(targets)
}

/// Solves every point of the grid `axes` over `ocp` (see the module docs). Errors only for
/// a bad set-up (no axis, an empty or non-finite axis, a name the problem does not have, a
/// name twice, a worker pool that cannot start); each point's own failure is recorded in it.
pub fn sweep(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    axes: &[SweepAxis],
    options: &SweepOptions,
    observer: Option<&dyn SweepObserver>,
) -> Result<Sweep, SweepError> {
    let start = Instant::now();
    let targets = targets(ocp, axes)?;
    let sizes: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
    let order: Vec<IndexedPoint> = snake_order(&sizes).into_iter().map(|i| (i, point_values(axes, i))).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers)
        .build()
        .map_err(|e| SweepError::Values(format!("cannot start the worker threads: {e}")))?;
    let workers = pool.current_num_threads().min(order.len()).max(1);
    let chunk = order.len().div_ceil(workers);
    let chunks: Vec<(usize, &[IndexedPoint])> = order.chunks(chunk).enumerate().collect();
    let solved: Vec<Vec<SweepPoint>> = pool.install(|| {
        chunks
            .par_iter()
            .map(|&(worker, points)| {
                let ctx = Chunk { ocp, settings, schedule, targets: &targets, warm: options.warm_start, observer, worker };
                ctx.solve(points)
            })
            .collect()
    });
    let mut points: Vec<SweepPoint> = solved.into_iter().flatten().collect();
    points.sort_by_key(|p| p.index);
    Ok(Sweep { axes: axes.to_vec(), points, workers: chunks.len(), wall_time_s: start.elapsed().as_secs_f64() })
}

/// One worker's share of a sweep, on the calling thread: `points` (grid index and values,
/// one value per name of `names`) in the order given, each from the last solution this
/// call converged (with `warm_start`). The building block of a sweep spread over several
/// processes or machines (the Python package's Dask recipe): each gets a contiguous run of
/// [`snake_order`]. Errors as [`sweep`]'s, and for a point without one value per name.
#[allow(clippy::too_many_arguments)] // the settings of `sweep`, with the points instead of the grid
pub fn solve_points(
    ocp: &Ocp,
    settings: &SolveSettings,
    schedule: &ScheduleChoice,
    names: &[String],
    points: &[(usize, Vec<f64>)],
    warm_start: bool,
    worker: usize,
    observer: Option<&dyn SweepObserver>,
) -> Result<Vec<SweepPoint>, SweepError> {
    let axes: Vec<SweepAxis> = names.iter().enumerate().map(|(i, n)| SweepAxis { name: n.clone(), values: points.iter().map(|p| p.1.get(i).copied().unwrap_or(0.0)).collect() }).collect();
    if let Some((index, v)) = points.iter().find(|p| p.1.len() != names.len()) {
        return Err(SweepError::Values(format!("point {index} has {} values for {} names", v.len(), names.len())));
    }
    let targets = if points.is_empty() { names.iter().map(|n| target(ocp, n)).collect::<Result<Vec<_>, _>>()? } else { targets(ocp, &axes)? };
    let ctx = Chunk { ocp, settings, schedule, targets: &targets, warm: warm_start, observer, worker };
    Ok(ctx.solve(points))
}

/// A point to solve: its grid index and its value on each axis.
type IndexedPoint = (usize, Vec<f64>);

/// What a worker needs to solve its chunk.
struct Chunk<'a> {
    ocp: &'a Ocp,
    settings: &'a SolveSettings,
    schedule: &'a ScheduleChoice,
    targets: &'a [SweepTarget],
    warm: bool,
    observer: Option<&'a dyn SweepObserver>,
    worker: usize,
}

impl Chunk<'_> {
    /// Solves `points` in order, each from the last converged solution of the chunk.
    fn solve(&self, points: &[IndexedPoint]) -> Vec<SweepPoint> {
        let mut last: Option<(usize, OcpGuess)> = None;
        let mut out = Vec::with_capacity(points.len());
        for (index, values) in points {
            let (index, values) = (*index, values.clone());
            if self.observer.is_some_and(|o| o.interrupted()) {
                out.push(SweepPoint { index, values, outcome: PointOutcome::Skipped, warm_from: None, worker: self.worker, wall_time_s: 0.0 });
                continue;
            }
            let started = Instant::now();
            let guess = last.as_ref().filter(|_| self.warm);
            let outcome = self.solve_point(&values, guess.map(|(_, g)| g));
            let point = SweepPoint {
                index,
                values,
                warm_from: guess.map(|(i, _)| *i),
                outcome,
                worker: self.worker,
                wall_time_s: started.elapsed().as_secs_f64(),
            };
            if let Some(sol) = point.run().and_then(OcpRun::optimum) {
                last = Some((index, OcpGuess::from_solution(sol, &format!("sweep point {index}"))));
            }
            if let Some(o) = self.observer {
                o.on_point(&point);
            }
            out.push(point);
        }
        out
    }

    /// One point: its problem, then a solve from `guess` or from the problem's own start.
    /// A panic inside the solver is caught and recorded, so the other points go on.
    fn solve_point(&self, values: &[f64], guess: Option<&OcpGuess>) -> PointOutcome {
        let ocp = match apply(self.ocp, self.targets, values) {
            Ok(o) => o,
            Err(e) => return PointOutcome::Error(e),
        };
        let result = catch_unwind(AssertUnwindSafe(|| match guess {
            Some(g) => solve_ocp_from(&ocp, self.settings, self.schedule, g, None),
            None => solve_ocp(&ocp, self.settings, self.schedule, None),
        }));
        match result {
            Ok(Ok(run)) => PointOutcome::Ran(Box::new(run)),
            Ok(Err(e)) => PointOutcome::Error(e.to_string()),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown".into());
                PointOutcome::Error(format!("internal error (a bug; please report it): {what}"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_snake_order_visits_every_point_once_by_neighbour_steps() {
        for sizes in [vec![5], vec![3, 4], vec![2, 3, 3], vec![3, 1, 2]] {
            let order = snake_order(&sizes);
            let total: usize = sizes.iter().product();
            let mut seen = order.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..total).collect::<Vec<_>>(), "{sizes:?}");
            let digits = |mut k: usize| {
                let mut d = vec![0; sizes.len()];
                for i in (0..sizes.len()).rev() {
                    d[i] = k % sizes[i];
                    k /= sizes[i];
                }
                d
            };
            for w in order.windows(2) {
                let (a, b) = (digits(w[0]), digits(w[1]));
                let dist: usize = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).sum();
                assert_eq!(dist, 1, "{sizes:?}: {a:?} -> {b:?}");
            }
        }
    }

    #[test]
    fn axes_parse_ranges_and_lists_and_name_their_errors() {
        let a = SweepAxis::parse("vmax=0.3:0.6:4").unwrap();
        assert_eq!(a.name, "vmax");
        assert_eq!(a.values.len(), 4);
        assert!((a.values[1] - 0.4).abs() < 1e-15 && a.values[3] == 0.6);
        assert_eq!(SweepAxis::parse("k = 1, 2.5,4").unwrap().values, vec![1.0, 2.5, 4.0]);
        for (bad, says) in [
            ("vmax", "no `=`"),
            ("=1,2", "no name"),
            ("k=1:2", "three parts"),
            ("k=1:2:0", "count is 0"),
            ("k=1:2:x", "whole number"),
            ("k=1,two", "`two` is not a number"),
            ("k=1,inf", "not finite"),
        ] {
            let e = SweepAxis::parse(bad).unwrap_err().to_string();
            assert!(e.contains(says) && e.contains(bad), "{bad}: {e}");
        }
    }
}
