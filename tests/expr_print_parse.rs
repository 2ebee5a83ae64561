//! expr: plain-text printing, the parser (round trip, precedence, errors with spans) and
//! LaTeX.

mod expr_common;

use expr_common::{any_constant, arb_expr, nice_constant};
use pontryagin::expr::{
    abs, atan2, cos, exp, max, min, parse, sat, select_nonneg, sin, smooth_step, sqrt, Expr,
    ParseErrorKind,
};
use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_0004),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

fn s(name: &str) -> Expr {
    Expr::symbol(name)
}

/// `parse(print(e))` is the same node for random expressions with arbitrary constants
/// (any finite or non-finite f64, so the shortest-representation printing of floats is
/// exercised), and printing is a fixed point.
#[test]
fn print_parse_round_trip_is_the_same_node() {
    for constants in [any_constant(true), nice_constant()] {
        TestRunner::new(config(1500))
            .run(&arb_expr(constants, false), |e| {
                let text = e.to_string();
                let back = parse(&text).map_err(|err| TestCaseError::fail(format!("{text}: {err}")))?;
                prop_assert_eq!(&back, &e, "text {}", text);
                prop_assert_eq!(back.to_string(), text);
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn constants_print_in_shortest_round_trip_form() {
    let cases = [
        (0.1, "0.1"),
        (3.0, "3"),
        (-2.5, "-2.5"),
        (1e-300, "1e-300"),
        (1.5e20, "1.5e20"),
        (-4.9e-324, "-5e-324"),
        (f64::MAX, "1.7976931348623157e308"),
        (f64::INFINITY, "inf"),
        (f64::NAN, "nan"),
        (123456.75, "123456.75"),
    ];
    for (v, text) in cases {
        assert_eq!(Expr::constant(v).to_string(), text);
        let back = parse(text).unwrap().as_constant().unwrap();
        assert!(back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()), "{text}");
    }
}

#[test]
fn precedence_and_associativity() {
    let (a, b, c) = (s("a"), s("b"), s("c"));
    let cases: Vec<(&str, Expr)> = vec![
        ("a + b * c", &a + &b * &c),
        ("(a + b) * c", (&a + &b) * &c),
        ("a - b - c", &a - &b - &c),
        ("a - (b - c)", &a - (&b - &c)),
        ("a / b / c", &a / &b / &c),
        ("a / (b * c)", &a / (&b * &c)),
        ("a^b^c", a.pow(&b.pow(&c))),
        ("(a^b)^c", a.pow(&b).pow(&c)),
        ("-a^2", -a.powi(2)),
        ("(-a)^2", (-&a).powi(2)),
        ("2^-a", Expr::constant(2.0).pow(&-&a)),
        ("a * -b", &a * -&b),
        ("-a * b", -&a * &b),
        ("-(a * b)", -(&a * &b)),
        ("a ** 2", a.powi(2)),
        ("a^0.5", a.powf(0.5)),
        ("a^(-1)", a.powi(-1)),
        ("+a", a.clone()),
        ("1e-3 * a", 1e-3 * &a),
        ("atan2(a, b + c)", atan2(&a, &b + &c)),
        ("min(a, max(b, c))", min(&a, max(&b, &c))),
        ("sat(a, -1, 1)", sat(&a, -1.0, 1.0)),
        ("smooth_step(a, 0.1)", smooth_step(&a, 0.1)),
        ("select(a - b, c, 0)", select_nonneg(&a - &b, &c, 0.0)),
        ("sqrt(abs(a)) + exp(-a)", sqrt(abs(&a)) + exp(-&a)),
        (" sin ( a )\n* cos(b)\t", sin(&a) * cos(&b)),
        ("inf", Expr::constant(f64::INFINITY)),
    ];
    for (text, expected) in cases {
        assert_eq!(parse(text).unwrap(), expected, "{text}");
    }
}

#[test]
fn printing_is_readable() {
    let (a, b, x) = (s("a"), s("b"), s("x"));
    assert_eq!((&a - (&b - 1.0)).to_string(), "a - (b - 1)");
    assert_eq!((&a * -&b).to_string(), "-(a * b)"); // negation pulled out of products
    assert_eq!((-(&a * &b)).to_string(), "-(a * b)");
    assert_eq!((&a * -2.0).to_string(), "a * (-2)");
    assert_eq!(Expr::constant(-2.0).pow(&x).to_string(), "(-2)^x");
    assert_eq!(x.powi(-2).to_string(), "x^(-2)");
    assert_eq!((-x.powi(2)).to_string(), "-x^2");
    assert_eq!(sin(&x).diff(&x).to_string(), "cos(x)");
    assert_eq!((&x / &a).diff(&x).to_string(), "1 / a");
    assert_eq!((&a / &x).diff(&x).to_string(), "-(a / x / x)");
}

#[test]
fn errors_name_the_place() {
    let cases: Vec<(&str, ParseErrorKind, std::ops::Range<usize>, &str)> = vec![
        ("x +", ParseErrorKind::UnexpectedEnd, 3..3, "unexpected end of formula; expected an expression"),
        ("", ParseErrorKind::UnexpectedEnd, 0..0, "unexpected end of formula; expected an expression"),
        ("x * )", ParseErrorKind::UnexpectedToken, 4..5, "unexpected `)`; expected an expression"),
        ("x y", ParseErrorKind::UnexpectedToken, 2..3, "unexpected `y` after a complete expression; expected an operator"),
        ("(x + 1", ParseErrorKind::UnexpectedEnd, 0..1, "unclosed `(` at byte 0; expected `)`"),
        ("sin(x, y", ParseErrorKind::UnexpectedEnd, 3..4, "unclosed `(` at byte 3; expected `)`"),
        ("x # 2", ParseErrorKind::InvalidCharacter, 2..3, "unexpected character `#`"),
        ("2 * é", ParseErrorKind::InvalidCharacter, 4..6, "unexpected character `é`"),
        ("3x", ParseErrorKind::InvalidNumber, 0..2, "invalid number `3x`"),
        ("1.5e", ParseErrorKind::InvalidNumber, 0..4, "invalid number `1.5e`"),
        (
            "1 + sinn(x)",
            ParseErrorKind::UnknownFunction { name: "sinn".into(), suggestion: Some("sin".into()) },
            4..8,
            "unknown function `sinn`; did you mean `sin`?",
        ),
        (
            "log(x)",
            ParseErrorKind::UnknownFunction { name: "log".into(), suggestion: Some("ln".into()) },
            0..3,
            "unknown function `log`; did you mean `ln`?",
        ),
        (
            "frobnicate(x)",
            ParseErrorKind::UnknownFunction { name: "frobnicate".into(), suggestion: None },
            0..10,
            "unknown function `frobnicate`",
        ),
        (
            "2 * atan2(y)",
            ParseErrorKind::WrongArity { name: "atan2".into(), expected: 2, found: 1 },
            4..12,
            "function `atan2` takes 2 arguments, found 1",
        ),
        (
            "sin()",
            ParseErrorKind::WrongArity { name: "sin".into(), expected: 1, found: 0 },
            0..5,
            "function `sin` takes 1 argument, found 0",
        ),
    ];
    for (src, kind, span, message) in cases {
        let err = parse(src).unwrap_err();
        assert_eq!(err.kind, kind, "{src}");
        assert_eq!(err.span, span, "{src}");
        assert_eq!(err.to_string(), message, "{src}");
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let src = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
    assert_eq!(parse(&src).unwrap_err().kind, ParseErrorKind::TooDeep);
    let ok = format!("{}x{}", "(".repeat(100), ")".repeat(100));
    assert_eq!(parse(&ok).unwrap(), s("x"));
}

#[test]
fn latex_of_known_expressions() {
    let (x, lam, q1) = (s("x"), s("lambda_2"), s("q1"));
    let cases = [
        ((&x + 1.0) / (2.0 * &x), "\\frac{x + 1}{2 \\cdot x}"),
        (sqrt(x.powi(2) + 1.0), "\\sqrt{x^{2} + 1}"),
        (&lam * sin(&q1), "\\lambda_{2} \\cdot \\sin\\left(q_{1}\\right)"),
        ((&x + 1.0).powf(0.5), "\\left(x + 1\\right)^{0.5}"),
        (abs(&x) - (&x - 1.0), "\\left|x\\right| - \\left(x - 1\\right)"),
        (1.5e-7 * s("mass"), "1.5 \\cdot 10^{-7} \\cdot \\mathrm{mass}"),
        (-(&x * &x), "-\\left(x \\cdot x\\right)"),
        (exp(-&x), "\\exp\\left(-x\\right)"),
        (max(&x, 0.0), "\\max\\left(x, 0\\right)"),
        (
            select_nonneg(&x, 1.0, -1.0),
            "\\begin{cases} 1 & \\text{if } x \\geq 0 \\\\ -1 & \\text{otherwise} \\end{cases}",
        ),
    ];
    for (e, tex) in cases {
        assert_eq!(e.to_latex(), tex, "{e}");
    }
}
