//! The plain-BVP problem file (format: docs/problem-format.md): its TOML shapes and their
//! conversion into a [`BvpModel`], with the shared reader of `ocp::file`.

use std::collections::HashMap;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::bvp_model::{boundary_symbols, BvpModel, GuessSpec};
use crate::bvp::BvpSettings;
use crate::expr::Expr;
use crate::ocp::file::raw::{Formula, OrderedMap};
use crate::ocp::file::reader::{name_or, KnownNames, Reader};
use crate::ocp::suggest::suggest;
use crate::ocp::{is_identifier, Constant, Diagnostic, Item, SymbolKind, FUNCTION_NAMES, TIME};

// ---------------------------------------------------------------------------------------
// The TOML shapes (deserialized by serde with spans, checked in `convert`).

/// The `[bvp]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBvpHeader {
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    pub interval: Spanned<Vec<Spanned<Formula>>>,
    #[serde(default)]
    pub interior: Option<Spanned<Vec<Spanned<Formula>>>>,
    pub continuity: Option<bool>,
    pub nodes: Option<Spanned<i64>>,
    pub tolerance: Option<Spanned<f64>>,
    pub max_nodes: Option<Spanned<i64>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBvpVariable {
    pub guess: Option<Spanned<Formula>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBvpParameter {
    pub guess: Spanned<Formula>,
}

/// A tabulated guess: `t = [...]` and one column per variable.
#[derive(Debug, Clone, Deserialize)]
pub struct RawGuessTable(pub OrderedMap<Spanned<Vec<f64>>>);

/// A whole BVP file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBvpFile {
    pub bvp: Spanned<RawBvpHeader>,
    #[serde(default)]
    pub constants: OrderedMap<Spanned<Formula>>,
    /// Named subexpressions, in order.
    #[serde(default)]
    pub definitions: OrderedMap<Spanned<Formula>>,
    pub variables: Spanned<OrderedMap<Spanned<RawBvpVariable>>>,
    #[serde(default)]
    pub parameters: OrderedMap<Spanned<RawBvpParameter>>,
    pub ode: Spanned<OrderedMap<Spanned<Formula>>>,
    #[serde(default)]
    pub boundary_condition: Vec<Spanned<RawBvpBoundary>>,
    pub guess_table: Option<Spanned<RawGuessTable>>,
}

/// `[[boundary_condition]]` of a BVP file: an equation (a BVP has no inequality rows).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBvpBoundary {
    pub name: Option<Spanned<String>>,
    pub equation: Spanned<Formula>,
}

// ---------------------------------------------------------------------------------------
// Conversion.

/// Default number of nodes per region of the initial mesh when the file gives none.
pub const DEFAULT_GUESS_NODES: usize = 11;

/// A BVP file: the model, the initial guess and the solver settings it asks for.
#[derive(Debug)]
pub struct BvpFile {
    /// The problem, compiled.
    pub model: BvpModel,
    /// `BvpSettings::default()` with the file's `tolerance` and `max_nodes`.
    pub settings: BvpSettings,
}

/// What a symbol means in a BVP file.
#[derive(Clone, Copy, PartialEq, Eq)]
enum BvpSym {
    Var,
    Param,
    Const,
    Time,
    Boundary,
}

pub(crate) fn convert(r: &mut Reader<'_>, raw: &RawBvpFile) -> Option<BvpFile> {
    let h = raw.bvp.get_ref();
    let name = h.name.as_ref().map_or_else(|| "bvp".to_string(), |n| n.get_ref().clone());
    let mut table: HashMap<String, (BvpSym, Range<usize>)> = HashMap::new();
    table.insert(TIME.into(), (BvpSym::Time, 0..0));
    let mut declare = |r: &mut Reader<'_>, key: &toml::Spanned<String>, kind: BvpSym, what: &str| {
        let n = key.get_ref();
        let bad = if !is_identifier(n) {
            Some("is not a valid name (letters, digits and `_`, not starting with a digit)".to_string())
        } else if n == TIME || n == "pi" || FUNCTION_NAMES.contains(&n.as_str()) {
            Some("is a reserved name".to_string())
        } else {
            table.get(n).map(|_| "is declared twice".to_string())
        };
        match bad {
            Some(why) => r.error(Diagnostic::new(format!("{what} `{n}` {why}")).at(key.span(), "")),
            None => {
                table.insert(n.clone(), (kind, key.span()));
            }
        }
    };

    let mut constants = Vec::new();
    for (key, v) in &raw.constants.0 {
        declare(r, key, BvpSym::Const, "constant");
        match v.get_ref() {
            Formula::Number(x) if !x.is_finite() => r.error(
                Diagnostic::new(format!("constant `{}` is not a finite number ({x})", key.get_ref())).at(v.span(), "not finite"),
            ),
            Formula::Number(x) => {
                r.constants.insert(key.get_ref().clone(), *x);
                constants.push(Constant { name: key.get_ref().clone(), value: *x });
            }
            Formula::Text(s) => r.error(
                Diagnostic::new(format!("constant `{}` must be a number, found the string \"{s}\"", key.get_ref()))
                    .at(v.span(), "not a number")
                    .help("constants are plain numbers; write formulas where the constant is used"),
            ),
        }
    }
    let variables: Vec<String> = raw.variables.get_ref().0.iter().map(|(k, _)| k.get_ref().clone()).collect();
    for (key, _) in &raw.variables.get_ref().0 {
        declare(r, key, BvpSym::Var, "variable");
    }
    let mut parameters = Vec::new();
    let mut parameter_guess = Vec::new();
    for (key, _) in &raw.parameters.0 {
        declare(r, key, BvpSym::Param, "parameter");
        parameters.push(key.get_ref().clone());
    }
    if variables.is_empty() {
        r.error(Diagnostic::new("the problem has no variables").at(raw.variables.span(), "empty [variables]"));
    }
    definitions(r, raw, &table, &variables);
    for (key, p) in &raw.parameters.0 {
        parameter_guess.push(r.number(&p.get_ref().guess, &format!("the guess of parameter `{}`", key.get_ref())).unwrap_or(0.0));
    }

    // interval and interior points
    let iv = raw.bvp.get_ref().interval.get_ref();
    let mut interval = [0.0, 1.0];
    if iv.len() != 2 {
        r.error(
            Diagnostic::new(format!("`interval` must have 2 entries [a, b], found {}", iv.len()))
                .at(h.interval.span(), "expected [a, b]"),
        );
    } else {
        let a = r.number(&iv[0], "the start of the interval");
        let b = r.number(&iv[1], "the end of the interval");
        if let (Some(a), Some(b)) = (a, b) {
            if a >= b {
                r.error(Diagnostic::new(format!("the interval [{a}, {b}] is empty or reversed")).at(h.interval.span(), "need a < b"));
            }
            interval = [a, b];
        }
    }
    let mut interior = Vec::new();
    if let Some(pts) = &h.interior {
        for f in pts.get_ref() {
            if let Some(v) = r.number(f, "an interior point") {
                let prev = interior.last().copied().unwrap_or(interval[0]);
                if !(v > prev && v < interval[1]) {
                    r.error(
                        Diagnostic::new(format!("interior point {v} is not strictly inside ({prev}, {}) in increasing order", interval[1]))
                            .at(f.span(), "out of order or outside the interval"),
                    );
                }
                interior.push(v);
            }
        }
    }
    let (ya, yb) = boundary_symbols(&variables, interior.len());
    for s in ya.iter().chain(&yb) {
        if let Some((_, span)) = table.get(s) {
            r.error(Diagnostic::new(format!("`{s}` clashes with the boundary symbol of the same name")).at(span.clone(), "rename this"));
        }
        table.insert(s.clone(), (BvpSym::Boundary, 0..0));
    }

    // equations
    let mut rhs: Vec<Option<Expr>> = vec![None; variables.len()];
    for (key, f) in &raw.ode.get_ref().0 {
        let item = Item::Dynamics(key.get_ref().clone());
        let what = format!("the ODE of `{}`", key.get_ref());
        let e = r.formula(f, &item, &what);
        match variables.iter().position(|v| v == key.get_ref()) {
            Some(i) => {
                if let Some(e) = e {
                    check_symbols(r, &table, &e, &item, &what, &[BvpSym::Var, BvpSym::Param, BvpSym::Const, BvpSym::Time]);
                    rhs[i] = Some(e);
                }
            }
            None => {
                let mut d = Diagnostic::new(format!("`{}` in [ode] is not a declared variable", key.get_ref())).at(key.span(), "not a variable");
                if let Some(s) = suggest(key.get_ref(), variables.iter().map(String::as_str)) {
                    d = d.help(format!("did you mean `{s}`?"));
                } else {
                    d = d.help(format!("declare it in [variables]: `{} = {{ guess = 0.0 }}`", key.get_ref()));
                }
                r.error(d);
            }
        }
    }
    for (i, (key, _)) in raw.variables.get_ref().0.iter().enumerate() {
        let given = raw.ode.get_ref().0.iter().any(|(k, _)| k.get_ref() == key.get_ref());
        if rhs[i].is_none() && !given {
            r.error(
                Diagnostic::new(format!("variable `{}` has no ODE", key.get_ref()))
                    .at(key.span(), "declared here")
                    .help(format!("add `{} = \"...\"` (the formula for d{}/dt) to [ode]", key.get_ref(), key.get_ref())),
            );
        }
    }
    let continuity = h.continuity.unwrap_or(true);
    let mut bc = Vec::new();
    if continuity {
        for k in 1..=interior.len() {
            for v in &variables {
                bc.push(Expr::symbol(&format!("{v}_l{k}")) - Expr::symbol(&format!("{v}_r{k}")));
            }
        }
    }
    for (i, b) in raw.boundary_condition.iter().enumerate() {
        let b = b.get_ref();
        let name = name_or(&b.name, format!("bc{}", i + 1));
        let item = Item::BoundaryEquation(i);
        let what = format!("the boundary condition `{name}`");
        if let Some(e) = r.equation(&b.equation, &item, &what) {
            check_symbols(r, &table, &e, &item, &what, &[BvpSym::Boundary, BvpSym::Param, BvpSym::Const]);
            bc.push(e);
        }
    }
    let n_regions = interior.len() + 1;
    let needed = variables.len() * n_regions + parameters.len();
    if r.diags.is_empty() && bc.len() != needed {
        let user = bc.len() - if continuity { variables.len() * interior.len() } else { 0 };
        let user_needed = needed - if continuity { variables.len() * interior.len() } else { 0 };
        let span = raw.boundary_condition.last().map_or(raw.bvp.span(), toml::Spanned::span);
        r.error(
            Diagnostic::new(format!(
                "wrong number of boundary conditions: expected {user_needed}, found {user}"
            ))
            .at(span, if user > user_needed { "one too many" } else { "more needed" })
            .note(format!(
                "{} variable(s), {} parameter(s){}: a BVP needs one condition per variable{} plus one per parameter",
                variables.len(),
                parameters.len(),
                if interior.is_empty() { String::new() } else { format!(", {} region(s)", n_regions) },
                if interior.is_empty() { "" } else { " and region" },
            )),
        );
    }

    // guess
    let nodes = match &h.nodes {
        Some(n) if *n.get_ref() >= 2 => *n.get_ref() as usize,
        Some(n) => {
            r.error(Diagnostic::new(format!("`nodes` must be at least 2, found {}", n.get_ref())).at(n.span(), ""));
            DEFAULT_GUESS_NODES
        }
        None => DEFAULT_GUESS_NODES,
    };
    let guess = if let Some(tab) = &raw.guess_table {
        guess_table(r, tab, &variables, interval)
    } else {
        let mut values = Vec::new();
        for (key, v) in &raw.variables.get_ref().0 {
            let g = match &v.get_ref().guess {
                Some(f) => {
                    let item = Item::State(values.len());
                    let what = format!("the guess of `{}`", key.get_ref());
                    let e = r.formula(f, &item, &what).unwrap_or_else(|| Expr::constant(0.0));
                    check_symbols(r, &table, &e, &item, &what, &[BvpSym::Const, BvpSym::Time]);
                    e
                }
                None => Expr::constant(0.0),
            };
            values.push(g);
        }
        Some(GuessSpec::Formulas { values, nodes })
    };

    let mut settings = BvpSettings::default();
    if let Some(tol) = &h.tolerance {
        let t = *tol.get_ref();
        if !(t > 0.0 && t < 1.0) {
            r.error(Diagnostic::new(format!("`tolerance` must be in (0, 1), found {t}")).at(tol.span(), ""));
        }
        settings = settings.with_tol(t);
    }
    if let Some(m) = &h.max_nodes {
        if *m.get_ref() < 3 {
            r.error(Diagnostic::new(format!("`max_nodes` must be at least 3, found {}", m.get_ref())).at(m.span(), ""));
        } else {
            settings = settings.with_max_nodes(*m.get_ref() as usize);
        }
    }
    if !r.diags.is_empty() {
        return None;
    }
    let rhs: Vec<Expr> = rhs.into_iter().map(|e| e.unwrap_or_else(|| Expr::constant(0.0))).collect();
    match BvpModel::new(&name, constants, variables, parameters, parameter_guess, interval, interior, rhs, bc, guess?) {
        Ok(mut model) => {
            model.description = h.description.clone().unwrap_or_default();
            Some(BvpFile { model, settings })
        }
        Err(e) => {
            r.error(Diagnostic::new(format!("internal error compiling the model: {e}")));
            None
        }
    }
}

/// Reads `[definitions]`: they may use the declared names, the boundary symbols, `t` and
/// `pi`; whether those are allowed is checked where a definition is used.
fn definitions(r: &mut Reader<'_>, raw: &RawBvpFile, table: &HashMap<String, (BvpSym, Range<usize>)>, variables: &[String]) {
    if raw.definitions.0.is_empty() {
        return;
    }
    let mut known = KnownNames::new();
    known.insert("pi".to_string(), ("number".to_string(), None));
    for (name, (kind, span)) in table {
        let (kind, span) = match kind {
            BvpSym::Var => ("variable", Some(span.clone())),
            BvpSym::Param => ("parameter", Some(span.clone())),
            BvpSym::Const => ("constant", Some(span.clone())),
            BvpSym::Time => ("time", None),
            BvpSym::Boundary => ("boundary value", None),
        };
        known.insert(name.clone(), (kind.to_string(), span));
    }
    let interior = raw.bvp.get_ref().interior.as_ref().map_or(0, |p| p.get_ref().len());
    let (ya, yb) = boundary_symbols(variables, interior);
    for s in ya.into_iter().chain(yb) {
        known.entry(s).or_insert_with(|| ("boundary value".to_string(), None));
    }
    let reserved = |n: &str| match n {
        TIME => Some("time"),
        "pi" => Some("the number pi"),
        "inf" | "nan" => Some("a number in formulas"),
        _ if FUNCTION_NAMES.contains(&n) => Some("a function name"),
        _ => None,
    };
    r.read_definitions(&raw.definitions, &known, &reserved);
}

fn guess_table(
    r: &mut Reader<'_>,
    tab: &toml::Spanned<RawGuessTable>,
    variables: &[String],
    [a, b]: [f64; 2],
) -> Option<GuessSpec> {
    let cols = &tab.get_ref().0 .0;
    let Some((_, t_col)) = cols.iter().find(|(k, _)| k.get_ref() == TIME) else {
        r.error(Diagnostic::new("[guess_table] needs a column `t` with the mesh").at(tab.span(), "no `t` column"));
        return None;
    };
    let t = t_col.get_ref().clone();
    // The mesh must span the interval and must not decrease (an interior point appears
    // twice; the solver checks those); otherwise the solve would run on another interval.
    let mesh_error = if t.len() < 2 {
        Some(format!("the guess mesh `t` needs at least 2 values, found {}", t.len()))
    } else if let Some(k) = t.iter().position(|v| !v.is_finite()) {
        Some(format!("the guess mesh `t` has a value that is not a finite number: t[{k}] = {}", t[k]))
    } else if let Some(k) = (1..t.len()).find(|&k| t[k] < t[k - 1]) {
        Some(format!("the guess mesh `t` must increase: t[{k}] = {} follows t[{}] = {}", t[k], k - 1, t[k - 1]))
    } else if t[0] != a || t[t.len() - 1] != b {
        Some(format!("the guess mesh `t` runs from {} to {}, but the interval is [{a}, {b}]", t[0], t[t.len() - 1]))
    } else {
        None
    };
    if let Some(m) = mesh_error {
        r.error(Diagnostic::new(m).at(t_col.span(), "the guess mesh"));
        return None;
    }
    let mut columns = vec![vec![0.0; t.len()]; variables.len()];
    for (key, col) in cols {
        if key.get_ref() == TIME {
            continue;
        }
        let Some(i) = variables.iter().position(|v| v == key.get_ref()) else {
            let mut d = Diagnostic::new(format!("`{}` in [guess_table] is not a declared variable", key.get_ref())).at(key.span(), "not a variable");
            if let Some(s) = suggest(key.get_ref(), variables.iter().map(String::as_str)) {
                d = d.help(format!("did you mean `{s}`?"));
            }
            r.error(d);
            continue;
        };
        if col.get_ref().len() != t.len() {
            r.error(
                Diagnostic::new(format!(
                    "sizes do not match: column `{}` has {} values, but `t` has {}",
                    key.get_ref(),
                    col.get_ref().len(),
                    t.len()
                ))
                .at(col.span(), format!("{} values", col.get_ref().len())),
            );
            continue;
        }
        columns[i] = col.get_ref().clone();
    }
    Some(GuessSpec::Table { t, columns })
}

fn check_symbols(
    r: &mut Reader<'_>,
    table: &HashMap<String, (BvpSym, Range<usize>)>,
    e: &Expr,
    item: &Item,
    what: &str,
    allowed: &[BvpSym],
) {
    for name in e.free_symbols() {
        let written = r.formulas.get(item).and_then(|fs| fs.iter().find_map(|f| f.find_identifier(&name)));
        // a symbol not written in the formula came in through a definition
        let through = match written {
            Some(_) => None,
            None => r.uses.get(item).and_then(|u| r.through_definitions(u, &name)),
        };
        let span = written.or_else(|| r.spans.get(item).cloned());
        if r.failed_definitions.contains(&name) {
            continue;
        }
        match table.get(&name) {
            None => {
                let candidates: Vec<&str> = table.keys().chain(r.definition_names()).map(String::as_str).collect();
                let mut d = Diagnostic::new(format!("unknown symbol `{name}` in {what}"));
                if let Some(span) = span {
                    d = d.at(span, "not declared");
                }
                d = match suggest(&name, candidates) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help(format!("declare `{name}` as a variable, parameter or constant")),
                };
                r.error(d);
            }
            Some((kind, _)) if !allowed.contains(kind) => {
                let (k, hint) = match kind {
                    BvpSym::Var => (SymbolKind::State, format!("in boundary conditions write `{name}_a` for {name}(a) and `{name}_b` for {name}(b)")),
                    BvpSym::Boundary => (SymbolKind::FinalValue, "boundary values can only be used in boundary conditions".to_string()),
                    BvpSym::Time => (SymbolKind::Time, "boundary conditions cannot depend on t".to_string()),
                    BvpSym::Param => (SymbolKind::Parameter, "a guess cannot depend on the unknown parameters".to_string()),
                    BvpSym::Const => (SymbolKind::Constant, String::new()),
                };
                let kind_name = match kind {
                    BvpSym::Var => "variable".to_string(),
                    BvpSym::Boundary => "boundary value".to_string(),
                    _ => k.to_string(),
                };
                let mut d = Diagnostic::new(format!("{kind_name} `{name}` is not allowed in {what}"));
                match (&through, span) {
                    (Some(t), _) => d = t.decorate(d, &format!("{kind_name} `{name}`"), &format!("a {kind_name}")),
                    (None, Some(span)) => d = d.at(span, format!("a {kind_name}")),
                    (None, None) => {}
                }
                r.error(d.help(hint));
            }
            Some(_) => {}
        }
    }
}
