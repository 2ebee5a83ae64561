//! Shared machinery of the readers: formulas with positions, relations, diagnostics.

use std::collections::HashMap;
use std::ops::Range;

use toml::Spanned;

use super::raw::Formula;
use super::strings::StringMap;
use crate::expr::{parse, Expr, ParseErrorKind};
use crate::ocp::diagnostic::{Diagnostic, SourceFile};
use crate::ocp::error::{Item, ModelError, ModelErrorKind};
use crate::ocp::suggest::suggest;

/// Where a formula came from: its token in the file, the decoded text and the offset map.
#[derive(Debug, Clone)]
pub(crate) struct FormulaSrc {
    pub token: Range<usize>,
    pub text: String,
    pub map: Option<StringMap>,
}

impl FormulaSrc {
    /// File span of the decoded byte range `r` (the whole token if positions are unknown).
    pub fn file_span(&self, r: Range<usize>) -> Range<usize> {
        match &self.map {
            Some(m) => m.file_span(r),
            None => self.token.clone(),
        }
    }

    /// File span of the first occurrence of identifier `name` in the formula.
    pub fn find_identifier(&self, name: &str) -> Option<Range<usize>> {
        let b = self.text.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let ch = b[i];
            let starts = (ch.is_ascii_alphabetic() || ch == b'_')
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
            if starts {
                let mut j = i;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                    j += 1;
                }
                if &self.text[i..j] == name {
                    return Some(self.file_span(i..j));
                }
                i = j;
            } else {
                i += 1;
            }
        }
        None
    }
}

/// The comparison written in a relation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RelOp {
    Le,
    Ge,
    Eq,
    /// `<` or `>` (rejected with a hint).
    Strict,
}

/// State of a reader: the file, the diagnostics so far, and where each model item is.
pub(crate) struct Reader<'a> {
    pub src: &'a SourceFile,
    pub diags: Vec<Diagnostic>,
    pub spans: HashMap<Item, Range<usize>>,
    pub formulas: HashMap<Item, Vec<FormulaSrc>>,
    /// Numeric constants known so far (for evaluating numbers written as formulas).
    pub constants: HashMap<String, f64>,
}

impl<'a> Reader<'a> {
    pub fn new(src: &'a SourceFile) -> Self {
        Reader {
            src,
            diags: Vec::new(),
            spans: HashMap::new(),
            formulas: HashMap::new(),
            constants: HashMap::new(),
        }
    }

    pub fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    pub fn locate(&mut self, item: Item, span: Range<usize>) {
        self.spans.entry(item).or_insert(span);
    }

    fn source_of(&self, f: &Spanned<Formula>) -> FormulaSrc {
        let token = f.span();
        match f.get_ref() {
            Formula::Text(s) => FormulaSrc {
                map: StringMap::new(&self.src.text, token.clone(), s),
                token,
                text: s.clone(),
            },
            Formula::Number(_) => FormulaSrc {
                text: self.src.text.get(token.clone()).unwrap_or_default().to_string(),
                token,
                map: None,
            },
        }
    }

    /// Parses `text[range]` of a formula; on error records a diagnostic about `what`.
    fn parse_part(&mut self, fs: &FormulaSrc, range: Range<usize>, what: &str) -> Option<Expr> {
        let part = &fs.text[range.clone()];
        match parse(part) {
            Ok(e) => Some(substitute_pi(&e)),
            Err(err) => {
                let span = fs.file_span(err.span.start + range.start..err.span.end + range.start);
                // the suggestion goes to the help line
                let message = err.message.split("; did you mean").next().unwrap_or_default();
                let mut d = Diagnostic::new(format!("invalid formula in {what}: {message}")).at(span, label_of(&err.kind));
                match &err.kind {
                    ParseErrorKind::UnknownFunction { suggestion: Some(s), .. } => {
                        d = d.help(format!("did you mean `{s}`?"));
                    }
                    ParseErrorKind::UnknownFunction { suggestion: None, .. } => {
                        d = d.note("functions: sqrt exp ln sin cos tan atan sinh cosh tanh abs sign (1 argument), atan2 min max smooth_step (2), sat select (3)");
                    }
                    _ => {}
                }
                self.error(d);
                None
            }
        }
    }

    /// A formula (number or string) as an expression, remembering it for `item`.
    pub fn formula(&mut self, f: &Spanned<Formula>, item: &Item, what: &str) -> Option<Expr> {
        let fs = self.source_of(f);
        self.formulas.entry(item.clone()).or_default().push(fs.clone());
        self.locate(item.clone(), f.span());
        match f.get_ref() {
            Formula::Number(v) => Some(Expr::constant(*v)),
            Formula::Text(s) => self.parse_part(&fs, 0..s.len(), what),
        }
    }

    /// Top-level comparison operators of a formula (outside parentheses), in order.
    fn relations(text: &str) -> Vec<(Range<usize>, RelOp)> {
        let b = text.as_bytes();
        let mut depth = 0i32;
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            match b[i] {
                b'(' => depth += 1,
                b')' => depth -= 1,
                b'<' | b'>' | b'=' if depth == 0 => {
                    let two = b.get(i + 1) == Some(&b'=');
                    let op = match (b[i], two) {
                        (b'<', true) => RelOp::Le,
                        (b'>', true) => RelOp::Ge,
                        (b'=', _) => RelOp::Eq,
                        _ => RelOp::Strict,
                    };
                    let len = if two { 2 } else { 1 };
                    out.push((i..i + len, op));
                    i += len;
                    continue;
                }
                _ => {}
            }
            i += 1;
        }
        out
    }

    /// An inequality `a <= b`, `a >= b`, or two-sided `a <= e <= b` / `a >= e >= b`, as
    /// constraint functions `g <= 0` (one or two; two-sided gives [lower, upper]).
    pub fn inequality(&mut self, f: &Spanned<Formula>, item: &Item, what: &str) -> Option<Vec<Expr>> {
        let fs = self.source_of(f);
        self.formulas.entry(item.clone()).or_default().push(fs.clone());
        self.locate(item.clone(), f.span());
        let text = match f.get_ref() {
            Formula::Text(s) => s.clone(),
            Formula::Number(_) => String::new(),
        };
        let ops = Self::relations(&text);
        let bad = |r: &mut Self, span: Range<usize>, msg: String, label: &str| {
            r.error(
                Diagnostic::new(msg)
                    .at(span, label)
                    .help("write the constraint as `lhs <= rhs` or `lhs >= rhs`, or two-sided as `lo <= expr <= hi`"),
            );
            None
        };
        if let Some((r, _)) = ops.iter().find(|(_, op)| matches!(op, RelOp::Eq | RelOp::Strict)) {
            return bad(self, fs.file_span(r.clone()), format!("{what} must be an inequality with `<=` or `>=`"), "not allowed here");
        }
        if ops.is_empty() {
            return bad(self, f.span(), format!("{what} is not an inequality"), "expected `<=` or `>=`");
        }
        if ops.len() > 2 || (ops.len() == 2 && ops[0].1 != ops[1].1) {
            return bad(
                self,
                fs.file_span(ops[1].0.clone()),
                format!("{what} must be one inequality or a two-sided bound in one direction"),
                "unexpected comparison",
            );
        }
        let mut parts = Vec::new();
        let mut start = 0;
        for (r, _) in &ops {
            parts.push(start..r.start);
            start = r.end;
        }
        parts.push(start..text.len());
        let exprs: Vec<Option<Expr>> = parts.into_iter().map(|p| self.parse_part(&fs, p, what)).collect();
        let exprs: Vec<Expr> = exprs.into_iter().collect::<Option<_>>()?;
        let le = ops[0].1 == RelOp::Le;
        let g = |a: &Expr, b: &Expr| if le { a - b } else { b - a };
        Some(if exprs.len() == 2 {
            vec![g(&exprs[0], &exprs[1])]
        } else {
            // lo <= e <= hi: [lo - e, e - hi]; hi >= e >= lo: [lo - e, e - hi] as well
            let (first, second) = (g(&exprs[0], &exprs[1]), g(&exprs[1], &exprs[2]));
            if le { vec![first, second] } else { vec![second, first] }
        })
    }

    /// An equation `lhs = rhs` (as `lhs - rhs`) or an expression meaning `expr = 0`.
    pub fn equation(&mut self, f: &Spanned<Formula>, item: &Item, what: &str) -> Option<Expr> {
        let fs = self.source_of(f);
        self.formulas.entry(item.clone()).or_default().push(fs.clone());
        self.locate(item.clone(), f.span());
        let text = match f.get_ref() {
            Formula::Text(s) => s.clone(),
            Formula::Number(v) => return Some(Expr::constant(*v)),
        };
        let ops = Self::relations(&text);
        if let Some((r, _)) = ops.iter().find(|(_, op)| *op != RelOp::Eq) {
            self.error(
                Diagnostic::new(format!("{what} must be an equation"))
                    .at(fs.file_span(r.clone()), "an inequality here")
                    .help("write `lhs = rhs`, or an expression that must vanish"),
            );
            return None;
        }
        match ops.len() {
            0 => self.parse_part(&fs, 0..text.len(), what),
            1 => {
                let r = ops[0].0.clone();
                let lhs = self.parse_part(&fs, 0..r.start, what);
                let rhs = self.parse_part(&fs, r.end..text.len(), what);
                Some(lhs? - rhs?)
            }
            _ => {
                self.error(
                    Diagnostic::new(format!("{what} has more than one `=`"))
                        .at(fs.file_span(ops[1].0.clone()), "second `=`"),
                );
                None
            }
        }
    }

    /// A number written as a number or as a formula of constants (and `pi`).
    pub fn number(&mut self, f: &Spanned<Formula>, what: &str) -> Option<f64> {
        if let Formula::Number(v) = f.get_ref() {
            return Some(*v);
        }
        let fs = self.source_of(f);
        let Formula::Text(s) = f.get_ref() else { unreachable!() };
        let e = self.parse_part(&fs, 0..s.len(), what)?;
        for name in e.free_symbols() {
            if !self.constants.contains_key(&name) {
                let suggestion = suggest(&name, self.constants.keys().map(String::as_str));
                let span = fs.find_identifier(&name).unwrap_or(f.span());
                let mut d = Diagnostic::new(format!("{what} must be a number or a formula of constants; `{name}` is not a constant"))
                    .at(span, "not a constant");
                if let Some(s) = suggestion {
                    d = d.help(format!("did you mean `{s}`?"));
                }
                self.error(d);
                return None;
            }
        }
        match e.eval(&|n: &str| self.constants.get(n).copied()) {
            Ok(v) if v.is_finite() => Some(v),
            Ok(v) => {
                self.error(Diagnostic::new(format!("{what} evaluates to {v}, not a finite number")).at(f.span(), ""));
                None
            }
            Err(err) => {
                self.error(Diagnostic::new(format!("cannot evaluate {what}: {err}")).at(f.span(), ""));
                None
            }
        }
    }

    /// A diagnostic for a model error, placed at its item (and at the symbol's occurrence
    /// for symbol errors).
    pub fn model_diagnostic(&self, e: &ModelError) -> Diagnostic {
        let symbol = match &e.kind {
            ModelErrorKind::UnknownSymbol { name, .. } | ModelErrorKind::SymbolNotAllowed { name, .. } => Some(name.as_str()),
            _ => None,
        };
        let value_error = matches!(
            e.kind,
            ModelErrorKind::InvalidValue { .. } | ModelErrorKind::NotFinite { .. } | ModelErrorKind::EvalFailed { .. }
        );
        let first_formula = || self.formulas.get(&e.item).and_then(|fs| fs.first()).map(|f| f.token.clone());
        let span = symbol
            .and_then(|n| {
                self.formulas
                    .get(&e.item)
                    .and_then(|fs| fs.iter().find_map(|f| f.find_identifier(n)))
            })
            .or_else(|| if value_error { first_formula() } else { None })
            .or_else(|| self.spans.get(&e.item).cloned());
        let label = match &e.kind {
            ModelErrorKind::UnknownSymbol { .. } => "not declared".to_string(),
            ModelErrorKind::SymbolNotAllowed { kind, .. } => format!("a {kind}"),
            ModelErrorKind::BoundsReversed { .. } => "lower > upper".to_string(),
            ModelErrorKind::MissingDynamics { .. } => "declared here".to_string(),
            ModelErrorKind::DuplicateName { .. } => "declared again here".to_string(),
            ModelErrorKind::NotAState { .. } => "not a state".to_string(),
            ModelErrorKind::ReservedName { .. } => "reserved".to_string(),
            ModelErrorKind::InvalidName { .. } => "invalid name".to_string(),
            ModelErrorKind::MixedWithoutControl => "no control in here".to_string(),
            ModelErrorKind::StageEndMismatch { .. } => "last stage".to_string(),
            ModelErrorKind::AuxForFreeEnd { .. } => "no fixed value to replace".to_string(),
            ModelErrorKind::UnknownStageParameter { .. } => "unknown parameter".to_string(),
            _ => String::new(),
        };
        let mut d = Diagnostic::new(e.headline());
        if let Some(span) = span {
            d = d.at(span, label);
        }
        if let Some(h) = e.kind.help() {
            d = d.help(h);
        }
        d
    }
}

fn label_of(kind: &ParseErrorKind) -> String {
    match kind {
        ParseErrorKind::InvalidCharacter => "invalid character".into(),
        ParseErrorKind::UnexpectedToken => "unexpected".into(),
        ParseErrorKind::UnexpectedEnd => "formula ends here".into(),
        ParseErrorKind::UnknownFunction { .. } => "unknown function".into(),
        ParseErrorKind::WrongArity { expected, .. } => {
            format!("takes {expected} argument{}", if *expected == 1 { "" } else { "s" })
        }
        ParseErrorKind::InvalidNumber => "invalid number".into(),
        ParseErrorKind::TooDeep => "nested too deeply".into(),
    }
}

/// Replaces the symbol `pi` by the number.
fn substitute_pi(e: &Expr) -> Expr {
    if e.free_symbols().iter().any(|s| s == "pi") {
        e.substitute(&[(Expr::symbol("pi"), Expr::constant(std::f64::consts::PI))])
    } else {
        e.clone()
    }
}

/// The name of an optional `name` field, or a default.
pub(crate) fn name_or(name: &Option<Spanned<String>>, default: String) -> String {
    name.as_ref().map_or(default, |n| n.get_ref().clone())
}

/// A toml deserialization error as a diagnostic (with "did you mean" for unknown fields).
pub(crate) fn toml_diagnostic(err: &toml::de::Error) -> Diagnostic {
    let msg = err.message().trim_end().to_string();
    let mut d = Diagnostic::new(if msg.starts_with("unknown field") || msg.starts_with("missing field") || msg.starts_with("invalid type") || msg.starts_with("duplicate key") {
        msg.clone()
    } else {
        format!("TOML syntax error: {msg}")
    });
    if let Some(span) = err.span() {
        d = d.at(span, "");
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        if let Some((name, _)) = rest.split_once('`') {
            d = d.help(format!("add `{name} = ...` to this table (see docs/problem-format.md)"));
        }
    }
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        if let Some((name, expected)) = rest.split_once('`') {
            let names: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            if let Some(s) = suggest(name, names.iter().copied()) {
                d = d.help(format!("did you mean `{s}`?"));
            }
        }
    }
    d
}
