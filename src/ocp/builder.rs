//! [`OcpBuilder`]: the Rust API that builds an [`Ocp`] with operator overloading on
//! [`Expr`]. The problem-file reader uses the same builder, so both give the same `Ocp`.
//!
//! ```ignore
//! use pontryagin::expr::sin;
//! use pontryagin::ocp::{Compare, Ocp, StateConstraintMethod};
//! let mut b = Ocp::builder("one-link");
//! let (x1, x2) = (b.state("x1"), b.state("x2"));
//! let u = b.control("u");
//! b.bounds(&u, -10.0, 10.0);
//! b.dynamics(&x1, &x2);
//! b.dynamics(&x2, -9.8 * sin(&x1) - 3.0 * &x2 + 0.5 * &u);
//! b.running_cost(0.5 * ((&x1 - 0.4).powi(2) + (&u - 7.63).powi(2)));
//! b.state_constraint("speed", x2.at_most(0.4), StateConstraintMethod::fda(1e-3));
//! b.horizon(0.0, 2.0).initial_state([0.0, 0.0]).final_state([0.4, 0.0]);
//! let ocp = b.build()?;
//! ```

use super::error::{Item, ModelError, ModelErrorKind, ModelErrors, SymbolKind};
use super::model::*;
use super::suggest::suggest;
use crate::expr::Expr;

/// Builds an [`Ocp`]; [`OcpBuilder::build`] assembles and validates it.
#[derive(Debug, Clone)]
pub struct OcpBuilder {
    ocp: Ocp,
    dynamics: Vec<(Expr, Expr)>,
    aux_dynamics: Vec<(Expr, Expr)>,
    aux_initial: Vec<(Expr, Expr)>,
    aux_final: Vec<(Expr, Expr)>,
    aux_equations: Vec<(usize, Expr)>,
    parameter_start: Vec<(Expr, f64)>,
    errors: Vec<ModelError>,
}

impl OcpBuilder {
    /// An empty problem on `[0, 1]` with zero costs.
    #[must_use]
    pub fn new(name: &str) -> Self {
        OcpBuilder {
            ocp: Ocp {
                name: name.to_string(),
                description: String::new(),
                constants: Vec::new(),
                states: Vec::new(),
                controls: Vec::new(),
                parameters: Vec::new(),
                horizon: Horizon {
                    t0: 0.0,
                    tf: FinalTime::Fixed(1.0),
                },
                dynamics: Vec::new(),
                running_cost: Expr::constant(0.0),
                terminal_cost: Expr::constant(0.0),
                mixed_constraints: Vec::new(),
                state_constraints: Vec::new(),
                integral_constraints: Vec::new(),
                boundary_equations: Vec::new(),
                homotopy: HomotopySpec::default(),
            },
            dynamics: Vec::new(),
            aux_dynamics: Vec::new(),
            aux_initial: Vec::new(),
            aux_final: Vec::new(),
            aux_equations: Vec::new(),
            parameter_start: Vec::new(),
            errors: Vec::new(),
        }
    }

    /// Sets the free-text description.
    pub fn description(&mut self, text: &str) -> &mut Self {
        self.ocp.description = text.to_string();
        self
    }

    /// Declares a named constant; returns its symbol (the value is not substituted).
    pub fn constant(&mut self, name: &str, value: f64) -> Expr {
        self.ocp.constants.push(Constant {
            name: name.into(),
            value,
        });
        Expr::symbol(name)
    }

    /// Declares a state (free at both ends until fixed); returns its symbol.
    pub fn state(&mut self, name: &str) -> Expr {
        self.ocp.states.push(State {
            name: name.into(),
            initial: EndCondition::Free,
            terminal: EndCondition::Free,
        });
        Expr::symbol(name)
    }

    /// Declares an unbounded control; returns its symbol. See [`OcpBuilder::bounds`].
    pub fn control(&mut self, name: &str) -> Expr {
        self.ocp.controls.push(Control {
            name: name.into(),
            lower: None,
            upper: None,
        });
        Expr::symbol(name)
    }

    /// Declares an unknown parameter with a guess; returns its symbol.
    pub fn parameter(&mut self, name: &str, guess: f64) -> Expr {
        self.ocp.parameters.push(Parameter {
            name: name.into(),
            guess,
            lower: None,
            upper: None,
        });
        Expr::symbol(name)
    }

    /// `lower <= var <= upper` for a control or parameter `var`.
    pub fn bounds(&mut self, var: &Expr, lower: impl Into<Expr>, upper: impl Into<Expr>) -> &mut Self {
        self.set_bounds(var, Some(lower.into()), Some(upper.into()))
    }
    /// `lower <= var` for a control or parameter `var`.
    pub fn lower_bound(&mut self, var: &Expr, lower: impl Into<Expr>) -> &mut Self {
        self.set_bounds(var, Some(lower.into()), None)
    }
    /// `var <= upper` for a control or parameter `var`.
    pub fn upper_bound(&mut self, var: &Expr, upper: impl Into<Expr>) -> &mut Self {
        self.set_bounds(var, None, Some(upper.into()))
    }

    fn set_bounds(&mut self, var: &Expr, lower: Option<Expr>, upper: Option<Expr>) -> &mut Self {
        let name = var.as_symbol().unwrap_or_default().to_string();
        if let Some(u) = self.ocp.controls.iter_mut().find(|u| u.name == name) {
            if lower.is_some() {
                u.lower = lower;
            }
            if upper.is_some() {
                u.upper = upper;
            }
        } else if let Some(b) = self.ocp.parameters.iter_mut().find(|b| b.name == name) {
            if lower.is_some() {
                b.lower = lower;
            }
            if upper.is_some() {
                b.upper = upper;
            }
        } else {
            let actual = self.kind_of(&name);
            self.error(ModelErrorKind::NotBoundable { name: var.to_string(), actual }, Item::Model, "");
        }
        self
    }

    /// Fixed horizon `[t0, tf]`.
    pub fn horizon(&mut self, t0: f64, tf: f64) -> &mut Self {
        self.ocp.horizon = Horizon {
            t0,
            tf: FinalTime::Fixed(tf),
        };
        self
    }

    /// Horizon `[t0, tf]` with a free final time, starting from `guess`, optionally bounded.
    pub fn free_final_time(&mut self, t0: f64, guess: f64, lower: Option<f64>, upper: Option<f64>) -> &mut Self {
        self.ocp.horizon = Horizon {
            t0,
            tf: FinalTime::Free { guess, lower, upper },
        };
        self
    }

    /// `state' = f`.
    pub fn dynamics(&mut self, state: &Expr, f: impl Into<Expr>) -> &mut Self {
        self.dynamics.push((state.clone(), f.into()));
        self
    }

    /// The running cost `L`.
    pub fn running_cost(&mut self, l: impl Into<Expr>) -> &mut Self {
        self.ocp.running_cost = l.into();
        self
    }

    /// The terminal cost `phi`, written with the state symbols (meaning their values at tf).
    pub fn terminal_cost(&mut self, phi: impl Into<Expr>) -> &mut Self {
        self.ocp.terminal_cost = phi.into();
        self
    }

    /// Fixes `state(t0) = value`.
    pub fn initial(&mut self, state: &Expr, value: impl Into<Expr>) -> &mut Self {
        let value = value.into();
        if let Some(i) = self.state_index(state, "an initial value") {
            self.ocp.states[i].initial = EndCondition::Fixed(value);
        }
        self
    }

    /// Fixes `state(tf) = value`.
    pub fn terminal(&mut self, state: &Expr, value: impl Into<Expr>) -> &mut Self {
        let value = value.into();
        if let Some(i) = self.state_index(state, "a final value") {
            self.ocp.states[i].terminal = EndCondition::Fixed(value);
        }
        self
    }

    /// Fixes all initial values, in state order (the count must match the states declared).
    pub fn initial_state<I: IntoIterator<Item = f64>>(&mut self, values: I) -> &mut Self {
        let values: Vec<f64> = values.into_iter().collect();
        if self.check_len("initial state", values.len()) {
            for (s, v) in self.ocp.states.iter_mut().zip(values) {
                s.initial = EndCondition::Fixed(Expr::constant(v));
            }
        }
        self
    }

    /// Fixes all final values, in state order (the count must match the states declared).
    pub fn final_state<I: IntoIterator<Item = f64>>(&mut self, values: I) -> &mut Self {
        let values: Vec<f64> = values.into_iter().collect();
        if self.check_len("final state", values.len()) {
            for (s, v) in self.ocp.states.iter_mut().zip(values) {
                s.terminal = EndCondition::Fixed(Expr::constant(v));
            }
        }
        self
    }

    /// The symbol `x_0` standing for `state(t0)` in boundary equations.
    #[must_use]
    pub fn at_start(&self, state: &Expr) -> Expr {
        Expr::symbol(&initial_symbol_name(state.as_symbol().unwrap_or("?")))
    }

    /// The symbol `x_f` standing for `state(tf)` in boundary equations.
    #[must_use]
    pub fn at_end(&self, state: &Expr) -> Expr {
        Expr::symbol(&final_symbol_name(state.as_symbol().unwrap_or("?")))
    }

    /// A mixed constraint `h(x, u, b, t) <= 0`.
    pub fn mixed_constraint(&mut self, name: &str, c: Inequality) -> &mut Self {
        self.soft_mixed_constraint(name, c, 0.0)
    }

    /// A mixed constraint `h(x, u, b, t) <= 0` that the indirect control law enforces as
    /// `h - rho mu <= 0` (softness `rho >= 0`, constants and `c`; see
    /// [`StateConstraintMethod::with_softness`]).
    pub fn soft_mixed_constraint(&mut self, name: &str, c: Inequality, softness: impl Into<Expr>) -> &mut Self {
        self.ocp.mixed_constraints.push(MixedConstraint {
            name: name.into(),
            h: c.g,
            softness: softness.into(),
        });
        self
    }

    /// A state constraint `g(x, b, t) <= 0` handled by `method`.
    pub fn state_constraint(&mut self, name: &str, c: Inequality, method: StateConstraintMethod) -> &mut Self {
        self.ocp.state_constraints.push(StateConstraint {
            name: name.into(),
            g: c.g,
            method,
        });
        self
    }

    /// `int k dt = value`.
    pub fn integral_constraint(&mut self, name: &str, integrand: impl Into<Expr>, value: impl Into<Expr>) -> &mut Self {
        self.integral_relation(name, integrand, Relation::Equal, value)
    }

    /// `int k dt = value`, `<= value` or `>= value`.
    pub fn integral_relation(
        &mut self,
        name: &str,
        integrand: impl Into<Expr>,
        relation: Relation,
        value: impl Into<Expr>,
    ) -> &mut Self {
        self.ocp.integral_constraints.push(IntegralConstraint {
            name: name.into(),
            integrand: integrand.into(),
            relation,
            value: value.into(),
        });
        self
    }

    /// A general boundary condition `psi = 0` (use [`OcpBuilder::at_start`] / `at_end`).
    pub fn boundary_equation(&mut self, name: &str, psi: impl Into<Expr>) -> &mut Self {
        self.ocp.boundary_equations.push(BoundaryEquation {
            name: name.into(),
            psi: psi.into(),
            kind: BoundaryKind::Equation,
        });
        self
    }

    /// A boundary inequality `g <= 0` in the boundary symbols (e.g. `x_f - a` for `x(tf) <= a`).
    pub fn boundary_inequality(&mut self, name: &str, g: impl Into<Expr>) -> &mut Self {
        self.ocp.boundary_equations.push(BoundaryEquation {
            name: name.into(),
            psi: g.into(),
            kind: BoundaryKind::Inequality,
        });
        self
    }

    /// Auxiliary dynamics `f_hat` of a state (eq 16).
    pub fn aux_dynamics(&mut self, state: &Expr, f_hat: impl Into<Expr>) -> &mut Self {
        self.aux_dynamics.push((state.clone(), f_hat.into()));
        self
    }
    /// Auxiliary running cost `L_hat` (eq 17).
    pub fn aux_running_cost(&mut self, l_hat: impl Into<Expr>) -> &mut Self {
        self.ocp.homotopy.aux.running_cost = Some(l_hat.into());
        self
    }
    /// Auxiliary terminal cost `phi_hat` (eq 17).
    pub fn aux_terminal_cost(&mut self, phi_hat: impl Into<Expr>) -> &mut Self {
        self.ocp.homotopy.aux.terminal_cost = Some(phi_hat.into());
        self
    }
    /// Auxiliary initial value of a state fixed at t0 (eq 18).
    pub fn aux_initial(&mut self, state: &Expr, value: impl Into<Expr>) -> &mut Self {
        self.aux_initial.push((state.clone(), value.into()));
        self
    }
    /// Auxiliary final value of a state fixed at tf (eq 18).
    pub fn aux_terminal(&mut self, state: &Expr, value: impl Into<Expr>) -> &mut Self {
        self.aux_final.push((state.clone(), value.into()));
        self
    }
    /// Auxiliary form `B_hat` of boundary equation number `index` (0-based, eq 18).
    pub fn aux_boundary_equation(&mut self, index: usize, psi_hat: impl Into<Expr>) -> &mut Self {
        self.aux_equations.push((index, psi_hat.into()));
        self
    }
    /// Start value `b0` of a parameter (eq 19).
    pub fn parameter_start(&mut self, parameter: &Expr, b0: f64) -> &mut Self {
        self.parameter_start.push((parameter.clone(), b0));
        self
    }
    /// Homotopy powers n_s, n_p, n_B, n_b.
    pub fn homotopy_powers(&mut self, powers: HomotopyPowers) -> &mut Self {
        self.ocp.homotopy.powers = powers;
        self
    }
    /// Factor on the constraint multipliers (the paper's `c mu`, eq 38).
    pub fn multiplier_scale(&mut self, s: impl Into<Expr>) -> &mut Self {
        self.ocp.homotopy.multiplier_scale = Some(s.into());
        self
    }
    /// Adds a continuation schedule (the first added is the default).
    pub fn schedule(&mut self, schedule: Schedule) -> &mut Self {
        self.ocp.homotopy.schedules.push(schedule);
        self
    }

    /// Assembles the dynamics and auxiliary parts in state order, then runs
    /// [`Ocp::validate`]. Returns every error found.
    pub fn build(mut self) -> Result<Ocp, ModelErrors> {
        let n = self.ocp.states.len();
        let mut dynamics: Vec<Option<Expr>> = vec![None; n];
        for (target, f) in std::mem::take(&mut self.dynamics) {
            let name = target.as_symbol().map(str::to_string).unwrap_or_else(|| target.to_string());
            match self.state_position(&name) {
                Some(i) if dynamics[i].is_some() => self.error(
                    ModelErrorKind::DuplicateDynamics { state: name.clone() },
                    Item::Dynamics(name),
                    "",
                ),
                Some(i) => dynamics[i] = Some(f),
                None => self.not_a_state(name.clone(), Item::Dynamics(name), "[dynamics]"),
            }
        }
        for (i, d) in dynamics.iter().enumerate() {
            if d.is_none() {
                let state = self.ocp.states[i].name.clone();
                self.error(ModelErrorKind::MissingDynamics { state }, Item::State(i), "");
            }
        }
        self.ocp.dynamics = dynamics
            .into_iter()
            .map(|d| d.unwrap_or_else(|| Expr::constant(0.0)))
            .collect();

        let aux_dyn = { let e = std::mem::take(&mut self.aux_dynamics); self.per_state(e, Item::AuxDynamics, "the auxiliary dynamics") };
        let aux_init = { let e = std::mem::take(&mut self.aux_initial); self.per_state(e, Item::AuxInitialValue, "the auxiliary initial values") };
        let aux_fin = { let e = std::mem::take(&mut self.aux_final); self.per_state(e, Item::AuxFinalValue, "the auxiliary final values") };
        let aux = &mut self.ocp.homotopy.aux;
        aux.dynamics = aux_dyn;
        aux.initial = aux_init;
        aux.terminal = aux_fin;

        let m = self.ocp.boundary_equations.len();
        let mut eqs: Vec<Option<Expr>> = vec![None; m];
        for (index, e) in std::mem::take(&mut self.aux_equations) {
            if index < m {
                eqs[index] = Some(e);
            } else {
                self.error(
                    ModelErrorKind::AuxWithoutEquation { index: index + 1, count: m },
                    Item::AuxBoundaryEquation(index),
                    "",
                );
            }
        }
        self.ocp.homotopy.aux.boundary_equations = if eqs.iter().any(Option::is_some) { eqs } else { Vec::new() };

        let p = self.ocp.parameters.len();
        let mut starts: Vec<Option<f64>> = vec![None; p];
        for (param, b0) in std::mem::take(&mut self.parameter_start) {
            let name = param.as_symbol().map(str::to_string).unwrap_or_else(|| param.to_string());
            match self.ocp.parameters.iter().position(|b| b.name == name) {
                Some(i) => starts[i] = Some(b0),
                None => {
                    let suggestion = suggest(&name, self.ocp.parameters.iter().map(|b| b.name.as_str()));
                    self.error(
                        ModelErrorKind::NotAParameter { name: name.clone(), suggestion },
                        Item::AuxParameterStart(name),
                        "the parameter start values",
                    );
                }
            }
        }
        self.ocp.homotopy.aux.parameter_start = if starts.iter().any(Option::is_some) { starts } else { Vec::new() };

        let mut errors = std::mem::take(&mut self.errors);
        if let Err(ModelErrors(more)) = self.ocp.validate() {
            errors.extend(more);
        }
        if errors.is_empty() {
            Ok(self.ocp)
        } else {
            Err(ModelErrors(errors))
        }
    }

    /// Entries by state into a per-state vector (empty if there are none).
    fn per_state(
        &mut self,
        entries: Vec<(Expr, Expr)>,
        item: fn(String) -> Item,
        context: &str,
    ) -> Vec<Option<Expr>> {
        if entries.is_empty() {
            return Vec::new();
        }
        let mut out = vec![None; self.ocp.states.len()];
        for (target, e) in entries {
            let name = target.as_symbol().map(str::to_string).unwrap_or_else(|| target.to_string());
            match self.state_position(&name) {
                Some(i) => out[i] = Some(e),
                None => self.not_a_state(name.clone(), item(name), context),
            }
        }
        out
    }

    fn not_a_state(&mut self, name: String, item: Item, context: &str) {
        let actual = self.kind_of(&name);
        let suggestion = if actual.is_none() {
            suggest(&name, self.ocp.states.iter().map(|s| s.name.as_str()))
        } else {
            None
        };
        self.error(ModelErrorKind::NotAState { name, actual, suggestion }, item, context);
    }

    fn state_position(&self, name: &str) -> Option<usize> {
        self.ocp.states.iter().position(|s| s.name == name)
    }

    fn state_index(&mut self, state: &Expr, what: &str) -> Option<usize> {
        let name = state.as_symbol().map(str::to_string).unwrap_or_else(|| state.to_string());
        let i = self.state_position(&name);
        if i.is_none() {
            self.not_a_state(name, Item::Model, &format!("{what} (only states have boundary values)"));
        }
        i
    }

    fn check_len(&mut self, what: &str, found: usize) -> bool {
        let expected = self.ocp.states.len();
        if found != expected {
            self.error(
                ModelErrorKind::SizeMismatch { what: format!("the {what}"), expected, found },
                Item::Model,
                "",
            );
        }
        found == expected
    }

    fn kind_of(&self, name: &str) -> Option<SymbolKind> {
        let o = &self.ocp;
        if o.states.iter().any(|s| s.name == name) {
            Some(SymbolKind::State)
        } else if o.controls.iter().any(|s| s.name == name) {
            Some(SymbolKind::Control)
        } else if o.parameters.iter().any(|s| s.name == name) {
            Some(SymbolKind::Parameter)
        } else if o.constants.iter().any(|s| s.name == name) {
            Some(SymbolKind::Constant)
        } else {
            None
        }
    }

    fn error(&mut self, kind: ModelErrorKind, item: Item, context: &str) {
        self.errors.push(ModelError {
            kind,
            item,
            context: context.to_string(),
        });
    }
}
