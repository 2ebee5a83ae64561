//! The derived conditions as text and LaTeX, for `pontryagin derive FILE [--latex]`.

use std::fmt;

use super::conditions::{derive_conditions, MultiplierHomotopy};
use super::error::IndirectError;
use super::normal::NormalOcp;
use super::steps::{run_chain, ChainOptions, StepRecord};
use crate::expr::Expr;

/// One derived equation: a left side and a right side (`lhs = rhs`, or `lhs <= 0` etc.).
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedLine {
    /// Left side as text.
    pub lhs: String,
    /// Left side as LaTeX.
    pub lhs_latex: String,
    /// Relation (`=`, `<=`).
    pub rel: &'static str,
    /// Right side.
    pub rhs: Expr,
}

/// A titled group of equations.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedSection {
    /// Title.
    pub title: String,
    /// Equations.
    pub lines: Vec<DerivedLine>,
}

/// The derived necessary conditions of a problem: Display gives plain text,
/// [`DerivedReport::to_latex`] a LaTeX fragment.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedReport {
    /// Problem name.
    pub name: String,
    /// Steps applied (one line each).
    pub steps: Vec<String>,
    /// Sections: Hamiltonian, dynamics, costates, control law, multipliers, BCs.
    pub sections: Vec<DerivedSection>,
}

fn line(lhs: &str, lhs_latex: &str, rel: &'static str, rhs: Expr) -> DerivedLine {
    DerivedLine {
        lhs: lhs.to_owned(),
        lhs_latex: lhs_latex.to_owned(),
        rel,
        rhs,
    }
}

/// The report of a normal-form problem with the given chain options and multiplier homotopy.
///
/// # Errors
/// From the chain ([`IndirectError`]).
pub fn derive_report_normal(
    ocp: &NormalOcp,
    chain: ChainOptions,
    homotopy: MultiplierHomotopy,
) -> Result<DerivedReport, IndirectError> {
    let ch = run_chain(ocp, chain)?;
    let c = derive_conditions(&ch.transformed, homotopy);
    let l = &c.layout;
    let tp = &ch.transformed;
    let mut steps = Vec::new();
    for r in &ch.records {
        steps.push(match r {
            StepRecord::IntegralStates { first, count } => {
                format!(
                    "integral constraints -> states {}..{} (eq 26)",
                    first + 1,
                    first + count
                )
            }
            StepRecord::CostState { index } => {
                format!("running cost -> cost state {} (eqs 27-28)", index + 1)
            }
            StepRecord::ParamSubstitution {
                original, value, ..
            } => {
                format!("parameter bounds: {original} = {value} (eq 29)")
            }
            StepRecord::TimeScaling { t0, duration, .. } => {
                format!("free final time: t = {t0} + {duration} tau, tau in [0, 1] (eqs 51-52)")
            }
            StepRecord::StateToMixed { svic, mixed, order } => format!(
                "state constraint `{}` -> mixed constraint mu_{} by {} (eq 25)",
                ocp.state_constraints[*svic].name,
                mixed + 1,
                if *order == 1 {
                    "FDA".to_owned()
                } else {
                    format!("Taylor form of order {order}")
                }
            ),
        });
    }
    let mut sections = Vec::new();
    sections.push(DerivedSection {
        title: "Hamiltonian and Lagrangian".into(),
        lines: vec![
            line("H", "H", "=", c.hamiltonian.clone()),
            line("Lag", "\\mathcal{L}", "=", c.lagrangian.clone()),
        ],
    });
    let n = l.n();
    let mut dyn_lines = Vec::new();
    let mut co_lines = Vec::new();
    for i in 0..n {
        let xn = &c.state_names[i];
        dyn_lines.push(line(
            &format!("{xn}'"),
            &format!("\\dot{{{}}}", Expr::symbol(xn).to_latex()),
            "=",
            c.rhs[i].clone(),
        ));
        let ln = l.lambda[i].as_symbol().unwrap_or("");
        co_lines.push(line(
            &format!("{ln}'"),
            &format!("\\dot{{{}}}", l.lambda[i].to_latex()),
            "=",
            c.rhs[n + i].clone(),
        ));
    }
    for k in 0..l.b.len() {
        let mn = l.m[k].as_symbol().unwrap_or("");
        co_lines.push(line(
            &format!("{mn}'"),
            &format!("\\dot{{{}}}", l.m[k].to_latex()),
            "=",
            c.rhs[2 * n + k].clone(),
        ));
    }
    sections.push(DerivedSection {
        title: "State equations".into(),
        lines: dyn_lines,
    });
    let title = match homotopy {
        MultiplierHomotopy::None => "Costate equations (eq 9) and parameter adjoints (eq 13)",
        MultiplierHomotopy::FactorC => "Costate equations with the homotopy factor c on mu (eqs 38-40) and parameter adjoints (eq 13)",
    };
    sections.push(DerivedSection {
        title: title.into(),
        lines: co_lines,
    });
    // Control law.
    let mut law = Vec::new();
    for (i, g) in c.lag_u.iter().enumerate() {
        let un = &c.control_names[i];
        law.push(line(
            &format!("dLag/d{un}"),
            &format!("\\partial\\mathcal{{L}}/\\partial {}", l.u[i].to_latex()),
            "=",
            g.clone(),
        ));
        let (lo, hi) = c.boxes[i];
        if lo.is_finite() || hi.is_finite() {
            law.push(line(
                &format!("{lo} <= {un}"),
                &format!("{lo} \\le {}", l.u[i].to_latex()),
                "<=",
                Expr::constant(hi),
            ));
        }
    }
    for (k, h) in c.h.iter().enumerate() {
        law.push(line(
            &format!("0 >= h_{} [{}]", k + 1, c.constraint_names[k]),
            &format!("0 \\ge h_{{{}}}", k + 1),
            "=",
            h.clone(),
        ));
    }
    sections.push(DerivedSection {
        title: "Control law: u* = argmin H s.t. bounds and h <= 0; KKT: dLag/du = 0, mu >= 0, mu h = 0 (eqs 10-12)".into(),
        lines: law,
    });
    // Multiplier formulas for a single active mixed constraint: mu = -(h_u . H_u)/|h_u|^2.
    let mut mul = Vec::new();
    for (k, h) in c.h.iter().enumerate() {
        let hu: Vec<Expr> = l.u.iter().map(|u| h.diff(u)).collect();
        let hamu: Vec<Expr> = l.u.iter().map(|u| c.hamiltonian.diff(u)).collect();
        let num: Expr = hu.iter().zip(&hamu).map(|(a, b)| a * b).sum();
        let den: Expr = hu.iter().map(|a| a.powi(2)).sum();
        let mn = l.mu[k].as_symbol().unwrap_or("");
        mul.push(line(mn, &l.mu[k].to_latex(), "=", -num / den));
    }
    if !mul.is_empty() {
        sections.push(DerivedSection {
            title: "Multipliers where only h_k is active (from dLag/du = 0; eq 41)".into(),
            lines: mul,
        });
    }
    let bcs = c
        .bcs
        .iter()
        .map(|b| line(&b.label, &b.label.replace('_', "\\_"), "=", Expr::zero()))
        .collect();
    sections.push(DerivedSection {
        title: "Boundary conditions (transversality)".into(),
        lines: bcs,
    });
    let _ = tp;
    Ok(DerivedReport {
        name: ocp.name.clone(),
        steps,
        sections,
    })
}

/// The report of an [`crate::ocp::Ocp`] with the default options.
///
/// # Errors
/// From the conversion and the chain.
pub fn derive_report(ocp: &crate::ocp::Ocp) -> Result<DerivedReport, IndirectError> {
    derive_report_normal(
        &NormalOcp::from_ocp(ocp)?,
        ChainOptions::default(),
        MultiplierHomotopy::None,
    )
}

impl fmt::Display for DerivedReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Necessary conditions of `{}`", self.name)?;
        if !self.steps.is_empty() {
            writeln!(f, "\nTransformations:")?;
            for s in &self.steps {
                writeln!(f, "  - {s}")?;
            }
        }
        for sec in &self.sections {
            writeln!(f, "\n{}:", sec.title)?;
            for l in &sec.lines {
                if l.rhs.is_const(0.0) && l.rel == "=" && sec.title.starts_with("Boundary") {
                    writeln!(f, "  {}", l.lhs)?;
                } else {
                    writeln!(f, "  {} {} {}", l.lhs, l.rel, l.rhs)?;
                }
            }
        }
        Ok(())
    }
}

impl DerivedReport {
    /// A LaTeX fragment (one `align*` environment per section).
    #[must_use]
    pub fn to_latex(&self) -> String {
        let mut s = format!(
            "% Necessary conditions of `{}` (pontryagin derive)\n",
            self.name
        );
        for sec in &self.sections {
            s.push_str(&format!(
                "\\paragraph{{{}}}\n\\begin{{align*}}\n",
                sec.title.replace('_', "\\_")
            ));
            for (i, l) in sec.lines.iter().enumerate() {
                let end = if i + 1 < sec.lines.len() {
                    " \\\\\n"
                } else {
                    "\n"
                };
                if sec.title.starts_with("Boundary") {
                    s.push_str(&format!("&\\text{{{}}}{end}", l.lhs.replace('_', "\\_")));
                } else {
                    let rel = if l.rel == "<=" { "\\le" } else { "=" };
                    s.push_str(&format!("{} &{rel} {}{end}", l.lhs_latex, l.rhs.to_latex()));
                }
            }
            s.push_str("\\end{align*}\n");
        }
        s
    }
}
