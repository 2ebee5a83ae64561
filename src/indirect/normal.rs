//! The internal normal form of an optimal control problem (DESIGN.md 3.1), on which every
//! step of the transformation chain operates. Built only from an [`crate::ocp::Ocp`]
//! (`NormalOcp::from_ocp`); users see the `Ocp`. End conditions are the model's
//! [`EndCondition`]; the types kept here differ from the model's on purpose: [`Horizon`]
//! (no `tf` bounds: they become the parameter bound [`NormalOcp::final_time_bound`], and after
//! time scaling the horizon is `[0, 1]`), [`SvicMethod`] (only the methods that become mixed
//! rows: the penalty is already in `L` and SCOP is refused before), [`ParamBound`] (bounds as
//! numbers: eq 29's substitution for a free final time, the projected row otherwise).
//!
//! ```text
//!   minimize  J = phi(x(tf), b, tf) + int_{t0}^{tf} L(x, u, b, t) dt
//!   subject to x' = f(x, u, b, t),  u_lo <= u <= u_hi,  h(x, u, b, t) <= 0,
//!              g(x, b, t) <= 0 (state constraints, each with its conversion method),
//!              int k dt = k_f (integral constraints), b_lo <= b <= b_hi,
//!              x_i(t0), x_i(tf) fixed or free, psi(x(end), b) = 0 at either end.
//! ```
//! Every expression may use the named constants (kept as symbols, with values) and the
//! homotopy symbol `c`; the values are inputs of the compiled tapes, so changing `c` or a
//! constant never recompiles. In the terminal cost and in terminal boundary equations the
//! time symbol means `tf`.

use crate::expr::{exp, Expr};
pub(crate) use crate::ocp::{BoundaryKind, EndCondition, Relation};

/// An end of the horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// `t0`.
    Initial,
    /// `tf`.
    Terminal,
    /// Both ends (a condition linking them, e.g. periodicity `x(tf) = x(t0)`): its `psi`
    /// keeps the boundary symbols `x_0`, `x_f` of [`crate::ocp::initial_symbol_name`].
    Both,
}

/// A state variable with its boundary values.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// The symbol (its name is the state's name).
    pub symbol: Expr,
    /// `x_i(t0)`.
    pub initial: EndCondition,
    /// `x_i(tf)`.
    pub terminal: EndCondition,
}

/// A control with its box `lo <= u <= hi`. The bounds are expressions of the constants and
/// `c`, evaluated by the control law at every point with the current values (so that a
/// continuation stage on a constant in a bound moves the bound).
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// The symbol.
    pub symbol: Expr,
    /// Lower bound (`None` for none).
    pub lo: Option<Expr>,
    /// Upper bound (`None` for none).
    pub hi: Option<Expr>,
}

/// Bounds of an unknown parameter (PIC, eq 6): eq 29's substitution for the duration of a
/// free final time, else kept to the conditions (projected stationarity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamBound {
    /// Unbounded.
    None,
    /// `lo <= b <= hi`.
    Interval { lo: f64, hi: f64 },
    /// `lo <= b`.
    Lower(f64),
    /// `b <= hi`.
    Upper(f64),
}

/// An unknown constant parameter `b_k` of the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The symbol.
    pub symbol: Expr,
    /// Initial guess for the BVP.
    pub guess: f64,
    /// Bounds.
    pub bound: ParamBound,
}

/// How a state constraint `g(x, b, t) <= 0` is turned into a mixed one (DESIGN.md 3.2, 4):
/// the conversions of [`crate::ocp::StateConstraintMethod`] that the chain performs (its
/// `kappa` and `softness` are fields of [`StateConstraint`], the same for both).
#[derive(Debug, Clone, PartialEq)]
pub enum SvicMethod {
    /// First-order finite difference approximation (eq 25):
    /// `h = g(x + f(x, u) dt, t + dt) + kappa`; `dt` is physical time.
    Fda {
        /// The look-ahead step (physical time; may be a named constant, for a continuation in dt).
        dt: Expr,
    },
    /// k-th order Taylor form `h = sum_{j=0..k} g^(j) dt^j / j! + kappa` with `g^(j)` the
    /// total time derivatives (Lie derivatives along f), `k` the order at which `u` first
    /// appears. Handles constraints of higher order, where the FDA form has no `u`.
    Taylor {
        /// The look-ahead step (physical time).
        dt: Expr,
        /// Order `k`; 0 = the lowest order at which a control appears.
        order: usize,
    },
}

/// A pure state constraint.
#[derive(Debug, Clone, PartialEq)]
pub struct StateConstraint {
    /// Name used in reports and diagnostics.
    pub name: String,
    /// `g(x, b, t)`, feasible where `g <= 0`.
    pub g: Expr,
    /// Conversion method.
    pub method: SvicMethod,
    /// The homotopic offset `kappa >= 0` of eq 67 (may use `c`; usually `0`).
    pub kappa: Expr,
    /// Softness `rho >= 0` of the converted row (constants and `c`; 0: hard), see
    /// [`MixedConstraint::softness`].
    pub softness: Expr,
}

/// Where a mixed constraint came from.
#[derive(Debug, Clone, PartialEq)]
pub enum ConstraintOrigin {
    /// Given by the user.
    User,
    /// Converted from state constraint `index` by the FDA / Taylor form of `order`.
    StateConstraint {
        /// Index into `state_constraints` of the problem before conversion.
        index: usize,
        /// Order of the Taylor form (1 for the FDA).
        order: usize,
        /// Look-ahead step (physical time).
        dt: Expr,
    },
}

/// A mixed state-control constraint `h(x, u, b, t) <= 0` (SCIC, eq 3).
#[derive(Debug, Clone, PartialEq)]
pub struct MixedConstraint {
    /// Name.
    pub name: String,
    /// `h`.
    pub h: Expr,
    /// Origin.
    pub origin: ConstraintOrigin,
    /// Softness `rho >= 0` (constants and `c`): the control law enforces `h - rho mu <= 0`,
    /// `mu >= 0`, `mu (h - rho mu) = 0`, the KKT conditions of the penalty
    /// `max(h, 0)^2 / (2 rho)` (`ocp::StateConstraintMethod::with_softness`). 0: hard.
    pub softness: Expr,
}

/// An integral constraint `int k dt = value` (IVEC, eq 5), or `<=` / `>=`.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegralConstraint {
    /// Name.
    pub name: String,
    /// Integrand `k(x, u, b, t)`.
    pub k: Expr,
    /// How the integral compares with `value`.
    pub relation: Relation,
    /// Required value `k_f`.
    pub value: Expr,
}

/// A general boundary condition `psi(x(end), b) = 0` (or `<= 0`) at one end.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryEquation {
    /// Name.
    pub name: String,
    /// Which end the states refer to.
    pub at: End,
    /// `psi`, in the state symbols (meaning their values at `at`; at [`End::Both`] the
    /// boundary symbols `x_0`, `x_f`), parameters, constants.
    pub psi: Expr,
    /// `psi = 0` or `psi <= 0`.
    pub kind: BoundaryKind,
}

/// The horizon `[t0, tf]` of the normal form: unlike [`crate::ocp::Horizon`] a free `tf`
/// carries no bounds here (see [`NormalOcp::final_time_bound`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Horizon {
    /// Both ends fixed.
    Fixed { t0: f64, tf: f64 },
    /// `tf` free (an unknown), with a guess. Inside the equations (dynamics, running cost,
    /// constraints, integrands) the symbol `tf` ([`crate::ocp::final_time`]) stands for it;
    /// [`crate::indirect::steps::scale_time`] replaces it by `t0 + T`.
    FreeFinal { t0: f64, tf_guess: f64 },
}

/// Time scaling applied by [`crate::indirect::steps::scale_time`] (eqs 51-52):
/// `t = t0 + duration * tau`, `tau` in `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeScale {
    /// Physical start time.
    pub t0: f64,
    /// `T = tf - t0`, an expression of the parameters (usually one parameter symbol).
    pub duration: Expr,
}

/// An exponential penalty term of a state constraint `g <= 0` (eq 33), part of `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct Penalty {
    /// The state constraint's name.
    pub name: String,
    /// `g(x, b, t)`, feasible where `g <= 0`.
    pub g: Expr,
    /// `exp(g / (1 - c + eps))`, the term added to the running cost.
    pub term: Expr,
}

/// The normal form, built from an [`crate::ocp::Ocp`] by `NormalOcp::from_ocp` (with the
/// builder methods below, which only that conversion and the chain's unit tests use).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalOcp {
    /// Problem name.
    pub name: String,
    /// The independent variable (`t`; after time scaling it means `tau`).
    pub time: Expr,
    /// The homotopy symbol `c`.
    pub homotopy: Expr,
    /// Named constants and their values.
    pub constants: Vec<(Expr, f64)>,
    /// States.
    pub states: Vec<State>,
    /// `f`, one per state.
    pub dynamics: Vec<Expr>,
    /// Controls with boxes.
    pub controls: Vec<Control>,
    /// Unknown parameters.
    pub params: Vec<Parameter>,
    /// `L`.
    pub running_cost: Expr,
    /// `phi` (time symbol = tf).
    pub terminal_cost: Expr,
    /// Mixed constraints `h <= 0`.
    pub mixed: Vec<MixedConstraint>,
    /// State constraints `g <= 0` (removed by [`crate::indirect::steps::convert_state_constraints`]).
    pub state_constraints: Vec<StateConstraint>,
    /// Integral constraints (removed by [`crate::indirect::steps::integrals_to_states`]).
    pub integrals: Vec<IntegralConstraint>,
    /// State constraints by the exponential penalty (eq 33), whose terms are already part of
    /// `running_cost` ([`NormalOcp::penalty`]); kept so that the solution reports the
    /// problem's own cost (`L` without them) and each constraint's `max g`. The chain's
    /// steps leave this list as it is: the output reads it from [`crate::indirect::steps::Chain::original`].
    pub penalties: Vec<Penalty>,
    /// The solver's control regularization `eps * sum_i ((u_i - m_i)/r_i)^2` (DESIGN 7.1),
    /// already part of `running_cost`; kept, like `penalties`, so that the solution reports
    /// the problem's own cost without it.
    pub regularization: Option<Expr>,
    /// General boundary equations.
    pub boundary_equations: Vec<BoundaryEquation>,
    /// The horizon (after time scaling: `Fixed { 0, 1 }`).
    pub horizon: Horizon,
    /// Set once time has been scaled.
    pub time_scale: Option<TimeScale>,
    /// Bounds of a free final time `tf` (applied to `T = tf - t0` by the parameter-bound
    /// substitution after time scaling). Default none.
    pub final_time_bound: ParamBound,
    /// Factor `s` on the multiplier terms of the costate equations,
    /// `lambda' = -(H_x + s mu^T h_x)` (1 = the true conditions; `c` = the paper's eq 38).
    pub multiplier_scale: Expr,
}

impl NormalOcp {
    /// An empty problem on `[0, 1]` with time symbol `t`, homotopy symbol `c`, `L = phi = 0`.
    #[must_use]
    pub fn new(name: &str) -> Self {
        NormalOcp {
            name: name.to_owned(),
            time: Expr::symbol("t"),
            homotopy: Expr::symbol("c"),
            constants: Vec::new(),
            states: Vec::new(),
            dynamics: Vec::new(),
            controls: Vec::new(),
            params: Vec::new(),
            running_cost: Expr::zero(),
            terminal_cost: Expr::zero(),
            mixed: Vec::new(),
            state_constraints: Vec::new(),
            integrals: Vec::new(),
            penalties: Vec::new(),
            regularization: None,
            boundary_equations: Vec::new(),
            horizon: Horizon::Fixed { t0: 0.0, tf: 1.0 },
            time_scale: None,
            final_time_bound: ParamBound::None,
            multiplier_scale: Expr::one(),
        }
    }

    /// Adds a state with dynamics `0` (set `dynamics[i]` after).
    pub fn state(&mut self, name: &str, initial: EndCondition, terminal: EndCondition) -> Expr {
        let symbol = Expr::symbol(name);
        self.states.push(State {
            symbol: symbol.clone(),
            initial,
            terminal,
        });
        self.dynamics.push(Expr::zero());
        symbol
    }

    /// Adds a control with the bounds `lo <= u <= hi`, expressions of the constants and `c`
    /// (`None`: no bound).
    pub fn control(&mut self, name: &str, lo: Option<Expr>, hi: Option<Expr>) -> Expr {
        let symbol = Expr::symbol(name);
        self.controls.push(Control {
            symbol: symbol.clone(),
            lo,
            hi,
        });
        symbol
    }

    /// Adds an unknown parameter.
    pub fn parameter(&mut self, name: &str, guess: f64, bound: ParamBound) -> Expr {
        let symbol = Expr::symbol(name);
        self.params.push(Parameter {
            symbol: symbol.clone(),
            guess,
            bound,
        });
        symbol
    }

    /// Adds a named constant (kept as a symbol).
    pub fn constant(&mut self, name: &str, value: f64) -> Expr {
        let symbol = Expr::symbol(name);
        self.constants.push((symbol.clone(), value));
        symbol
    }

    /// Adds a mixed constraint `h <= 0`.
    pub fn mixed_constraint(&mut self, name: &str, h: Expr) {
        self.mixed.push(MixedConstraint {
            name: name.to_owned(),
            h,
            origin: ConstraintOrigin::User,
            softness: Expr::zero(),
        });
    }

    /// Adds a state constraint `g <= 0` with its conversion method (kappa = 0).
    pub fn state_constraint(&mut self, name: &str, g: Expr, method: SvicMethod) {
        self.state_constraints.push(StateConstraint {
            name: name.to_owned(),
            g,
            method,
            kappa: Expr::zero(),
            softness: Expr::zero(),
        });
    }

    /// Adds the state constraint `g <= 0` as the exponential penalty of eq 33: the term
    /// `exp(g / (1 - c + eps))` is added to the running cost and recorded in `penalties`.
    pub fn penalty(&mut self, name: &str, g: Expr, eps: &Expr) {
        let term = exp(&g / (1.0 - &self.homotopy + eps));
        self.running_cost = &self.running_cost + &term;
        self.penalties.push(Penalty { name: name.to_owned(), g, term });
    }

    /// Adds an integral constraint `int k dt` `=`, `<=` or `>=` `value`.
    pub fn integral_relation(&mut self, name: &str, k: Expr, relation: Relation, value: Expr) {
        self.integrals.push(IntegralConstraint {
            name: name.to_owned(),
            k,
            relation,
            value,
        });
    }

    /// Adds a boundary condition `psi = 0` or `psi <= 0` at `at`.
    pub fn boundary_condition(&mut self, name: &str, at: End, psi: Expr, kind: BoundaryKind) {
        self.boundary_equations.push(BoundaryEquation {
            name: name.to_owned(),
            at,
            psi,
            kind,
        });
    }

    /// State symbols in order.
    #[must_use]
    pub fn state_symbols(&self) -> Vec<Expr> {
        self.states.iter().map(|s| s.symbol.clone()).collect()
    }

    /// Control symbols in order.
    #[must_use]
    pub fn control_symbols(&self) -> Vec<Expr> {
        self.controls.iter().map(|s| s.symbol.clone()).collect()
    }

    /// Parameter symbols in order.
    #[must_use]
    pub fn param_symbols(&self) -> Vec<Expr> {
        self.params.iter().map(|s| s.symbol.clone()).collect()
    }

    /// Names of every symbol declared (time, c, constants, states, controls, parameters;
    /// with a free final time also `tf`, see [`Horizon::FreeFinal`]).
    #[must_use]
    pub fn declared_names(&self) -> Vec<String> {
        let mut v: Vec<String> = vec![sym_name(&self.time), sym_name(&self.homotopy)];
        if matches!(self.horizon, Horizon::FreeFinal { .. }) {
            v.push(sym_name(&crate::ocp::final_time()));
        }
        v.extend(self.constants.iter().map(|(s, _)| sym_name(s)));
        v.extend(self.states.iter().map(|s| sym_name(&s.symbol)));
        v.extend(self.controls.iter().map(|s| sym_name(&s.symbol)));
        v.extend(self.params.iter().map(|s| sym_name(&s.symbol)));
        v
    }

    /// A symbol name starting with `base` not yet declared (appends `_` until free).
    #[must_use]
    pub fn fresh_name(&self, base: &str) -> String {
        let used = self.declared_names();
        let mut name = base.to_owned();
        while used.contains(&name) {
            name.push('_');
        }
        name
    }

    /// Applies a simultaneous substitution to every expression of the problem.
    pub fn substitute_all(&mut self, pairs: &[(Expr, Expr)]) {
        let s = |e: &Expr| e.substitute(pairs);
        for f in &mut self.dynamics {
            *f = s(f);
        }
        self.running_cost = s(&self.running_cost);
        self.terminal_cost = s(&self.terminal_cost);
        for m in &mut self.mixed {
            m.h = s(&m.h);
            m.softness = s(&m.softness);
        }
        for g in &mut self.state_constraints {
            g.g = s(&g.g);
            g.kappa = s(&g.kappa);
            g.softness = s(&g.softness);
        }
        for k in &mut self.integrals {
            k.k = s(&k.k);
            k.value = s(&k.value);
        }
        for b in &mut self.boundary_equations {
            b.psi = s(&b.psi);
        }
        for st in &mut self.states {
            for bv in [&mut st.initial, &mut st.terminal] {
                if let EndCondition::Fixed(v) = bv {
                    *v = s(v);
                }
            }
        }
        if let Some(ts) = &mut self.time_scale {
            ts.duration = s(&ts.duration);
        }
        self.multiplier_scale = s(&self.multiplier_scale);
    }
}

/// The name of a symbol (empty for a non-symbol).
#[must_use]
pub(crate) fn sym_name(e: &Expr) -> String {
    e.as_symbol().unwrap_or("").to_owned()
}
