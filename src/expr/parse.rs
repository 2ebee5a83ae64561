//! Recursive-descent parser for formulas in problem files.
//!
//! Grammar (precedence climbing by one function per level; `^` is right associative and
//! binds tighter than unary minus, so `-x^2 = -(x^2)` and `2^-x = 2^(-x)`):
//!
//! ```text
//! expr    := term (("+" | "-") term)*
//! term    := unary (("*" | "/") unary)*
//! unary   := ("-" | "+") unary | power
//! power   := primary (("^" | "**") unary)?
//! primary := number | "inf" | "nan" | ident | ident "(" args ")" | "(" expr ")"
//! args    := expr ("," expr)*
//! number  := digits ["." digits] [("e" | "E") ["+" | "-"] digits]  |  "." digits [...]
//! ident   := [A-Za-z_][A-Za-z0-9_]*
//! ```
//!
//! Functions: `sqrt exp ln sin cos tan atan sinh cosh tanh abs sign` (1 argument),
//! `atan2 min max smooth_step` (2), `sat select` (3). Identifiers not followed by `(`
//! become symbols.

use std::ops::Range;
use std::sync::Arc;

use super::node::{self, Expr, Func1, Func2};
use super::table::{Table, TableFn};

/// Deepest nesting of parentheses/unary operators accepted (guards the recursion; a
/// formula in a problem file never comes close).
const MAX_DEPTH: usize = 256;

/// What went wrong while parsing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// A character that starts no token.
    InvalidCharacter,
    /// A token where it cannot stand.
    UnexpectedToken,
    /// The input ended where more was needed (empty formula, missing `)`).
    UnexpectedEnd,
    /// A call of a function that does not exist.
    UnknownFunction {
        /// The name written.
        name: String,
        /// A known function with a close name.
        suggestion: Option<String>,
    },
    /// A call with the wrong number of arguments.
    WrongArity {
        /// The function.
        name: String,
        /// Its number of arguments.
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// A malformed number (`1e`, `2x`, `1.2.3`).
    InvalidNumber,
    /// Nesting deeper than the parser accepts.
    TooDeep,
}

/// A parse error with the byte range of the offending text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ParseError {
    /// The kind of error.
    pub kind: ParseErrorKind,
    /// Byte offsets in the source of the offending text.
    pub span: Range<usize>,
    /// A human-readable message naming the offending text.
    pub message: String,
}

impl ParseError {
    fn new(kind: ParseErrorKind, span: Range<usize>, message: impl Into<String>) -> Self {
        ParseError { kind, span, message: message.into() }
    }
}

/// Parse a formula. Identifiers become symbols (the caller checks them against declared
/// names); function names and arities are checked here.
///
/// # Errors
/// A [`ParseError`] with the span of the offending text.
pub fn parse(src: &str) -> Result<Expr, ParseError> {
    parse_with(src, &mut |_, _| None)
}

/// Parse a formula in which some identifiers name expressions (the `[definitions]` of a
/// problem file): for every identifier not followed by `(` (other than `inf`, `nan`),
/// `lookup(name, span)` may return an expression, which then stands in its place exactly
/// as if it were written there in parentheses (the same node: `parse_with("2*a")` with
/// `a` ↦ `parse("x + 1")` equals `parse("2*(x + 1)")`). `None` leaves the symbol.
///
/// # Errors
/// A [`ParseError`] with the span of the offending text.
pub fn parse_with(src: &str, lookup: &mut dyn FnMut(&str, Range<usize>) -> Option<Expr>) -> Result<Expr, ParseError> {
    parse_with_tables(src, lookup, &|_| None)
}

/// [`parse_with`] where a call `name(args)` that is no built-in function may name a
/// tabulated function: `tables(name)` returns it (the problem file's `[tables]`).
///
/// # Errors
/// A [`ParseError`] with the span of the offending text (a table called with the wrong
/// number of arguments is [`ParseErrorKind::WrongArity`]).
pub fn parse_with_tables(
    src: &str,
    lookup: &mut dyn FnMut(&str, Range<usize>) -> Option<Expr>,
    tables: &dyn Fn(&str) -> Option<Arc<Table>>,
) -> Result<Expr, ParseError> {
    let tokens = lex(src)?;
    let mut p = Parser { src, tokens, pos: 0, depth: 0, lookup, tables };
    let e = p.expr()?;
    let t = p.peek();
    if t.tok != Tok::End {
        return Err(ParseError::new(
            ParseErrorKind::UnexpectedToken,
            t.span.clone(),
            format!("unexpected `{}` after a complete expression; expected an operator", &src[t.span.clone()]),
        ));
    }
    Ok(e)
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    End,
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    span: Range<usize>,
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

fn lex(src: &str) -> Result<Vec<Token>, ParseError> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        let start = i;
        let single = match c {
            b' ' | b'\t' | b'\n' | b'\r' => {
                i += 1;
                continue;
            }
            b'+' => Some(Tok::Plus),
            b'-' => Some(Tok::Minus),
            b'*' if b.get(i + 1) == Some(&b'*') => {
                i += 1;
                Some(Tok::Caret)
            }
            b'*' => Some(Tok::Star),
            b'/' => Some(Tok::Slash),
            b'^' => Some(Tok::Caret),
            b'(' => Some(Tok::LParen),
            b')' => Some(Tok::RParen),
            b',' => Some(Tok::Comma),
            _ => None,
        };
        if let Some(tok) = single {
            i += 1;
            out.push(Token { tok, span: start..i });
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            i = lex_number(b, i);
            // A number glued to letters or another dot is a typo (`2x`, `1.2.3`).
            let mut end = i;
            while end < b.len() && (is_ident_char(b[end]) || b[end] == b'.') {
                end += 1;
            }
            let text = &src[start..end];
            match text.parse::<f64>() {
                Ok(v) if end == i => out.push(Token { tok: Tok::Num(v), span: start..end }),
                _ => {
                    return Err(ParseError::new(
                        ParseErrorKind::InvalidNumber,
                        start..end,
                        format!("invalid number `{text}`"),
                    ))
                }
            }
            i = end;
        } else if is_ident_start(c) {
            while i < b.len() && is_ident_char(b[i]) {
                i += 1;
            }
            out.push(Token { tok: Tok::Ident, span: start..i });
        } else {
            let ch = src[i..].chars().next().unwrap_or('?');
            return Err(ParseError::new(
                ParseErrorKind::InvalidCharacter,
                i..i + ch.len_utf8(),
                format!("unexpected character `{ch}`"),
            ));
        }
    }
    out.push(Token { tok: Tok::End, span: b.len()..b.len() });
    Ok(out)
}

/// End of the longest prefix of `b[i..]` of the form digits [. digits] [e [+-] digits].
/// An `e` not followed by digits is included (so that `1e` is reported as invalid).
fn lex_number(b: &[u8], mut i: usize) -> usize {
    let digits = |b: &[u8], mut i: usize| {
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(b, i);
    if i < b.len() && b[i] == b'.' {
        i = digits(b, i + 1);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let k = digits(b, j);
        i = if k > j { k } else { j };
    }
    i
}

/// A function the parser knows: name, arity, builder.
struct Function {
    name: &'static str,
    arity: usize,
    build: fn(&[Expr]) -> Expr,
}

fn functions() -> Vec<Function> {
    let mut fs: Vec<Function> = Vec::new();
    macro_rules! f1 {
        ($f:ident) => {
            fs.push(Function { name: Func1::$f.name(), arity: 1, build: |a| Expr::call1(Func1::$f, &a[0]) })
        };
    }
    macro_rules! f2 {
        ($f:ident) => {
            fs.push(Function { name: Func2::$f.name(), arity: 2, build: |a| Expr::call2(Func2::$f, &a[0], &a[1]) })
        };
    }
    f1!(Sqrt);
    f1!(Exp);
    f1!(Ln);
    f1!(Sin);
    f1!(Cos);
    f1!(Tan);
    f1!(Atan);
    f1!(Sinh);
    f1!(Cosh);
    f1!(Tanh);
    f1!(Abs);
    f1!(Sign);
    f2!(Atan2);
    f2!(Min);
    f2!(Max);
    fs.push(Function { name: "smooth_step", arity: 2, build: |a| node::smooth_step(&a[0], &a[1]) });
    fs.push(Function { name: "sat", arity: 3, build: |a| node::sat(&a[0], &a[1], &a[2]) });
    fs.push(Function { name: "select", arity: 3, build: |a| Expr::select(&a[0], &a[1], &a[2]) });
    fs
}

/// Names users write for functions that exist under another name.
const ALIASES: [(&str, &str); 6] =
    [("log", "ln"), ("arctan", "atan"), ("sgn", "sign"), ("fabs", "abs"), ("pow", "^"), ("clamp", "sat")];

/// Levenshtein distance (for "did you mean").
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest known function name (edit distance at most 1 for names up to 4 letters,
/// else 2; ties go to the longer common prefix, so `sinn` suggests `sin`, not `sign`).
fn suggest(name: &str, fs: &[Function]) -> Option<String> {
    if let Some((_, to)) = ALIASES.iter().find(|(from, _)| *from == name) {
        return Some((*to).to_owned());
    }
    let limit = if name.len() <= 4 { 1 } else { 2 };
    let common_prefix = |a: &str, b: &str| a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    fs.iter()
        .map(|f| (edit_distance(name, f.name), std::cmp::Reverse(common_prefix(name, f.name)), f.name))
        .filter(|(d, _, _)| *d <= limit)
        .min()
        .map(|(_, _, n)| n.to_owned())
}

struct Parser<'a> {
    src: &'a str,
    tokens: Vec<Token>,
    pos: usize,
    depth: usize,
    /// Expressions standing for identifiers ([`parse_with`]).
    lookup: &'a mut dyn FnMut(&str, Range<usize>) -> Option<Expr>,
    /// Tabulated functions by name ([`parse_with_tables`]).
    tables: &'a dyn Fn(&str) -> Option<Arc<Table>>,
}

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.tokens[self.pos]
    }

    fn bump(&mut self) -> Token {
        let t = self.tokens[self.pos].clone();
        if t.tok != Tok::End {
            self.pos += 1;
        }
        t
    }

    fn text(&self, span: &Range<usize>) -> &str {
        &self.src[span.clone()]
    }

    /// "expected X" at the current token (end of input or an unexpected token).
    fn expected(&self, what: &str) -> ParseError {
        let t = self.peek();
        if t.tok == Tok::End {
            ParseError::new(
                ParseErrorKind::UnexpectedEnd,
                t.span.clone(),
                format!("unexpected end of formula; expected {what}"),
            )
        } else {
            ParseError::new(
                ParseErrorKind::UnexpectedToken,
                t.span.clone(),
                format!("unexpected `{}`; expected {what}", self.text(&t.span)),
            )
        }
    }

    fn enter(&mut self) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let span = self.peek().span.clone();
            return Err(ParseError::new(
                ParseErrorKind::TooDeep,
                span,
                format!("formula nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Expr, ParseError> {
        let mut lhs = self.term()?;
        loop {
            match self.peek().tok {
                Tok::Plus => {
                    self.bump();
                    lhs = lhs + self.term()?;
                }
                Tok::Minus => {
                    self.bump();
                    lhs = lhs - self.term()?;
                }
                _ => return Ok(lhs),
            }
        }
    }

    fn term(&mut self) -> Result<Expr, ParseError> {
        let mut lhs = self.unary()?;
        loop {
            match self.peek().tok {
                Tok::Star => {
                    self.bump();
                    lhs = lhs * self.unary()?;
                }
                Tok::Slash => {
                    self.bump();
                    lhs = lhs / self.unary()?;
                }
                _ => return Ok(lhs),
            }
        }
    }

    fn unary(&mut self) -> Result<Expr, ParseError> {
        self.enter()?;
        let e = match self.peek().tok {
            Tok::Minus => {
                self.bump();
                self.unary().map(|e| -e)
            }
            Tok::Plus => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        e
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            self.bump();
            let exponent = self.unary()?;
            return Ok(base.pow(&exponent));
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr, ParseError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::Num(v) => {
                self.bump();
                Ok(Expr::constant(v))
            }
            Tok::Ident => {
                self.bump();
                let name = self.text(&t.span).to_owned();
                if self.peek().tok == Tok::LParen {
                    self.call(&name, t.span)
                } else {
                    Ok(match name.as_str() {
                        "inf" => Expr::constant(f64::INFINITY),
                        "nan" => Expr::constant(f64::NAN),
                        _ => (self.lookup)(&name, t.span.clone()).unwrap_or_else(|| Expr::symbol(&name)),
                    })
                }
            }
            Tok::LParen => {
                self.bump();
                self.enter()?;
                let e = self.expr()?;
                self.depth -= 1;
                self.close_paren(&t.span)?;
                Ok(e)
            }
            _ => Err(self.expected("an expression")),
        }
    }

    /// Expect `)` closing the `(` at `open`.
    fn close_paren(&mut self, open: &Range<usize>) -> Result<(), ParseError> {
        match self.peek().tok {
            Tok::RParen => {
                self.bump();
                Ok(())
            }
            Tok::End => Err(ParseError::new(
                ParseErrorKind::UnexpectedEnd,
                open.clone(),
                format!("unclosed `(` at byte {}; expected `)`", open.start),
            )),
            _ => Err(self.expected("`)`")),
        }
    }

    /// A call `name(args)`; the current token is `(`.
    fn call(&mut self, name: &str, name_span: Range<usize>) -> Result<Expr, ParseError> {
        let fs = functions();
        let builtin = fs.iter().find(|f| f.name == name);
        let table = if builtin.is_none() { (self.tables)(name) } else { None };
        let Some(arity) = builtin.map(|f| f.arity).or(table.as_ref().map(|t| t.arity())) else {
            let suggestion = suggest(name, &fs);
            let hint = suggestion.as_ref().map_or(String::new(), |s| format!("; did you mean `{s}`?"));
            return Err(ParseError::new(
                ParseErrorKind::UnknownFunction { name: name.to_owned(), suggestion },
                name_span,
                format!("unknown function `{name}`{hint}"),
            ));
        };
        let open = self.bump().span;
        self.enter()?;
        let mut args = Vec::new();
        if self.peek().tok != Tok::RParen {
            loop {
                args.push(self.expr()?);
                if self.peek().tok == Tok::Comma {
                    self.bump();
                } else {
                    break;
                }
            }
        }
        self.depth -= 1;
        let close_end = self.peek().span.end;
        self.close_paren(&open)?;
        if args.len() != arity {
            return Err(ParseError::new(
                ParseErrorKind::WrongArity { name: name.to_owned(), expected: arity, found: args.len() },
                name_span.start..close_end,
                format!(
                    "{} `{name}` takes {} argument{}, found {}",
                    if table.is_some() { "table" } else { "function" },
                    arity,
                    if arity == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        Ok(match (builtin, table) {
            (Some(f), _) => (f.build)(&args),
            (None, Some(t)) => Expr::table_call(TableFn { table: t, orders: [0, 0] }, &args),
            (None, None) => unreachable!("the arity came from one of them"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("sinn", "sin"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn lookup_stands_for_the_parenthesized_text() {
        // `-a + b` with a = -y: written out, `-(-y) + b` is `y + b`; substituting into the
        // parsed `-a + b` afterwards gives `b + y` (the constructors rewrite `(-a) + b` as
        // `b - a`, then `b - (-y)` as `b + y`). Parse-time lookup gives the written-out node.
        let a = parse("-y").unwrap();
        let mut seen = Vec::new();
        let e = parse_with("-a + b*a", &mut |n, span| {
            seen.push((n.to_owned(), span));
            (n == "a").then(|| a.clone())
        })
        .unwrap();
        assert_eq!(e, parse("-(-y) + b*(-y)").unwrap());
        let written_out = parse("-(-y) + b").unwrap();
        assert_eq!(parse_with("-a + b", &mut |n, _| (n == "a").then(|| a.clone())).unwrap(), written_out);
        let late = parse("-a + b").unwrap().substitute(&[(Expr::symbol("a"), a.clone())]);
        assert_ne!(late, written_out, "the reason for substituting at parse time");
        assert_eq!(seen, [("a".to_owned(), 1..2), ("b".to_owned(), 5..6), ("a".to_owned(), 7..8)]);
        assert_eq!(parse_with("inf + sin(x)", &mut |n, _| {
            assert_eq!(n, "x", "no lookup of inf or of function names");
            None
        })
        .unwrap(), parse("inf + sin(x)").unwrap());
    }

    #[test]
    fn lexes_numbers() {
        for (s, v) in [("1e-3", 1e-3), ("2.5", 2.5), (".5", 0.5), ("3E+2", 300.0), ("7", 7.0)] {
            assert_eq!(parse(s).unwrap().as_constant(), Some(v), "{s}");
        }
        for s in ["1e", "2x", "1.2.3", "1e+"] {
            assert_eq!(parse(s).unwrap_err().kind, ParseErrorKind::InvalidNumber, "{s}");
        }
    }
}
