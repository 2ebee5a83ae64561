//! [`SolveSettings`]: every setting of a solve in one tree, validated in one place
//! ([`SolveSettings::validate`]), and the typed choice of the continuation schedule
//! ([`ScheduleChoice`]).
//!
//! It lives in `indirect` because that is the lowest layer that knows all its parts: the
//! BVP solver's ([`crate::bvp`]), the continuation's ([`crate::homotopy`]) and the indirect
//! method's own (chain, control law, SCOP). The partial overlay that a problem file's
//! `[solver]` table and the command-line flags fill, [`SettingsOverlay`], is plain data of
//! the layer below (`ocp`); [`SolveSettings::overlaid`] lays it over the settings, generated
//! from the one knob list [`crate::solver_knobs!`].

use super::conditions::MultiplierHomotopy;
use super::pipeline::ZERO_GUESS_NODES;
use super::law::LawSettings;
use super::scop::ScopSettings;
use super::steps::ChainOptions;
use crate::bvp::{BvpSettings, BvpSetupError};
use crate::homotopy::StepSettings;
use crate::ocp::{SettingProblem, SettingsError, SettingsOverlay};

/// Newton iterations per mesh in the default BVP settings. The control law is only
/// piecewise smooth (active-set switches), so Newton is damped more than on smooth BVPs:
/// examples/one_link.toml at c = 0 from a zero guess needs 20 (10, the BVP default, fails).
pub const DEFAULT_MAX_NEWTON_ITERATIONS: usize = 20;

/// Meshes on which Newton may fail before a BVP solve gives up, in the default BVP settings
/// (the BVP default is 3). Where the control law's multipliers jump (a change of active set
/// at a degenerate point, e.g. a state constraint's FDA row entered with both torques at
/// their bounds) the collocation equations are discontinuous in the unknowns until the
/// interval holding the jump is narrower than the jump floor (`BvpSettings::jump_width`),
/// which takes several refinements from a failed iterate. Measured on
/// examples/two_link_tocp_b_constrained.toml at c = 0.97065 and 0.9708 (from c = 0.9706):
/// NotConverged with 3, Converged with 10.
pub const DEFAULT_MAX_NEWTON_FAILURES: usize = 10;

/// BVP residual tolerance (and `bc_tol`) of the default settings, tighter than the BVP
/// solver's own default 1e-3 (scipy's).
pub const DEFAULT_TOL: f64 = 1e-6;

/// Maximal mesh nodes of the default settings, above the BVP solver's own default 1000
/// (scipy's).
pub const DEFAULT_MAX_NODES: usize = 100_000;

/// Every setting of a solve of an optimal control problem (the problem is separate).
/// `SolveSettings::default()` is what `pontryagin solve` runs without `[solver]` or flags:
/// BVP `tol = bc_tol = 1e-6` ([`DEFAULT_TOL`]), `max_nodes = 100000`
/// ([`DEFAULT_MAX_NODES`]), `max_newton_iterations = DEFAULT_MAX_NEWTON_ITERATIONS`,
/// `max_newton_failures = DEFAULT_MAX_NEWTON_FAILURES`, the other BVP settings at
/// [`BvpSettings::default`]; [`LawSettings::default`], [`ChainOptions::default`], no
/// multiplier homotopy, [`StepSettings::default`], [`ScopSettings::default`], a fine grid of
/// 8 sub-intervals and an active tolerance of 1e-6.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveSettings {
    /// The BVP solver (collocation, Newton, mesh control).
    pub bvp: BvpSettings,
    /// The pointwise control law.
    pub law: LawSettings,
    /// The chain of model steps 1-4 (e.g. a cost state).
    pub chain: ChainOptions,
    /// The homotopy factor on the multiplier terms of the costate equations.
    pub multiplier_homotopy: MultiplierHomotopy,
    /// The continuation's step control (the `Automatic` stages of a schedule).
    pub steps: StepSettings,
    /// The SCOP loop (problems with `method = "scop"` state constraints).
    pub scop: ScopSettings,
    /// Sub-intervals per mesh interval of the fine grid on which the cost is integrated
    /// (composite Simpson) and the constraints are checked. Default 8 (even).
    pub fine_grid_per_interval: usize,
    /// A constraint counts as active on the fine grid where its row is in the control law's
    /// active set; a state constraint also where `g >= -active_tol`. Default 1e-6.
    pub active_tol: f64,
}

impl Default for SolveSettings {
    fn default() -> Self {
        SolveSettings {
            bvp: BvpSettings::default()
                .with_tol(DEFAULT_TOL)
                .with_max_nodes(DEFAULT_MAX_NODES)
                .with_max_newton_iterations(DEFAULT_MAX_NEWTON_ITERATIONS)
                .with_max_newton_failures(DEFAULT_MAX_NEWTON_FAILURES),
            law: LawSettings::default(),
            chain: ChainOptions::default(),
            multiplier_homotopy: MultiplierHomotopy::None,
            steps: StepSettings::default(),
            scop: ScopSettings::default(),
            fine_grid_per_interval: 8,
            active_tol: 1e-6,
        }
    }
}

/// Generates [`SolveSettings::apply`] from the knob list.
macro_rules! apply_items {
    ($( $(#[doc = $doc:literal])* $key:ident : $ty:ty => $($t0:ident $(. $tn:ident)*),+ ; )*) => {
        impl SolveSettings {
            /// Sets every value that `overlay` gives, in the order of the knob list (so
            /// `tol` alone also sets `bc_tol`); nothing is checked here (see
            /// [`SolveSettings::validate`]).
            pub fn apply(&mut self, overlay: &SettingsOverlay) {
                $(
                    if let Some(v) = overlay.$key {
                        $( self.$t0 $(. $tn)* = v; )+
                    }
                )*
            }
        }
    };
}

crate::solver_knobs!(apply_items);

/// Generates [`SolveSettings::knob_values`] from the knob list.
macro_rules! knob_value_items {
    ($( $(#[doc = $doc:literal])* $key:ident : $ty:ty => $t0:ident $(. $tn:ident)* $(, $($u0:ident $(. $un:ident)*),+)? ; )*) => {
        impl SolveSettings {
            /// The value of every knob (the first field each one sets): the overlay that
            /// [`SolveSettings::apply`] would take to reproduce these knobs.
            #[must_use]
            pub fn knob_values(&self) -> SettingsOverlay {
                SettingsOverlay { $( $key: Some(self.$t0 $(. $tn)*), )* }
            }
        }
    };
}

crate::solver_knobs!(knob_value_items);

impl SolveSettings {
    /// `self` with `overlay` applied ([`SolveSettings::apply`]).
    #[must_use]
    pub fn overlaid(mut self, overlay: &SettingsOverlay) -> Self {
        self.apply(overlay);
        self
    }

    /// The default settings with `overlay` applied, validated: the check a problem file's
    /// `[solver]` table gets (`problem_file::read_problem_file_with_solver`).
    ///
    /// # Errors
    /// [`SettingsError`] as [`SolveSettings::validate`].
    pub fn check_overlay(overlay: &SettingsOverlay) -> Result<(), SettingsError> {
        SolveSettings::default().overlaid(overlay).validate()
    }

    /// Checks every setting and lists every problem (in the order of the knob list, then
    /// the BVP solver's own checks of its other settings): `tol` in (0, 1) (a relative
    /// residual); `bc_tol`, `scop.tol` finite and > 0; `max_nodes >= ZERO_GUESS_NODES` (the
    /// first solve's mesh); `max_newton_iterations`, `max_newton_failures`, `max_steps >= 1`;
    /// `jump_width` finite and >= 0; the steps in (0, 1] (fractions of a stage) and
    /// `min_step <= max_step` (`initial_step` outside `[min_step, max_step]` is clamped by
    /// the step control); then [`BvpSettings::validate`].
    ///
    /// # Errors
    /// [`SettingsError`] with every problem found.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let mut out = self.knob_problems();
        if out.is_empty() {
            if let Err(BvpSetupError::InvalidSetting { name, value, reason }) = self.bvp.validate() {
                out.push(SettingProblem { keys: vec![name], message: format!("`bvp.{name}` {reason}, got {value}") });
            }
        }
        if out.is_empty() {
            Ok(())
        } else {
            Err(SettingsError { problems: out })
        }
    }

    /// The problems of the knobs' values (see [`SolveSettings::validate`]).
    fn knob_problems(&self) -> Vec<SettingProblem> {
        let mut out = Vec::new();
        let mut bad = |keys: &[&'static str], message: String| out.push(SettingProblem { keys: keys.to_vec(), message });
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let b = &self.bvp;
        let tol_ok = positive(b.tol) && b.tol < 1.0;
        if !tol_ok {
            bad(&["tol"], format!("`tol` must be in (0, 1) (a relative residual), got {}", b.tol));
        }
        // A bc_tol equal to a bad tol is that tol's problem (`tol` alone sets both).
        if !positive(b.bc_tol) && (tol_ok || b.bc_tol.to_bits() != b.tol.to_bits()) {
            bad(&["bc_tol", "tol"], format!("`bc_tol` must be finite and > 0, got {}", b.bc_tol));
        }
        if b.max_nodes < ZERO_GUESS_NODES {
            bad(
                &["max_nodes"],
                format!(
                    "`max_nodes` must be at least {ZERO_GUESS_NODES} (the nodes of the first solve from the zero guess), got {}",
                    b.max_nodes
                ),
            );
        }
        for (key, v) in [("max_newton_iterations", b.max_newton_iterations), ("max_newton_failures", b.max_newton_failures)] {
            if v == 0 {
                bad(&[key], format!("`{key}` must be at least 1"));
            }
        }
        if !(b.jump_width.is_finite() && b.jump_width >= 0.0) {
            bad(&["jump_width"], format!("`jump_width` must be finite and >= 0 (a multiple of tol (b - a)), got {}", b.jump_width));
        }
        let s = &self.steps;
        let mut steps_ok = true;
        for (key, v) in [("initial_step", s.initial_step), ("min_step", s.min_step), ("max_step", s.max_step)] {
            if !(positive(v) && v <= 1.0) {
                bad(&[key], format!("`{key}` must be in (0, 1] (a fraction of the stage), got {v}"));
                steps_ok = false;
            }
        }
        if steps_ok && s.min_step > s.max_step {
            bad(&["max_step", "min_step"], format!("`min_step` = {} is larger than `max_step` = {}", s.min_step, s.max_step));
        }
        if s.max_steps == 0 {
            bad(&["max_steps"], "`max_steps` must be at least 1".to_owned());
        }
        if !(positive(s.path_tol) && s.path_tol < 1.0) {
            bad(&["path_tol"], format!("`path_tol` must be in (0, 1) (a BVP tolerance; a value <= tol solves every step at tol), got {}", s.path_tol));
        }
        if !positive(self.scop.tol) {
            bad(&["scop_tol"], format!("`scop_tol` must be finite and > 0, got {}", self.scop.tol));
        }
        out
    }
}

/// Which continuation schedule a solve runs.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum ScheduleChoice {
    /// The problem's first declared schedule; with none declared, [`solve_ocp`] runs
    /// [`default_schedule`] (`c: 0 -> 1`, automatic steps) when the problem has homotopy
    /// parts (an auxiliary problem or a multiplier scale) and one solve at `c = 1`
    /// otherwise. `pontryagin solve` without `--schedule`.
    ///
    /// [`solve_ocp`]: super::solve_ocp
    /// [`default_schedule`]: super::pipeline::default_schedule
    #[default]
    ProblemDefault,
    /// The schedule of that name (an error if the problem declares none of that name);
    /// `pontryagin solve --schedule NAME`.
    Named(String),
    /// One solve at `c = 1` from the zero guess, whatever the problem declares.
    SingleSolve,
}

impl ScheduleChoice {
    /// [`ScheduleChoice::Named`] from a name.
    #[must_use]
    pub fn named(name: impl Into<String>) -> Self {
        ScheduleChoice::Named(name.into())
    }

    /// `--schedule NAME` of the command line: `Some(name)` names it, `None` is the
    /// problem's default.
    #[must_use]
    pub fn from_flag(name: Option<&str>) -> Self {
        name.map_or(ScheduleChoice::ProblemDefault, ScheduleChoice::named)
    }
}
