//! From the user's [`Ocp`] to the normal form: evaluates bounds, puts boundary equations
//! on their end, and applies the declared homotopy blends of eqs 15-19
//! (`X = c^n X1 + (1 - c^n) X0` for the system, cost, boundary values, boundary equations;
//! the parameter pull `(1 - c^n_b) |b - b0|^2` added to `L`).

use super::error::IndirectError;
use super::normal::{End, Horizon, NormalOcp, ParamBound, SvicMethod};
use crate::expr::Expr;
use crate::ocp::{self, EndCondition, FinalTime, Ocp, StateConstraintMethod};

/// `c^n` (as `c` for `n = 1`).
fn c_pow(c: &Expr, n: f64) -> Expr {
    if n == 1.0 {
        c.clone()
    } else if n.fract() == 0.0 && n.abs() < 64.0 {
        c.powi(n as i32)
    } else {
        c.powf(n)
    }
}

/// `c^n x1 + (1 - c^n) x0` (eq 15).
fn blend(c: &Expr, n: f64, x1: &Expr, x0: &Expr) -> Expr {
    let w = c_pow(c, n);
    &w * x1 + (1.0 - &w) * x0
}

fn eval_const(ocp: &Ocp, what: &str, name: &str, e: &Expr) -> Result<f64, IndirectError> {
    if e.depends_on(&ocp::homotopy_parameter()) {
        return Err(IndirectError::Invalid {
            what: "bound",
            name: format!("{what} of `{name}`"),
            reason: "bounds that depend on c are not supported by the indirect chain yet".into(),
        });
    }
    ocp.eval_value(e, 1.0).map_err(|err| IndirectError::Eval {
        what: format!("{what} of `{name}`"),
        reason: err.to_string(),
    })
}

/// A control bound kept symbolic (the control law evaluates it at every point with the
/// current constants and `c`); refused with a located error if it does not evaluate with
/// the declared constants.
fn control_bound(ocp: &Ocp, what: &str, name: &str, e: &Expr) -> Result<Expr, IndirectError> {
    ocp.eval_value(e, 1.0).map_err(|err| IndirectError::Eval {
        what: format!("{what} of `{name}`"),
        reason: err.to_string(),
    })?;
    Ok(e.clone())
}

impl NormalOcp {
    /// The normal form of a validated [`Ocp`].
    ///
    /// # Errors
    /// [`IndirectError::Invalid`] for what the chain does not support (bounds depending on
    /// `c`, a boundary equation using both ends),
    /// [`IndirectError::UnsupportedMethod`] for SCOP state constraints.
    pub fn from_ocp(o: &Ocp) -> Result<NormalOcp, IndirectError> {
        let mut p = NormalOcp::new(&o.name);
        let c = p.homotopy.clone();
        let hs = &o.homotopy;
        let pw = hs.powers;
        for k in &o.constants {
            p.constant(&k.name, k.value);
        }
        let t0 = o.horizon.t0;
        // t0 always, tf when fixed, become numbers.
        let mut time_pairs = vec![(ocp::initial_time(), Expr::constant(t0))];
        if let FinalTime::Fixed(tf) = o.horizon.tf {
            time_pairs.push((ocp::final_time(), Expr::constant(tf)));
        }
        // A free tf stays the symbol `tf` (`ocp::final_time()`) inside the equations;
        // `steps::scale_time` replaces it by `t0 + T` with the parameter `T`, so its
        // derivatives enter T's adjoint and transversality condition.
        let fix = |e: &Expr, _place: &str| -> Result<Expr, IndirectError> {
            Ok(e.substitute(&time_pairs))
        };
        let bv = |e: &EndCondition, aux: Option<&Option<Expr>>| -> EndCondition {
            match e {
                EndCondition::Free => EndCondition::Free,
                EndCondition::Fixed(v) => match aux.and_then(Option::as_ref) {
                    Some(v0) => EndCondition::Fixed(blend(&c, pw.boundary, v, v0)),
                    None => EndCondition::Fixed(v.clone()),
                },
            }
        };
        for (i, s) in o.states.iter().enumerate() {
            let initial = bv(&s.initial, hs.aux.initial.get(i));
            let terminal = bv(&s.terminal, hs.aux.terminal.get(i));
            p.state(&s.name, initial, terminal);
        }
        for (i, f) in o.dynamics.iter().enumerate() {
            let f = fix(f, &format!("dynamics of `{}`", o.states[i].name))?;
            p.dynamics[i] = match hs.aux.dynamics.get(i).and_then(Option::as_ref) {
                Some(fh) => blend(&c, pw.system, &f, &fix(fh, "auxiliary dynamics")?),
                None => f,
            };
        }
        for u in &o.controls {
            let lo = u.lower.as_ref().map(|e| control_bound(o, "lower bound", &u.name, e)).transpose()?;
            let hi = u.upper.as_ref().map(|e| control_bound(o, "upper bound", &u.name, e)).transpose()?;
            p.control(&u.name, lo, hi);
        }
        for b in &o.parameters {
            let lo = b
                .lower
                .as_ref()
                .map(|e| eval_const(o, "lower bound", &b.name, e))
                .transpose()?;
            let hi = b
                .upper
                .as_ref()
                .map(|e| eval_const(o, "upper bound", &b.name, e))
                .transpose()?;
            let bound = match (lo, hi) {
                (Some(lo), Some(hi)) => ParamBound::Interval { lo, hi },
                (Some(lo), None) => ParamBound::Lower(lo),
                (None, Some(hi)) => ParamBound::Upper(hi),
                (None, None) => ParamBound::None,
            };
            p.parameter(&b.name, b.guess, bound);
        }
        p.horizon = match o.horizon.tf {
            FinalTime::Fixed(tf) => Horizon::Fixed { t0, tf },
            FinalTime::Free {
                guess,
                lower,
                upper,
            } => {
                p.final_time_bound = match (lower, upper) {
                    (Some(lo), Some(hi)) => ParamBound::Interval { lo, hi },
                    (Some(lo), None) => ParamBound::Lower(lo),
                    (None, Some(hi)) => ParamBound::Upper(hi),
                    (None, None) => ParamBound::None,
                };
                Horizon::FreeFinal {
                    t0,
                    tf_guess: guess,
                }
            }
        };
        // Costs (eq 17) and the parameter pull (eq 19).
        let mut l = fix(&o.running_cost, "the running cost")?;
        if let Some(lh) = &hs.aux.running_cost {
            l = blend(&c, pw.cost, &l, &fix(lh, "the auxiliary running cost")?);
        }
        for (k, b0) in hs.aux.parameter_start.iter().enumerate() {
            if let Some(b0) = b0 {
                let b = Expr::symbol(&o.parameters[k].name);
                l = l + (1.0 - c_pow(&c, pw.parameters)) * (b - *b0).powi(2);
            }
        }
        // The solver's regularization (DESIGN 7.1): in L, recorded to be left out of J.
        if let Some(r) = &hs.regularization {
            let term = fix(&r.term, "the control regularization")?;
            l = l + &term;
            p.regularization = Some(term);
        }
        // phi: tf -> the time symbol (which means tf in the terminal cost).
        let to_t = [
            (ocp::final_time(), p.time.clone()),
            (ocp::initial_time(), Expr::constant(t0)),
        ];
        let mut phi = o.terminal_cost.substitute(&to_t);
        if let Some(ph) = &hs.aux.terminal_cost {
            phi = blend(&c, pw.cost, &phi, &ph.substitute(&to_t));
        }
        p.terminal_cost = phi;
        for m in &o.mixed_constraints {
            p.mixed_constraint(
                &m.name,
                fix(&m.h, &format!("mixed constraint `{}`", m.name))?,
            );
            if let Some(last) = p.mixed.last_mut() {
                last.softness = m.softness.clone();
            }
        }
        p.running_cost = l;
        for (i, s) in o.state_constraints.iter().enumerate() {
            let g = fix(&s.g, &format!("state constraint `{}`", s.name))?;
            let resolved = o.resolved_method(i).map_err(|e| IndirectError::UncontrollableConstraint {
                name: e.name,
                max_order: e.max_order,
            })?;
            let (method, kappa, softness) = match &resolved {
                StateConstraintMethod::Fda { dt, kappa, softness } => {
                    (SvicMethod::Fda { dt: dt.clone() }, kappa.clone(), softness.clone())
                }
                StateConstraintMethod::Taylor { dt, order, kappa, softness } => (
                    SvicMethod::Taylor {
                        dt: dt.clone(),
                        order: *order as usize,
                    },
                    kappa.clone(),
                    softness.clone(),
                ),
                StateConstraintMethod::Penalty { eps } => {
                    // Eq 33: exp(g / (1 - c + eps)) added to L.
                    p.penalty(&s.name, g, eps);
                    continue;
                }
                StateConstraintMethod::Automatic { .. } => unreachable!("resolved above"),
                StateConstraintMethod::Scop => {
                    return Err(IndirectError::UnsupportedMethod {
                        name: s.name.clone(),
                        method: "scop (solved by indirect::scop::solve_scop, or `pontryagin compare --methods scop`)".into(),
                    })
                }
            };
            p.state_constraint(&s.name, g, method);
            if let Some(last) = p.state_constraints.last_mut() {
                last.kappa = kappa;
                last.softness = softness;
            }
        }
        for k in &o.integral_constraints {
            p.integral_relation(
                &k.name,
                fix(&k.integrand, &format!("integral constraint `{}`", k.name))?,
                k.relation,
                k.value.clone(),
            );
        }
        // Boundary equations: on the end whose symbols they use.
        let init: Vec<(Expr, Expr)> = o
            .states
            .iter()
            .map(|s| {
                (
                    Expr::symbol(&ocp::initial_symbol_name(&s.name)),
                    Expr::symbol(&s.name),
                )
            })
            .collect();
        let fin: Vec<(Expr, Expr)> = o
            .states
            .iter()
            .map(|s| {
                (
                    Expr::symbol(&ocp::final_symbol_name(&s.name)),
                    Expr::symbol(&s.name),
                )
            })
            .collect();
        for (k, e) in o.boundary_equations.iter().enumerate() {
            let mut psi = e.psi.clone();
            if let Some(Some(bh)) = hs.aux.boundary_equations.get(k) {
                psi = blend(&c, pw.boundary, &psi, bh);
            }
            let uses = |pairs: &[(Expr, Expr)]| pairs.iter().any(|(s, _)| psi.depends_on(s));
            // One end: its boundary symbols become the plain state symbols; both ends: the
            // boundary symbols stay (the conditions step tells the ends apart by them).
            let none: Vec<(Expr, Expr)> = Vec::new();
            let (at, pairs) = match (uses(&init), uses(&fin)) {
                (true, true) => (End::Both, &none),
                (true, false) => (End::Initial, &init),
                _ => (End::Terminal, &fin),
            };
            let mut sub: Vec<(Expr, Expr)> = pairs.clone();
            sub.push((ocp::initial_time(), Expr::constant(t0)));
            match at {
                End::Terminal | End::Both => sub.push((ocp::final_time(), p.time.clone())),
                End::Initial => {
                    if let FinalTime::Fixed(tf) = o.horizon.tf {
                        sub.push((ocp::final_time(), Expr::constant(tf)));
                    }
                }
            }
            p.boundary_condition(&e.name, at, psi.substitute(&sub), e.kind);
        }
        if let Some(s) = &hs.multiplier_scale {
            p.multiplier_scale = s.clone();
        }
        Ok(p)
    }
}
