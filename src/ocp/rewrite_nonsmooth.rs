//! The split of an L1 control cost (`abs(u)` in the running cost) into two nonnegative
//! controls, `u = u_pos - u_neg`, `abs(u) -> u_pos + u_neg`: the standard linear-programming
//! reformulation of `|u|` (e.g. Betts, Practical Methods for Optimal Control, 2nd ed. 2010,
//! sec. 4.12, "slack variables" for the L1 norm).
//!
//! Why it is exact: every other expression sees `u` only through `u_pos - u_neg`, and
//! `u_pos + u_neg >= |u_pos - u_neg|` with equality iff one of them is 0; with a nonnegative
//! weight on the term, replacing `(u_pos, u_neg)` by `(max(u, 0), max(-u, 0))` keeps every
//! constraint and does not raise the cost, so a minimizer has one of them at 0 and the two
//! problems have the same optimal value and the same `u`. The box is preserved when
//! `lo <= 0 <= hi` (`u_pos - u_neg` then ranges over `[lo, hi]`).
//!
//! Why it helps the indirect method: `H` becomes piecewise linear with bounds instead of a
//! kink at `u = 0`, which the active-set law handles (the dead zone `|lambda| < 1` is a box
//! face); and the term's weight is continued from 0 (a stage on a new constant), so the
//! first solve, from costates 0, does not start inside the dead zone, where the controls
//! do not respond to the costates and the Newton matrix is singular.

use super::model::{Constant, ContinuationParameter, Control, Ocp, Spacing, Stage, StagePath, HOMOTOPY};
use super::rewrite_plain::PlainRewrite;
use crate::expr::{max, Expr, Func1, Func2, Node};

/// The base name of the weight on the split L1 terms (a number is appended if taken).
pub const ABS_WEIGHT: &str = "abs_weight";

/// Whether `e` has a piecewise node (`abs`, `sign`, `min`, `max`, `select`) whose
/// argument depends on `u`, other than `allowed` itself.
fn has_other_kink(e: &Expr, u: &Expr, allowed: Option<&Expr>) -> bool {
    e.postorder().iter().any(|n| {
        if Some(n) == allowed {
            return false;
        }
        match n.node() {
            Node::Call1(Func1::Abs | Func1::Sign, a) => a.depends_on(u),
            Node::Call2(Func2::Min | Func2::Max, a, b) => a.depends_on(u) || b.depends_on(u),
            Node::Select(c, t, f) => c.depends_on(u) || t.depends_on(u) || f.depends_on(u),
            _ => false,
        }
    })
}

impl Ocp {
    /// Whether the control at `index` qualifies for the split (module doc): `abs(u)` occurs
    /// in the running cost and only there, `L` is affine in `abs(u)` with a weight of
    /// constants (and `c`) that is `>= 0` at `c = 0` and `c = 1`, no other piecewise
    /// function of `u` occurs anywhere, and `lo <= 0 <= hi` at `c = 0` and `c = 1`.
    #[must_use]
    pub fn abs_split_applies(&self, index: usize) -> bool {
        let Some(ctrl) = self.controls.get(index) else { return false };
        let u = Expr::symbol(&ctrl.name);
        let abs_u = Expr::call1(Func1::Abs, &u);
        let mut other = false;
        self.for_each_expr(|site, e| {
            let is_running = site.item == super::error::Item::RunningCost;
            other = other || has_other_kink(e, &u, is_running.then_some(&abs_u));
        });
        if other || !self.running_cost.depends_on(&abs_u) {
            return false;
        }
        let a = Expr::symbol(&self.fresh_symbol_name("abs_term"));
        let weight = self.running_cost.substitute(&[(abs_u, a.clone())]).diff(&a);
        let only_constants = weight
            .free_symbols()
            .iter()
            .all(|n| n == HOMOTOPY || self.constant_value(n).is_some());
        if weight.depends_on(&a) || !only_constants {
            return false;
        }
        let nonnegative = |e: &Expr, sign: f64| self.values_at_ends(e).is_some_and(|v| v.iter().all(|&x| sign * x >= 0.0));
        nonnegative(&weight, 1.0)
            && ctrl.lower.as_ref().is_none_or(|lo| nonnegative(lo, -1.0))
            && ctrl.upper.as_ref().is_none_or(|hi| nonnegative(hi, 1.0))
    }

    /// The problem with every control that qualifies ([`Ocp::abs_split_applies`]) split into
    /// `u_pos - u_neg` (module doc), and the rewrites done. The weight of the split terms is
    /// one new constant ([`ABS_WEIGHT`], declared 1), continued from 0 to 1 by a stage in
    /// [`super::HomotopySpec::solver_stages`]. Unchanged (and no rewrite) when none qualifies.
    #[must_use]
    pub fn split_abs_controls(&self) -> (Ocp, Vec<PlainRewrite>) {
        let mut o = self.clone();
        let mut rewrites = Vec::new();
        let mut weight: Option<String> = None;
        let mut i = 0;
        while i < o.controls.len() {
            if !o.abs_split_applies(i) {
                i += 1;
                continue;
            }
            let w = weight
                .get_or_insert_with(|| {
                    let name = o.fresh_symbol_name(ABS_WEIGHT);
                    o.constants.push(Constant {
                        name: name.clone(),
                        value: 1.0,
                    });
                    o.homotopy.solver_stages.push(Stage {
                        parameter: ContinuationParameter::Constant(name.clone()),
                        path: StagePath::Automatic {
                            from: 0.0,
                            to: 1.0,
                            spacing: Spacing::Linear,
                        },
                    });
                    name
                })
                .clone();
            rewrites.push(o.split_control(i, &w));
            i += 2;
        }
        (o, rewrites)
    }

    /// Splits the control at `index` in place (it qualifies), the L1 term weighted by the
    /// constant `weight`.
    fn split_control(&mut self, index: usize, weight: &str) -> PlainRewrite {
        let ctrl = self.controls.remove(index);
        let positive = self.fresh_symbol_name(&format!("{}_pos", ctrl.name));
        // Reserve the first name before asking for the second.
        self.controls.insert(
            index,
            Control {
                name: positive.clone(),
                lower: Some(Expr::zero()),
                upper: ctrl.upper.as_ref().map(|hi| max(hi, 0.0)),
            },
        );
        let negative = self.fresh_symbol_name(&format!("{}_neg", ctrl.name));
        self.controls.insert(
            index + 1,
            Control {
                name: negative.clone(),
                lower: Some(Expr::zero()),
                upper: ctrl.lower.as_ref().map(|lo| max(-lo, 0.0)),
            },
        );
        let (u, p, n) = (Expr::symbol(&ctrl.name), Expr::symbol(&positive), Expr::symbol(&negative));
        let pairs = [
            (Expr::call1(Func1::Abs, &u), Expr::symbol(weight) * (&p + &n)),
            (u, &p - &n),
        ];
        *self = self.substitute_all(&pairs);
        PlainRewrite::AbsSplit {
            control: ctrl.name,
            index,
            positive,
            negative,
            weight: weight.to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::{abs, Expr};
    use crate::ocp::{ContinuationParameter, Ocp, PlainRewrite, StagePath};

    /// min int w |u| + q u^2 dt, x' = u, u in [lo, hi].
    fn fuel(lo: f64, hi: f64, w: f64, q: f64) -> Ocp {
        let mut b = Ocp::builder("fuel");
        let wk = b.constant("w", w);
        let x = b.state("x");
        let u = b.control("u");
        b.bounds(&u, lo, hi);
        b.dynamics(&x, u.clone());
        b.running_cost(wk * abs(&u) + q * u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.5]);
        b.build().unwrap()
    }

    #[test]
    fn the_split_model_has_two_nonnegative_controls_and_the_weight_stage() {
        let o = fuel(-1.0, 2.0, 1.0, 0.0);
        let (s, rw) = o.split_abs_controls();
        assert_eq!(
            rw,
            vec![PlainRewrite::AbsSplit {
                control: "u".into(),
                index: 0,
                positive: "u_pos".into(),
                negative: "u_neg".into(),
                weight: "abs_weight".into(),
            }]
        );
        let names: Vec<&str> = s.controls.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["u_pos", "u_neg"]);
        let val = |e: &Option<Expr>| s.eval_value(e.as_ref().unwrap(), 1.0).unwrap();
        assert_eq!([val(&s.controls[0].lower), val(&s.controls[0].upper)], [0.0, 2.0]);
        assert_eq!([val(&s.controls[1].lower), val(&s.controls[1].upper)], [0.0, 1.0]);
        let (p, n, wt) = (Expr::symbol("u_pos"), Expr::symbol("u_neg"), Expr::symbol("abs_weight"));
        assert_eq!(s.dynamics[0], &p - &n);
        assert_eq!(s.running_cost, Expr::symbol("w") * (wt * (&p + &n)));
        assert_eq!(s.constant_value("abs_weight"), Some(1.0));
        let st = &s.homotopy.solver_stages;
        assert_eq!(st.len(), 1);
        assert_eq!(st[0].parameter, ContinuationParameter::Constant("abs_weight".into()));
        assert_eq!((st[0].path.start(), st[0].path.end()), (0.0, 1.0));
        assert!(matches!(st[0].path, StagePath::Automatic { .. }));
        s.validate().unwrap();
    }

    #[test]
    fn bounds_as_expressions_stay_expressions() {
        let mut b = Ocp::builder("fuel");
        let umax = b.constant("umax", 3.0);
        let x = b.state("x");
        let u = b.control("u");
        b.bounds(&u, -&umax, &umax);
        b.dynamics(&x, u.clone());
        b.running_cost(abs(&u));
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.5]);
        let o = b.build().unwrap();
        let (mut s, _) = o.split_abs_controls();
        let hi = s.controls[0].upper.clone().unwrap();
        assert!(hi.depends_on(&umax));
        s.constants.iter_mut().find(|k| k.name == "umax").unwrap().value = 5.0;
        assert_eq!(s.eval_value(&hi, 1.0).unwrap(), 5.0);
        assert_eq!(s.eval_value(s.controls[1].upper.as_ref().unwrap(), 1.0).unwrap(), 5.0);
    }

    #[test]
    fn the_split_applies_only_where_it_is_exact() {
        // A one-sided box: u_pos - u_neg would not reach lo = 0.5.
        assert!(!fuel(0.5, 1.0, 1.0, 0.0).abs_split_applies(0));
        // A negative weight: the split is not exact (the minimizer would take both > 0).
        assert!(!fuel(-1.0, 1.0, -1.0, 0.0).abs_split_applies(0));
        // Smooth terms beside it are fine.
        assert!(fuel(-1.0, 1.0, 2.0, 0.5).abs_split_applies(0));
        // abs(u) in the dynamics, or abs of something else of u, or nonlinear in abs(u).
        let mut d = fuel(-1.0, 1.0, 1.0, 0.0);
        d.dynamics[0] = abs(Expr::symbol("u"));
        assert!(!d.abs_split_applies(0));
        let mut n = fuel(-1.0, 1.0, 1.0, 0.0);
        n.running_cost = abs(Expr::symbol("u") - 0.1);
        assert!(!n.abs_split_applies(0));
        n.running_cost = abs(Expr::symbol("u")).powi(2);
        assert!(!n.abs_split_applies(0));
        n.running_cost = Expr::symbol("x") * abs(Expr::symbol("u"));
        assert!(!n.abs_split_applies(0));
        // No abs at all: nothing to do.
        let mut p = fuel(-1.0, 1.0, 1.0, 0.0);
        p.running_cost = Expr::symbol("u").powi(2);
        assert_eq!(p.split_abs_controls(), (p.clone(), vec![]));
    }
}
