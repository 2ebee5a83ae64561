//! Rewrites of a model that keep it a model: a constraint's method switched, every row made
//! soft. Used by the command line (`--method`, `--softness`, `compare`) and by SCOP.

use super::model::{ContinuationParameter, Ocp, StateConstraintMethod};
use crate::expr::Expr;

impl Ocp {
    /// The problem with every state constraint's method replaced by `method` (see
    /// [`Ocp::map_state_constraint_methods`]).
    #[must_use]
    pub fn with_state_constraint_method(&self, method: &StateConstraintMethod) -> Ocp {
        self.map_state_constraint_methods(|_| method.clone())
    }

    /// The problem with each state constraint's method `m` replaced by `f(m)`, and the
    /// continuation stages in a constant that no expression uses any more dropped (e.g.
    /// van_der_pol's FDA `dt` stage when the constraint becomes a penalty).
    #[must_use]
    pub fn map_state_constraint_methods(&self, f: impl Fn(&StateConstraintMethod) -> StateConstraintMethod) -> Ocp {
        let mut o = self.clone();
        for s in &mut o.state_constraints {
            s.method = f(&s.method);
        }
        o.drop_unused_stages();
        o
    }

    /// The problem with every mixed constraint and every FDA / Taylor row at softness
    /// `rho` ([`StateConstraintMethod::with_softness`]); stages in a constant no expression
    /// uses any more are dropped, as in [`Ocp::map_state_constraint_methods`].
    #[must_use]
    pub fn with_softness(&self, rho: f64) -> Ocp {
        let mut o = self.clone();
        for m in &mut o.mixed_constraints {
            m.softness = Expr::constant(rho);
        }
        o.map_state_constraint_methods(|m| m.clone().with_softness(rho))
    }

    /// Removes the continuation stages in a named constant that no expression uses (a stage
    /// there would move nothing).
    pub fn drop_unused_stages(&mut self) {
        let keep: Vec<Vec<bool>> = self
            .homotopy
            .schedules
            .iter()
            .map(|sch| {
                sch.stages
                    .iter()
                    .map(|st| match &st.parameter {
                        ContinuationParameter::Homotopy => true,
                        ContinuationParameter::Constant(n) => self.uses_symbol(n),
                    })
                    .collect()
            })
            .collect();
        for (sch, k) in self.homotopy.schedules.iter_mut().zip(keep) {
            let mut it = k.into_iter();
            sch.stages.retain(|_| it.next().unwrap_or(true));
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ocp::{Compare, ContinuationParameter, Ocp, Schedule, Stage, StagePath, StateConstraintMethod};

    fn fda_model() -> Ocp {
        let mut b = Ocp::builder("fda");
        let dt = b.constant("dt", 0.01);
        let x = b.state("x");
        let u = b.control("u");
        b.dynamics(&x, u.clone());
        b.running_cost(u.powi(2));
        b.horizon(0.0, 1.0).initial_state([0.0]).final_state([0.5]);
        b.mixed_constraint("u_max", u.at_most(2.0));
        b.state_constraint("x_max", x.at_most(1.0), StateConstraintMethod::fda(dt));
        let stage = |p: ContinuationParameter, from: f64, to: f64| Stage {
            parameter: p,
            path: StagePath::Values(vec![from, to]),
        };
        b.schedule(Schedule {
            name: "s".into(),
            stages: vec![
                stage(ContinuationParameter::Homotopy, 0.0, 1.0),
                stage(ContinuationParameter::Constant("dt".into()), 0.1, 0.01),
            ],
        });
        b.build().unwrap()
    }

    #[test]
    fn switching_the_method_drops_the_dt_stage() {
        let o = fda_model();
        let p = o.with_state_constraint_method(&StateConstraintMethod::penalty(1e-3));
        assert_eq!(p.state_constraints[0].method, StateConstraintMethod::penalty(1e-3));
        assert_eq!(p.homotopy.schedules[0].stages.len(), 1);
        assert_eq!(p.homotopy.schedules[0].stages[0].parameter, ContinuationParameter::Homotopy);
        assert_eq!(o.map_state_constraint_methods(Clone::clone), o);
    }

    #[test]
    fn softness_reaches_every_row() {
        let o = fda_model().with_softness(0.25);
        assert_eq!(o.mixed_constraints[0].softness, 0.25.into());
        let StateConstraintMethod::Fda { softness, .. } = &o.state_constraints[0].method else {
            panic!("still FDA")
        };
        assert_eq!(*softness, 0.25.into());
        assert_eq!(o.homotopy.schedules[0].stages.len(), 2);
    }
}
