//! Readable summaries of models (what `pontryagin check` prints).

use std::fmt::{self, Write};

use super::model::*;
use crate::expr::Expr;

/// A number as the expression printer writes it (exponent form for large and small).
fn num(v: f64) -> String {
    crate::expr::number_text(v)
}

fn bound_text(lower: Option<&Expr>, upper: Option<&Expr>) -> String {
    match (lower, upper) {
        (None, None) => "unbounded".into(),
        (Some(l), None) => format!(">= {l}"),
        (None, Some(u)) => format!("<= {u}"),
        (Some(l), Some(u)) => format!("in [{l}, {u}]"),
    }
}

/// `n word` or `n words`.
pub(crate) fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

fn method_text(m: &StateConstraintMethod) -> String {
    let extra = |name: &str, k: &Expr| if k.as_constant() == Some(0.0) { String::new() } else { format!(", {name} = {k}") };
    match m {
        StateConstraintMethod::Fda { dt, kappa, softness } => {
            format!("FDA, dt = {dt}{}{}", extra("kappa", kappa), extra("softness", softness))
        }
        StateConstraintMethod::Taylor { dt, order, kappa, softness } => {
            format!("Taylor order {order}, dt = {dt}{}{}", extra("kappa", kappa), extra("softness", softness))
        }
        StateConstraintMethod::Penalty { eps } => format!("penalty, eps = {eps}"),
        StateConstraintMethod::Scop => "SCOP".into(),
        StateConstraintMethod::Automatic { dt } => format!("automatic, dt = {dt}"),
    }
}

fn stage_text(s: &Stage) -> String {
    let p = s.parameter.name();
    match &s.path {
        StagePath::Automatic { from, to, spacing } => format!(
            "{p}: {from} -> {to} (automatic steps{})",
            if *spacing == Spacing::Logarithmic { ", log scale" } else { "" }
        ),
        StagePath::Values(v) => format!(
            "{p}: values [{}]",
            v.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
        ),
    }
}

impl fmt::Display for Ocp {
    /// Several lines: sizes, variables with bounds, equations, constraints with methods,
    /// boundary conditions and homotopy declarations.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut o = String::new();
        writeln!(o, "optimal control problem `{}`", self.name)?;
        if !self.description.is_empty() {
            writeln!(o, "  {}", self.description.trim())?;
        }
        writeln!(
            o,
            "sizes: {}, {}, {}, {}",
            plural(self.states.len(), "state"),
            plural(self.controls.len(), "control"),
            plural(self.parameters.len(), "parameter"),
            plural(self.constants.len(), "constant")
        )?;
        match &self.horizon.tf {
            FinalTime::Fixed(tf) => writeln!(o, "horizon: t in [{}, {}]", num(self.horizon.t0), num(*tf))?,
            FinalTime::Free { guess, lower, upper } => writeln!(
                o,
                "horizon: t in [{}, tf], tf free (guess {}{}{})",
                num(self.horizon.t0),
                num(*guess),
                lower.map_or(String::new(), |l| format!(", >= {}", num(l))),
                upper.map_or(String::new(), |u| format!(", <= {}", num(u))),
            )?,
        }
        if !self.constants.is_empty() {
            writeln!(o, "constants:")?;
            for k in &self.constants {
                writeln!(o, "  {} = {}", k.name, crate::expr::number_text(k.value))?;
            }
        }
        writeln!(o, "states:")?;
        for (s, fx) in self.states.iter().zip(&self.dynamics) {
            let end = |c: &EndCondition| c.value().map_or("free".to_string(), |v| v.to_string());
            writeln!(o, "  {}' = {}", s.name, fx)?;
            writeln!(o, "      {}(t0) = {}, {}(tf) = {}", s.name, end(&s.initial), s.name, end(&s.terminal))?;
        }
        if !self.controls.is_empty() {
            writeln!(o, "controls:")?;
            for u in &self.controls {
                writeln!(o, "  {} {}", u.name, bound_text(u.lower.as_ref(), u.upper.as_ref()))?;
            }
        }
        if !self.parameters.is_empty() {
            writeln!(o, "parameters:")?;
            for b in &self.parameters {
                writeln!(o, "  {} {} (guess {})", b.name, bound_text(b.lower.as_ref(), b.upper.as_ref()), num(b.guess))?;
            }
        }
        let zero = |e: &Expr| e.as_constant() == Some(0.0);
        match (zero(&self.terminal_cost), zero(&self.running_cost)) {
            (true, true) => writeln!(o, "cost: J = 0")?,
            (true, false) => writeln!(o, "cost: J = int {} dt", self.running_cost)?,
            (false, true) => writeln!(o, "cost: J = {} (at tf)", self.terminal_cost)?,
            (false, false) => writeln!(o, "cost: J = {} (at tf) + int {} dt", self.terminal_cost, self.running_cost)?,
        }
        if !self.mixed_constraints.is_empty() {
            writeln!(o, "mixed constraints (h <= 0):")?;
            for m in &self.mixed_constraints {
                if m.softness.as_constant() == Some(0.0) {
                    writeln!(o, "  {}: {} <= 0", m.name, m.h)?;
                } else {
                    writeln!(o, "  {}: {} <= 0   [softness = {}]", m.name, m.h, m.softness)?;
                }
            }
        }
        if !self.state_constraints.is_empty() {
            writeln!(o, "state constraints (g <= 0):")?;
            for s in &self.state_constraints {
                let method = match (&s.method, self.constraint_order(&s.g)) {
                    (StateConstraintMethod::Automatic { dt }, Some(1)) => {
                        format!("order 1: FDA, dt = {dt} (chosen by the solver)")
                    }
                    (StateConstraintMethod::Automatic { dt }, Some(k)) => {
                        format!("order {k}: Taylor order {k}, dt = {dt} (chosen by the solver)")
                    }
                    (StateConstraintMethod::Automatic { .. }, None) => {
                        format!("no control in its first {} derivatives: cannot be enforced", self.states.len())
                    }
                    (m, _) => method_text(m),
                };
                writeln!(o, "  {}: {} <= 0   [{method}]", s.name, s.g)?;
            }
        }
        if !self.integral_constraints.is_empty() {
            writeln!(o, "integral constraints:")?;
            for k in &self.integral_constraints {
                writeln!(o, "  {}: int {} dt {} {}", k.name, k.integrand, k.relation.symbol(), k.value)?;
            }
        }
        if !self.boundary_equations.is_empty() {
            let all_equations = self.boundary_equations.iter().all(|b| b.kind == BoundaryKind::Equation);
            writeln!(o, "{}", if all_equations { "boundary equations (psi = 0):" } else { "boundary conditions:" })?;
            for b in &self.boundary_equations {
                let rel = if b.kind == BoundaryKind::Equation { "=" } else { "<=" };
                writeln!(o, "  {}: {} {rel} 0", b.name, b.psi)?;
            }
        }
        let h = &self.homotopy;
        if !h.aux.is_empty() || h.multiplier_scale.is_some() || !h.schedules.is_empty() {
            writeln!(o, "homotopy (c = 0 auxiliary, c = 1 real problem):")?;
            let p = h.powers;
            writeln!(o, "  powers: n_s = {}, n_p = {}, n_B = {}, n_b = {}", p.system, p.cost, p.boundary, p.parameters)?;
            if let Some(s) = &h.multiplier_scale {
                writeln!(o, "  multiplier scale: {s}")?;
            }
            for (s, fh) in self.states.iter().zip(&h.aux.dynamics) {
                if let Some(fh) = fh {
                    writeln!(o, "  aux {}' = {}", s.name, fh)?;
                }
            }
            if let Some(l) = &h.aux.running_cost {
                writeln!(o, "  aux running cost: {l}")?;
            }
            if let Some(p) = &h.aux.terminal_cost {
                writeln!(o, "  aux terminal cost: {p}")?;
            }
            for (s, v) in self.states.iter().zip(&h.aux.initial) {
                if let Some(v) = v {
                    writeln!(o, "  aux {}(t0) = {v}", s.name)?;
                }
            }
            for (s, v) in self.states.iter().zip(&h.aux.terminal) {
                if let Some(v) = v {
                    writeln!(o, "  aux {}(tf) = {v}", s.name)?;
                }
            }
            for (b, v) in self.boundary_equations.iter().zip(&h.aux.boundary_equations) {
                if let Some(v) = v {
                    writeln!(o, "  aux {}: {v} = 0", b.name)?;
                }
            }
            for (b, v) in self.parameters.iter().zip(&h.aux.parameter_start) {
                if let Some(v) = v {
                    writeln!(o, "  start {} = {v}", b.name)?;
                }
            }
            for (i, s) in h.schedules.iter().enumerate() {
                writeln!(o, "  schedule `{}`{}:", s.name, if i == 0 { " (default)" } else { "" })?;
                for (j, st) in s.stages.iter().enumerate() {
                    writeln!(o, "    {}. {}", j + 1, stage_text(st))?;
                }
            }
        }
        f.write_str(o.trim_end())
    }
}
