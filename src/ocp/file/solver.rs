//! The optional `[solver]` table of an OCP file: per-problem defaults of the solver
//! settings (docs/problem-format.md, "`[solver]`"). The problem stays separate from the
//! settings: [`SolverOptions`] is returned next to the [`crate::ocp::Ocp`], and a caller
//! (the command line) lets its own options win over the file's ([`SolverOptions::or`]).
//!
//! Plain data: this module names no settings type. The values are checked on plain
//! numbers against [`SolverLimits`], whose values ([`SolverLimits::SETTINGS`]) and the
//! functions that set the options in the BVP and step settings (`SolverOptions::apply_bvp`,
//! `apply_steps`) are defined beside the settings, in `indirect::pipeline`.

use std::ops::Range;

use toml::Spanned;

use super::raw::{Formula, RawSolver};
use super::reader::Reader;
use crate::ocp::diagnostic::Diagnostic;

/// The keys of `[solver]`, in the order of the documentation.
pub const SOLVER_KEYS: [&str; 11] = [
    "tol",
    "bc_tol",
    "max_nodes",
    "max_newton_iterations",
    "max_newton_failures",
    "jump_width",
    "initial_step",
    "min_step",
    "max_step",
    "max_steps",
    "scop_tol",
];

/// Solver options of a problem file (or of the command line); `None` = not given, the
/// setting keeps its default (or the value of a lower-precedence source).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolverOptions {
    /// BVP residual tolerance, `bvp::BvpSettings::tol` (indirect default 1e-6).
    pub tol: Option<f64>,
    /// BVP boundary-condition tolerance, `bvp::BvpSettings::bc_tol` (default: `tol`).
    pub bc_tol: Option<f64>,
    /// `bvp::BvpSettings::max_nodes` (indirect default 100000).
    pub max_nodes: Option<usize>,
    /// `bvp::BvpSettings::max_newton_iterations` (indirect default 20).
    pub max_newton_iterations: Option<usize>,
    /// `bvp::BvpSettings::max_newton_failures`: meshes on which Newton may fail before a
    /// BVP solve gives up (indirect default 10).
    pub max_newton_failures: Option<usize>,
    /// `bvp::BvpSettings::jump_width`: intervals narrower than `jump_width * tol * (b - a)`
    /// count as resolved, where the right-hand side may jump (default 1e-3; 0 turns it off).
    pub jump_width: Option<f64>,
    /// `homotopy::StepSettings::initial_step` (fraction of the stage, default 0.2).
    pub initial_step: Option<f64>,
    /// `homotopy::StepSettings::min_step` (default 1/8192).
    pub min_step: Option<f64>,
    /// `homotopy::StepSettings::max_step` (default 1).
    pub max_step: Option<f64>,
    /// `homotopy::StepSettings::max_steps` (default 400).
    pub max_steps: Option<usize>,
    /// SCOP feasibility tolerance on `max g` (`method = "scop"` constraints; default 1e-3).
    pub scop_tol: Option<f64>,
}

/// Default SCOP feasibility tolerance of the command line (`--scop-tol`), `max g <= 1e-3`.
pub const DEFAULT_SCOP_TOL: f64 = 1e-3;

/// What [`SolverOptions::problems`] checks the options against, as plain numbers: the
/// settings' values (`SolverLimits::SETTINGS`, defined beside the settings in
/// `indirect::pipeline`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverLimits {
    /// Smallest valid `max_nodes`: the nodes of the first solve from the zero guess.
    pub min_nodes: usize,
    /// `min_step` where an option gives none.
    pub default_min_step: f64,
    /// `max_step` where an option gives none.
    pub default_max_step: f64,
}

impl SolverOptions {
    /// Each option of `self`, or of `fallback` where `self` has none (`flags.or(&file)`:
    /// the flags win, key by key).
    #[must_use]
    pub fn or(&self, fallback: &SolverOptions) -> SolverOptions {
        SolverOptions {
            tol: self.tol.or(fallback.tol),
            bc_tol: self.bc_tol.or(fallback.bc_tol),
            max_nodes: self.max_nodes.or(fallback.max_nodes),
            max_newton_iterations: self.max_newton_iterations.or(fallback.max_newton_iterations),
            max_newton_failures: self.max_newton_failures.or(fallback.max_newton_failures),
            jump_width: self.jump_width.or(fallback.jump_width),
            initial_step: self.initial_step.or(fallback.initial_step),
            min_step: self.min_step.or(fallback.min_step),
            max_step: self.max_step.or(fallback.max_step),
            max_steps: self.max_steps.or(fallback.max_steps),
            scop_tol: self.scop_tol.or(fallback.scop_tol),
        }
    }

    /// The SCOP tolerance, [`DEFAULT_SCOP_TOL`] if not given.
    #[must_use]
    pub fn scop_tol_or_default(&self) -> f64 {
        self.scop_tol.unwrap_or(DEFAULT_SCOP_TOL)
    }

    /// Every invalid option as `(key, reason)`: `tol` in (0, 1) (a relative residual);
    /// `bc_tol`, `scop_tol` > 0; `jump_width` finite and >= 0; `max_nodes >= limits.min_nodes` (the first solve's mesh);
    /// `max_newton_iterations`, `max_steps >= 1`; steps in (0, 1] (fractions of a stage)
    /// and `min_step <= max_step`, a missing one taking its default from `limits`
    /// (`initial_step` outside `[min_step, max_step]` is clamped, as by the step control).
    #[must_use]
    pub fn problems(&self, limits: &SolverLimits) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if let Some(v) = self.tol {
            if !(positive(v) && v < 1.0) {
                out.push(("tol", format!("`tol` must be in (0, 1) (a relative residual), got {v}")));
            }
        }
        for (key, v) in [("bc_tol", self.bc_tol), ("scop_tol", self.scop_tol)] {
            if let Some(v) = v.filter(|v| !positive(*v)) {
                out.push((key, format!("`{key}` must be finite and > 0, got {v}")));
            }
        }
        if let Some(v) = self.jump_width.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            out.push(("jump_width", format!("`jump_width` must be finite and >= 0 (a multiple of tol (b - a)), got {v}")));
        }
        let min_nodes = limits.min_nodes;
        if let Some(n) = self.max_nodes.filter(|n| *n < min_nodes) {
            out.push((
                "max_nodes",
                format!("`max_nodes` must be at least {min_nodes} (the nodes of the first solve from the zero guess), got {n}"),
            ));
        }
        for (key, v) in [
            ("max_newton_iterations", self.max_newton_iterations),
            ("max_newton_failures", self.max_newton_failures),
            ("max_steps", self.max_steps),
        ] {
            if v == Some(0) {
                out.push((key, format!("`{key}` must be at least 1")));
            }
        }
        let mut steps_ok = true;
        for (key, v) in [("initial_step", self.initial_step), ("min_step", self.min_step), ("max_step", self.max_step)] {
            if let Some(v) = v.filter(|v| !(positive(*v) && *v <= 1.0)) {
                out.push((key, format!("`{key}` must be in (0, 1] (a fraction of the stage), got {v}")));
                steps_ok = false;
            }
        }
        let (min, max) = (self.min_step.unwrap_or(limits.default_min_step), self.max_step.unwrap_or(limits.default_max_step));
        if steps_ok && min > max {
            let key = if self.max_step.is_some() { "max_step" } else { "min_step" };
            let (min_src, max_src) = (if self.min_step.is_some() { "" } else { " (default)" }, if self.max_step.is_some() { "" } else { " (default)" });
            out.push((key, format!("`min_step` = {min}{min_src} is larger than `max_step` = {max}{max_src}")));
        }
        out
    }
}

/// Reads `[solver]` (key types are checked by serde); errors go to `r.diags`.
pub(crate) fn convert(r: &mut Reader<'_>, raw: &Option<Spanned<RawSolver>>) -> SolverOptions {
    let Some(raw) = raw else { return SolverOptions::default() };
    let s = raw.get_ref();
    let mut spans: Vec<(&'static str, Range<usize>)> = Vec::new();
    let mut real = |r: &mut Reader<'_>, key: &'static str, f: &Option<Spanned<Formula>>| {
        let f = f.as_ref()?;
        spans.push((key, f.span()));
        r.number(f, &format!("`{key}` of [solver]"))
    };
    let tol = real(r, "tol", &s.tol);
    let bc_tol = real(r, "bc_tol", &s.bc_tol);
    let initial_step = real(r, "initial_step", &s.initial_step);
    let min_step = real(r, "min_step", &s.min_step);
    let max_step = real(r, "max_step", &s.max_step);
    let scop_tol = real(r, "scop_tol", &s.scop_tol);
    let jump_width = real(r, "jump_width", &s.jump_width);
    let mut count = |r: &mut Reader<'_>, key: &'static str, v: &Option<Spanned<i64>>| {
        let v = v.as_ref()?;
        spans.push((key, v.span()));
        match usize::try_from(*v.get_ref()) {
            Ok(n) => Some(n),
            Err(_) => {
                r.error(Diagnostic::new(format!("`{key}` of [solver] must be a count >= 0, got {}", v.get_ref())).at(v.span(), "negative"));
                None
            }
        }
    };
    let max_nodes = count(r, "max_nodes", &s.max_nodes);
    let max_newton_iterations = count(r, "max_newton_iterations", &s.max_newton_iterations);
    let max_newton_failures = count(r, "max_newton_failures", &s.max_newton_failures);
    let max_steps = count(r, "max_steps", &s.max_steps);
    let opts = SolverOptions {
        tol,
        bc_tol,
        max_nodes,
        max_newton_iterations,
        max_newton_failures,
        jump_width,
        initial_step,
        min_step,
        max_step,
        max_steps,
        scop_tol,
    };
    for (key, reason) in opts.problems(&SolverLimits::SETTINGS) {
        let span = spans.iter().find(|(k, _)| *k == key).map_or_else(|| raw.span(), |(_, s)| s.clone());
        r.error(Diagnostic::new(format!("invalid [solver] option: {reason}")).at(span, "invalid value").note("see docs/problem-format.md, `[solver]`"));
    }
    opts
}
