//! [`Ocp::validate`]: every check that does not need a file position. The file reader
//! attaches positions through [`Item`].

use std::collections::HashMap;

use super::error::{Item, ModelError, ModelErrorKind, ModelErrors, Place, SymbolKind};
use super::model::*;
use super::suggest::suggest;
use super::visit::ExprRole;
use crate::expr::{Expr, Node};

/// Largest `g`, relative to `1 +` the sum of the magnitudes of its additive terms, that
/// still counts as on a state constraint `g <= 0` at a fixed end: far above the rounding of
/// `g` (`x^2 + y^2 - R^2` on a circle of radius 1e4 gives 1.5e-8 absolute); a violation
/// this small is left to the solver.
pub const END_VIOLATION_SLACK: f64 = 1e-6;

/// `sum |t_j|` over the additive terms `t_j` of `e` (through `+`, `-` and negation), each
/// evaluated with `lookup`; `None` if one cannot be.
fn additive_scale(e: &Expr, lookup: &dyn Fn(&str) -> Option<f64>) -> Option<f64> {
    match e.node() {
        Node::Add(a, b) | Node::Sub(a, b) => Some(additive_scale(a, lookup)? + additive_scale(b, lookup)?),
        Node::Neg(a) => additive_scale(a, lookup),
        _ => e.eval(lookup).ok().map(f64::abs),
    }
}

/// Function names of the expression language; reserved as variable names.
pub const FUNCTION_NAMES: &[&str] = &[
    "sqrt", "exp", "ln", "log", "sin", "cos", "tan", "atan", "atan2", "sinh", "cosh", "tanh",
    "abs", "min", "max", "sat", "smooth_step", "sign", "select", "asin", "acos", "pow",
];

/// Names with a fixed meaning, and that meaning.
pub fn reserved_meaning(name: &str) -> Option<&'static str> {
    match name {
        TIME => Some("time"),
        HOMOTOPY => Some("the homotopy parameter"),
        INITIAL_TIME => Some("the initial time"),
        FINAL_TIME => Some("the final time"),
        "pi" => Some("the number pi"),
        "inf" | "nan" => Some("a number in formulas"),
        _ if FUNCTION_NAMES.contains(&name) => Some("a function name"),
        _ => None,
    }
}

/// Whether `name` is an identifier of the expression language: `[A-Za-z_][A-Za-z0-9_]*`.
#[must_use]
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && chars.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// The declared symbols of a model with their kinds (first declaration wins).
pub(crate) struct SymbolTable {
    pub kinds: HashMap<String, SymbolKind>,
    /// For `x_0`/`x_f`: the state it belongs to.
    pub boundary_of: HashMap<String, String>,
}

impl SymbolTable {
    pub(crate) fn of(ocp: &Ocp) -> Self {
        let mut kinds = HashMap::new();
        for (name, kind) in [
            (TIME, SymbolKind::Time),
            (HOMOTOPY, SymbolKind::Homotopy),
            (INITIAL_TIME, SymbolKind::InitialTime),
            (FINAL_TIME, SymbolKind::FinalTime),
        ] {
            kinds.insert(name.to_string(), kind);
        }
        let mut boundary_of = HashMap::new();
        for (name, kind) in declarations(ocp) {
            kinds.entry(name.to_string()).or_insert(kind);
        }
        for s in &ocp.states {
            for (n, kind) in [
                (initial_symbol_name(&s.name), SymbolKind::InitialValue),
                (final_symbol_name(&s.name), SymbolKind::FinalValue),
            ] {
                kinds.entry(n.clone()).or_insert(kind);
                boundary_of.insert(n, s.name.clone());
            }
        }
        SymbolTable { kinds, boundary_of }
    }

    /// Names a user could have meant (declared names and the built-in symbols).
    fn candidates(&self) -> impl Iterator<Item = &str> {
        self.kinds.keys().map(String::as_str)
    }
}

/// Every declaration in order: (name, kind).
fn declarations(ocp: &Ocp) -> Vec<(&str, SymbolKind)> {
    let mut out = Vec::new();
    out.extend(ocp.constants.iter().map(|k| (k.name.as_str(), SymbolKind::Constant)));
    out.extend(ocp.states.iter().map(|k| (k.name.as_str(), SymbolKind::State)));
    out.extend(ocp.controls.iter().map(|k| (k.name.as_str(), SymbolKind::Control)));
    out.extend(ocp.parameters.iter().map(|k| (k.name.as_str(), SymbolKind::Parameter)));
    out
}

fn decl_item(kind: SymbolKind, index: usize) -> Item {
    match kind {
        SymbolKind::Constant => Item::Constant(index),
        SymbolKind::State => Item::State(index),
        SymbolKind::Control => Item::Control(index),
        _ => Item::Parameter(index),
    }
}

/// Collects errors while checking.
pub(crate) struct Checker<'a> {
    pub ocp: &'a Ocp,
    pub table: SymbolTable,
    pub errors: Vec<ModelError>,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(ocp: &'a Ocp) -> Self {
        Checker {
            ocp,
            table: SymbolTable::of(ocp),
            errors: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, kind: ModelErrorKind, item: Item, context: impl Into<String>) {
        self.errors.push(ModelError {
            kind,
            item,
            context: context.into(),
        });
    }

    /// Checks that `e` uses only symbols allowed at `place`.
    pub(crate) fn symbols(&mut self, e: &Expr, place: Place, item: &Item, context: &str) {
        for name in e.free_symbols() {
            match self.table.kinds.get(&name) {
                None => {
                    let suggestion = suggest(&name, self.table.candidates());
                    self.push(
                        ModelErrorKind::UnknownSymbol { name, suggestion },
                        item.clone(),
                        context,
                    );
                }
                Some(&kind) if !place.allows(kind) => self.push(
                    ModelErrorKind::SymbolNotAllowed { name, kind, place },
                    item.clone(),
                    context,
                ),
                Some(_) => {}
            }
        }
    }

    /// Checks a value expression (constants and `c`) and returns its value at c = 0 and
    /// c = 1 when it can be evaluated.
    pub(crate) fn value(&mut self, e: &Expr, item: &Item, context: &str) -> Option<[f64; 2]> {
        let before = self.errors.len();
        self.symbols(e, Place::Value, item, context);
        if self.errors.len() > before {
            return None;
        }
        let mut out = [0.0; 2];
        for (k, c) in [0.0, 1.0].into_iter().enumerate() {
            match self.ocp.eval_value(e, c) {
                Ok(v) if v.is_finite() => out[k] = v,
                Ok(v) => {
                    self.push(
                        ModelErrorKind::NotFinite {
                            what: format!("the value `{e}`"),
                            value: v,
                        },
                        item.clone(),
                        context,
                    );
                    return None;
                }
                Err(err) => {
                    self.push(
                        ModelErrorKind::EvalFailed {
                            what: format!("`{e}`"),
                            message: err.to_string(),
                        },
                        item.clone(),
                        context,
                    );
                    return None;
                }
            }
        }
        Some(out)
    }

    fn positive(&mut self, e: &Expr, what: &str, item: &Item, context: &str) {
        if let Some(v) = self.value(e, item, context) {
            if v[1] <= 0.0 {
                self.push(
                    ModelErrorKind::InvalidValue {
                        what: what.to_string(),
                        value: v[1],
                        requirement: "must be > 0".into(),
                    },
                    item.clone(),
                    context,
                );
            }
        }
    }

    /// `e` is a value (constants and `c`) that is `>= 0` at `c = 0` and at `c = 1`.
    fn non_negative(&mut self, e: &Expr, what: &str, item: &Item, context: &str) {
        if let Some(v) = self.value(e, item, context) {
            if let Some(&bad) = v.iter().find(|&&x| x < 0.0) {
                self.push(
                    ModelErrorKind::InvalidValue {
                        what: what.to_string(),
                        value: bad,
                        requirement: "must be >= 0".into(),
                    },
                    item.clone(),
                    context,
                );
            }
        }
    }

    /// Every part of `e` that depends on constants and `c` only (e.g. `ln(0)`, `sqrt(k)`
    /// with `k = -0.16`) is finite in the real problem (`c = 1`): such a part is the same
    /// NaN or infinity at every point, so the solver could only fail on it, or drop it.
    /// (At other `c` a part may be undefined where the schedule never goes.)
    fn constant_parts_finite(&mut self, e: &Expr, item: &Item, context: &str) {
        let value_only = |k: Option<&SymbolKind>| matches!(k, Some(SymbolKind::Constant | SymbolKind::Homotopy));
        let mut constant: HashMap<Expr, bool> = HashMap::new();
        for sub in e.postorder() {
            let is_const = match sub.node() {
                Node::Const(_) => true,
                Node::Sym(name) => value_only(self.table.kinds.get(name.as_ref())),
                n => n.children().iter().all(|c| constant[*c]),
            };
            constant.insert(sub.clone(), is_const);
        }
        for sub in e.postorder() {
            if !constant[&sub] {
                continue;
            }
            if let Ok(v) = self.ocp.eval_value(&sub, 1.0) {
                if !v.is_finite() {
                    let what = if sub == *e { format!("`{e}`") } else { format!("`{sub}` in `{e}`") };
                    self.push(ModelErrorKind::NotFinite { what, value: v }, item.clone(), context);
                    return;
                }
            }
        }
    }

    fn finite(&mut self, v: f64, what: &str, item: Item, context: &str) {
        if !v.is_finite() {
            self.push(
                ModelErrorKind::NotFinite {
                    what: what.to_string(),
                    value: v,
                },
                item,
                context,
            );
        }
    }

    fn names(&mut self) {
        let ocp = self.ocp;
        let decls = declarations(ocp);
        let mut first: HashMap<&str, SymbolKind> = HashMap::new();
        let mut counters: HashMap<SymbolKind, usize> = HashMap::new();
        for (name, kind) in decls {
            let idx = counters.entry(kind).or_insert(0);
            let item = decl_item(kind, *idx);
            *idx += 1;
            if !is_identifier(name) {
                self.push(ModelErrorKind::InvalidName { name: name.into() }, item, "");
                continue;
            }
            if let Some(meaning) = reserved_meaning(name) {
                self.push(
                    ModelErrorKind::ReservedName {
                        name: name.into(),
                        meaning,
                    },
                    item,
                    "",
                );
                continue;
            }
            if let Some(&prev) = first.get(name) {
                self.push(
                    ModelErrorKind::DuplicateName {
                        name: name.into(),
                        first: prev,
                        second: kind,
                    },
                    item,
                    "",
                );
                continue;
            }
            first.insert(name, kind);
            if let Some(state) = self.table.boundary_of.get(name) {
                let end = if name.ends_with(INITIAL_SUFFIX) { "t0" } else { "tf" };
                self.push(
                    ModelErrorKind::BoundarySymbolClash {
                        name: name.into(),
                        kind,
                        state: state.clone(),
                        end,
                    },
                    item,
                    "",
                );
            }
        }
        for (i, k) in ocp.constants.iter().enumerate() {
            self.finite(k.value, "the value", Item::Constant(i), &format!("constant `{}`", k.name));
        }
    }

    fn sizes(&mut self) {
        let ocp = self.ocp;
        let n = ocp.states.len();
        if n == 0 {
            self.push(ModelErrorKind::NoStates, Item::Model, "");
        }
        let checks = [
            ("dynamics", ocp.dynamics.len(), n),
            ("auxiliary dynamics", ocp.homotopy.aux.dynamics.len(), n),
            ("auxiliary initial values", ocp.homotopy.aux.initial.len(), n),
            ("auxiliary final values", ocp.homotopy.aux.terminal.len(), n),
            (
                "auxiliary boundary equations",
                ocp.homotopy.aux.boundary_equations.len(),
                ocp.boundary_equations.len(),
            ),
            (
                "parameter start values",
                ocp.homotopy.aux.parameter_start.len(),
                ocp.parameters.len(),
            ),
        ];
        for (what, found, expected) in checks {
            // empty auxiliary vectors mean "nothing declared"
            if found != expected && !(found == 0 && what != "dynamics") {
                self.push(
                    ModelErrorKind::SizeMismatch {
                        what: what.into(),
                        expected,
                        found,
                    },
                    Item::Model,
                    "",
                );
            }
        }
    }

    fn horizon(&mut self) {
        let ocp = self.ocp;
        let t0 = ocp.horizon.t0;
        self.finite(t0, "t0", Item::Horizon, "");
        match ocp.horizon.tf {
            FinalTime::Fixed(tf) => {
                self.finite(tf, "tf", Item::Horizon, "");
                if tf.is_finite() && t0.is_finite() && tf <= t0 {
                    self.push(
                        ModelErrorKind::InvalidValue {
                            what: "tf".into(),
                            value: tf,
                            requirement: format!("must be greater than t0 = {t0}"),
                        },
                        Item::Horizon,
                        "",
                    );
                }
            }
            FinalTime::Free { guess, lower, upper } => {
                self.finite(guess, "the guess of tf", Item::Horizon, "");
                let lo = lower.unwrap_or(f64::NEG_INFINITY);
                let hi = upper.unwrap_or(f64::INFINITY);
                if lo > hi {
                    self.push(
                        ModelErrorKind::BoundsReversed { lower: lo, upper: hi },
                        Item::Horizon,
                        "the final time",
                    );
                } else if lo == hi {
                    self.push(ModelErrorKind::EqualBounds { value: lo }, Item::Horizon, "the final time");
                } else if !(lo <= guess && guess <= hi) || guess <= t0 {
                    self.push(
                        ModelErrorKind::InvalidValue {
                            what: "the guess of tf".into(),
                            value: guess,
                            requirement: format!(
                                "must be greater than t0 = {t0} and within its bounds"
                            ),
                        },
                        Item::Horizon,
                        "",
                    );
                }
            }
        }
    }

    fn parameter_guesses(&mut self) {
        let ocp = self.ocp;
        for (i, b) in ocp.parameters.iter().enumerate() {
            self.finite(b.guess, "the guess", Item::ParameterGuess(i), &format!("parameter `{}`", b.name));
        }
    }

    /// Every expression of the model, through [`Ocp::for_each_expr`]: its symbols against
    /// its [`Place`]; values (constants and `c`) evaluated at c = 0 and 1, with the checks
    /// of their role (bounds ordered, `dt` and `eps` positive, softness non-negative).
    fn expressions(&mut self) {
        let ocp = self.ocp;
        let controls = ocp.control_symbols();
        // The lower bound of the item whose upper bound may follow.
        let mut lower: Option<(Item, Option<[f64; 2]>)> = None;
        ocp.for_each_expr(|site, e| {
            let (item, ctx) = (&site.item, site.context.as_str());
            if site.place != Place::Value {
                let before = self.errors.len();
                self.symbols(e, site.place, item, ctx);
                if self.errors.len() == before {
                    self.constant_parts_finite(e, item, ctx);
                }
                if matches!(item, Item::MixedConstraint(_) | Item::StateConstraint(_))
                    && self.errors.len() == before
                    && !e.free_symbols().iter().any(|n| {
                        matches!(self.table.kinds.get(n), Some(SymbolKind::State | SymbolKind::Control))
                    })
                {
                    if let Ok(v) = self.ocp.eval_value(e, 1.0) {
                        let verdict = if v <= 0.0 { "always satisfied" } else { "never satisfied" };
                        self.push(ModelErrorKind::ConstantConstraint { value: v, verdict }, item.clone(), ctx);
                        return;
                    }
                }
                if let Item::MixedConstraint(_) = item {
                    if self.errors.len() == before && !controls.iter().any(|u| e.depends_on(u)) {
                        self.push(ModelErrorKind::MixedWithoutControl, item.clone(), ctx);
                    }
                }
                return;
            }
            match (item, site.role) {
                (_, ExprRole::Lower) => lower = Some((item.clone(), self.value(e, item, ctx))),
                (_, ExprRole::Upper) => {
                    let hi = self.value(e, item, ctx);
                    let lo = match lower.take() {
                        Some((it, lo)) if &it == item => lo,
                        _ => None,
                    };
                    if let (Some(lo), Some(hi)) = (lo, hi) {
                        if let Some(k) = (0..2).find(|&k| lo[k] > hi[k]) {
                            self.push(ModelErrorKind::BoundsReversed { lower: lo[k], upper: hi[k] }, item.clone(), ctx);
                        } else if matches!(item, Item::ParameterBounds(_)) && lo[1] == hi[1] {
                            self.push(ModelErrorKind::EqualBounds { value: lo[1] }, item.clone(), ctx);
                        }
                    }
                }
                (Item::StateConstraintMethod(i), ExprRole::Dt) => {
                    let what = match ocp.state_constraints[*i].method {
                        StateConstraintMethod::Taylor { .. } => "the Taylor step dt",
                        _ => "the FDA step dt",
                    };
                    self.positive(e, what, item, ctx);
                }
                (_, ExprRole::Eps) => self.positive(e, "the penalty eps", item, ctx),
                (_, ExprRole::Softness) => {
                    self.non_negative(e, "the softness", item, ctx);
                    if let Item::StateConstraintSoftness(i) = item {
                        if let StateConstraintMethod::Taylor { order: 0, .. } = ocp.state_constraints[*i].method {
                            self.push(
                                ModelErrorKind::InvalidValue {
                                    what: "the Taylor order".into(),
                                    value: 0.0,
                                    requirement: "must be >= 1".into(),
                                },
                                Item::StateConstraintMethod(*i),
                                ctx,
                            );
                        }
                    }
                }
                (Item::AuxInitialValue(name) | Item::AuxFinalValue(name), _) => {
                    let initial = matches!(item, Item::AuxInitialValue(_));
                    let fixed = ocp.states.iter().find(|s| &s.name == name).map(|s| if initial { &s.initial } else { &s.terminal });
                    if fixed.is_some_and(|f| f.value().is_none()) {
                        let end = if initial { "initial" } else { "final" };
                        self.push(ModelErrorKind::AuxForFreeEnd { state: name.clone(), end }, item.clone(), "");
                    }
                    self.value(e, item, ctx);
                }
                _ => {
                    self.value(e, item, ctx);
                }
            }
        });
    }

    /// Every control must enter the Hamiltonian `L + lambda^T f + mu^T h` (or an integral
    /// constraint's integrand, a state of the Hamiltonian too): the minimum condition cannot
    /// determine a control it does not depend on (the law would fail at every point with a
    /// singular `Lag_uu`). State constraints and boundary conditions take no controls.
    fn controls_used(&mut self) {
        let ocp = self.ocp;
        for (i, u) in ocp.controls.iter().enumerate() {
            let sym = Expr::symbol(&u.name);
            let used = ocp.dynamics.iter().any(|f| f.depends_on(&sym))
                || ocp.running_cost.depends_on(&sym)
                || ocp.mixed_constraints.iter().any(|m| m.h.depends_on(&sym))
                || ocp.integral_constraints.iter().any(|k| k.integrand.depends_on(&sym));
            if !used {
                self.push(ModelErrorKind::UnusedControl { name: u.name.clone() }, Item::Control(i), "");
            }
        }
    }

    /// A hard state constraint `g <= 0` that fixed end values violate makes the problem
    /// infeasible: checked at c = 1 where `g` can be evaluated at that end (every state in
    /// it fixed there, `t` at a fixed `t0` / `tf`, no parameters), with the slack
    /// [`END_VIOLATION_SLACK`] relative to the size of `g`'s terms. Which ends, by method:
    /// - SCOP: both (its interior conditions `g = 0` cannot move a fixed end);
    /// - hard FDA / Taylor rows: the final end only (the row at `t` bounds `g` at
    ///   `t + dt`, so a start outside can be left by the control; an end outside cannot be
    ///   reached from inside);
    /// - the penalty and soft rows (softness > 0 at c = 1) allow violation: not checked.
    fn state_constraints_at_the_ends(&mut self) {
        let ocp = self.ocp;
        let tf = match ocp.horizon.tf {
            FinalTime::Fixed(tf) => Some(tf),
            FinalTime::Free { .. } => None,
        };
        let soft = |e: &Expr| !ocp.eval_value(e, 1.0).is_ok_and(|v| v == 0.0);
        for (end, t_end) in [("initial", Some(ocp.horizon.t0)), ("final", tf)] {
            let lookup = |name: &str| -> Option<f64> {
                match name {
                    HOMOTOPY => Some(1.0),
                    TIME => t_end,
                    INITIAL_TIME => Some(ocp.horizon.t0),
                    FINAL_TIME => tf,
                    _ => ocp.constant_value(name).or_else(|| {
                        let s = ocp.states.iter().find(|s| s.name == name)?;
                        let fixed = if end == "initial" { s.initial.value() } else { s.terminal.value() };
                        ocp.eval_value(fixed?, 1.0).ok()
                    }),
                }
            };
            for (i, sc) in ocp.state_constraints.iter().enumerate() {
                let checked = match &sc.method {
                    StateConstraintMethod::Scop => true,
                    StateConstraintMethod::Fda { softness, .. } | StateConstraintMethod::Taylor { softness, .. } => {
                        end == "final" && !soft(softness)
                    }
                    StateConstraintMethod::Automatic { .. } => end == "final",
                    StateConstraintMethod::Penalty { .. } => false,
                };
                if !checked {
                    continue;
                }
                let (Ok(value), Some(scale)) = (sc.g.eval(&lookup), additive_scale(&sc.g, &lookup)) else {
                    continue;
                };
                if value > END_VIOLATION_SLACK * (1.0 + scale) {
                    let name = sc.name.clone();
                    self.push(ModelErrorKind::ConstraintViolatedAtEnd { end, name, value }, Item::StateConstraint(i), "");
                }
            }
        }
    }

    fn constraint_names(&mut self) {
        let ocp = self.ocp;
        // constraint names label report columns: they must be unique
        let named: Vec<(&str, Item)> = ocp
            .mixed_constraints
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.as_str(), Item::MixedConstraint(i)))
            .chain(ocp.state_constraints.iter().enumerate().map(|(i, c)| (c.name.as_str(), Item::StateConstraint(i))))
            .chain(ocp.integral_constraints.iter().enumerate().map(|(i, c)| (c.name.as_str(), Item::IntegralConstraint(i))))
            .chain(ocp.boundary_equations.iter().enumerate().map(|(i, c)| (c.name.as_str(), Item::BoundaryEquation(i))))
            .collect();
        for (k, (name, item)) in named.iter().enumerate() {
            if named[..k].iter().any(|(n, _)| n == name) {
                self.push(ModelErrorKind::DuplicateConstraintName { name: name.to_string() }, item.clone(), "");
            }
        }
    }

    fn homotopy(&mut self) {
        let ocp = self.ocp;
        let h = &ocp.homotopy;
        for (i, b0) in h.aux.parameter_start.iter().enumerate() {
            if let (Some(b0), Some(p)) = (b0, ocp.parameters.get(i)) {
                self.finite(*b0, "the start value", Item::AuxParameterStart(p.name.clone()), &format!("parameter `{}`", p.name));
            }
        }
        let p = h.powers;
        for (what, v) in [
            ("the system power n_s", p.system),
            ("the cost power n_p", p.cost),
            ("the boundary power n_B", p.boundary),
            ("the parameter power n_b", p.parameters),
        ] {
            if !(v.is_finite() && v > 0.0) {
                self.push(
                    ModelErrorKind::InvalidValue {
                        what: what.into(),
                        value: v,
                        requirement: "must be finite and > 0".into(),
                    },
                    Item::HomotopyPowers,
                    "",
                );
            }
        }
        for (k, sched) in h.schedules.iter().enumerate() {
            if h.schedules[..k].iter().any(|s| s.name == sched.name) {
                self.push(
                    ModelErrorKind::DuplicateSchedule {
                        name: sched.name.clone(),
                    },
                    Item::Schedule(k),
                    "",
                );
            }
            self.schedule(k, sched);
        }
    }

    fn schedule(&mut self, k: usize, sched: &Schedule) {
        let ocp = self.ocp;
        let ctx = format!("schedule `{}`", sched.name);
        let mut last_end: HashMap<&ContinuationParameter, (usize, f64)> = HashMap::new();
        for (j, stage) in sched.stages.iter().enumerate() {
            let item = Item::Stage { schedule: k, stage: j };
            let ctx = format!("stage {} of {ctx}", j + 1);
            if let ContinuationParameter::Constant(name) = &stage.parameter {
                if ocp.constant_value(name).is_none() {
                    let suggestion = suggest(
                        name,
                        ocp.constants.iter().map(|c| c.name.as_str()).chain([HOMOTOPY]),
                    );
                    self.push(
                        ModelErrorKind::UnknownStageParameter {
                            name: name.clone(),
                            suggestion,
                        },
                        item,
                        ctx,
                    );
                    continue;
                }
            }
            let values: Vec<f64> = match &stage.path {
                StagePath::Automatic { from, to, spacing } => {
                    if from == to {
                        self.push(
                            ModelErrorKind::InvalidStage {
                                reason: format!("the stage starts and ends at {from}"),
                            },
                            item.clone(),
                            ctx.clone(),
                        );
                    }
                    if *spacing == Spacing::Logarithmic && !(*from > 0.0 && *to > 0.0) {
                        self.push(
                            ModelErrorKind::InvalidStage {
                                reason: format!(
                                    "a logarithmic stage needs both ends > 0 (from = {from}, to = {to})"
                                ),
                            },
                            item.clone(),
                            ctx.clone(),
                        );
                    }
                    vec![*from, *to]
                }
                StagePath::Values(v) => {
                    if v.is_empty() {
                        self.push(
                            ModelErrorKind::InvalidStage {
                                reason: "the list of values is empty".into(),
                            },
                            item.clone(),
                            ctx.clone(),
                        );
                    }
                    v.clone()
                }
            };
            if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
                self.push(
                    ModelErrorKind::NotFinite {
                        what: "a stage value".into(),
                        value: *bad,
                    },
                    item.clone(),
                    ctx.clone(),
                );
            }
            if !values.is_empty() {
                last_end.insert(&stage.parameter, (j, stage.path.end()));
            }
        }
        for (param, (j, end)) in last_end {
            let declared = match param {
                ContinuationParameter::Homotopy => 1.0,
                ContinuationParameter::Constant(n) => ocp.constant_value(n).unwrap_or(end),
            };
            if end != declared {
                self.push(
                    ModelErrorKind::StageEndMismatch {
                        name: param.name().to_string(),
                        end,
                        declared,
                    },
                    Item::Stage { schedule: k, stage: j },
                    format!("stage {} of schedule `{}`", j + 1, sched.name),
                );
            }
        }
    }
}

impl Ocp {
    /// Checks the whole model: names (valid, not reserved, no duplicates, no clash with the
    /// `x_0`/`x_f` boundary symbols), sizes, the horizon, bounds `lower <= upper` (at c = 0
    /// and c = 1), that every expression uses only declared symbols allowed at its place
    /// (see [`Place`]), method parameters, the homotopy declarations (auxiliary parts only
    /// where the real problem has them; stages move `c` or a declared constant and end at
    /// its declared value). Returns every error found.
    pub fn validate(&self) -> Result<(), ModelErrors> {
        let mut ch = Checker::new(self);
        ch.names();
        ch.sizes();
        if !ch.errors.is_empty() {
            return Err(ModelErrors(ch.errors));
        }
        ch.horizon();
        ch.expressions();
        ch.parameter_guesses();
        ch.constraint_names();
        ch.controls_used();
        ch.state_constraints_at_the_ends();
        ch.homotopy();
        if ch.errors.is_empty() {
            Ok(())
        } else {
            Err(ModelErrors(ch.errors))
        }
    }
}
