//! Shared machinery of the readers: formulas with positions, relations, diagnostics.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::ops::Range;

use toml::Spanned;

use super::raw::{Formula, OrderedMap};
use super::strings::StringMap;
use crate::expr::{parse_with_tables, Expr, ParseErrorKind};
use crate::ocp::diagnostic::{Diagnostic, SourceFile};
use crate::ocp::error::{Item, ModelError, ModelErrorKind};
use crate::ocp::model::BoundaryKind;
use crate::ocp::suggest::suggest;
use crate::ocp::validate::is_identifier;

/// The largest formula accepted, in terms of its printed form with every definition written
/// out ([`Expr::tree_size`]): the largest shipped model (the 6-axis ABB arm) prints under
/// 4 KB, while a chain of 30 doubling definitions reaches 2^30 terms.
pub const MAX_FORMULA_TERMS: u64 = 1_000_000;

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

/// One entry of the `[definitions]` table: a named subexpression.
#[derive(Debug, Clone)]
pub(crate) struct Definition {
    pub name: String,
    /// The formula with the earlier definitions in place (`pi` still a symbol, as in every
    /// freshly parsed formula), so that using it is the same as writing it out.
    pub expr: Expr,
    pub src: FormulaSrc,
    /// Definitions its formula uses directly, with the file span of each use.
    pub uses: Vec<(String, Range<usize>)>,
}

/// A name a definition may use, for the checks of `[definitions]`: what it is ("constant",
/// "state", ...) and where it is declared (`None` for built-in names such as `t`).
/// (Ordered by name, so that "did you mean" is deterministic.)
pub(crate) type KnownNames = BTreeMap<String, (String, Option<Range<usize>>)>;

/// How a symbol enters a formula through definitions (see [`Reader::through_definitions`]).
pub(crate) struct Through {
    /// The definitions from the one written in the formula to the one whose text has the
    /// symbol.
    pub chain: Vec<String>,
    /// File span of the use of `chain[0]` in the formula.
    pub use_span: Range<usize>,
    /// File span of the symbol in the text of the last definition of the chain.
    pub symbol_span: Range<usize>,
}

impl Through {
    /// Moves `d` to the use of the definition (label naming the symbol) and shows the
    /// symbol inside the definition as a second place; `what` is e.g. "state `q2`".
    pub fn decorate(&self, mut d: Diagnostic, what: &str, symbol_label: &str) -> Diagnostic {
        let first = &self.chain[0];
        d.message = format!("{} (through the definition `{first}`)", d.message);
        let label = if self.chain.len() == 1 {
            format!("`{first}` uses {what}")
        } else {
            format!("`{first}` uses {what} through `{}`", self.chain[1..].join("`, `"))
        };
        d.at(self.use_span.clone(), label).also_at(self.symbol_span.clone(), symbol_label)
    }
}

/// State of a reader: the file, the diagnostics so far, and where each model item is.
pub(crate) struct Reader<'a> {
    pub src: &'a SourceFile,
    pub diags: Vec<Diagnostic>,
    pub spans: HashMap<Item, Range<usize>>,
    pub formulas: HashMap<Item, Vec<FormulaSrc>>,
    /// Numeric constants known so far (for evaluating numbers written as formulas).
    pub constants: HashMap<String, f64>,
    /// The valid definitions read so far, in file order, and their index by name.
    pub definitions: Vec<Definition>,
    definition_index: HashMap<String, usize>,
    /// Definitions with an error (their uses are not reported again).
    pub failed_definitions: HashSet<String>,
    /// Definitions used directly in the formulas of each item, with the span of each use.
    pub uses: HashMap<Item, Vec<(String, Range<usize>)>>,
    /// Uses found by the last parse, not yet attached to an item.
    pending_uses: Vec<(String, Range<usize>)>,
    /// The `[tables]` by name (formulas call them as functions).
    pub tables: HashMap<String, std::sync::Arc<crate::expr::Table>>,
}

impl<'a> Reader<'a> {
    pub fn new(src: &'a SourceFile) -> Self {
        Reader {
            src,
            diags: Vec::new(),
            spans: HashMap::new(),
            formulas: HashMap::new(),
            constants: HashMap::new(),
            tables: HashMap::new(),
            definitions: Vec::new(),
            definition_index: HashMap::new(),
            failed_definitions: HashSet::new(),
            uses: HashMap::new(),
            pending_uses: Vec::new(),
        }
    }

    /// Moves the uses of definitions found by the last parses to `item`.
    fn attach_uses(&mut self, item: &Item) {
        let pending = std::mem::take(&mut self.pending_uses);
        if !pending.is_empty() {
            self.uses.entry(item.clone()).or_default().extend(pending);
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
        self.parse_raw(fs, range, what).map(|e| substitute_pi(&e))
    }

    /// Parses `text[range]` with the definitions read so far in place (`pi` left a symbol),
    /// recording their uses in `pending_uses`; on error records a diagnostic.
    fn parse_raw(&mut self, fs: &FormulaSrc, range: Range<usize>, what: &str) -> Option<Expr> {
        let part = &fs.text[range.clone()];
        let (definitions, index, tables) = (&self.definitions, &self.definition_index, &self.tables);
        let mut used = Vec::new();
        let parsed = parse_with_tables(
            part,
            &mut |name, span| {
                let d = &definitions[*index.get(name)?];
                used.push((name.to_owned(), span));
                Some(d.expr.clone())
            },
            &|name| tables.get(name).cloned(),
        );
        for (name, span) in used {
            let span = fs.file_span(span.start + range.start..span.end + range.start);
            self.pending_uses.push((name, span));
        }
        match parsed {
            Ok(e) if e.tree_size() > MAX_FORMULA_TERMS => {
                let d = Diagnostic::new(format!(
                    "the formula in {what} has {} terms once its definitions are written out (limit {MAX_FORMULA_TERMS})",
                    e.tree_size()
                ))
                .at(fs.file_span(range), "too large after substituting definitions")
                .help("a chain of definitions that each use the previous one several times grows exponentially; use a state or fewer uses");
                self.error(d);
                None
            }
            Ok(e) => Some(e),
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
        let e = match f.get_ref() {
            Formula::Number(v) => Some(Expr::constant(*v)),
            Formula::Text(s) => self.parse_part(&fs, 0..s.len(), what),
        };
        self.attach_uses(item);
        e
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
        self.attach_uses(item);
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

    /// A boundary condition: an equation (see [`Reader::equation`]) or an inequality (see
    /// [`Reader::inequality`]; two-sided gives [lower, upper]), as `psi` with its kind.
    pub fn boundary_relation(&mut self, f: &Spanned<Formula>, item: &Item, what: &str) -> Option<Vec<(Expr, BoundaryKind)>> {
        let is_inequality = match f.get_ref() {
            Formula::Text(s) => Self::relations(s).iter().any(|(_, op)| matches!(op, RelOp::Le | RelOp::Ge | RelOp::Strict)),
            Formula::Number(_) => false,
        };
        if is_inequality {
            let gs = self.inequality(f, item, what)?;
            Some(gs.into_iter().map(|g| (g, BoundaryKind::Inequality)).collect())
        } else {
            Some(vec![(self.equation(f, item, what)?, BoundaryKind::Equation)])
        }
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
            0 => {
                let e = self.parse_part(&fs, 0..text.len(), what);
                self.attach_uses(item);
                e
            }
            1 => {
                let r = ops[0].0.clone();
                let lhs = self.parse_part(&fs, 0..r.start, what);
                let rhs = self.parse_part(&fs, r.end..text.len(), what);
                self.attach_uses(item);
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
        let e = self.parse_part(&fs, 0..s.len(), what);
        let uses = std::mem::take(&mut self.pending_uses);
        let e = e?;
        for name in e.free_symbols() {
            if self.failed_definitions.contains(&name) {
                return None;
            }
            if !self.constants.contains_key(&name) {
                let mut d = Diagnostic::new(format!("{what} must be a number or a formula of constants; `{name}` is not a constant"));
                match fs.find_identifier(&name).map(|s| (s, None)).or_else(|| self.through_definitions(&uses, &name).map(|t| (t.use_span.clone(), Some(t)))) {
                    Some((span, None)) => d = d.at(span, "not a constant"),
                    Some((_, Some(t))) => d = t.decorate(d, &format!("`{name}`"), "not a constant"),
                    None => d = d.at(f.span(), "not a constant"),
                }
                let candidates = self.constants.keys().chain(self.definition_names());
                if let Some(s) = suggest(&name, candidates.map(String::as_str)) {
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
        let written = symbol.and_then(|n| {
            self.formulas
                .get(&e.item)
                .and_then(|fs| fs.iter().find_map(|f| f.find_identifier(n)))
        });
        // a symbol not written in the formula came in through a definition
        let through = match (symbol, &written) {
            (Some(n), None) => self.uses.get(&e.item).and_then(|u| self.through_definitions(u, n)),
            _ => None,
        };
        let span = written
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
        match (&through, &e.kind) {
            (Some(t), ModelErrorKind::SymbolNotAllowed { name, kind, .. }) => d = t.decorate(d, &format!("{kind} `{name}`"), &label),
            _ => {
                if let Some(span) = span {
                    d = d.at(span, label);
                }
            }
        }
        if let ModelErrorKind::UnknownSymbol { name, suggestion } = &e.kind {
            // the model knows no definitions: offer them too
            let candidates = suggestion.iter().chain(self.definition_names());
            if let Some(s) = suggest(name, candidates.map(String::as_str)) {
                return d.help(format!("did you mean `{s}`?"));
            }
        }
        if let Some(h) = e.kind.help() {
            d = d.help(h);
        }
        d
    }

    /// How symbol `name` (not written in a formula) enters it through the definitions the
    /// formula uses (`uses`, with their spans): the first chain of definitions, in use
    /// order, that leads to one whose text has `name`.
    pub fn through_definitions(&self, uses: &[(String, Range<usize>)], name: &str) -> Option<Through> {
        // depth first over the (acyclic) use graph; `seen` makes it linear
        fn path(r: &Reader<'_>, d: &str, name: &str, seen: &mut HashSet<String>) -> Option<(Vec<String>, Range<usize>)> {
            if !seen.insert(d.to_owned()) {
                return None;
            }
            let def = &r.definitions[*r.definition_index.get(d)?];
            if let Some(span) = def.src.find_identifier(name) {
                return Some((vec![d.to_owned()], span));
            }
            def.uses.iter().find_map(|(next, _)| {
                let (mut chain, span) = path(r, next, name, seen)?;
                chain.insert(0, d.to_owned());
                Some((chain, span))
            })
        }
        let mut seen = HashSet::new();
        uses.iter().find_map(|(d, use_span)| {
            let (chain, symbol_span) = path(self, d, name, &mut seen)?;
            Some(Through { chain, use_span: use_span.clone(), symbol_span })
        })
    }

    /// The names of the valid definitions, in file order.
    pub fn definition_names(&self) -> impl Iterator<Item = &String> {
        self.definitions.iter().map(|d| &d.name)
    }

    /// Whether `name` is a definition (valid or not).
    pub fn is_definition(&self, name: &str) -> bool {
        self.definition_index.contains_key(name) || self.failed_definitions.contains(name)
    }

    /// Reads the `[definitions]` table in order. `known` are the names a definition may use
    /// besides earlier definitions; `reserved` gives the meaning of names nobody may declare.
    /// Each definition is checked here: a valid name of its own, a formula that parses, and
    /// only known names or definitions above it.
    pub fn read_definitions(
        &mut self,
        table: &OrderedMap<Spanned<Formula>>,
        known: &KnownNames,
        reserved: &dyn Fn(&str) -> Option<&'static str>,
    ) {
        let names: Vec<&str> = table.0.iter().map(|(k, _)| k.get_ref().as_str()).collect();
        for (i, (key, f)) in table.0.iter().enumerate() {
            let name = key.get_ref().clone();
            let what = format!("the definition `{name}`");
            let ok_name = self.definition_name(&name, key.span(), known, reserved);
            let fs = self.source_of(f);
            let parsed = match f.get_ref() {
                Formula::Number(v) => Some(Expr::constant(*v)),
                Formula::Text(s) => self.parse_raw(&fs, 0..s.len(), &what),
            };
            let uses = std::mem::take(&mut self.pending_uses);
            let ok_symbols = parsed.as_ref().is_some_and(|e| self.definition_symbols(e, &name, &fs, i, &names, table, known));
            match parsed {
                Some(expr) if ok_name && ok_symbols => {
                    self.definition_index.insert(name.clone(), self.definitions.len());
                    self.definitions.push(Definition { name, expr, src: fs, uses });
                }
                _ => {
                    self.failed_definitions.insert(name);
                }
            }
        }
    }

    /// Checks the name of a definition; reports and returns false if it is not usable.
    fn definition_name(&mut self, name: &str, span: Range<usize>, known: &KnownNames, reserved: &dyn Fn(&str) -> Option<&'static str>) -> bool {
        let d = if !is_identifier(name) {
            Diagnostic::new(format!("definition `{name}` is not a valid name"))
                .at(span, "invalid name")
                .help("names start with a letter or `_` and contain only ASCII letters, digits and `_`")
        } else if let Some(meaning) = reserved(name) {
            Diagnostic::new(format!("definition `{name}` has a reserved name ({meaning})"))
                .at(span, "reserved")
                .help("choose another name")
        } else if let Some((kind, decl)) = known.get(name) {
            let mut d = Diagnostic::new(format!("definition `{name}` would shadow the {kind} `{name}`"))
                .at(span, "defined again here")
                .help(format!("a definition needs a name of its own (inside formulas `{name}` means the {kind}); rename it"));
            if let Some(decl) = decl {
                d = d.also_at(decl.clone(), format!("the {kind}"));
            }
            d
        } else {
            return true;
        };
        self.error(d);
        false
    }

    /// Checks the symbols of definition `names[index]`: each must be known or a definition
    /// above it (earlier valid ones are already substituted in `e`).
    #[allow(clippy::too_many_arguments)]
    fn definition_symbols(
        &mut self,
        e: &Expr,
        name: &str,
        fs: &FormulaSrc,
        index: usize,
        names: &[&str],
        table: &OrderedMap<Spanned<Formula>>,
        known: &KnownNames,
    ) -> bool {
        let mut ok = true;
        for sym in e.free_symbols() {
            if known.contains_key(&sym) || self.failed_definitions.contains(&sym) {
                continue;
            }
            ok = false;
            let span = fs.find_identifier(&sym).unwrap_or_else(|| fs.token.clone());
            let later = names.iter().position(|n| *n == sym);
            let d = match later {
                Some(j) if j == index => Diagnostic::new(format!("definition `{name}` uses itself"))
                    .at(span, "defined in terms of itself")
                    .help("a definition may use only constants, variables and the definitions above it, so it cannot be recursive"),
                Some(j) => {
                    let (later_key, later_formula) = &table.0[j];
                    let mut d = Diagnostic::new(format!("definition `{name}` uses `{sym}`, which is defined after it"))
                        .at(span, "used before its definition")
                        .also_at(later_key.span(), format!("`{sym}` is defined here"));
                    let cycle = self.source_of(later_formula).find_identifier(name).is_some();
                    if cycle {
                        d = d
                            .note(format!("`{sym}` uses `{name}` in turn: the two definitions form a cycle"))
                            .help("definitions are read in order and each may use only the definitions above it; break the cycle");
                    } else {
                        d = d.help(format!("definitions are read in order and each may use only the definitions above it; move `{sym}` above `{name}`"));
                    }
                    d
                }
                None => {
                    let candidates = known.keys().chain(self.definition_names());
                    let d = Diagnostic::new(format!("unknown symbol `{sym}` in {}", format_args!("the definition `{name}`"))).at(span, "not declared");
                    match suggest(&sym, candidates.map(String::as_str)) {
                        Some(s) => d.help(format!("did you mean `{s}`?")),
                        None => d.help(format!("declare `{sym}` (as a constant, variable or parameter), or define it above `{name}`")),
                    }
                }
            };
            self.error(d);
        }
        ok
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
