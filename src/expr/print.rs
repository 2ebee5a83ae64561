//! Plain-text (parseable) and LaTeX printing.
//!
//! Plain text uses the grammar of [`parse`](super::parse) with these precedence levels
//! (higher binds tighter):
//!
//! | level | forms                                  |
//! |-------|----------------------------------------|
//! | 1     | `a + b`, `a - b` (left associative)    |
//! | 2     | `a * b`, `a / b` (left associative)    |
//! | 3     | `-a`, negative constants               |
//! | 4     | `a ^ b` (right associative)            |
//! | 5     | numbers, symbols, calls, `( ... )`     |
//!
//! A child is parenthesized when its level is below what its position needs; in addition a
//! unary minus to the right of a binary operator is always parenthesized (`a * (-b)`), for
//! readability. Numbers are printed in Rust's shortest round-trip form (`{}` or, for very
//! small or large magnitudes, `{:e}`), so the parser gets back the same bits.

use std::fmt::{self, Write};

use super::node::{Expr, Func1, Func2, Node};

/// Precedence of the unary-minus level.
const UNARY: u8 = 3;

/// The precedence level of `e` as printed (see the module table).
fn prec(e: &Expr) -> u8 {
    match e.node() {
        Node::Add(..) | Node::Sub(..) => 1,
        Node::Mul(..) | Node::Div(..) => 2,
        Node::Neg(_) => UNARY,
        Node::Const(v) if v.is_sign_negative() && !v.is_nan() => UNARY,
        Node::Pow(..) | Node::Powi(..) => 4,
        _ => 5,
    }
}

/// Shortest round-trip text of a finite or non-finite constant (`inf`, `-inf`, `nan`),
/// with an exponent below 1e-4 and from 1e16 on (never 300 digits).
pub fn number_text(v: f64) -> String {
    if v.is_nan() {
        "nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else if v != 0.0 && (v.abs() < 1e-4 || v.abs() >= 1e16) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Write `e` so that it parses at a position that needs level `min`.
fn text(e: &Expr, min: u8, out: &mut String) {
    if prec(e) < min {
        out.push('(');
        text_bare(e, out);
        out.push(')');
    } else {
        text_bare(e, out);
    }
}

/// Right operand of a binary operator: level `min`, and a unary minus always in parentheses.
fn text_rhs(e: &Expr, min: u8, out: &mut String) {
    text(e, if prec(e) == UNARY { UNARY + 1 } else { min }, out);
}

fn text_bare(e: &Expr, out: &mut String) {
    let bin = |a: &Expr, op: &str, b: &Expr, l: u8, out: &mut String| {
        text(a, l, out);
        out.push_str(op);
        text_rhs(b, l + 1, out);
    };
    match e.node() {
        Node::Const(v) => out.push_str(&number_text(*v)),
        Node::Sym(s) => out.push_str(s),
        Node::Add(a, b) => bin(a, " + ", b, 1, out),
        Node::Sub(a, b) => bin(a, " - ", b, 1, out),
        Node::Mul(a, b) => bin(a, " * ", b, 2, out),
        Node::Div(a, b) => bin(a, " / ", b, 2, out),
        Node::Neg(a) => {
            out.push('-');
            text_rhs(a, UNARY + 1, out);
        }
        Node::Powi(a, n) => {
            text(a, 5, out);
            if *n < 0 {
                let _ = write!(out, "^({n})");
            } else {
                let _ = write!(out, "^{n}");
            }
        }
        Node::Pow(a, b) => {
            text(a, 5, out);
            out.push('^');
            text_rhs(b, 4, out);
        }
        Node::Call1(f, a) => call(f.name(), &[a], out),
        Node::Call2(f, a, b) => call(f.name(), &[a, b], out),
        Node::Select(c, t, f) => call("select", &[c, t, f], out),
        Node::Table(f, args) => call(&f.display_name(), &args.iter().collect::<Vec<_>>(), out),
    }
}

fn call(name: &str, args: &[&Expr], out: &mut String) {
    out.push_str(name);
    out.push('(');
    for (k, a) in args.iter().enumerate() {
        if k > 0 {
            out.push_str(", ");
        }
        text(a, 0, out);
    }
    out.push(')');
}

impl fmt::Display for Expr {
    /// Plain text that [`parse`](super::parse) reads back to the same node.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        text(self, 0, &mut s);
        f.write_str(&s)
    }
}

impl Expr {
    /// LaTeX rendering (for `derive` output and documentation): `\frac` for quotients,
    /// `\cdot` for products, `\sqrt`, `\left|x\right|`, `\sin`, `\ln`, `\min`, `cases` for
    /// `select`; symbols with a trailing number or an underscore get a subscript, Greek
    /// names their letter (`lambda_2` gives `\lambda_{2}`), other multi-letter names
    /// `\mathrm`.
    #[must_use]
    pub fn to_latex(&self) -> String {
        let mut s = String::new();
        latex(self, 0, &mut s);
        s
    }
}

/// LaTeX precedence: like plain text, but a `\frac` is an atom.
fn latex_prec(e: &Expr) -> u8 {
    match e.node() {
        Node::Div(..) => 5,
        _ => prec(e),
    }
}

fn latex(e: &Expr, min: u8, out: &mut String) {
    if latex_prec(e) < min {
        out.push_str("\\left(");
        latex_bare(e, out);
        out.push_str("\\right)");
    } else {
        latex_bare(e, out);
    }
}

fn latex_rhs(e: &Expr, min: u8, out: &mut String) {
    latex(e, if latex_prec(e) == UNARY { UNARY + 1 } else { min }, out);
}

/// Base of a power: symbols, non-negative numbers and calls as they are, the rest in
/// parentheses (a `\frac` too).
fn latex_base(e: &Expr, out: &mut String) {
    let plain = match e.node() {
        Node::Sym(_) | Node::Call1(..) | Node::Call2(..) | Node::Table(..) => true,
        Node::Const(v) => *v >= 0.0 && v.is_finite(),
        _ => false,
    };
    if plain {
        latex_bare(e, out);
    } else {
        out.push_str("\\left(");
        latex_bare(e, out);
        out.push_str("\\right)");
    }
}

fn latex_bare(e: &Expr, out: &mut String) {
    let bin = |a: &Expr, op: &str, b: &Expr, l: u8, out: &mut String| {
        latex(a, l, out);
        out.push_str(op);
        latex_rhs(b, l + 1, out);
    };
    match e.node() {
        Node::Const(v) => out.push_str(&latex_number(*v)),
        Node::Sym(s) => out.push_str(&latex_symbol(s)),
        Node::Add(a, b) => bin(a, " + ", b, 1, out),
        Node::Sub(a, b) => bin(a, " - ", b, 1, out),
        Node::Mul(a, b) => bin(a, " \\cdot ", b, 2, out),
        Node::Div(a, b) => {
            out.push_str("\\frac{");
            latex(a, 0, out);
            out.push_str("}{");
            latex(b, 0, out);
            out.push('}');
        }
        Node::Neg(a) => {
            out.push('-');
            latex_rhs(a, UNARY + 1, out);
        }
        Node::Powi(a, n) => {
            latex_base(a, out);
            let _ = write!(out, "^{{{n}}}");
        }
        Node::Pow(a, b) => {
            latex_base(a, out);
            out.push_str("^{");
            latex(b, 0, out);
            out.push('}');
        }
        Node::Call1(Func1::Sqrt, a) => {
            out.push_str("\\sqrt{");
            latex(a, 0, out);
            out.push('}');
        }
        Node::Call1(Func1::Abs, a) => {
            out.push_str("\\left|");
            latex(a, 0, out);
            out.push_str("\\right|");
        }
        Node::Call1(f, a) => latex_call(latex_func1(*f), &[a], out),
        Node::Call2(f, a, b) => {
            let name = match f {
                Func2::Atan2 => "\\operatorname{atan2}",
                Func2::Min => "\\min",
                Func2::Max => "\\max",
            };
            latex_call(name, &[a, b], out);
        }
        Node::Select(c, t, f) => {
            out.push_str("\\begin{cases} ");
            latex(t, 0, out);
            out.push_str(" & \\text{if } ");
            latex(c, 0, out);
            out.push_str(" \\geq 0 \\\\ ");
            latex(f, 0, out);
            out.push_str(" & \\text{otherwise} \\end{cases}");
        }
        Node::Table(f, args) => {
            let name = format!("\\operatorname{{{}}}", f.display_name().replace('_', "\\_"));
            latex_call(&name, &args.iter().collect::<Vec<_>>(), out);
        }
    }
}

fn latex_func1(f: Func1) -> &'static str {
    match f {
        Func1::Exp => "\\exp",
        Func1::Ln => "\\ln",
        Func1::Sin => "\\sin",
        Func1::Cos => "\\cos",
        Func1::Tan => "\\tan",
        Func1::Atan => "\\arctan",
        Func1::Sinh => "\\sinh",
        Func1::Cosh => "\\cosh",
        Func1::Tanh => "\\tanh",
        Func1::Sign => "\\operatorname{sign}",
        Func1::Sqrt => "\\sqrt",
        Func1::Abs => "\\operatorname{abs}",
    }
}

fn latex_call(name: &str, args: &[&Expr], out: &mut String) {
    out.push_str(name);
    out.push_str("\\left(");
    for (k, a) in args.iter().enumerate() {
        if k > 0 {
            out.push_str(", ");
        }
        latex(a, 0, out);
    }
    out.push_str("\\right)");
}

/// `1.5e-7` as `1.5 \cdot 10^{-7}`; infinities as `\infty`.
fn latex_number(v: f64) -> String {
    if v.is_nan() {
        return "\\mathrm{NaN}".to_owned();
    }
    if v.is_infinite() {
        return if v > 0.0 { "\\infty" } else { "-\\infty" }.to_owned();
    }
    let t = number_text(v);
    match t.split_once('e') {
        Some(("1", x)) => format!("10^{{{x}}}"),
        Some(("-1", x)) => format!("-10^{{{x}}}"),
        Some((m, x)) => format!("{m} \\cdot 10^{{{x}}}"),
        None => t,
    }
}

/// Greek letter names recognised in symbol names.
const GREEK: [&str; 33] = [
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
    "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega",
];

/// `x1` -> `x_{1}`, `lambda_x1` -> `\lambda_{x1}`, `mass` -> `\mathrm{mass}`.
fn latex_symbol(name: &str) -> String {
    let (base, sub) = match name.split_once('_') {
        Some((b, s)) if !b.is_empty() && !s.is_empty() => (b, Some(s)),
        _ => {
            let cut = name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
            if cut > 0 && cut < name.len() {
                (&name[..cut], Some(&name[cut..]))
            } else {
                (name, None)
            }
        }
    };
    let base_tex = latex_name(base);
    match sub {
        Some(s) if GREEK.contains(&s) => format!("{base_tex}_{{\\{s}}}"),
        Some(s) => format!("{base_tex}_{{{}}}", s.replace('_', "\\_")),
        None => base_tex,
    }
}

fn latex_name(s: &str) -> String {
    if GREEK.contains(&s) {
        format!("\\{s}")
    } else if s.chars().count() <= 1 || s.chars().all(|c| c.is_ascii_digit()) {
        s.to_owned()
    } else {
        format!("\\mathrm{{{}}}", s.replace('_', "\\_"))
    }
}
