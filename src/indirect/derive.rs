//! The derived conditions as text and LaTeX, for `pontryagin derive FILE [--latex] [--homotopy]`.
//!
//! By default the report shows the *target* problem, the conditions at `c = 1` (the homotopy
//! parameter substituted, constants kept symbolic); [`Family::Homotopy`] shows the whole
//! `c`-family the solver continues along. Every expression passes through [`tidy`] (from
//! `expr::simplify`), a small display-only cleanup (the solver never sees it).

use std::fmt;

use super::conditions::{derive_conditions, Conditions, MultiplierHomotopy};
use super::error::IndirectError;
use super::normal::NormalOcp;
use super::steps::{run_chain, ChainOptions, StepRecord};
use crate::expr::simplify::{neg_sum, tidy};
use crate::expr::Expr;

/// Which conditions to print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Family {
    /// The target problem: the homotopy parameter `c` substituted by 1.
    #[default]
    Target,
    /// The whole homotopy family, `c` symbolic.
    Homotopy,
}

/// Options of [`derive_report_ocp`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DeriveOptions {
    /// Target problem (default) or the `c`-family.
    pub family: Family,
    /// Substitute the values of the file's constants (default: keep them symbolic).
    pub substitute_constants: bool,
}

/// How a [`DerivedLine`] relates its sides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// `lhs = rhs`.
    Eq,
    /// `lhs = rhs <= 0` (a constraint function and its sign condition).
    EqNonPositive,
    /// `lhs <= rhs` (e.g. `-10 <= u <= 10` with `lhs = "-10 <= u"`).
    Le,
}

/// One derived equation.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedLine {
    /// Left side as text.
    pub lhs: String,
    /// Left side as LaTeX (math mode).
    pub lhs_latex: String,
    /// The relation.
    pub relation: Relation,
    /// Right side.
    pub rhs: Expr,
    /// Right side as LaTeX (math mode; the report's symbol names applied).
    pub rhs_latex: String,
    /// A remark printed after the line, as text and as LaTeX (text mode, escaped).
    pub note: Option<String>,
}

/// A titled group of equations.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedSection {
    /// Title as plain text.
    pub title: String,
    /// Title as LaTeX (text mode with `$...$` for the mathematics).
    pub title_latex: String,
    /// Equations.
    pub lines: Vec<DerivedLine>,
}

/// The derived necessary conditions of a problem: Display gives plain text,
/// [`DerivedReport::to_latex`] a LaTeX fragment.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedReport {
    /// Problem name.
    pub name: String,
    /// Which conditions are shown.
    pub family: Family,
    /// Steps applied (one line each).
    pub steps: Vec<String>,
    /// Sections: Hamiltonian, dynamics, costates, control law, multipliers, BCs.
    pub sections: Vec<DerivedSection>,
}

// ---------------------------------------------------------------------------------------
// LaTeX names.

/// LaTeX spellings of the report's generated symbols, replacing the default rendering:
/// `lambda_x1` as `\lambda_{x_{1}}` (the state's own subscript convention), boundary values
/// `x1_t0` as `x_{1}(t_0)`.
struct TexNames {
    /// `(default rendering, wanted rendering)`, longest first.
    pairs: Vec<(String, String)>,
}

impl TexNames {
    fn new(c: &Conditions) -> Self {
        let l = &c.layout;
        let mut pairs = Vec::new();
        let mut add = |sym: &Expr, want: String| {
            let have = sym.to_latex();
            if have != want {
                pairs.push((have, want));
            }
        };
        // y = (x, lambda, m) in the order of the boundary symbols.
        let mut y_tex: Vec<String> = l.x.iter().map(Expr::to_latex).collect();
        for (x, lam) in l.x.iter().zip(&l.lambda) {
            let tex = format!("\\lambda_{{{}}}", x.to_latex());
            add(lam, tex.clone());
            y_tex.push(tex);
        }
        for (b, m) in l.b.iter().zip(&l.m) {
            let tex = format!("m_{{{}}}", b.to_latex());
            add(m, tex.clone());
            y_tex.push(tex);
        }
        for (syms, end) in [(&c.bc_ya, "t_0"), (&c.bc_yb, "t_f")] {
            for (s, tex) in syms.iter().zip(&y_tex) {
                add(s, format!("{tex}({end})"));
            }
        }
        pairs.sort_by_key(|(have, _)| std::cmp::Reverse(have.len()));
        TexNames { pairs }
    }

    /// `e` as LaTeX with the report's names.
    fn expr(&self, e: &Expr) -> String {
        self.apply(&e.to_latex())
    }

    fn apply(&self, s: &str) -> String {
        let mut s = s.to_owned();
        for (have, want) in &self.pairs {
            s = s.replace(have, want);
        }
        s
    }
}

/// `\dot{x}_{1}` from `x_{1}`; `\dot{\lambda}_{x_{1}}` from `\lambda_{x_{1}}`.
fn tex_dot(sym_tex: &str) -> String {
    match sym_tex.find("_{") {
        Some(pos) if pos > 0 => format!("\\dot{{{}}}{}", &sym_tex[..pos], &sym_tex[pos..]),
        _ => format!("\\dot{{{sym_tex}}}"),
    }
}

/// Escapes LaTeX's special characters for text mode.
fn tex_text(s: &str) -> String {
    let mut out = String::new();
    for ch in s.chars() {
        match ch {
            '_' | '%' | '&' | '#' | '$' | '{' | '}' => {
                out.push('\\');
                out.push(ch);
            }
            '\\' => out.push_str("\\textbackslash{}"),
            '^' => out.push_str("\\^{}"),
            '~' => out.push_str("\\~{}"),
            '<' => out.push_str("\\textless{}"),
            '>' => out.push_str("\\textgreater{}"),
            _ => out.push(ch),
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// The report.

/// Builds lines with the report's expression cleanup (`c` and constants substituted as
/// asked, then [`tidy`]) and LaTeX names.
struct Builder {
    subs: Vec<(Expr, Expr)>,
    tex: TexNames,
}

impl Builder {
    fn expr(&self, e: &Expr) -> Expr {
        tidy(&e.substitute(&self.subs))
    }

    fn line(&self, lhs: &str, lhs_latex: &str, relation: Relation, rhs: &Expr) -> DerivedLine {
        let rhs = self.expr(rhs);
        DerivedLine {
            lhs: lhs.to_owned(),
            lhs_latex: lhs_latex.to_owned(),
            relation,
            rhs_latex: self.tex.expr(&rhs),
            rhs,
            note: None,
        }
    }
}

fn section(title: &str, title_latex: &str, lines: Vec<DerivedLine>) -> DerivedSection {
    DerivedSection {
        title: title.to_owned(),
        title_latex: title_latex.to_owned(),
        lines,
    }
}

fn step_text(ocp: &NormalOcp, r: &StepRecord) -> String {
    match r {
        StepRecord::IntegralStates { first, count } => {
            format!(
                "integral constraints -> states {}..{} (eq 26)",
                first + 1,
                first + count
            )
        }
        StepRecord::CostState { index } => format!("running cost -> cost state {} (eqs 27-28)", index + 1),
        StepRecord::ParamSubstitution { original, value, .. } => {
            format!("parameter bounds: {original} = {value} (eq 29)")
        }
        StepRecord::TimeScaling { t0, duration, .. } => {
            format!("free final time: t = {t0} + {duration} tau, tau in [0, 1] (eqs 51-52)")
        }
        StepRecord::StateToMixed { svic, mixed, order } => format!(
            "state constraint `{}` -> mixed constraint h_{} <= 0 by {} (eq 25)",
            ocp.state_constraints[*svic].name,
            mixed + 1,
            if *order == 1 {
                "FDA".to_owned()
            } else {
                format!("Taylor form of order {order}")
            }
        ),
    }
}

/// The report of a normal-form problem with the given chain options, multiplier homotopy
/// and display options.
///
/// # Errors
/// From the chain ([`IndirectError`]).
pub(crate) fn derive_report_with(
    ocp: &NormalOcp,
    chain: ChainOptions,
    homotopy: MultiplierHomotopy,
    options: DeriveOptions,
) -> Result<DerivedReport, IndirectError> {
    let ch = run_chain(ocp, chain)?;
    let tp = &ch.transformed;
    let c = derive_conditions(tp, homotopy);
    let l = &c.layout;
    let steps = ch.records.iter().map(|r| step_text(ocp, r)).collect();
    let mut subs = Vec::new();
    if options.family == Family::Target {
        subs.push((l.c.clone(), Expr::one()));
    }
    if options.substitute_constants {
        subs.extend(tp.constants.iter().map(|(s, v)| (s.clone(), Expr::constant(*v))));
    }
    let bld = Builder {
        subs,
        tex: TexNames::new(&c),
    };
    // The factor s of the multiplier terms in the costate equations (as derive_conditions).
    let scale = bld.expr(&match homotopy {
        MultiplierHomotopy::None => tp.multiplier_scale.clone(),
        MultiplierHomotopy::FactorC => tp.homotopy.clone(),
    });
    let scaled = !scale.is_const(1.0) && !c.h.is_empty();
    let mu_h: Expr = l.mu.iter().zip(&c.h).map(|(m, h)| m * h).sum();
    let sections = vec![
        hamiltonian_section(&bld, &c, &scale, scaled, &mu_h),
        state_section(&bld, &c),
        costate_section(&bld, &c, &scale, scaled),
        control_law_section(&bld, &c),
    ]
    .into_iter()
    .chain(multiplier_section(&bld, &c))
    .chain(std::iter::once(boundary_section(&bld, &c)))
    .collect();
    Ok(DerivedReport {
        name: ocp.name.clone(),
        family: options.family,
        steps,
        sections,
    })
}

/// `H = L + lambda^T f`, `Lag = H + mu^T h` and, when the costates use a factor `s != 1`,
/// `Lag_s = H + s mu^T h`.
fn hamiltonian_section(bld: &Builder, c: &Conditions, scale: &Expr, scaled: bool, mu_h: &Expr) -> DerivedSection {
    let mut lines = vec![
        bld.line("H", "H", Relation::Eq, &c.hamiltonian),
        bld.line("Lag", "\\mathcal{L}", Relation::Eq, &c.lagrangian),
    ];
    if scaled {
        lines.push(bld.line(
            "Lag_s",
            "\\mathcal{L}_s",
            Relation::Eq,
            &(&c.hamiltonian + scale * mu_h),
        ));
        return section(
            &format!("Hamiltonian H = L + lambda^T f (eq 8), Lag = H + mu^T h (control law), Lag_s = H + s mu^T h with s = {scale} (costates; eqs 38-40)"),
            &format!("Hamiltonian $H = L + \\lambda^T f$ (eq 8), $\\mathcal{{L}} = H + \\mu^T h$ (control law), $\\mathcal{{L}}_s = H + s\\,\\mu^T h$ with $s = {}$ (costates; eqs 38--40)", bld.tex.expr(scale)),
            lines,
        );
    }
    section(
        "Hamiltonian H = L + lambda^T f (eq 8) and Lagrangian Lag = H + mu^T h",
        "Hamiltonian $H = L + \\lambda^T f$ (eq 8) and Lagrangian $\\mathcal{L} = H + \\mu^T h$",
        lines,
    )
}

fn state_section(bld: &Builder, c: &Conditions) -> DerivedSection {
    let lines = (0..c.layout.n())
        .map(|i| {
            let x = &c.layout.x[i];
            bld.line(
                &format!("{}'", c.state_names[i]),
                &tex_dot(&bld.tex.expr(x)),
                Relation::Eq,
                &c.rhs[i],
            )
        })
        .collect();
    section("State equations x' = f", "State equations $\\dot{x} = f$", lines)
}

/// `lambda' = -Lag_x` (or `-(Lag_s)_x`), `m' = -Lag_b` (eqs 9, 13).
fn costate_section(bld: &Builder, c: &Conditions, scale: &Expr, scaled: bool) -> DerivedSection {
    let l = &c.layout;
    let n = l.n();
    let mut lines = Vec::new();
    for (k, adj) in l.lambda.iter().chain(&l.m).enumerate() {
        let name = adj.as_symbol().unwrap_or("");
        lines.push(bld.line(
            &format!("{name}'"),
            &tex_dot(&bld.tex.expr(adj)),
            Relation::Eq,
            &c.rhs[n + k],
        ));
    }
    let (lag, lag_tex) = if scaled {
        ("Lag_s", "\\mathcal{L}_s")
    } else {
        ("Lag", "\\mathcal{L}")
    };
    let mut title = format!("Costate equations lambda' = -d{lag}/dx (eq 9)");
    let mut title_tex = format!("Costate equations $\\dot{{\\lambda}} = -\\partial {lag_tex}/\\partial x$ (eq 9)");
    if scaled {
        title.push_str(&format!(", the multiplier terms scaled by s = {scale} (eqs 38-40)"));
        title_tex.push_str(&format!(
            ", the multiplier terms scaled by $s = {}$ (eqs 38--40)",
            bld.tex.expr(scale)
        ));
    }
    if !l.m.is_empty() {
        title.push_str(&format!(", parameter adjoints m' = -d{lag}/db (eq 13)"));
        title_tex.push_str(&format!(
            ", parameter adjoints $\\dot{{m}} = -\\partial {lag_tex}/\\partial b$ (eq 13)"
        ));
    }
    section(&title, &title_tex, lines)
}

/// `Lag_u`, the boxes and `h_k = ... <= 0`.
fn control_law_section(bld: &Builder, c: &Conditions) -> DerivedSection {
    let l = &c.layout;
    let mut lines = Vec::new();
    for (i, g) in c.lag_u.iter().enumerate() {
        let (un, ut) = (&c.control_names[i], bld.tex.expr(&l.u[i]));
        lines.push(bld.line(
            &format!("dLag/d{un}"),
            &format!("\\partial\\mathcal{{L}}/\\partial {ut}"),
            Relation::Eq,
            g,
        ));
        let (lo, hi) = &c.boxes[i];
        if lo.is_some() || hi.is_some() {
            let lo_e = lo.clone().unwrap_or_else(|| Expr::constant(f64::NEG_INFINITY));
            let hi_e = hi.clone().unwrap_or_else(|| Expr::constant(f64::INFINITY));
            let lo_text = lo_e.as_constant().map_or_else(|| lo_e.to_string(), |v| v.to_string());
            lines.push(bld.line(
                &format!("{lo_text} <= {un}"),
                &format!("{} \\le {ut}", lo_e.to_latex()),
                Relation::Le,
                &hi_e,
            ));
        }
    }
    for (k, h) in c.h.iter().enumerate() {
        let mut ln = bld.line(
            &format!("h_{}", k + 1),
            &format!("h_{{{}}}", k + 1),
            Relation::EqNonPositive,
            h,
        );
        ln.note = Some(match c.softness.get(k).filter(|r| !r.is_const(0.0)) {
            // A soft row (MixedConstraint::softness): the law enforces h - rho mu <= 0.
            Some(rho) => format!("`{}`, soft: h_{} - rho mu_{} <= 0 where active, rho = {rho} (the multiplier formula below is the hard row's)", c.constraint_names[k], k + 1, k + 1),
            None => format!("`{}`", c.constraint_names[k]),
        });
        lines.push(ln);
    }
    section(
        "Control law (eqs 10-12): u* = argmin_u H subject to the bounds and h <= 0; KKT: dLag/du = 0 (no bound active), mu >= 0, mu h = 0",
        "Control law (eqs 10--12): $u^* = \\arg\\min_u H$ subject to the bounds and $h \\le 0$; KKT: $\\partial\\mathcal{L}/\\partial u = 0$ (no bound active), $\\mu \\ge 0$, $\\mu h = 0$",
        lines,
    )
}

/// On an arc where only `h_k` is active: `mu_k = -(h_u . H_u) / |h_u|^2` (from `Lag_u = 0`,
/// eq 41), with the arc's control `u = -h(u=0) / h_u` substituted when there is one control
/// and `h_k` is linear in it (eq 37); otherwise `u` is the one fixed by `h_k = 0`.
fn multiplier_section(bld: &Builder, c: &Conditions) -> Option<DerivedSection> {
    if c.h.is_empty() {
        return None;
    }
    let l = &c.layout;
    let mut lines = Vec::new();
    for (k, h) in c.h.iter().enumerate() {
        let h = bld.expr(h);
        let ham = bld.expr(&c.hamiltonian);
        let hu: Vec<Expr> = l.u.iter().map(|u| tidy(&h.diff(u))).collect();
        let hamu: Vec<Expr> = l.u.iter().map(|u| tidy(&ham.diff(u))).collect();
        let num: Expr = hu.iter().zip(&hamu).map(|(a, b)| a * b).sum();
        let den: Expr = hu.iter().map(|a| a.powi(2)).sum();
        let mut mu = tidy(&(neg_sum(&num) / den));
        let linear = l.u.len() == 1 && !hu[0].depends_on(&l.u[0]) && !hu[0].is_const(0.0);
        let (mn, mt) = (l.mu[k].as_symbol().unwrap_or(""), bld.tex.expr(&l.mu[k]));
        let mu_note;
        if linear {
            let u = &l.u[0];
            let u_arc = tidy(&(neg_sum(&h.substitute(&[(u.clone(), Expr::zero())])) / &hu[0]));
            let mut ul = bld.line(&c.control_names[0], &bld.tex.expr(u), Relation::Eq, &u_arc);
            ul.note = Some(format!("on the arc of h_{} (from h_{} = 0, eq 37)", k + 1, k + 1));
            lines.push(ul);
            mu = tidy(&(neg_sum(&hamu[0].substitute(&[(u.clone(), u_arc)])) / &hu[0]));
            mu_note = "from dLag/du = 0 with the arc's control above".to_owned();
        } else {
            mu_note = format!("u is the control of the arc: h_{} = 0 with dLag/du = 0 fixes it", k + 1);
        }
        let mut ml = bld.line(mn, &mt, Relation::Eq, &mu);
        ml.note = Some(mu_note);
        lines.push(ml);
    }
    Some(section(
        "Multipliers on an arc where only h_k is active (eq 41)",
        "Multipliers on an arc where only $h_k$ is active (eq 41)",
        lines,
    ))
}

/// Splits a boundary label `y(t0) = e`, `lambda_y(tf) = e` or `name: e = 0` into a left side
/// and the expression.
fn split_bc_label(label: &str) -> Option<(String, Option<String>, Expr)> {
    if let Some((name, rest)) = label.split_once(": ") {
        let e = crate::expr::parse(rest.strip_suffix(" = 0")?).ok()?;
        return Some((name.to_owned(), None, e));
    }
    let (lhs, rhs) = label.split_once(" = ")?;
    let (sym, end) = lhs.strip_suffix(')')?.split_once('(')?;
    Some((sym.to_owned(), Some(end.to_owned()), crate::expr::parse(rhs).ok()?))
}

fn boundary_section(bld: &Builder, c: &Conditions) -> DerivedSection {
    let mut lines = Vec::new();
    for b in &c.bcs {
        let ln = match split_bc_label(&b.label) {
            Some((sym, Some(end), e)) => {
                let end_tex = match end.as_str() {
                    "t0" => "t_0".to_owned(),
                    "tf" => "t_f".to_owned(),
                    other => tex_text(other),
                };
                let lhs_tex = format!("{}({end_tex})", bld.tex.expr(&Expr::symbol(&sym)));
                bld.line(&format!("{sym}({end})"), &lhs_tex, Relation::Eq, &e)
            }
            // `name: psi = 0`, or (not one of the label forms) the residual itself.
            other => {
                let (note, e) = match other {
                    Some((name, _, e)) => (name, e),
                    None => (b.label.clone(), b.residual.clone()),
                };
                let lhs = bld.expr(&e);
                let mut ln = bld.line(&lhs.to_string(), &bld.tex.expr(&lhs), Relation::Eq, &Expr::zero());
                ln.note = Some(note);
                ln
            }
        };
        lines.push(ln);
    }
    section(
        "Boundary conditions (fixed ends, transversality)",
        "Boundary conditions (fixed ends, transversality)",
        lines,
    )
}

/// The report of an [`crate::ocp::Ocp`] with the default options (target problem, `c = 1`).
///
/// # Errors
/// From the conversion and the chain.
pub fn derive_report(ocp: &crate::ocp::Ocp) -> Result<DerivedReport, IndirectError> {
    derive_report_ocp(ocp, DeriveOptions::default())
}

/// The report of an [`crate::ocp::Ocp`] with the given display options.
///
/// # Errors
/// From the conversion and the chain.
///
/// State constraints with `method = "scop"` are not part of the BVP: the conditions are those
/// SCOP solves between its iterations (the problem without them), and a step line names
/// each one and what SCOP adds.
pub fn derive_report_ocp(ocp: &crate::ocp::Ocp, options: DeriveOptions) -> Result<DerivedReport, IndirectError> {
    let mut free = ocp.clone();
    let (scops, rest): (Vec<_>, Vec<_>) =
        free.state_constraints.drain(..).partition(|s| s.method == crate::ocp::StateConstraintMethod::Scop);
    free.state_constraints = rest;
    if !scops.is_empty() {
        free.drop_unused_stages();
    }
    let mut report = derive_report_with(
        &NormalOcp::from_ocp(&free)?,
        ChainOptions::default(),
        MultiplierHomotopy::None,
        options,
    )?;
    for s in &scops {
        report.steps.push(format!(
            "state constraint `{}` ({} <= 0) by SCOP: not in these conditions; SCOP adds interior points \
             t_k with g(x(t_k)) = 0 and the costate jump lambda(t_k-) = lambda(t_k+) + nu_k g_x, nu_k >= 0 (indirect::scop)",
            s.name, s.g
        ));
    }
    Ok(report)
}

impl DerivedReport {
    /// The first line whose left side is `lhs` (text form), in any section.
    #[must_use]
    pub fn line(&self, lhs: &str) -> Option<&DerivedLine> {
        self.sections.iter().flat_map(|s| &s.lines).find(|l| l.lhs == lhs)
    }

    fn family_text(&self) -> &'static str {
        match self.family {
            Family::Target => "the target problem, c = 1 (`--homotopy` prints the c-family)",
            Family::Homotopy => "the homotopy family in c (c = 1 is the target problem)",
        }
    }
}

impl fmt::Display for DerivedReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Necessary conditions of `{}`: {}", self.name, self.family_text())?;
        if !self.steps.is_empty() {
            writeln!(f, "\nTransformations:")?;
            for s in &self.steps {
                writeln!(f, "  - {s}")?;
            }
        }
        for sec in &self.sections {
            writeln!(f, "\n{}:", sec.title)?;
            for l in &sec.lines {
                match l.relation {
                    Relation::Eq => write!(f, "  {} = {}", l.lhs, l.rhs)?,
                    Relation::EqNonPositive => write!(f, "  {} = {} <= 0", l.lhs, l.rhs)?,
                    Relation::Le => write!(f, "  {} <= {}", l.lhs, l.rhs)?,
                }
                match &l.note {
                    Some(n) => writeln!(f, "   ({n})")?,
                    None => writeln!(f)?,
                }
            }
        }
        Ok(())
    }
}

impl DerivedReport {
    /// A LaTeX fragment (needs `amsmath`): one `\paragraph` and `align*` per section, the
    /// transformations as comments.
    #[must_use]
    pub fn to_latex(&self) -> String {
        let mut s = format!(
            "% Necessary conditions of `{}` (pontryagin derive): {}\n",
            self.name,
            self.family_text()
        );
        for st in &self.steps {
            s.push_str(&format!("% transformation: {st}\n"));
        }
        for sec in &self.sections {
            s.push_str(&format!("\\paragraph{{{}}}\n\\begin{{align*}}\n", sec.title_latex));
            for (i, l) in sec.lines.iter().enumerate() {
                let body = match l.relation {
                    Relation::Eq => format!("{} &= {}", l.lhs_latex, l.rhs_latex),
                    Relation::EqNonPositive => format!("{} &= {} \\le 0", l.lhs_latex, l.rhs_latex),
                    Relation::Le => format!("{} &\\le {}", l.lhs_latex, l.rhs_latex),
                };
                s.push_str(&body);
                if let Some(n) = &l.note {
                    s.push_str(&format!(" &&\\text{{({})}}", note_tex(n)));
                }
                s.push_str(if i + 1 < sec.lines.len() { " \\\\\n" } else { "\n" });
            }
            s.push_str("\\end{align*}\n");
        }
        s
    }
}

/// A note in LaTeX text mode: escaped, with `h_k` and `dLag/du` as mathematics.
fn note_tex(n: &str) -> String {
    let mut out = Vec::new();
    for word in n.split(' ') {
        let w = if let Some(k) = word
            .strip_prefix("h_")
            .filter(|k| k.chars().all(|c| c.is_ascii_digit()) && !k.is_empty())
        {
            format!("$h_{{{k}}}$")
        } else if let Some(code) = word.strip_prefix('`').and_then(|w| w.strip_suffix('`')) {
            format!("\\texttt{{{}}}", tex_text(code))
        } else if word == "dLag/du" {
            "$\\partial\\mathcal{L}/\\partial u$".to_owned()
        } else {
            tex_text(word)
        };
        out.push(w);
    }
    out.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latex_text_is_escaped() {
        assert_eq!(tex_text("a_b <= 50%"), "a\\_b \\textless{}= 50\\%");
        assert_eq!(note_tex("from h_1 = 0"), "from $h_{1}$ = 0");
        assert_eq!(note_tex("`a_b`"), "\\texttt{a\\_b}");
        assert_eq!(tex_dot("x_{1}"), "\\dot{x}_{1}");
        assert_eq!(tex_dot("\\theta"), "\\dot{\\theta}");
    }
}
