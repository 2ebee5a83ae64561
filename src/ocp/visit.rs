//! The one walk over every expression of an [`Ocp`]: validation, substitution and symbol
//! searches all go through it, so a new expression-bearing field is added in
//! [`walk_mut`] only.

use super::error::{Item, Place};
use super::model::{EndCondition, Ocp, StateConstraintMethod};
use crate::expr::Expr;

/// Which expression of an item a site is, where the item holds several.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExprRole {
    /// The item's one expression (a dynamics entry, a cost, `h`, `g`, `psi`, an integrand,
    /// a fixed end value, an integral target, the multiplier scale).
    Main,
    /// A lower bound of a control or parameter.
    Lower,
    /// An upper bound of a control or parameter.
    Upper,
    /// The FDA / Taylor look-ahead step `dt`.
    Dt,
    /// The FDA / Taylor offset `kappa`.
    Kappa,
    /// The softness `rho` of a mixed row or a converted state constraint.
    Softness,
    /// The penalty's `eps`.
    Eps,
}

/// Where an expression sits in an [`Ocp`]: the model item (as in [`crate::ocp::ModelError`],
/// so a file reader can point at it), the symbols it may use, which of the item's
/// expressions it is, and a phrase naming it for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct ExprSite {
    /// The model item.
    pub item: Item,
    /// Which symbols may appear there.
    pub place: Place,
    /// Which expression of the item.
    pub role: ExprRole,
    /// E.g. "the dynamics of `x1`", "the state constraint `speed`".
    pub context: String,
}

fn site(item: Item, place: Place, role: ExprRole, context: String) -> ExprSite {
    ExprSite { item, place, role, context }
}

/// Calls `f` on every expression of `o`, in the order of the fields of [`Ocp`]. The one
/// list of the model's expression-bearing fields.
fn walk_mut(o: &mut Ocp, f: &mut dyn FnMut(&ExprSite, &mut Expr)) {
    use ExprRole as R;
    for (i, s) in o.states.iter_mut().enumerate() {
        let name = s.name.clone();
        for (cond, item, end) in [
            (&mut s.initial, Item::InitialValue(i), "initial"),
            (&mut s.terminal, Item::FinalValue(i), "final"),
        ] {
            if let EndCondition::Fixed(v) = cond {
                f(&site(item, Place::Value, R::Main, format!("the {end} value of `{name}`")), v);
            }
        }
    }
    for (i, u) in o.controls.iter_mut().enumerate() {
        let ctx = format!("the bounds of control `{}`", u.name);
        for (e, role) in [(&mut u.lower, R::Lower), (&mut u.upper, R::Upper)] {
            if let Some(e) = e {
                f(&site(Item::ControlBounds(i), Place::Value, role, ctx.clone()), e);
            }
        }
    }
    for (i, b) in o.parameters.iter_mut().enumerate() {
        let ctx = format!("the bounds of parameter `{}`", b.name);
        for (e, role) in [(&mut b.lower, R::Lower), (&mut b.upper, R::Upper)] {
            if let Some(e) = e {
                f(&site(Item::ParameterBounds(i), Place::Value, role, ctx.clone()), e);
            }
        }
    }
    for (s, e) in o.states.iter().zip(o.dynamics.iter_mut()) {
        let ctx = format!("the dynamics of `{}`", s.name);
        f(&site(Item::Dynamics(s.name.clone()), Place::Path, R::Main, ctx), e);
    }
    f(&site(Item::RunningCost, Place::Path, R::Main, "the running cost".into()), &mut o.running_cost);
    f(&site(Item::TerminalCost, Place::Terminal, R::Main, "the terminal cost".into()), &mut o.terminal_cost);
    for (i, m) in o.mixed_constraints.iter_mut().enumerate() {
        let ctx = format!("the mixed constraint `{}`", m.name);
        f(&site(Item::MixedConstraint(i), Place::Path, R::Main, ctx.clone()), &mut m.h);
        f(&site(Item::MixedConstraintSoftness(i), Place::Value, R::Softness, ctx), &mut m.softness);
    }
    for (i, s) in o.state_constraints.iter_mut().enumerate() {
        let ctx = format!("the state constraint `{}`", s.name);
        f(&site(Item::StateConstraint(i), Place::StateConstraint, R::Main, ctx.clone()), &mut s.g);
        let method = Item::StateConstraintMethod(i);
        match &mut s.method {
            StateConstraintMethod::Fda { dt, kappa, softness } | StateConstraintMethod::Taylor { dt, kappa, softness, .. } => {
                f(&site(method.clone(), Place::Value, R::Dt, ctx.clone()), dt);
                f(&site(method, Place::Value, R::Kappa, ctx.clone()), kappa);
                f(&site(Item::StateConstraintSoftness(i), Place::Value, R::Softness, ctx), softness);
            }
            StateConstraintMethod::Penalty { eps } => f(&site(method, Place::Value, R::Eps, ctx), eps),
            StateConstraintMethod::Automatic { dt } => f(&site(method, Place::Value, R::Dt, ctx), dt),
            StateConstraintMethod::Scop => {}
        }
    }
    for (i, k) in o.integral_constraints.iter_mut().enumerate() {
        let ctx = format!("the integral constraint `{}`", k.name);
        f(&site(Item::IntegralConstraint(i), Place::Path, R::Main, ctx.clone()), &mut k.integrand);
        f(&site(Item::IntegralValue(i), Place::Value, R::Main, ctx), &mut k.value);
    }
    for (i, b) in o.boundary_equations.iter_mut().enumerate() {
        let ctx = format!("the boundary equation `{}`", b.name);
        f(&site(Item::BoundaryEquation(i), Place::Boundary, R::Main, ctx), &mut b.psi);
    }
    let aux = &mut o.homotopy.aux;
    for (i, e) in aux.dynamics.iter_mut().enumerate() {
        if let (Some(e), Some(s)) = (e, o.states.get(i)) {
            let ctx = format!("the auxiliary dynamics of `{}`", s.name);
            f(&site(Item::AuxDynamics(s.name.clone()), Place::Path, R::Main, ctx), e);
        }
    }
    if let Some(e) = &mut aux.running_cost {
        f(&site(Item::AuxRunningCost, Place::Path, R::Main, "the auxiliary running cost".into()), e);
    }
    if let Some(e) = &mut aux.terminal_cost {
        f(&site(Item::AuxTerminalCost, Place::Terminal, R::Main, "the auxiliary terminal cost".into()), e);
    }
    for (end, values) in [("initial", &mut aux.initial), ("final", &mut aux.terminal)] {
        for (i, e) in values.iter_mut().enumerate() {
            if let (Some(e), Some(s)) = (e, o.states.get(i)) {
                let item = if end == "initial" {
                    Item::AuxInitialValue(s.name.clone())
                } else {
                    Item::AuxFinalValue(s.name.clone())
                };
                f(&site(item, Place::Value, R::Main, format!("the auxiliary {end} value of `{}`", s.name)), e);
            }
        }
    }
    for (i, e) in aux.boundary_equations.iter_mut().enumerate() {
        if let Some(e) = e {
            let ctx = "an auxiliary boundary equation".to_owned();
            f(&site(Item::AuxBoundaryEquation(i), Place::Boundary, R::Main, ctx), e);
        }
    }
    if let Some(e) = &mut o.homotopy.multiplier_scale {
        f(&site(Item::MultiplierScale, Place::Value, R::Main, "the multiplier scale".into()), e);
    }
    if let Some(r) = &mut o.homotopy.regularization {
        let ctx = "the control regularization".to_owned();
        f(&site(Item::ControlRegularization, Place::Path, R::Main, ctx), &mut r.term);
    }
}

impl Ocp {
    /// Calls `f` on every expression of the problem with its [`ExprSite`], in the order of
    /// the fields of [`Ocp`] (states' fixed end values, bounds, dynamics, costs,
    /// constraints with their method parameters, boundary equations, the homotopy's
    /// auxiliary parts and multiplier scale).
    pub fn for_each_expr(&self, mut f: impl FnMut(&ExprSite, &Expr)) {
        // Cloning an `Ocp` copies handles of the hash-consed expressions, not the graphs.
        let mut o = self.clone();
        walk_mut(&mut o, &mut |s, e| f(s, e));
    }

    /// The problem with every expression `e` (at site `s`) replaced by `f(s, e)`.
    #[must_use]
    pub fn map_exprs(&self, mut f: impl FnMut(&ExprSite, &Expr) -> Expr) -> Ocp {
        let mut o = self.clone();
        walk_mut(&mut o, &mut |s, e| *e = f(s, e));
        o
    }

    /// The problem with the simultaneous substitution `pairs` applied to every expression.
    #[must_use]
    pub fn substitute_all(&self, pairs: &[(Expr, Expr)]) -> Ocp {
        self.map_exprs(|_, e| e.substitute(pairs))
    }

    /// Whether any expression of the problem uses the symbol `name`.
    #[must_use]
    pub fn uses_symbol(&self, name: &str) -> bool {
        let s = Expr::symbol(name);
        let mut used = false;
        self.for_each_expr(|_, e| used = used || e.depends_on(&s));
        used
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocp::{Compare, HomotopyPowers, Schedule, StateConstraintMethod};

    /// A problem that uses the constant `k` in every expression-bearing field.
    fn marked() -> Ocp {
        let mut b = Ocp::builder("marked");
        let k = b.constant("k", 0.5);
        let x = b.state("x");
        let y = b.state("y");
        let u = b.control("u");
        let p = b.parameter("p", 1.0);
        b.bounds(&u, -10.0 - &k, 10.0 + &k);
        b.bounds(&p, -5.0 * &k, 5.0 * &k);
        b.dynamics(&x, &y + &k * &u + &p);
        b.dynamics(&y, &u - &k);
        b.running_cost(&k * u.powi(2));
        b.terminal_cost(&k * x.powi(2));
        b.horizon(0.0, 1.0);
        b.initial(&x, k.clone()).terminal(&x, 1.0 + &k);
        b.initial(&y, 0.5 * &k);
        b.soft_mixed_constraint("h", (&u + &x).at_most(&k + 3.0), 0.1 * &k);
        b.state_constraint(
            "g1",
            (&x + &k).at_most(2.0),
            StateConstraintMethod::fda(&k * 0.01).with_kappa(&k * 0.001).with_softness(&k * 0.001),
        );
        b.state_constraint("g2", (&y - &k).at_most(2.0), StateConstraintMethod::penalty(&k * 0.01));
        b.integral_constraint("int", &u * &k, 2.0 * &k);
        let y_f = b.at_end(&y);
        b.boundary_equation("psi", &y_f - &k);
        b.aux_dynamics(&y, &k * &u);
        b.aux_running_cost(&k * u.powi(2) + 1.0);
        b.aux_terminal_cost(&k * &x);
        b.aux_initial(&x, 2.0 * &k);
        b.aux_terminal(&x, 3.0 * &k);
        b.aux_boundary_equation(0, &y_f - 2.0 * &k);
        b.homotopy_powers(HomotopyPowers::default());
        b.multiplier_scale(&k * crate::ocp::homotopy_parameter());
        b.schedule(Schedule { name: "s".into(), stages: vec![] });
        b.build().expect("the marked model is valid")
    }

    #[test]
    fn visitor_reaches_every_expression() {
        let o = marked();
        let k = Expr::symbol("k");
        let mut count = 0;
        o.for_each_expr(|s, e| {
            count += 1;
            assert!(e.depends_on(&k), "{}: {e} does not use the marker", s.context);
        });
        // 3 fixed ends, 4 bounds, 2 dynamics, 2 costs, 2 mixed, 3 + 1 + 2 state-constraint,
        // 2 integral, 1 boundary, 6 aux parts, 1 multiplier scale.
        assert_eq!(count, 29);
        let replaced = o.substitute_all(&[(k.clone(), Expr::constant(0.25))]);
        assert!(!replaced.uses_symbol("k"));
        // Nothing outside the visitor's reach still mentions `k`: the Debug text of the
        // whole model names it only as the constant's declaration.
        let text = format!("{replaced:?}");
        assert_eq!(text.matches("\"k\"").count(), 1, "{text}");
        assert!(o.uses_symbol("k"));
    }

    #[test]
    fn sites_name_their_items() {
        let mut sites = Vec::new();
        marked().for_each_expr(|s, _| sites.push(s.clone()));
        let g1 = sites.iter().find(|s| s.item == Item::StateConstraintMethod(0) && s.role == ExprRole::Dt).unwrap();
        assert_eq!(g1.place, Place::Value);
        assert_eq!(g1.context, "the state constraint `g1`");
        let f = sites.iter().find(|s| s.item == Item::Dynamics("y".into())).unwrap();
        assert_eq!(f.place, Place::Path);
    }
}
