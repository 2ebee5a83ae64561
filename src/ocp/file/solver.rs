//! The optional `[solver]` table of an OCP file and the command-line solver flags: both fill
//! one [`SettingsOverlay`] (docs/problem-format.md, "`[solver]`"). The problem stays separate
//! from the settings: the overlay is returned next to the [`crate::ocp::Ocp`], and a caller
//! lays it over the default settings (`indirect::SolveSettings::overlaid`, flags over the
//! file by [`SettingsOverlay::or`]).
//!
//! Every knob is declared once, in [`solver_knobs!`](crate::solver_knobs): its key, type,
//! doc line and the settings field(s) it sets. From that list this module generates the
//! overlay, its key list and the file's table reader; `indirect::settings` generates the
//! function that applies the overlay; the command line generates its flags. This module
//! names no settings type (the targets in the list are only tokens here), so `ocp` depends
//! on neither `indirect` nor `homotopy`; the values are checked where the settings are known
//! (`indirect::SolveSettings::validate`), through the `check` that a reader is given, and
//! the problems are located at their keys.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::raw::Formula;
use super::reader::Reader;
use crate::ocp::diagnostic::Diagnostic;

/// The solver knobs, the one declaration behind the `[solver]` table, the command-line
/// flags (`--tol`, ... : the key with `-` for `_`) and the overlay: per knob its doc line,
/// `key: type => field(s) of indirect::SolveSettings it sets` (in this order: a later key
/// wins over an earlier one that sets the same field, so `tol` alone also sets `bc_tol`, as
/// scipy's `bc_tol = tol`). `solver_knobs!(callback)` expands to `callback! { <the list> }`.
/// Adding a knob here adds it to the file format, the flags and [`SettingsOverlay`]; its
/// range check goes to `indirect::SolveSettings::validate` and its doc line to
/// docs/problem-format.md.
#[doc(hidden)]
#[macro_export]
macro_rules! solver_knobs {
    ($callback:ident) => {
        $callback! {
            /// BVP residual tolerance: the relative rms residual of the collocation's continuous extension
            /// (also sets `bc_tol` where that is not given).
            tol: f64 => bvp.tol, bvp.bc_tol;
            /// BVP boundary-condition tolerance (max-abs residual).
            bc_tol: f64 => bvp.bc_tol;
            /// Maximal BVP mesh nodes.
            max_nodes: usize => bvp.max_nodes;
            /// Maximal Newton iterations per BVP mesh.
            max_newton_iterations: usize => bvp.max_newton_iterations;
            /// Meshes on which Newton may fail before a BVP solve gives up.
            max_newton_failures: usize => bvp.max_newton_failures;
            /// Intervals narrower than this times tol (b - a) count as resolved (jumps of the
            /// right-hand side); 0 turns it off.
            jump_width: f64 => bvp.jump_width;
            /// First homotopy step, as a fraction of a stage.
            initial_step: f64 => steps.initial_step;
            /// Smallest homotopy step (fraction of a stage) before a stage gives up.
            min_step: f64 => steps.min_step;
            /// Largest homotopy step (fraction of a stage).
            max_step: f64 => steps.max_step;
            /// Attempted homotopy steps per stage before giving up.
            max_steps: usize => steps.max_steps;
            /// BVP tolerance of the homotopy steps in c before a stage's last (which is solved at
            /// it, then at tol), where looser than tol.
            path_tol: f64 => steps.path_tol;
            /// SCOP feasibility tolerance on max g (state constraints with method = "scop").
            scop_tol: f64 => scop.tol;
        }
    };
}

/// A value type of a knob: how the file writes it.
pub(crate) trait KnobValue: Sized {
    /// The TOML shape of the value.
    type Raw;
    /// The value of `v` (the knob `key`), or `None` after an error in `r`.
    fn read(r: &mut Reader<'_>, key: &'static str, v: &Spanned<Self::Raw>) -> Option<Self>;
}

/// A real knob: a number or a formula of the file's constants.
impl KnobValue for f64 {
    type Raw = Formula;
    fn read(r: &mut Reader<'_>, key: &'static str, v: &Spanned<Formula>) -> Option<f64> {
        r.number(v, &format!("`{key}` of [solver]"))
    }
}

/// A count knob: a TOML integer >= 0.
impl KnobValue for usize {
    type Raw = i64;
    fn read(r: &mut Reader<'_>, key: &'static str, v: &Spanned<i64>) -> Option<usize> {
        match usize::try_from(*v.get_ref()) {
            Ok(n) => Some(n),
            Err(_) => {
                r.error(Diagnostic::new(format!("`{key}` of [solver] must be a count >= 0, got {}", v.get_ref())).at(v.span(), "negative"));
                None
            }
        }
    }
}

/// Generates [`SettingsOverlay`], its key list and the file's raw table from the knob list.
macro_rules! overlay_items {
    ($( $(#[doc = $doc:literal])* $key:ident : $ty:ty => $($t0:ident $(. $tn:ident)*),+ ; )*) => {
        /// Solver settings given by a problem file's `[solver]` table or by command-line flags,
        /// each `None` where not given: the setting keeps its default (or the value of a
        /// lower-precedence source). One field per knob of [`solver_knobs!`](crate::solver_knobs).
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct SettingsOverlay {
            $( $(#[doc = $doc])* pub $key: Option<$ty>, )*
        }

        impl SettingsOverlay {
            /// The keys, in the order of the declaration (and of the documentation).
            pub const KEYS: &'static [&'static str] = &[$(stringify!($key)),*];

            /// Each value of `self`, or of `fallback` where `self` has none (`flags.or(&file)`:
            /// the flags win, key by key).
            #[must_use]
            pub fn or(&self, fallback: &SettingsOverlay) -> SettingsOverlay {
                SettingsOverlay { $( $key: self.$key.or(fallback.$key), )* }
            }

            /// The keys that are given, in declaration order.
            #[must_use]
            pub fn given(&self) -> Vec<&'static str> {
                let mut out = Vec::new();
                $( if self.$key.is_some() { out.push(stringify!($key)); } )*
                out
            }
        }

        /// The `[solver]` table of an OCP file as written (checked in [`convert`]).
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub(crate) struct RawSolver {
            $( $key: Option<Spanned<<$ty as KnobValue>::Raw>>, )*
        }

        /// The values of `raw` (errors go to `r`), and the span of each key's value.
        fn read_knobs(r: &mut Reader<'_>, raw: &RawSolver) -> (SettingsOverlay, Vec<(&'static str, Range<usize>)>) {
            let mut spans = Vec::new();
            let overlay = SettingsOverlay {
                $( $key: raw.$key.as_ref().and_then(|v| {
                    spans.push((stringify!($key), v.span()));
                    <$ty as KnobValue>::read(r, stringify!($key), v)
                }), )*
            };
            (overlay, spans)
        }
    };
}

solver_knobs!(overlay_items);

/// One invalid setting: the settings it concerns (knob keys such as `min_step`, or field
/// paths such as `bvp.armijo_sigma`; the first is the one to blame) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingProblem {
    /// The settings concerned; a located error points at the first one the source gives.
    pub keys: Vec<&'static str>,
    /// The reason, naming the settings and their values.
    pub message: String,
}

/// Invalid solver settings: every problem found, in the order of the knob list.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.problems.iter().map(|p| p.message.as_str()).collect::<Vec<_>>().join("; "))]
pub struct SettingsError {
    /// The problems, at least one.
    pub problems: Vec<SettingProblem>,
}

/// The check a reader runs on the `[solver]` values: `Err` lists the invalid ones (in the
/// library: `indirect::SolveSettings::check_overlay`, the defaults overlaid and validated).
pub type OverlayCheck<'a> = &'a dyn Fn(&SettingsOverlay) -> Result<(), SettingsError>;

/// Reads `[solver]` (key types are checked by serde) and runs `check` on the values; errors
/// go to `r.diags`, each at the value of the key it blames.
pub(crate) fn convert(r: &mut Reader<'_>, raw: &Option<Spanned<RawSolver>>, check: Option<OverlayCheck<'_>>) -> SettingsOverlay {
    let Some(raw) = raw else { return SettingsOverlay::default() };
    let (overlay, spans) = read_knobs(r, raw.get_ref());
    let Some(Err(e)) = check.map(|c| c(&overlay)) else { return overlay };
    for p in e.problems {
        let given = |k: &&str| spans.iter().find(|(s, _)| s == k).map(|(_, span)| span.clone());
        let span = p.keys.iter().find_map(&given).unwrap_or_else(|| raw.span());
        let mut d = Diagnostic::new(format!("invalid [solver] option: {}", p.message)).at(span, "invalid value");
        for k in p.keys.iter().filter(|k| given(k).is_none() && SettingsOverlay::KEYS.contains(k)) {
            d = d.note(format!("`{k}` is not in the table: its value is the default"));
        }
        r.error(d.note("see docs/problem-format.md, `[solver]`"));
    }
    overlay
}
