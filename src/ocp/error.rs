//! Model errors: what [`crate::ocp::Ocp::validate`] and the builder find, each with the item
//! of the model it concerns (so that the file reader can point at the file position).

use std::fmt;

/// Which part of the model an error concerns. Indices are positions in the model's vectors
/// (declaration order); names are used where the item is looked up by name.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Item {
    /// The model as a whole (no better place).
    Model,
    Constant(usize),
    State(usize),
    Control(usize),
    Parameter(usize),
    ControlBounds(usize),
    ParameterBounds(usize),
    ParameterGuess(usize),
    /// The condition on `states[i](t0)`.
    InitialValue(usize),
    /// The condition on `states[i](tf)`.
    FinalValue(usize),
    /// `t0` / `tf`.
    Horizon,
    /// The dynamics entry for the state of this name.
    Dynamics(String),
    RunningCost,
    TerminalCost,
    MixedConstraint(usize),
    /// The `softness` of `mixed_constraints[i]`.
    MixedConstraintSoftness(usize),
    StateConstraint(usize),
    /// The method (and its parameters) of `state_constraints[i]`.
    StateConstraintMethod(usize),
    /// The `softness` of `state_constraints[i]` (its own place in a problem file).
    StateConstraintSoftness(usize),
    IntegralConstraint(usize),
    IntegralValue(usize),
    BoundaryEquation(usize),
    AuxDynamics(String),
    AuxRunningCost,
    AuxTerminalCost,
    AuxInitialValue(String),
    AuxFinalValue(String),
    AuxBoundaryEquation(usize),
    AuxParameterStart(String),
    HomotopyPowers,
    MultiplierScale,
    /// `homotopy.schedules[schedule]` as a whole.
    Schedule(usize),
    /// `homotopy.schedules[schedule].stages[stage]`.
    Stage { schedule: usize, stage: usize },
}

/// What kind of thing a symbol is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SymbolKind {
    State,
    Control,
    Parameter,
    Constant,
    /// `t`.
    Time,
    /// `c`.
    Homotopy,
    /// `t0`.
    InitialTime,
    /// `tf`.
    FinalTime,
    /// `x_0`, a state's value at `t0` (boundary equations only).
    InitialValue,
    /// `x_f`, a state's value at `tf` (boundary equations only).
    FinalValue,
}

impl fmt::Display for SymbolKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SymbolKind::State => "state",
            SymbolKind::Control => "control",
            SymbolKind::Parameter => "parameter",
            SymbolKind::Constant => "constant",
            SymbolKind::Time => "time",
            SymbolKind::Homotopy => "homotopy parameter",
            SymbolKind::InitialTime => "initial time",
            SymbolKind::FinalTime => "final time",
            SymbolKind::InitialValue => "initial value",
            SymbolKind::FinalValue => "final value",
        })
    }
}

/// Where an expression sits, which decides the symbols it may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Place {
    /// Dynamics, running cost, mixed constraints, integrands: `x, u, b, constants, t, c, t0, tf`.
    Path,
    /// State constraints: like `Path` without controls.
    StateConstraint,
    /// Terminal cost: states (at tf), parameters, constants, `c`, `t0`, `tf`.
    Terminal,
    /// Boundary equations: `x_0`, `x_f`, parameters, constants, `c`, `t0`, `tf`.
    Boundary,
    /// Numbers of the problem (bounds, fixed values, targets, method parameters): constants
    /// and `c` only.
    Value,
}

impl Place {
    /// Whether a symbol of `kind` may appear here.
    #[must_use]
    pub fn allows(self, kind: SymbolKind) -> bool {
        use SymbolKind as K;
        match kind {
            K::Constant | K::Homotopy => true,
            K::InitialTime | K::FinalTime | K::Parameter => self != Place::Value,
            K::State => matches!(self, Place::Path | Place::StateConstraint | Place::Terminal),
            K::Control => self == Place::Path,
            K::Time => matches!(self, Place::Path | Place::StateConstraint),
            K::InitialValue | K::FinalValue => self == Place::Boundary,
        }
    }
}

/// The kinds of model errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelErrorKind {
    #[error("`{name}` is not a valid name")]
    InvalidName { name: String },
    #[error("`{name}` is a reserved name ({meaning})")]
    ReservedName { name: String, meaning: &'static str },
    #[error("`{name}` is declared twice (as a {first} and as a {second})")]
    DuplicateName {
        name: String,
        first: SymbolKind,
        second: SymbolKind,
    },
    #[error("{kind} `{name}` has the name of the boundary symbol `{name}` = {state}({end})")]
    BoundarySymbolClash {
        name: String,
        kind: SymbolKind,
        state: String,
        end: &'static str,
    },
    #[error("state `{state}` has no dynamics")]
    MissingDynamics { state: String },
    #[error("state `{state}` has dynamics twice")]
    DuplicateDynamics { state: String },
    #[error("`{name}` is not a declared state{}", actual.map_or(String::new(), |k| format!(" (it is a {k})")))]
    NotAState {
        name: String,
        actual: Option<SymbolKind>,
        suggestion: Option<String>,
    },
    #[error("`{name}` is not a control or parameter{}", actual.map_or(String::new(), |k| format!(" (it is a {k})")))]
    NotBoundable {
        name: String,
        actual: Option<SymbolKind>,
    },
    #[error("unknown symbol `{name}`")]
    UnknownSymbol {
        name: String,
        suggestion: Option<String>,
    },
    #[error("{kind} `{name}` is not allowed")]
    SymbolNotAllowed {
        name: String,
        kind: SymbolKind,
        place: Place,
    },
    #[error("lower bound {lower} is greater than upper bound {upper}")]
    BoundsReversed { lower: f64, upper: f64 },
    #[error("{what} is not a finite number ({value})")]
    NotFinite { what: String, value: f64 },
    #[error("{what} = {value} {requirement}")]
    InvalidValue {
        what: String,
        value: f64,
        requirement: String,
    },
    #[error("cannot evaluate {what}: {message}")]
    EvalFailed { what: String, message: String },
    #[error("{what}: expected {expected} values, found {found}")]
    SizeMismatch {
        what: String,
        expected: usize,
        found: usize,
    },
    #[error("no control appears")]
    MixedWithoutControl,
    #[error("the {end} values violate the state constraint `{name}`: g = {value} > 0")]
    ConstraintViolatedAtEnd { end: &'static str, name: String, value: f64 },
    #[error("the control `{name}` is used nowhere: not in the dynamics, the running cost or a mixed or integral constraint")]
    UnusedControl { name: String },
    #[error("`{name}` is neither `c` nor a declared constant")]
    UnknownStageParameter {
        name: String,
        suggestion: Option<String>,
    },
    #[error("the last stage moving `{name}` ends at {end}, but the problem declares {name} = {declared}")]
    StageEndMismatch {
        name: String,
        end: f64,
        declared: f64,
    },
    #[error("{reason}")]
    InvalidStage { reason: String },
    #[error("auxiliary {end} value for `{state}`, but {state}({time}) is free", time = if *end == "initial" { "t0" } else { "tf" })]
    AuxForFreeEnd { state: String, end: &'static str },
    #[error("auxiliary boundary equation {index} has no matching boundary equation (there are {count})")]
    AuxWithoutEquation { index: usize, count: usize },
    #[error("`{name}` is not a declared parameter")]
    NotAParameter {
        name: String,
        suggestion: Option<String>,
    },
    #[error("the problem has no states")]
    NoStates,
    #[error("two constraints are named `{name}`")]
    DuplicateConstraintName { name: String },
    #[error("two schedules are named `{name}`")]
    DuplicateSchedule { name: String },
}

impl ModelErrorKind {
    /// A hint for the user, when there is a useful one.
    #[must_use]
    pub fn help(&self) -> Option<String> {
        use ModelErrorKind as E;
        match self {
            E::InvalidName { .. } => Some(
                "names start with a letter or `_` and contain only ASCII letters, digits and `_`"
                    .into(),
            ),
            E::ReservedName { .. } => Some("choose another name".into()),
            E::DuplicateConstraintName { .. } => {
                Some("constraint names must be unique (they label the columns of reports)".into())
            }
            E::BoundarySymbolClash { .. } => Some(
                "in boundary equations `x_0` and `x_f` name a state's values at t0 and tf; rename this one".into(),
            ),
            E::MissingDynamics { state } => Some(format!(
                "add `{state} = \"...\"` (the formula for d{state}/dt) to [dynamics]"
            )),
            E::UnknownStageParameter { suggestion: None, .. } => Some(
                "a stage moves `c` or a constant declared in [constants]".into(),
            ),
            E::NotAState { suggestion: Some(s), .. }
            | E::UnknownSymbol { suggestion: Some(s), .. }
            | E::UnknownStageParameter { suggestion: Some(s), .. }
            | E::NotAParameter { suggestion: Some(s), .. } => Some(format!("did you mean `{s}`?")),
            E::NotAState { name, actual: None, suggestion: None } => Some(format!(
                "declare `{name}` in [states], or remove this entry"
            )),
            E::UnknownSymbol { name, suggestion: None } => Some(format!(
                "declare `{name}` as a state, control, parameter or constant"
            )),
            E::SymbolNotAllowed { kind, place, name } => Some(not_allowed_help(name, *kind, *place)),
            E::ConstraintViolatedAtEnd { end, .. } => Some(format!(
                "no trajectory can start or end outside the constraint: change the {end} values or the constraint"
            )),
            E::UnusedControl { .. } => Some(
                "the Hamiltonian does not depend on it, so the minimum condition cannot determine it; remove it, or let the dynamics or the cost use it"
                    .into(),
            ),
            E::MixedWithoutControl => Some(
                "a constraint on states only is a state constraint: declare it in [[state_constraint]] with a method (e.g. method = \"fda\")"
                    .into(),
            ),
            E::StageEndMismatch { .. } => Some(
                "end the last stage at the declared value, so that the last problem solved is the real one"
                    .into(),
            ),
            E::AuxForFreeEnd { .. } => Some(
                "auxiliary boundary values replace fixed values (eq 18); fix the state there or remove this entry"
                    .into(),
            ),
            _ => None,
        }
    }
}

fn not_allowed_help(name: &str, kind: SymbolKind, place: Place) -> String {
    use SymbolKind as K;
    match (kind, place) {
        (K::Control, Place::StateConstraint) => {
            "a constraint that involves a control is a mixed constraint: declare it in [[mixed_constraint]]".into()
        }
        (K::Control, Place::Terminal) => {
            "the terminal cost phi(x(tf), b, tf) cannot depend on controls".into()
        }
        (K::State, Place::Boundary) => format!(
            "in boundary equations write `{name}_0` for {name}(t0) and `{name}_f` for {name}(tf)"
        ),
        (K::InitialValue | K::FinalValue, _) => format!(
            "`{name}` (a state's value at one end) can only be used in boundary equations"
        ),
        (K::Time, Place::Terminal | Place::Boundary) => {
            "this is evaluated at an end of the horizon: use `t0` or `tf`".into()
        }
        (_, Place::Value) => {
            "only numbers, constants and `c` may appear here (the value must not depend on the solution)".into()
        }
        (K::Control, _) => "controls may not appear here".into(),
        _ => format!("a {kind} cannot appear here"),
    }
}

/// One model error: its kind, the item it concerns and a readable description of that item
/// ("the dynamics of `x2`").
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub kind: ModelErrorKind,
    pub item: Item,
    /// "the dynamics of `x2`", "control `u`", ...; empty when the kind says it all.
    pub context: String,
}

impl ModelError {
    /// The headline: the kind and, when known, where.
    #[must_use]
    pub fn headline(&self) -> String {
        if self.context.is_empty() {
            self.kind.to_string()
        } else {
            format!("{} in {}", self.kind, self.context)
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.headline())?;
        if let Some(help) = self.kind.help() {
            write!(f, " ({help})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// All errors found in a model (at least one).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ModelErrors(pub Vec<ModelError>);

impl fmt::Display for ModelErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}
