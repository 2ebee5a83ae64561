//! The printed derivation (`pontryagin derive`) checked against the paper by value: the
//! one-link problem with the FDA (paper section 4, eqs 36-41), every printed expression
//! parsed back and evaluated at random points against the paper's formulas transcribed
//! here. Two corrections to the paper: its eq 40 drops the `+0.4` of `-dL/dx1`, and its
//! multiplier belongs to `h3 = (2/dt) h` (the constraint divided by its u-coefficient), so
//! `mu_ours = (2/dt) mu3`.

use std::collections::HashMap;

use pontryagin::expr::{parse, Expr};
use pontryagin::indirect::derive::{derive_report_ocp, DeriveOptions, DerivedReport, Family};
use pontryagin::indirect::{Indirect, SolveSettings};
use pontryagin::ocp::{read_ocp_file, Ocp};

fn one_link() -> Ocp {
    read_ocp_file(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/one_link.toml")).unwrap()
}

/// Deterministic uniform numbers in [lo, hi) (a 64-bit LCG, Knuth's MMIX constants).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The printed right side of line `lhs`, parsed back from its text.
fn printed(r: &DerivedReport, lhs: &str) -> Expr {
    let line = r.line(lhs).unwrap_or_else(|| panic!("no line `{lhs}` in\n{r}"));
    parse(&line.rhs.to_string()).unwrap()
}

fn eval(e: &Expr, v: &HashMap<&str, f64>) -> f64 {
    e.eval(&|s| v.get(s).copied())
        .unwrap_or_else(|err| panic!("{e}: {err:?}"))
}

fn close(ours: f64, paper: f64, what: &str) {
    assert!(
        (ours - paper).abs() <= 1e-9 * paper.abs().max(1.0),
        "{what}: ours {ours}, paper {paper}"
    );
}

/// At c = 1 (the default report) our H, Lag, dLag/du, costate equations, FDA constraint,
/// arc control and multiplier equal the paper's eqs 36-41 at 200 random points.
#[test]
fn one_link_at_c_1_matches_the_paper_eqs_36_to_41() {
    let r = derive_report_ocp(&one_link(), DeriveOptions::default()).unwrap();
    assert_eq!(r.family, Family::Target);
    let names = ["H", "Lag", "dLag/du", "lambda_x1'", "lambda_x2'", "h_1", "u", "mu_1"];
    let ours: Vec<Expr> = names.iter().map(|n| printed(&r, n)).collect();
    for e in &ours {
        assert!(!e.free_symbols().iter().any(|s| s == "c"), "c substituted: {e}");
    }
    let dt = 0.001;
    let mut rng = Lcg(7);
    for _ in 0..200 {
        let (x1, x2) = (rng.next(-1.5, 1.5), rng.next(-1.0, 1.0));
        let (p1, p2) = (rng.next(-5.0, 5.0), rng.next(-5.0, 5.0));
        let (u, mu) = (rng.next(-10.0, 10.0), rng.next(0.0, 50.0));
        let v: HashMap<&str, f64> = [
            ("x1", x1),
            ("x2", x2),
            ("lambda_x1", p1),
            ("lambda_x2", p2),
            ("u", u),
            ("mu_1", mu),
            ("g", 9.8),
            ("l", 1.0),
            ("m", 2.0),
            ("v", 6.0),
            ("dt", dt),
        ]
        .into_iter()
        .collect();
        let mu3 = mu * dt / 2.0; // the paper's multiplier of h3 = (2/dt) h
        let u_arc = 2.0 * ((0.4 - x2) / dt + 9.8 * x1.sin() + 3.0 * x2); // eq 37
        let h3 = u - u_arc; // eq 38's bracket
        let ham =
            0.5 * (x1 - 0.4).powi(2) + 0.5 * (u - 7.63).powi(2) + p1 * x2 + p2 * (-9.8 * x1.sin() - 3.0 * x2 + 0.5 * u);
        let paper = [
            ham,                                                    // eq 38, mu1 = mu2 = 0, no mu3
            ham + mu3 * h3,                                         // eq 38 at c = 1
            u - (7.63 - 0.5 * p2 - mu3),                            // eq 39: H_u = 0 at that u
            0.4 + 9.8 * p2 * x1.cos() - x1 + 19.6 * mu3 * x1.cos(), // eq 40 (with +0.4)
            3.0 * p2 - p1 + 2.0 * mu3 * (3.0 - 1.0 / dt),           // eq 40
            x2 + (-9.8 * x1.sin() - 3.0 * x2 + u / 2.0) * dt - 0.4, // eq 36
            u_arc,                                                  // eq 37
            2.0 / dt * (7.63 - 0.5 * p2 - u_arc),                   // eq 41, times 2/dt
        ];
        for ((e, name), want) in ours.iter().zip(names).zip(paper) {
            close(eval(e, &v), want, name);
        }
    }
}

/// The homotopy family: every printed (tidied) expression equals the solver's own
/// conditions at random points and random c, so the display cleanup keeps the value.
#[test]
fn homotopy_family_prints_the_solvers_conditions() {
    let ocp = one_link();
    let r = derive_report_ocp(
        &ocp,
        DeriveOptions {
            family: Family::Homotopy,
            ..DeriveOptions::default()
        },
    )
    .unwrap();
    // The solver's conditions (default chain, no multiplier homotopy).
    let ind = Indirect::from_ocp(&ocp, &SolveSettings::default()).unwrap();
    let cond = &ind.bvp.conditions;
    let pairs = [
        ("H", cond.hamiltonian.clone()),
        ("Lag", cond.lagrangian.clone()),
        ("x2'", cond.rhs[1].clone()),
        ("lambda_x1'", cond.rhs[2].clone()),
        ("lambda_x2'", cond.rhs[3].clone()),
        ("dLag/du", cond.lag_u[0].clone()),
        ("h_1", cond.h[0].clone()),
    ];
    // The file's multiplier_scale = "c": the costates use Lag_s = H + c mu h, and say so.
    assert!(r.to_string().contains("Lag_s = H + s mu^T h with s = c"), "{r}");
    let mut rng = Lcg(11);
    for _ in 0..100 {
        let mut v: HashMap<&str, f64> = HashMap::new();
        for (s, lo, hi) in [
            ("x1", -1.5, 1.5),
            ("x2", -1.0, 1.0),
            ("lambda_x1", -5.0, 5.0),
            ("lambda_x2", -5.0, 5.0),
            ("u", -10.0, 10.0),
            ("mu_1", 0.0, 50.0),
            ("c", 0.0, 1.0),
            ("g", 5.0, 10.0),
            ("l", 0.5, 2.0),
            ("m", 1.0, 3.0),
            ("v", 1.0, 8.0),
            ("dt", 1e-3, 1e-1),
        ] {
            v.insert(s, rng.next(lo, hi));
        }
        for (name, raw) in &pairs {
            close(eval(&printed(&r, name), &v), eval(raw, &v), name);
        }
        // mu_1 with the arc's u: zero stationarity residual and h_1 = 0 there.
        let (u_arc, mu) = (eval(&printed(&r, "u"), &v), eval(&printed(&r, "mu_1"), &v));
        let mut w = v.clone();
        w.insert("u", u_arc);
        w.insert("mu_1", mu);
        let scale = eval(&cond.h[0].diff(&Expr::symbol("u")), &w).abs();
        assert!(
            eval(&cond.h[0], &w).abs() <= 1e-9 * (1.0 + u_arc.abs() * scale),
            "h_1 = 0 on the arc"
        );
        assert!(
            eval(&cond.lag_u[0], &w).abs() <= 1e-9 * (1.0 + mu.abs() * scale + u_arc.abs()),
            "dLag/du = 0"
        );
    }
}

/// The text reads `h_1 = ... <= 0`, the LaTeX is math mode throughout (no `<`, `*`, raw
/// underscores in text, or `\text{x1(t0) ...}`), with the states' subscripts on the costates.
#[test]
fn relations_and_latex_names() {
    let r = derive_report_ocp(&one_link(), DeriveOptions::default()).unwrap();
    let text = r.to_string();
    assert!(
        text.contains("  h_1 = x2 + ") && text.contains(" - 0.4 <= 0   (`speed`)"),
        "{text}"
    );
    assert!(!text.contains("0 >= h") && !text.contains("] <= x2"), "{text}");
    let tex = r.to_latex();
    for want in [
        "h_{1} &= x_{2} + ",
        " \\le 0",
        "\\dot{x}_{1} &= x_{2}",
        "\\dot{\\lambda}_{x_{1}} &= ",
        "x_{1}(t_0) &= 0",
        "$u^* = \\arg\\min_u H$",
    ] {
        assert!(tex.contains(want), "missing `{want}` in\n{tex}");
    }
    let body: String = tex
        .lines()
        .filter(|l| !l.starts_with('%'))
        .collect::<Vec<_>>()
        .join("\n");
    for bad in ["\\text{x1", "\\lambda_{x1}", "<", "u*", "\\dot{x1}", "`"] {
        assert!(!body.contains(bad), "`{bad}` in\n{tex}");
    }
    let depth = body.chars().try_fold(0i64, |d, ch| {
        let d = d + i64::from(ch == '{') - i64::from(ch == '}');
        (d >= 0).then_some(d)
    });
    assert_eq!(depth, Some(0), "balanced braces");
    // Every `$` pairs up within its line (math in titles and notes).
    for l in body.lines() {
        assert_eq!(l.matches('$').count() % 2, 0, "{l}");
    }
}
