//! Model errors: what [`crate::ocp::Ocp::validate`] and the builder find, each with the item
//! of the model it concerns (so that the file reader can point at the file position).

use std::fmt;

/// Which part of the model an error concerns. Indices are positions in the model's vectors
/// (declaration order); names are used where the item is looked up by name.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Item {
    /// The model as a whole (no better place).
    Model,
    /// A formula of the `[guess]` table (not part of the model).
    Guess,
    /// The declaration of `constants[i]` (its name or value).
    Constant(usize),
    /// The declaration of `states[i]` (its name; also where missing dynamics are reported).
    State(usize),
    /// The declaration of `controls[i]` (its name, or a control that is used nowhere).
    Control(usize),
    /// The declaration of `parameters[i]` (its name).
    Parameter(usize),
    /// The bounds `lower <= u <= upper` of `controls[i]`.
    ControlBounds(usize),
    /// The bounds `lower <= b <= upper` of `parameters[i]`.
    ParameterBounds(usize),
    /// The starting guess of `parameters[i]`.
    ParameterGuess(usize),
    /// The condition on `states[i](t0)`.
    InitialValue(usize),
    /// The condition on `states[i](tf)`.
    FinalValue(usize),
    /// `t0` / `tf`.
    Horizon,
    /// The dynamics entry for the state of this name.
    Dynamics(String),
    /// The running cost `L(x, u, b, t)`.
    RunningCost,
    /// The terminal cost `phi(x(tf), b, tf)`.
    TerminalCost,
    /// The function `h` of `mixed_constraints[i]` (`h <= 0`).
    MixedConstraint(usize),
    /// The `softness` of `mixed_constraints[i]`.
    MixedConstraintSoftness(usize),
    /// The function `g` of `state_constraints[i]` (`g <= 0`).
    StateConstraint(usize),
    /// The method (and its parameters) of `state_constraints[i]`.
    StateConstraintMethod(usize),
    /// The `softness` of `state_constraints[i]` (its own place in a problem file).
    StateConstraintSoftness(usize),
    /// The integrand `k` of `integral_constraints[i]`.
    IntegralConstraint(usize),
    /// The target `k_f` of `integral_constraints[i]` (`int k dt = k_f`).
    IntegralValue(usize),
    /// The residual `psi` of `boundary_equations[i]` (`psi = 0`).
    BoundaryEquation(usize),
    /// The auxiliary (c = 0) dynamics `f_hat` entry for the state of this name (eq 16).
    AuxDynamics(String),
    /// The auxiliary running cost `L_hat` (eq 17).
    AuxRunningCost,
    /// The auxiliary terminal cost `phi_hat` (eq 17).
    AuxTerminalCost,
    /// The auxiliary fixed value at `t0` of the state of this name (eq 18).
    AuxInitialValue(String),
    /// The auxiliary fixed value at `tf` of the state of this name (eq 18).
    AuxFinalValue(String),
    /// The auxiliary residual `B_hat` of `boundary_equations[i]` (eq 18).
    AuxBoundaryEquation(usize),
    /// The start value `b0` of the parameter of this name (eq 19).
    AuxParameterStart(String),
    /// The homotopy powers `n_s`, `n_p`, `n_B`, `n_b` (eq 15).
    HomotopyPowers,
    /// The factor `s` on the constraint multipliers, `Lag = H + s mu^T h`.
    MultiplierScale,
    /// The solver's control regularization term (`HomotopySpec::regularization`).
    ControlRegularization,
    /// `homotopy.schedules[schedule]` as a whole.
    Schedule(usize),
    /// `homotopy.schedules[schedule].stages[stage]`.
    Stage {
        /// Index of the schedule in `homotopy.schedules`.
        schedule: usize,
        /// Index of the stage in that schedule's `stages`.
        stage: usize,
    },
}

/// What kind of thing a symbol is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SymbolKind {
    /// A state `x_i`, declared in `Ocp::states`.
    State,
    /// A control `u_j`, declared in `Ocp::controls`.
    Control,
    /// An unknown constant parameter `b_k`, declared in `Ocp::parameters`.
    Parameter,
    /// A named constant with a value, declared in `Ocp::constants`.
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
    /// A declared name is not an identifier `[A-Za-z_][A-Za-z0-9_]*`.
    #[error("`{name}` is not a valid name")]
    InvalidName {
        /// The name as declared.
        name: String,
    },
    /// A declared name is reserved: `t`, `c`, `t0`, `tf`, `pi`, `inf`, `nan` or a function
    /// name of the expression language.
    #[error("`{name}` is a reserved name ({meaning})")]
    ReservedName {
        /// The name as declared.
        name: String,
        /// What the name already means, e.g. "the homotopy parameter".
        meaning: &'static str,
    },
    /// Two declarations (states, controls, parameters, constants) share one name.
    #[error("`{name}` is declared twice (as a {first} and as a {second})")]
    DuplicateName {
        /// The name declared twice.
        name: String,
        /// The kind of the first declaration.
        first: SymbolKind,
        /// The kind of the second declaration (the one reported).
        second: SymbolKind,
    },
    /// A declared name equals a boundary symbol `{state}_0` or `{state}_f` of a state, which
    /// boundary equations use for `state(t0)` / `state(tf)`.
    #[error("{kind} `{name}` has the name of the boundary symbol `{name}` = {state}({end})")]
    BoundarySymbolClash {
        /// The clashing name.
        name: String,
        /// What the clashing name is declared as.
        kind: SymbolKind,
        /// The state whose boundary symbol it is.
        state: String,
        /// `"t0"` or `"tf"`: the end the boundary symbol stands for.
        end: &'static str,
    },
    /// A declared state has no dynamics entry `x' = f` (builder).
    #[error("state `{state}` has no dynamics")]
    MissingDynamics {
        /// The state's name.
        state: String,
    },
    /// A state has two dynamics entries (builder).
    #[error("state `{state}` has dynamics twice")]
    DuplicateDynamics {
        /// The state's name.
        state: String,
    },
    /// An entry that must target a state (dynamics, boundary values, auxiliary per-state
    /// parts) names something else or nothing (builder).
    #[error("`{name}` is not a declared state{}", actual.map_or(String::new(), |k| format!(" (it is a {k})")))]
    NotAState {
        /// The name the entry targets.
        name: String,
        /// What the name is declared as, if anything.
        actual: Option<SymbolKind>,
        /// The closest state name, when the name is undeclared and one is close.
        suggestion: Option<String>,
    },
    /// Bounds were set on something that is neither a control nor a parameter (builder).
    #[error("`{name}` is not a control or parameter{}", actual.map_or(String::new(), |k| format!(" (it is a {k})")))]
    NotBoundable {
        /// The bounded expression as written.
        name: String,
        /// What the name is declared as, if anything.
        actual: Option<SymbolKind>,
    },
    /// An expression uses a symbol that no declaration defines.
    #[error("unknown symbol `{name}`")]
    UnknownSymbol {
        /// The undeclared symbol.
        name: String,
        /// The closest declared name, when one is close.
        suggestion: Option<String>,
    },
    /// An expression uses a declared symbol that its [`Place`] forbids (e.g. a control in a
    /// state constraint, `t` in a terminal cost).
    #[error("{kind} `{name}` is not allowed")]
    SymbolNotAllowed {
        /// The symbol.
        name: String,
        /// What the symbol is.
        kind: SymbolKind,
        /// Where the expression sits.
        place: Place,
    },
    /// A lower bound exceeds its upper bound (control, parameter or free `tf`; bound
    /// expressions are compared at c = 0 and at c = 1).
    #[error("lower bound {lower} is greater than upper bound {upper}")]
    BoundsReversed {
        /// The lower bound's value.
        lower: f64,
        /// The upper bound's value.
        upper: f64,
    },
    /// The bounds of a parameter or a free final time are equal: the value is fixed, and the
    /// bound substitution has no interior.
    #[error("lower = upper = {value}: the value is fixed, not free")]
    EqualBounds {
        /// The common value.
        value: f64,
    },
    /// A number of the problem (constant, `t0`, `tf`, guess, start or stage value, or a
    /// value expression at c = 0 or 1) is NaN or infinite.
    #[error("{what} is not a finite number ({value})")]
    NotFinite {
        /// The quantity, e.g. "the guess of tf".
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A finite number breaks its requirement (e.g. `tf <= t0`, `dt <= 0`, a negative
    /// softness, a homotopy power `<= 0`, Taylor order 0).
    #[error("{what} = {value} {requirement}")]
    InvalidValue {
        /// The quantity, e.g. "the FDA step dt".
        what: String,
        /// The offending value.
        value: f64,
        /// The requirement it breaks, e.g. "must be > 0".
        requirement: String,
    },
    /// A value expression (constants and `c`) cannot be evaluated.
    #[error("cannot evaluate {what}: {message}")]
    EvalFailed {
        /// The expression, quoted.
        what: String,
        /// The evaluator's message.
        message: String,
    },
    /// A per-item vector has the wrong length (dynamics, auxiliary parts, parameter start
    /// values).
    #[error("{what}: expected {expected} values, found {found}")]
    SizeMismatch {
        /// The vector, e.g. "auxiliary dynamics".
        what: String,
        /// The length it must have (states, boundary equations or parameters).
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// A mixed constraint `h <= 0` uses no control (it is a state constraint).
    #[error("no control appears")]
    MixedWithoutControl,
    /// A state or mixed constraint uses no state and no control: it holds everywhere or
    /// nowhere (`g` = `value` at c = 1).
    #[error("the constraint uses no state and no control (g = {value} everywhere: {verdict})")]
    ConstantConstraint {
        /// `g` at c = 1.
        value: f64,
        /// `always satisfied` or `never satisfied`.
        verdict: &'static str,
    },
    /// Fixed end values violate a hard state constraint `g <= 0` at c = 1 (checked where
    /// `g` can be evaluated there; see the checker for which methods check which end).
    #[error("the {end} values violate the state constraint `{name}`: g = {value} > 0")]
    ConstraintViolatedAtEnd {
        /// `"initial"` or `"final"`.
        end: &'static str,
        /// The state constraint's name.
        name: String,
        /// `g` at that end (positive).
        value: f64,
    },
    /// A control enters neither the dynamics, the running cost nor a mixed or integral
    /// constraint, so the minimum condition cannot determine it.
    #[error("the control `{name}` is used nowhere: not in the dynamics, the running cost or a mixed or integral constraint")]
    UnusedControl {
        /// The control's name.
        name: String,
    },
    /// A continuation stage moves a name that is neither `c` nor a declared constant.
    #[error("`{name}` is neither `c` nor a declared constant")]
    UnknownStageParameter {
        /// The name the stage moves.
        name: String,
        /// The closest constant name (or `c`), when one is close.
        suggestion: Option<String>,
    },
    /// The last stage moving a scalar ends away from its declared value (1 for `c`), so the
    /// last problem solved would not be the real one.
    #[error("the last stage moving `{name}` ends at {end}, but the problem declares {name} = {declared}")]
    StageEndMismatch {
        /// The scalar (`c` or a constant's name).
        name: String,
        /// Where its last stage ends.
        end: f64,
        /// Its declared value.
        declared: f64,
    },
    /// A stage's path is unusable: equal ends, a logarithmic path with an end `<= 0`, or an
    /// empty list of values.
    #[error("{reason}")]
    InvalidStage {
        /// What is wrong, as a sentence.
        reason: String,
    },
    /// An auxiliary boundary value is given for a state that is free at that end (auxiliary
    /// values replace fixed values, eq 18).
    #[error("auxiliary {end} value for `{state}`, but {state}({time}) is free", time = if *end == "initial" { "t0" } else { "tf" })]
    AuxForFreeEnd {
        /// The state's name.
        state: String,
        /// `"initial"` or `"final"`.
        end: &'static str,
    },
    /// An auxiliary boundary equation's index exceeds the number of boundary equations
    /// (builder).
    #[error("auxiliary boundary equation {index} has no matching boundary equation (there are {count})")]
    AuxWithoutEquation {
        /// Its 1-based index.
        index: usize,
        /// The number of boundary equations.
        count: usize,
    },
    /// A parameter start value `b0` names something that is not a declared parameter
    /// (builder).
    #[error("`{name}` is not a declared parameter")]
    NotAParameter {
        /// The name given.
        name: String,
        /// The closest parameter name, when one is close.
        suggestion: Option<String>,
    },
    /// The model declares no state.
    #[error("the problem has no states")]
    NoStates,
    /// Two constraints (mixed, state, integral or boundary equations) share a name; the
    /// names label report columns.
    #[error("two constraints are named `{name}`")]
    DuplicateConstraintName {
        /// The shared name.
        name: String,
    },
    /// Two homotopy schedules share a name.
    #[error("two schedules are named `{name}`")]
    DuplicateSchedule {
        /// The shared name.
        name: String,
    },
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
            E::ConstantConstraint { .. } => Some(
                "a constraint must depend on the states (or controls); remove it, or write the quantity it should bound".into(),
            ),
            E::EqualBounds { .. } => Some(
                "write a fixed value instead (a constant in [constants], or `tf = value`), or give a range".into(),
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
    /// What is wrong.
    pub kind: ModelErrorKind,
    /// The part of the model it concerns (the file reader maps it to a file position).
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

/// All errors found in a model (at least one), in the order the checks found them.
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
