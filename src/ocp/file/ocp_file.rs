//! The OCP problem file (format: docs/problem-format.md) into an [`Ocp`] via the builder.

use toml::Spanned;

use super::raw::*;
use super::reader::{name_or, KnownNames, Reader};
use crate::expr::Expr;
use crate::ocp::diagnostic::Diagnostic;
use crate::ocp::error::Item;
use crate::ocp::model::*;
use crate::ocp::suggest::suggest;
use crate::ocp::validate::reserved_meaning;
use crate::ocp::OcpBuilder;

const METHODS: [&str; 4] = ["fda", "taylor", "penalty", "scop"];

/// Converts a deserialized OCP file; errors are left in `r.diags`.
pub(crate) fn convert(r: &mut Reader<'_>, raw: &RawOcpFile) -> Option<Ocp> {
    let header = raw.ocp.get_ref();
    let name = header.name.as_ref().map_or_else(|| "ocp".to_string(), |n| n.get_ref().clone());
    let mut b = OcpBuilder::new(&name);
    if let Some(d) = &header.description {
        b.description(d);
    }

    tables(r, raw);
    // constants: plain numbers
    for (i, (key, value)) in raw.constants.0.iter().enumerate() {
        r.locate(Item::Constant(i), key.span());
        match value.get_ref() {
            Formula::Number(v) => {
                r.constants.insert(key.get_ref().clone(), *v);
                b.constant(key.get_ref(), *v);
            }
            Formula::Text(s) => {
                r.error(
                    Diagnostic::new(format!("constant `{}` must be a number, found the string \"{s}\"", key.get_ref()))
                        .at(value.span(), "not a number")
                        .help("constants are plain numbers (they stay named symbols, so a continuation can vary them); for a formula of constants, name it in [definitions]"),
                );
                b.constant(key.get_ref(), f64::NAN);
            }
        }
    }

    definitions(r, raw);

    // horizon
    let t0 = header.t0.as_ref().map_or(Some(0.0), |f| r.number(f, "t0"));
    r.locate(Item::Horizon, header.tf.span());
    match header.tf.get_ref() {
        RawFinalTime::Fixed(f) => {
            let f = Spanned::new(header.tf.span(), f.clone());
            if let (Some(t0), Some(tf)) = (t0, r.number(&f, "tf")) {
                b.horizon(t0, tf);
            }
        }
        RawFinalTime::Free(free) => {
            let guess = r.number(&free.guess, "the guess of tf");
            let lower = free.lower.as_ref().map(|f| r.number(f, "the lower bound of tf"));
            let upper = free.upper.as_ref().map(|f| r.number(f, "the upper bound of tf"));
            if let (Some(t0), Some(g)) = (t0, guess) {
                b.free_final_time(t0, g, lower.flatten(), upper.flatten());
            }
        }
    }

    // declarations
    let mut states = Vec::new();
    for (i, (key, st)) in raw.states.get_ref().0.iter().enumerate() {
        r.locate(Item::State(i), key.span());
        let x = b.state(key.get_ref());
        let name = key.get_ref();
        for (cond, initial) in [(&st.get_ref().initial, true), (&st.get_ref().terminal, false)] {
            let Some(cond) = cond else { continue };
            if matches!(cond.get_ref(), Formula::Text(s) if s.trim() == "free") {
                continue;
            }
            let (item, what) = if initial {
                (Item::InitialValue(i), format!("the initial value of `{name}`"))
            } else {
                (Item::FinalValue(i), format!("the final value of `{name}`"))
            };
            if let Some(v) = r.formula(cond, &item, &what) {
                if initial {
                    b.initial(&x, v);
                } else {
                    b.terminal(&x, v);
                }
            }
        }
        states.push(key.get_ref().clone());
    }
    for (i, (key, c)) in raw.controls.0.iter().enumerate() {
        r.locate(Item::Control(i), key.span());
        r.locate(Item::ControlBounds(i), c.span());
        let u = b.control(key.get_ref());
        bounds(r, &mut b, &u, &c.get_ref().lower, &c.get_ref().upper, Item::ControlBounds(i), &format!("control `{}`", key.get_ref()));
    }
    let mut parameters = Vec::new();
    for (i, (key, p)) in raw.parameters.0.iter().enumerate() {
        r.locate(Item::Parameter(i), key.span());
        r.locate(Item::ParameterBounds(i), p.span());
        let pr = p.get_ref();
        let guess = match &pr.guess {
            Some(g) => {
                r.locate(Item::ParameterGuess(i), g.span());
                r.number(g, &format!("the guess of parameter `{}`", key.get_ref())).unwrap_or(0.0)
            }
            None => 0.0,
        };
        let v = b.parameter(key.get_ref(), guess);
        bounds(r, &mut b, &v, &pr.lower, &pr.upper, Item::ParameterBounds(i), &format!("parameter `{}`", key.get_ref()));
        parameters.push(key.get_ref().clone());
    }

    // equations
    for (key, f) in &raw.dynamics.get_ref().0 {
        let item = Item::Dynamics(key.get_ref().clone());
        r.locate(item.clone(), key.span());
        if let Some(e) = r.formula(f, &item, &format!("the dynamics of `{}`", key.get_ref())) {
            b.dynamics(&Expr::symbol(key.get_ref()), e);
        }
    }
    if let Some(l) = &raw.cost.running {
        if let Some(e) = r.formula(l, &Item::RunningCost, "the running cost") {
            b.running_cost(e);
        }
    }
    if let Some(p) = &raw.cost.terminal {
        if let Some(e) = r.formula(p, &Item::TerminalCost, "the terminal cost") {
            b.terminal_cost(e);
        }
    }
    let mut k = 0;
    for (i, m) in raw.mixed_constraint.iter().enumerate() {
        let m = m.get_ref();
        let name = name_or(&m.name, format!("mixed{}", i + 1));
        let what = format!("the mixed constraint `{name}`");
        let item = Item::MixedConstraint(k);
        let soft_item = Item::MixedConstraintSoftness(k);
        let gs = r.inequality(&m.constraint, &item, &what);
        let softness = match &m.softness {
            Some(f) => r.formula(f, &soft_item, &format!("`softness` of {what}")),
            None => Some(Expr::constant(0.0)),
        };
        if let (Some(gs), Some(softness)) = (gs, softness) {
            for (j, g) in gs.iter().enumerate() {
                if j > 0 {
                    copy_location(r, &item, &Item::MixedConstraint(k + j));
                    copy_location(r, &soft_item, &Item::MixedConstraintSoftness(k + j));
                }
                b.soft_mixed_constraint(&side_name(&name, j, gs.len()), Inequality { g: g.clone() }, softness.clone());
            }
            k += gs.len();
        }
    }
    let mut k = 0;
    for (i, s) in raw.state_constraint.iter().enumerate() {
        let sc = s.get_ref();
        let name = name_or(&sc.name, format!("state{}", i + 1));
        let what = format!("the state constraint `{name}`");
        let item = Item::StateConstraint(k);
        let gs = r.inequality(&sc.constraint, &item, &what);
        let method = method(r, sc, k, &what);
        if let (Some(gs), Some(method)) = (gs, method) {
            for (j, g) in gs.iter().enumerate() {
                if j > 0 {
                    copy_location(r, &item, &Item::StateConstraint(k + j));
                    copy_location(r, &Item::StateConstraintMethod(k), &Item::StateConstraintMethod(k + j));
                    copy_location(r, &Item::StateConstraintSoftness(k), &Item::StateConstraintSoftness(k + j));
                }
                b.state_constraint(&side_name(&name, j, gs.len()), Inequality { g: g.clone() }, method.clone());
            }
            k += gs.len();
        }
    }
    let mut k = 0;
    for (i, ic) in raw.integral_constraint.iter().enumerate() {
        let whole = ic.span();
        let ic = ic.get_ref();
        let name = name_or(&ic.name, format!("integral{}", i + 1));
        let what = format!("the integral constraint `{name}`");
        let sides: Vec<(Relation, &Spanned<Formula>)> = match (&ic.value, &ic.lower, &ic.upper) {
            (Some(v), None, None) => vec![(Relation::Equal, v)],
            (None, lo, hi) if lo.is_some() || hi.is_some() => {
                lo.iter().map(|f| (Relation::AtLeast, f)).chain(hi.iter().map(|f| (Relation::AtMost, f))).collect()
            }
            (value, _, _) => {
                let msg = if value.is_some() {
                    format!("{what} has `value` and a bound: give either `value` (int = value) or `lower` and/or `upper`, not both")
                } else {
                    format!("{what} needs either `value` (int = value) or `lower` and/or `upper` (int >= lower, int <= upper)")
                };
                r.error(Diagnostic::new(msg).at(whole, "here").help("e.g. `value = 2.0`, `upper = 10.0`, or `lower = 1.0, upper = 2.0`"));
                continue;
            }
        };
        let item = Item::IntegralConstraint(k);
        let Some(k_e) = r.formula(&ic.integrand, &item, &what) else {
            k += sides.len();
            continue;
        };
        let count = sides.len();
        let mut bounds = Vec::new();
        for (j, (relation, f)) in sides.into_iter().enumerate() {
            if j > 0 {
                copy_location(r, &item, &Item::IntegralConstraint(k + j));
            }
            let side = side_name(&name, j, count);
            if let Some(v) = r.formula(f, &Item::IntegralValue(k + j), &format!("the bound of {what}")) {
                let constants = &r.constants;
                bounds.push((f.span(), v.eval(&|n: &str| constants.get(n).copied().or((n == HOMOTOPY).then_some(1.0))).ok()));
                b.integral_relation(&side, k_e.clone(), relation, v);
            }
        }
        if let [(_, Some(lo)), (span, Some(hi))] = &bounds[..] {
            if lo > hi {
                r.error(
                    Diagnostic::new(format!("{what} has `lower` = {lo} above `upper` = {hi}: no integral satisfies both"))
                        .at(span.clone(), "upper bound"),
                );
            }
        }
        k += count;
    }
    let mut bc_names = Vec::new();
    let mut k = 0;
    for (i, bc) in raw.boundary_condition.iter().enumerate() {
        let whole = bc.span();
        let bc = bc.get_ref();
        let name = name_or(&bc.name, format!("bc{}", i + 1));
        let what = format!("the boundary condition `{name}`");
        let f = match (&bc.equation, &bc.constraint) {
            (Some(f), None) | (None, Some(f)) => f,
            _ => {
                r.error(
                    Diagnostic::new(format!("{what} needs exactly one of `equation` and `constraint`"))
                        .at(whole, "here")
                        .help("e.g. `equation = \"x1_f = x1_0\"` or `constraint = \"x1_f <= 0.5\"`"),
                );
                bc_names.push(name);
                continue;
            }
        };
        let item = Item::BoundaryEquation(k);
        let Some(rows) = r.boundary_relation(f, &item, &what) else {
            bc_names.push(name);
            k += 1;
            continue;
        };
        let count = rows.len();
        for (j, (psi, kind)) in rows.into_iter().enumerate() {
            if j > 0 {
                copy_location(r, &item, &Item::BoundaryEquation(k + j));
            }
            let side = side_name(&name, j, count);
            match kind {
                BoundaryKind::Equation => b.boundary_equation(&side, psi),
                BoundaryKind::Inequality => b.boundary_inequality(&side, psi),
            };
            bc_names.push(side);
        }
        k += count;
    }

    if let Some(h) = &raw.homotopy {
        homotopy(r, &mut b, h, &bc_names);
    }

    if !r.diags.is_empty() {
        return None;
    }
    match b.build() {
        Ok(ocp) => Some(ocp),
        Err(errs) => {
            let mut diags: Vec<Diagnostic> = Vec::new();
            for e in &errs.0 {
                let d = r.model_diagnostic(e);
                if let Some(lower) = diags.iter_mut().find(|l| is_upper_twin(l, &d)) {
                    // The two sides of `lo <= h <= hi` share their formulas, so a problem in
                    // them is found once per side at the same place: report it once, under
                    // the constraint's own name.
                    lower.message = lower.message.replace("_lower`", "`");
                    continue;
                }
                diags.push(d);
            }
            for d in diags {
                r.error(d);
            }
            None
        }
    }
}

/// Reads `[definitions]`: they may use every declared name (constants, states, controls,
/// parameters, the boundary symbols `x_0`, `x_f`), `t`, `c`, `t0`, `tf` and `pi`; whether
/// those are allowed is checked where a definition is used.
fn definitions(r: &mut Reader<'_>, raw: &RawOcpFile) {
    if raw.definitions.0.is_empty() {
        return;
    }
    let mut known = KnownNames::new();
    for (name, kind) in [(TIME, "time"), (HOMOTOPY, "homotopy parameter"), (INITIAL_TIME, "initial time"), (FINAL_TIME, "final time"), ("pi", "number")] {
        known.insert(name.to_string(), (kind.to_string(), None));
    }
    let declared = [
        ("constant", raw.constants.0.iter().map(|(k, _)| k).collect::<Vec<_>>()),
        ("state", raw.states.get_ref().0.iter().map(|(k, _)| k).collect()),
        ("control", raw.controls.0.iter().map(|(k, _)| k).collect()),
        ("parameter", raw.parameters.0.iter().map(|(k, _)| k).collect()),
    ];
    for (kind, keys) in &declared {
        for key in keys {
            known.entry(key.get_ref().clone()).or_insert_with(|| (kind.to_string(), Some(key.span())));
        }
    }
    for (key, _) in &raw.states.get_ref().0 {
        let x = key.get_ref();
        for (symbol, end) in [(initial_symbol_name(x), "t0"), (final_symbol_name(x), "tf")] {
            known.entry(symbol).or_insert_with(|| (format!("boundary value {x}({end})"), None));
        }
    }
    r.read_definitions(&raw.definitions, &known, &reserved_meaning);
}

/// Whether `upper` is the same problem as `lower` found again on the upper side of a
/// two-sided constraint (names from [`side_name`]): the same place and text but for the side.
fn is_upper_twin(lower: &Diagnostic, upper: &Diagnostic) -> bool {
    lower.span.is_some()
        && lower.message.contains("_lower`")
        && Diagnostic { message: lower.message.replace("_lower`", "_upper`"), ..lower.clone() } == *upper
}

/// `name`, or `name_lower`/`name_upper` for the two halves of a two-sided constraint.
fn side_name(name: &str, j: usize, count: usize) -> String {
    match (count, j) {
        (1, _) => name.to_string(),
        (_, 0) => format!("{name}_lower"),
        _ => format!("{name}_upper"),
    }
}

fn copy_location(r: &mut Reader<'_>, from: &Item, to: &Item) {
    if let Some(s) = r.spans.get(from).cloned() {
        r.spans.insert(to.clone(), s);
    }
    if let Some(f) = r.formulas.get(from).cloned() {
        r.formulas.insert(to.clone(), f);
    }
}

#[allow(clippy::too_many_arguments)]
fn bounds(
    r: &mut Reader<'_>,
    b: &mut OcpBuilder,
    var: &Expr,
    lower: &Option<Spanned<Formula>>,
    upper: &Option<Spanned<Formula>>,
    item: Item,
    what: &str,
) {
    if let Some(lo) = lower {
        if let Some(e) = r.formula(lo, &item, &format!("the lower bound of {what}")) {
            b.lower_bound(var, e);
        }
    }
    if let Some(hi) = upper {
        if let Some(e) = r.formula(hi, &item, &format!("the upper bound of {what}")) {
            b.upper_bound(var, e);
        }
    }
}

/// The method of a state constraint and its parameters; checks which fields apply.
fn method(r: &mut Reader<'_>, sc: &RawStateConstraint, k: usize, what: &str) -> Option<StateConstraintMethod> {
    let item = &Item::StateConstraintMethod(k);
    // The softness has its own item, so that its errors point at it.
    let soft_item = &Item::StateConstraintSoftness(k);
    let Some(method_key) = &sc.method else {
        return automatic_method(r, sc, item, what);
    };
    r.locate(item.clone(), method_key.span());
    let kw = method_key.get_ref().as_str();
    if !METHODS.contains(&kw) {
        let mut d = Diagnostic::new(format!("unknown method `{kw}` for {what}"))
            .at(method_key.span(), "unknown method")
            .note("methods: \"fda\" (finite difference approximation), \"taylor\", \"penalty\", \"scop\"");
        if let Some(s) = suggest(kw, METHODS) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        r.error(d);
        return None;
    }
    // which fields each method takes
    let takes = |field: &str| match field {
        "dt" | "kappa" | "softness" => matches!(kw, "fda" | "taylor"),
        "order" => kw == "taylor",
        "eps" => kw == "penalty",
        _ => false,
    };
    let given: [(&str, Option<std::ops::Range<usize>>); 5] = [
        ("dt", sc.dt.as_ref().map(Spanned::span)),
        ("order", sc.order.as_ref().map(Spanned::span)),
        ("kappa", sc.kappa.as_ref().map(Spanned::span)),
        ("softness", sc.softness.as_ref().map(Spanned::span)),
        ("eps", sc.eps.as_ref().map(Spanned::span)),
    ];
    let mut ok = true;
    for (field, span) in &given {
        if let Some(span) = span {
            if !takes(field) {
                r.error(
                    Diagnostic::new(format!("`{field}` does not apply to method \"{kw}\" in {what}"))
                        .at(span.clone(), "not used by this method")
                        .note("fda takes dt, kappa and softness; taylor takes dt, order, kappa and softness; penalty takes eps; scop takes none"),
                );
                ok = false;
            }
        }
    }
    let mut required = |r: &mut Reader<'_>, f: &Option<Spanned<Formula>>, field: &str| -> Option<Expr> {
        match f {
            Some(f) => r.formula(f, item, &format!("`{field}` of {what}")),
            None => {
                r.error(
                    Diagnostic::new(format!("method \"{kw}\" needs `{field}` in {what}"))
                        .at(method_key.span(), format!("add `{field} = ...`")),
                );
                ok = false;
                None
            }
        }
    };
    let method = match kw {
        "fda" | "taylor" => {
            let dt = required(r, &sc.dt, "dt");
            let optional = |r: &mut Reader<'_>, f: &Option<Spanned<Formula>>, item: &Item, field: &str| match f {
                Some(k) => r.formula(k, item, &format!("`{field}` of {what}")),
                None => Some(Expr::constant(0.0)),
            };
            let kappa = optional(r, &sc.kappa, item, "kappa");
            let softness = optional(r, &sc.softness, soft_item, "softness");
            if kw == "fda" {
                StateConstraintMethod::Fda { dt: dt?, kappa: kappa?, softness: softness? }
            } else {
                let order = match &sc.order {
                    Some(o) if *o.get_ref() >= 1 && *o.get_ref() <= i64::from(u32::MAX) => *o.get_ref() as u32,
                    Some(o) => {
                        r.error(Diagnostic::new(format!("the Taylor order must be a positive integer, found {}", o.get_ref())).at(o.span(), "must be >= 1"));
                        return None;
                    }
                    None => {
                        r.error(Diagnostic::new(format!("method \"taylor\" needs `order` in {what}")).at(method_key.span(), "add `order = ...`"));
                        return None;
                    }
                };
                StateConstraintMethod::Taylor { dt: dt?, order, kappa: kappa?, softness: softness? }
            }
        }
        "penalty" => StateConstraintMethod::Penalty { eps: required(r, &sc.eps, "eps")? },
        _ => StateConstraintMethod::Scop,
    };
    ok.then_some(method)
}

/// A state constraint without `method`: the solver picks the method from the constraint's
/// order ([`StateConstraintMethod::Automatic`]); only `dt` applies (default
/// [`DEFAULT_LOOKAHEAD_DT`]).
fn automatic_method(r: &mut Reader<'_>, sc: &RawStateConstraint, item: &Item, what: &str) -> Option<StateConstraintMethod> {
    r.locate(item.clone(), sc.constraint.span());
    let given: [(&str, Option<std::ops::Range<usize>>); 4] = [
        ("order", sc.order.as_ref().map(Spanned::span)),
        ("kappa", sc.kappa.as_ref().map(Spanned::span)),
        ("softness", sc.softness.as_ref().map(Spanned::span)),
        ("eps", sc.eps.as_ref().map(Spanned::span)),
    ];
    let mut ok = true;
    for (field, span) in given {
        if let Some(span) = span {
            r.error(
                Diagnostic::new(format!("`{field}` needs a `method` in {what}"))
                    .at(span, "applies to a stated method only")
                    .note("without `method` the solver picks FDA (order 1) or the Taylor form of the constraint's order, and only `dt` may be given"),
            );
            ok = false;
        }
    }
    let dt = match &sc.dt {
        Some(f) => r.formula(f, item, &format!("`dt` of {what}"))?,
        None => Expr::constant(DEFAULT_LOOKAHEAD_DT),
    };
    ok.then(|| StateConstraintMethod::automatic(dt))
}

fn homotopy(r: &mut Reader<'_>, b: &mut OcpBuilder, h: &RawHomotopy, bc_names: &[String]) {
    if let Some(s) = &h.multiplier_scale {
        if let Some(e) = r.formula(s, &Item::MultiplierScale, "the multiplier scale") {
            b.multiplier_scale(e);
        }
    }
    if let Some(p) = &h.powers {
        r.locate(Item::HomotopyPowers, p.span());
        let p = p.get_ref();
        let d = HomotopyPowers::default();
        let get = |v: &Option<Spanned<f64>>, default: f64| v.as_ref().map_or(default, |v| *v.get_ref());
        b.homotopy_powers(HomotopyPowers {
            system: get(&p.system, d.system),
            cost: get(&p.cost, d.cost),
            boundary: get(&p.boundary, d.boundary),
            parameters: get(&p.parameters, d.parameters),
        });
    }
    let aux = &h.aux;
    for (key, f) in &aux.dynamics.0 {
        let item = Item::AuxDynamics(key.get_ref().clone());
        r.locate(item.clone(), key.span());
        if let Some(e) = r.formula(f, &item, &format!("the auxiliary dynamics of `{}`", key.get_ref())) {
            b.aux_dynamics(&Expr::symbol(key.get_ref()), e);
        }
    }
    if let Some(l) = &aux.running_cost {
        if let Some(e) = r.formula(l, &Item::AuxRunningCost, "the auxiliary running cost") {
            b.aux_running_cost(e);
        }
    }
    if let Some(p) = &aux.terminal_cost {
        if let Some(e) = r.formula(p, &Item::AuxTerminalCost, "the auxiliary terminal cost") {
            b.aux_terminal_cost(e);
        }
    }
    for (key, f) in &aux.initial.0 {
        let item = Item::AuxInitialValue(key.get_ref().clone());
        r.locate(item.clone(), key.span());
        if let Some(e) = r.formula(f, &item, &format!("the auxiliary initial value of `{}`", key.get_ref())) {
            b.aux_initial(&Expr::symbol(key.get_ref()), e);
        }
    }
    for (key, f) in &aux.terminal.0 {
        let item = Item::AuxFinalValue(key.get_ref().clone());
        r.locate(item.clone(), key.span());
        if let Some(e) = r.formula(f, &item, &format!("the auxiliary final value of `{}`", key.get_ref())) {
            b.aux_terminal(&Expr::symbol(key.get_ref()), e);
        }
    }
    for (key, f) in &aux.boundary_condition.0 {
        let Some(index) = bc_names.iter().position(|n| n == key.get_ref()) else {
            let mut d = Diagnostic::new(format!("auxiliary boundary condition `{}` has no [[boundary_condition]] of that name", key.get_ref()))
                .at(key.span(), "unknown boundary condition");
            if let Some(s) = suggest(key.get_ref(), bc_names.iter().map(String::as_str)) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            r.error(d);
            continue;
        };
        let item = Item::AuxBoundaryEquation(index);
        if let Some(e) = r.equation(f, &item, &format!("the auxiliary boundary condition `{}`", key.get_ref())) {
            b.aux_boundary_equation(index, e);
        }
    }
    for (key, v) in &aux.parameters.0 {
        r.locate(Item::AuxParameterStart(key.get_ref().clone()), key.span());
        b.parameter_start(&Expr::symbol(key.get_ref()), *v.get_ref());
    }
    for (k, (key, stages)) in h.schedules.0.iter().enumerate() {
        r.locate(Item::Schedule(k), key.span());
        let mut out = Vec::new();
        for (j, st) in stages.get_ref().iter().enumerate() {
            r.locate(Item::Stage { schedule: k, stage: j }, st.span());
            if let Some(s) = stage(r, st) {
                out.push(s);
            }
        }
        b.schedule(Schedule {
            name: key.get_ref().clone(),
            stages: out,
        });
    }
}

fn stage(r: &mut Reader<'_>, st: &Spanned<RawStage>) -> Option<Stage> {
    let s = st.get_ref();
    let name = s.parameter.get_ref();
    if r.is_definition(name) {
        r.error(
            Diagnostic::new(format!("a stage cannot move `{name}`: it is a definition, not a constant"))
                .at(s.parameter.span(), "a definition")
                .help("a stage moves `c` or a constant; move a constant the definition uses"),
        );
        return None;
    }
    let parameter = if name == HOMOTOPY {
        ContinuationParameter::Homotopy
    } else {
        ContinuationParameter::Constant(name.clone())
    };
    let scale = match s.scale.as_ref().map(|v| (v.get_ref().as_str(), v.span())) {
        None | Some(("linear", _)) => Spacing::Linear,
        Some(("log", _)) => Spacing::Logarithmic,
        Some((other, span)) => {
            r.error(
                Diagnostic::new(format!("unknown stage scale `{other}`"))
                    .at(span, "expected \"linear\" or \"log\""),
            );
            return None;
        }
    };
    let path = match (&s.from, &s.to, &s.values) {
        (Some(from), Some(to), None) => StagePath::Automatic {
            from: *from.get_ref(),
            to: *to.get_ref(),
            spacing: scale,
        },
        (None, None, Some(values)) => {
            if let Some(sc) = &s.scale {
                r.error(Diagnostic::new("`scale` applies only to automatic stages (`from`/`to`)").at(sc.span(), "not used with `values`"));
                return None;
            }
            StagePath::Values(values.get_ref().clone())
        }
        _ => {
            r.error(
                Diagnostic::new(format!("stage for `{name}` needs either `from` and `to` (automatic steps) or `values` (a fixed list)"))
                    .at(st.span(), "incomplete stage"),
            );
            return None;
        }
    };
    Some(Stage { parameter, path })
}

/// Reads `[guess]`: `file = "path.csv"` alone, or formulas of `t`, the constants, `t0` and
/// `tf` (its guess if free) per state or costate `lambda_<state>`, with an optional `nodes`.
pub(super) fn guess(r: &mut Reader<'_>, raw: &Option<Spanned<OrderedMap<Spanned<Formula>>>>, ocp: &Ocp) -> Option<super::GuessSpec> {
    let table = raw.as_ref()?;
    let entries = &table.get_ref().0;
    let file = entries.iter().find(|(k, _)| k.get_ref() == "file");
    if let Some((key, f)) = file {
        if let Some((other, _)) = entries.iter().find(|(k, _)| k.get_ref() != "file") {
            r.error(
                Diagnostic::new(format!("[guess] has `file` and `{}`: give either a table file or formulas", other.get_ref()))
                    .at(other.span(), "here")
                    .at(key.span(), "the file"),
            );
            return None;
        }
        return match f.get_ref() {
            Formula::Text(p) if !p.trim().is_empty() => Some(super::GuessSpec::Table { path: p.trim().into() }),
            _ => {
                r.error(Diagnostic::new("[guess] `file` must be a path string").at(f.span(), "expected a path"));
                None
            }
        };
    }
    let mut nodes = super::DEFAULT_GUESS_NODES;
    let mut values = Vec::new();
    let ok = |n: &str| {
        ocp.constants.iter().any(|c| c.name == n) || [TIME, INITIAL_TIME, FINAL_TIME, "pi"].contains(&n)
    };
    for (key, f) in entries {
        let name = key.get_ref();
        if name == "nodes" {
            match f.get_ref() {
                Formula::Number(v) if *v >= 2.0 && v.fract() == 0.0 && *v <= 1e6 => nodes = *v as usize,
                _ => r.error(Diagnostic::new("[guess] `nodes` must be an integer in [2, 1000000]").at(f.span(), "here")),
            }
            continue;
        }
        let target = name.strip_prefix("lambda_").unwrap_or(name);
        if !ocp.states.iter().any(|s| s.name == target) {
            let states: Vec<&str> = ocp.states.iter().map(|s| s.name.as_str()).collect();
            let mut d = Diagnostic::new(format!("[guess] `{name}` is neither a state nor the costate `lambda_<state>` of one"))
                .at(key.span(), "unknown name")
                .help(format!("the states: {}; or `file = \"guess.csv\"`", states.join(", ")));
            if let Some(s) = suggest(target, states.iter().copied()) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            r.error(d);
            continue;
        }
        let what = format!("the guess of `{name}`");
        let Some(e) = r.formula(f, &Item::Guess, &what) else { continue };
        if let Some(bad) = e.free_symbols().into_iter().find(|n| !ok(n)) {
            r.error(
                Diagnostic::new(format!("{what} uses `{bad}`: a guess may use `t`, the constants, `t0` and `tf`"))
                    .at(f.span(), "in this formula"),
            );
            continue;
        }
        values.push((name.clone(), e));
    }
    Some(super::GuessSpec::Formulas { nodes, values })
}

/// Reads `[tables]`: each entry a 1-D table `{ x, y }` or a 2-D table `{ x, y, z }`, a
/// function of that name in every formula. A name must be an identifier that is no
/// built-in function and no other declared name.
fn tables(r: &mut Reader<'_>, raw: &RawOcpFile) {
    let Some(tables) = &raw.tables else { return };
    let declared = |n: &str| {
        raw.constants.0.iter().any(|(k, _)| k.get_ref() == n)
            || raw.states.get_ref().0.iter().any(|(k, _)| k.get_ref() == n)
            || raw.controls.0.iter().any(|(k, _)| k.get_ref() == n)
            || raw.parameters.0.iter().any(|(k, _)| k.get_ref() == n)
    };
    for (key, t) in &tables.0 {
        let name = key.get_ref();
        let clash = if !crate::ocp::is_identifier(name) {
            Some("is not an identifier".to_owned())
        } else if crate::ocp::FUNCTION_NAMES.contains(&name.as_str()) {
            Some("is a built-in function".to_owned())
        } else if declared(name) {
            Some("is declared already (a constant, state, control or parameter)".to_owned())
        } else {
            reserved_meaning(name).map(|m| format!("is reserved ({m})"))
        };
        if let Some(why) = clash {
            r.error(Diagnostic::new(format!("table name `{name}` {why}")).at(key.span(), "this name"));
            continue;
        }
        let raw_t = t.get_ref();
        let built = match &raw_t.z {
            None => crate::expr::Table::one(name, raw_t.x.clone(), raw_t.y.clone()),
            Some(z) => crate::expr::Table::two(name, raw_t.x.clone(), raw_t.y.clone(), z.clone()),
        };
        match built {
            Ok(table) => {
                r.tables.insert(name.clone(), std::sync::Arc::new(table));
            }
            Err(e) => {
                r.error(Diagnostic::new(format!("[tables] {e}")).at(t.span(), "in this table"));
                // Its name stays declared, so its calls are not reported again as unknown.
                let placeholder = match raw_t.z {
                    None => crate::expr::Table::one(name, vec![0.0, 1.0], vec![0.0, 0.0]),
                    Some(_) => crate::expr::Table::two(name, vec![0.0, 1.0], vec![0.0, 1.0], vec![vec![0.0; 2]; 2]),
                };
                if let Ok(p) = placeholder {
                    r.tables.insert(name.clone(), std::sync::Arc::new(p));
                }
            }
        }
    }
}
