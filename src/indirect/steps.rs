//! The transformation chain of DESIGN.md 3.2, steps 1-4. Each step is a pure function
//! `NormalOcp -> (NormalOcp, StepRecord)`; the record says how to map a solution of the
//! new problem back to the old one ([`StepRecord`], used by `solution`).

use super::error::IndirectError;
use super::normal::{BoundaryKind, Relation,
    sym_name, EndCondition, ConstraintOrigin, End, Horizon, MixedConstraint, NormalOcp,
    ParamBound, State, SvicMethod, TimeScale,
};
use crate::expr::{sin, Expr};

/// What a step did, to map solutions back.
#[derive(Debug, Clone, PartialEq)]
pub enum StepRecord {
    /// Integral constraints became states `first .. first + count` (eq 26).
    IntegralStates {
        /// Index of the first added state in the new problem's states.
        first: usize,
        /// Number of added states, one per integral constraint (in their order).
        count: usize,
    },
    /// The running cost became state `index` (Mayer form, eqs 27-28).
    CostState {
        /// Index of the cost state `J` (`J' = L`, `J(t0) = 0`) in the new problem's states.
        index: usize,
    },
    /// Parameter `index` (symbol `original`, the duration of a free final time) was replaced
    /// by `value`, an expression of the new unconstrained parameter at the same index (eq 29).
    ParamSubstitution {
        /// Index of the parameter in the problem's parameters (unchanged by the step).
        index: usize,
        /// The bounded parameter's symbol, which the step removed from every equation.
        original: Expr,
        /// `b` in terms of the free parameter `b_free`: `lo + (hi - lo)(1 + sin b_free)/2`,
        /// `lo + b_free^2` or `hi - b_free^2`.
        value: Expr,
        /// The bounds of `b` that the map keeps.
        bound: ParamBound,
    },
    /// Time was scaled (eqs 51-52): `t = t0 + T tau`, `T` the parameter `param` (symbol
    /// `duration`, which a later bound substitution may replace).
    TimeScaling {
        /// The initial time `t0` of physical time.
        t0: f64,
        /// Index of the duration `T = tf - t0` in the new problem's parameters (the last one).
        param: usize,
        /// The symbol of `T`.
        duration: Expr,
    },
    /// State constraint `svic` became mixed constraint `mixed` (Taylor order `order`).
    StateToMixed {
        /// Index of the state constraint in the old problem's state constraints.
        svic: usize,
        /// Index of the new row in the new problem's mixed constraints.
        mixed: usize,
        /// 1 for FDA; for the Taylor form the order used (at least the constraint's order).
        order: usize,
    },
}

/// Checks the problem before the chain: dynamics count, symbols declared, finite bounds.
///
/// # Errors
/// [`IndirectError::DynamicsCount`], [`IndirectError::UndeclaredSymbol`] naming the place,
/// [`IndirectError::Invalid`] for inverted bounds.
pub(crate) fn validate(ocp: &NormalOcp) -> Result<(), IndirectError> {
    if ocp.dynamics.len() != ocp.states.len() {
        return Err(IndirectError::DynamicsCount {
            states: ocp.states.len(),
            dynamics: ocp.dynamics.len(),
        });
    }
    let declared = ocp.declared_names();
    let check = |place: String, e: &Expr| -> Result<(), IndirectError> {
        for s in e.free_symbols() {
            if !declared.contains(&s) {
                return Err(IndirectError::UndeclaredSymbol { place, symbol: s });
            }
        }
        Ok(())
    };
    for (s, f) in ocp.states.iter().zip(&ocp.dynamics) {
        check(format!("the dynamics of `{}`", sym_name(&s.symbol)), f)?;
    }
    check("the running cost".into(), &ocp.running_cost)?;
    check("the terminal cost".into(), &ocp.terminal_cost)?;
    for m in &ocp.mixed {
        check(format!("mixed constraint `{}`", m.name), &m.h)?;
    }
    for g in &ocp.state_constraints {
        check(format!("state constraint `{}`", g.name), &g.g)?;
    }
    for k in &ocp.integrals {
        check(format!("integral constraint `{}`", k.name), &k.k)?;
    }
    for b in &ocp.boundary_equations {
        let place = format!("boundary equation `{}`", b.name);
        if b.at == End::Both {
            // The boundary symbols of the states stand for their end values there.
            let ends: Vec<(Expr, Expr)> = ocp
                .states
                .iter()
                .flat_map(|s| {
                    let n = sym_name(&s.symbol);
                    [crate::ocp::initial_symbol_name(&n), crate::ocp::final_symbol_name(&n)]
                        .map(|e| (Expr::symbol(&e), s.symbol.clone()))
                })
                .collect();
            check(place, &b.psi.substitute(&ends))?;
        } else {
            check(place, &b.psi)?;
        }
    }
    // Control bounds at the constants' values and c = 1 (a continuation moves them later).
    let value = |name: &str| {
        if ocp.homotopy.as_symbol() == Some(name) {
            return Some(1.0);
        }
        ocp.constants.iter().find(|(s, _)| s.as_symbol() == Some(name)).map(|(_, v)| *v)
    };
    for c in &ocp.controls {
        let bound = |e: &Option<Expr>, none: f64| e.as_ref().map_or(Ok(none), |e| e.eval(&value));
        if let (Ok(lo), Ok(hi)) = (bound(&c.lo, f64::NEG_INFINITY), bound(&c.hi, f64::INFINITY)) {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(IndirectError::Invalid {
                    what: "control bounds",
                    name: sym_name(&c.symbol),
                    reason: format!("lo = {lo} > hi = {hi}"),
                });
            }
        }
    }
    for p in &ocp.params {
        if let ParamBound::Interval { lo, hi } = p.bound {
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(IndirectError::Invalid {
                    what: "parameter bounds",
                    name: sym_name(&p.symbol),
                    reason: format!("lo = {lo} must be < hi = {hi}"),
                });
            }
        }
    }
    Ok(())
}

/// Step 1 (eq 26): every integral constraint `int k dt = k_f` becomes a state `q` with
/// `q' = k`, `q(t0) = 0`, `q(tf) = k_f`; an inequality `<= k_f` (`>= k_f`) leaves `q(tf)`
/// free and adds the terminal inequality `q(tf) - k_f <= 0` (`k_f - q(tf) <= 0`). With `cost_state`, also the running cost becomes a
/// state `J` with `J' = L`, `J(t0) = 0`, free `J(tf)`, and `phi <- phi + J(tf)`, `L <- 0`
/// (Mayer form, eqs 27-28).
#[must_use]
pub(crate) fn integrals_to_states(ocp: &NormalOcp, cost_state: bool) -> (NormalOcp, Vec<StepRecord>) {
    let mut out = ocp.clone();
    let mut records = Vec::new();
    let first = out.states.len();
    let integrals = std::mem::take(&mut out.integrals);
    for k in &integrals {
        let name = out.fresh_name(&format!("int_{}", k.name));
        let q = Expr::symbol(&name);
        let terminal = match k.relation {
            Relation::Equal => EndCondition::Fixed(k.value.clone()),
            Relation::AtMost | Relation::AtLeast => EndCondition::Free,
        };
        out.states.push(State {
            symbol: q.clone(),
            initial: EndCondition::Fixed(Expr::zero()),
            terminal,
        });
        out.dynamics.push(k.k.clone());
        // An inequality keeps `q(tf)` free with `q(tf) - k_f <= 0` (`k_f - q(tf)` for `>=`):
        // its multiplier `nu >= 0` is the constant costate `lambda_q` (complementarity row).
        let excess = match k.relation {
            Relation::Equal => None,
            Relation::AtMost => Some(&q - &k.value),
            Relation::AtLeast => Some(&k.value - &q),
        };
        if let Some(g) = excess {
            out.boundary_condition(&k.name, End::Terminal, g, BoundaryKind::Inequality);
        }
    }
    if !integrals.is_empty() {
        records.push(StepRecord::IntegralStates {
            first,
            count: integrals.len(),
        });
    }
    if cost_state {
        let name = out.fresh_name("J");
        let j = Expr::symbol(&name);
        out.states.push(State {
            symbol: j.clone(),
            initial: EndCondition::Fixed(Expr::zero()),
            terminal: EndCondition::Free,
        });
        out.dynamics.push(out.running_cost.clone());
        out.running_cost = Expr::zero();
        out.terminal_cost = &out.terminal_cost + &j;
        records.push(StepRecord::CostState {
            index: out.states.len() - 1,
        });
    }
    (out, records)
}

/// Step 2a (eq 29), for the duration `T` of a free final time only (`index`): a bounded
/// `T` is replaced by an unconstrained `b'`: `T = lo + (hi - lo)(1 + sin b')/2`,
/// `lo + b'^2` or `hi - b'^2`. The guess of `b'` inverts the map (`asin`, `sqrt`), moved off
/// the stationary points `b' = +-pi/2, 0`. (The map keeps every Newton iterate's `T` inside
/// its bounds, on which the tuned minimum-time continuations rely; but its stationary points
/// make both bounds solutions: the certificate checks the sign of `dJ/dtf` at an active
/// bound, `super::certificate`. Other parameters keep their bounds:
/// [`clamp_param_guesses`].)
#[must_use]
pub(crate) fn substitute_param_bounds(ocp: &NormalOcp, index: Option<usize>) -> (NormalOcp, Vec<StepRecord>) {
    let mut out = ocp.clone();
    let mut records = Vec::new();
    let mut pairs = Vec::new();
    let n_params = out.params.len();
    for index in index.into_iter().filter(|&i| i < n_params) {
        let p = out.params[index].clone();
        if matches!(p.bound, ParamBound::None) {
            continue;
        }
        let name = out.fresh_name(&format!("{}_free", sym_name(&p.symbol)));
        let bp = Expr::symbol(&name);
        let value = match p.bound {
            ParamBound::Interval { lo, hi } => lo + (hi - lo) * (1.0 + sin(&bp)) / 2.0,
            ParamBound::Lower(lo) => lo + bp.powi(2),
            ParamBound::Upper(hi) => hi - bp.powi(2),
            ParamBound::None => unreachable!(),
        };
        out.params[index].symbol = bp;
        out.params[index].guess = free_value(p.bound, p.guess);
        out.params[index].bound = ParamBound::None;
        pairs.push((p.symbol.clone(), value.clone()));
        records.push(StepRecord::ParamSubstitution {
            index,
            original: p.symbol.clone(),
            value,
            bound: p.bound,
        });
    }
    if !pairs.is_empty() {
        out.substitute_all(&pairs);
    }
    (out, records)
}

/// The free parameter `b'` of [`substitute_param_bounds`] whose image is `value` (`asin`,
/// `sqrt`), kept [`GUESS_MARGIN`] off the map's stationary points `b' = +-pi/2, 0`.
pub(crate) fn free_value(bound: ParamBound, value: f64) -> f64 {
    match bound {
        ParamBound::Interval { lo, hi } => {
            (2.0 * (value - lo) / (hi - lo) - 1.0).clamp(-1.0 + GUESS_MARGIN, 1.0 - GUESS_MARGIN).asin()
        }
        ParamBound::Lower(lo) => (value - lo).max(GUESS_MARGIN).sqrt(),
        ParamBound::Upper(hi) => (hi - value).max(GUESS_MARGIN).sqrt(),
        ParamBound::None => value,
    }
}

/// Fraction of the range kept between a guess and a bound of eq 29's map (stationary there).
const GUESS_MARGIN: f64 = 1e-3;

/// Step 2b: the other bounded parameters stay parameters with their bounds; the conditions
/// replace their stationarity `dJ/db = 0` by the projected form
/// `b = sat(sat(b) - dJ/db, lo, hi)` and evaluate every equation at `sat(b, lo, hi)`
/// ([`super::conditions`]). Only the guess is moved into the bounds here. (Eq 29's
/// substitution would make both bounds stationary points of any cost: a run could end
/// `converged` at a bound the cost points away from.)
#[must_use]
pub(crate) fn clamp_param_guesses(ocp: &NormalOcp) -> NormalOcp {
    let mut out = ocp.clone();
    for p in &mut out.params {
        p.guess = match p.bound {
            ParamBound::None => p.guess,
            ParamBound::Interval { lo, hi } => p.guess.clamp(lo, hi),
            ParamBound::Lower(lo) => p.guess.max(lo),
            ParamBound::Upper(hi) => p.guess.min(hi),
        };
    }
    out
}

/// Step 3 (eqs 51-52, 59; run before the parameter bounds so that bounds on `tf` become
/// bounds on `T`): a free final time becomes the parameter `T = tf - t0`, time the
/// variable `tau = (t - t0)/T` in `[0, 1]`: every `t` becomes `t0 + T tau`, `f <- T f`,
/// `L <- T L`, integrands `k <- T k`; in `phi` and terminal boundary equations `t = t0 + T`.
/// The symbol `tf` inside any equation becomes `t0 + T` (so a running cost over normalized
/// time, `L = l(x, u)/(tf - t0)`, is `T L = l(x, u)` after scaling, and `dL/dtf` enters
/// the adjoint of `T`).
/// A fixed horizon is left as it is (no record).
#[must_use]
pub(crate) fn scale_time(ocp: &NormalOcp) -> (NormalOcp, Vec<StepRecord>) {
    let Horizon::FreeFinal { t0, tf_guess } = ocp.horizon else {
        return (ocp.clone(), Vec::new());
    };
    let mut out = ocp.clone();
    let name = out.fresh_name("T");
    let bound = match ocp.final_time_bound {
        ParamBound::None => ParamBound::None,
        ParamBound::Interval { lo, hi } => ParamBound::Interval {
            lo: lo - t0,
            hi: hi - t0,
        },
        ParamBound::Lower(lo) => ParamBound::Lower(lo - t0),
        ParamBound::Upper(hi) => ParamBound::Upper(hi - t0),
    };
    let big_t = out.parameter(&name, tf_guess - t0, bound);
    let param = out.params.len() - 1;
    let tau = out.time.clone();
    // The symbol tf (a free final time inside the equations) is t0 + T everywhere.
    let tf = (crate::ocp::final_time(), t0 + &big_t);
    let inner = [(tau.clone(), t0 + &big_t * &tau), tf.clone()];
    let at_end = [(tau.clone(), t0 + &big_t), tf.clone()];
    let at_start = [(tau.clone(), Expr::constant(t0)), tf];
    for f in &mut out.dynamics {
        *f = &big_t * f.substitute(&inner);
    }
    out.running_cost = &big_t * out.running_cost.substitute(&inner);
    out.terminal_cost = out.terminal_cost.substitute(&at_end);
    for m in &mut out.mixed {
        m.h = m.h.substitute(&inner);
        m.softness = m.softness.substitute(&inner);
    }
    for g in &mut out.state_constraints {
        g.g = g.g.substitute(&inner);
        g.kappa = g.kappa.substitute(&inner);
        g.softness = g.softness.substitute(&inner);
    }
    for k in &mut out.integrals {
        k.k = &big_t * k.k.substitute(&inner);
    }
    for b in &mut out.boundary_equations {
        b.psi = b.psi.substitute(match b.at {
            End::Initial => &at_start,
            End::Terminal | End::Both => &at_end,
        });
    }
    out.horizon = Horizon::Fixed { t0: 0.0, tf: 1.0 };
    out.time_scale = Some(TimeScale {
        t0,
        duration: big_t.clone(),
    });
    out.final_time_bound = ParamBound::None;
    (
        out,
        vec![StepRecord::TimeScaling {
            t0,
            param,
            duration: big_t,
        }],
    )
}

/// Total derivative with respect to physical time along the dynamics (a Lie derivative):
/// `dg/dt = (g_t + g_x . f) * rate` with `rate = 1/T` under time scaling (then `f` is the
/// scaled `T f_phys` and `g_t` a `tau`-derivative), else `rate = 1`.
fn lie_derivative(ocp: &NormalOcp, g: &Expr) -> Expr {
    let mut d = g.diff(&ocp.time);
    for (s, f) in ocp.states.iter().zip(&ocp.dynamics) {
        d = d + g.diff(&s.symbol) * f;
    }
    match &ocp.time_scale {
        Some(ts) => d / &ts.duration,
        None => d,
    }
}

/// True if `e` depends on some control.
fn has_control(ocp: &NormalOcp, e: &Expr) -> bool {
    ocp.controls.iter().any(|c| e.depends_on(&c.symbol))
}

/// The lowest order `k <= n` at which a control appears in `g^(k)` (0 if none).
fn control_order(ocp: &NormalOcp, g: &Expr) -> usize {
    let mut d = g.clone();
    for k in 1..=ocp.states.len() {
        d = lie_derivative(ocp, &d);
        if has_control(ocp, &d) {
            return k;
        }
    }
    0
}

/// FDA form (eq 25): `h = g(x + f_phys dt, t + dt) + kappa`. Under time scaling
/// `f_phys = f / T` and the time shift is `dt / T` in `tau`.
fn fda_form(ocp: &NormalOcp, g: &Expr, kappa: &Expr, dt: &Expr) -> Expr {
    let rate = ocp.time_scale.as_ref().map(|ts| 1.0 / &ts.duration);
    let scaled = |e: Expr| match &rate {
        Some(r) => e * r,
        None => e,
    };
    let mut pairs: Vec<(Expr, Expr)> = ocp
        .states
        .iter()
        .zip(&ocp.dynamics)
        .map(|(s, f)| (s.symbol.clone(), &s.symbol + scaled(f * dt)))
        .collect();
    pairs.push((ocp.time.clone(), &ocp.time + scaled(dt.clone())));
    g.substitute(&pairs) + kappa
}

/// Taylor form of order `k`: `h = sum_{j=0..k} g^(j) dt^j / j! + kappa`.
fn taylor_form(ocp: &NormalOcp, g: &Expr, kappa: &Expr, dt: &Expr, k: usize) -> Expr {
    let mut sum = g.clone();
    let mut d = g.clone();
    let mut coef = Expr::one();
    for j in 1..=k {
        d = lie_derivative(ocp, &d);
        coef = coef * dt / j as f64;
        sum = sum + &coef * &d;
    }
    sum + kappa
}

/// Step 4: every state constraint becomes a mixed constraint by its method (eq 25 or the
/// Taylor form); see [`StateRecord`](StepRecord::StateToMixed).
///
/// # Errors
/// [`IndirectError::HigherOrderConstraint`] when the FDA form has no control,
/// [`IndirectError::UncontrollableConstraint`] when no control appears up to order n.
pub(crate) fn convert_state_constraints(
    ocp: &NormalOcp,
) -> Result<(NormalOcp, Vec<StepRecord>), IndirectError> {
    let mut out = ocp.clone();
    let constraints = std::mem::take(&mut out.state_constraints);
    let mut records = Vec::new();
    for (svic, sc) in constraints.iter().enumerate() {
        let (h, order, dt) = match &sc.method {
            SvicMethod::Fda { dt } => {
                let h = fda_form(ocp, &sc.g, &sc.kappa, dt);
                if !has_control(ocp, &h) {
                    return Err(IndirectError::HigherOrderConstraint {
                        name: sc.name.clone(),
                        order_hint: control_order(ocp, &sc.g),
                    });
                }
                (h, 1, dt.clone())
            }
            SvicMethod::Taylor { dt, order } => {
                let k = control_order(ocp, &sc.g);
                if k == 0 {
                    return Err(IndirectError::UncontrollableConstraint {
                        name: sc.name.clone(),
                        max_order: ocp.states.len(),
                    });
                }
                if *order != 0 && *order < k {
                    return Err(IndirectError::HigherOrderConstraint {
                        name: sc.name.clone(),
                        order_hint: k,
                    });
                }
                let k = k.max(*order);
                (taylor_form(ocp, &sc.g, &sc.kappa, dt, k), k, dt.clone())
            }
        };
        out.mixed.push(MixedConstraint {
            name: sc.name.clone(),
            h,
            origin: ConstraintOrigin::StateConstraint {
                index: svic,
                order,
                dt,
            },
            softness: sc.softness.clone(),
        });
        records.push(StepRecord::StateToMixed {
            svic,
            mixed: out.mixed.len() - 1,
            order,
        });
    }
    Ok((out, records))
}

/// Options of the chain (steps 1-4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChainOptions {
    /// Turn the running cost into a cost state (eqs 27-28). Default false.
    pub cost_state: bool,
}

/// The chain of steps 1-4 as run: the normal form before and after (internal) and the
/// records of every step, which map a solution back to the problem as given.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Before any step.
    pub(crate) original: NormalOcp,
    /// After steps 1-4: no integrals, no parameter bounds, fixed horizon, no state constraints.
    pub(crate) transformed: NormalOcp,
    /// Records in the order applied.
    pub records: Vec<StepRecord>,
}

/// Runs steps 1-4 in the order integrals, time scaling, parameter bounds (so a bound on a
/// free `tf` is a bound on the parameter `T`), state constraints.
///
/// # Errors
/// From [`validate`] and [`convert_state_constraints`].
pub(crate) fn run_chain(ocp: &NormalOcp, options: ChainOptions) -> Result<Chain, IndirectError> {
    validate(ocp)?;
    let mut records = Vec::new();
    let (p, r) = integrals_to_states(ocp, options.cost_state);
    records.extend(r);
    let (p, r) = scale_time(&p);
    let duration = r.iter().find_map(|rec| match rec {
        StepRecord::TimeScaling { param, .. } => Some(*param),
        _ => None,
    });
    records.extend(r);
    let (p, r) = substitute_param_bounds(&p, duration);
    records.extend(r);
    let p = clamp_param_guesses(&p);
    let (p, r) = convert_state_constraints(&p)?;
    records.extend(r);
    Ok(Chain {
        original: ocp.clone(),
        transformed: p,
        records,
    })
}

#[cfg(test)]
mod tests {
    use crate::indirect::{solve_ocp, RunStatus, ScheduleChoice, SolveSettings};
    use crate::ocp::parse_ocp;

    /// Rest-to-rest double integrator over distance 1 with free final time and the effort
    /// integrated over normalized time: `J = T + int_t0^tf u^2 dt / T`, `T = tf - t0`.
    /// For a fixed `T` the minimum effort is `int u^2 dt = 12/T^3` (`u = 6/T^2 - 12 s/T^3`,
    /// `s = t - t0`), so `J(T) = T + 12/T^4`, minimal at `T* = 48^(1/5)` with
    /// `J* = T* + 12/T*^4 = 1.25 T*`. (Ignoring `dL/dtf` in the adjoint of `T` would give
    /// `H(tf) = -1` with `L = u^2/T` held fixed, i.e. a different `T`.) From the zero guess
    /// the adjoint of `T` has a zero Jacobian (`dH/dT = lambda^T f` vanishes with lambda),
    /// so the file continues from `J = (T - 2)^2 + ...` at c = 0, as eq 56 does.
    fn double_integrator_over_tau(t0: f64) -> String {
        format!(
            r#"
[ocp]
name = "double_integrator_tau"
t0 = {t0}
tf = {{ guess = {guess} }}
[states]
x1 = {{ initial = 0.0, final = 1.0 }}
x2 = {{ initial = 0.0, final = 0.0 }}
[controls]
u = {{}}
[dynamics]
x1 = "x2"
x2 = "u"
[cost]
running = "u^2/(tf - t0)"
terminal = "c*(tf - t0) + (1 - c)*(tf - t0 - 2)^2"
[homotopy.schedules]
auto = [ {{ parameter = "c", from = 0.0, to = 1.0 }} ]
"#,
            guess = t0 + 2.0
        )
    }

    #[test]
    fn free_tf_in_the_running_cost_gives_the_closed_form_optimum() {
        let t_star = 48f64.powf(0.2);
        for t0 in [0.0, 1.0] {
            let Ok(ocp) = parse_ocp("di.toml", &double_integrator_over_tau(t0))
            else {
                panic!("the test problem parses");
            };
            let run = solve_ocp(&ocp, &SolveSettings::default(), &ScheduleChoice::ProblemDefault, None).expect("set up");
            assert_eq!(run.status, RunStatus::Solved, "t0 = {t0}");
            let sol = run.solution.expect("solution");
            assert!(
                (sol.final_time - (t0 + t_star)).abs() < 1e-7,
                "t0 = {t0}: tf = {}",
                sol.final_time
            );
            // the reported cost integrates the user's L = u^2/(tf - t0) in physical time
            assert!(
                (sol.cost - 1.25 * t_star).abs() < 1e-7,
                "t0 = {t0}: J = {}",
                sol.cost
            );
            // u(t0) = 6/T^2, u(tf) = -6/T^2
            let u0 = sol.controls[0][0];
            let uf = sol.controls.last().expect("nodes")[0];
            assert!((u0 - 6.0 / t_star.powi(2)).abs() < 1e-6, "u(t0) = {u0}");
            assert!((uf + 6.0 / t_star.powi(2)).abs() < 1e-6, "u(tf) = {uf}");
        }
    }
}
