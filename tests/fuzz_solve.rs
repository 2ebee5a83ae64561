//! Fuzz of the whole path (issue #16): small plain problems with one edit each (a number
//! replaced by a hostile value, or a hostile term added to a formula) go through the
//! parser and, where they parse, a short solve. Nothing may panic, a refusal is a rendered
//! error, and a run that says `converged` has a finite cost and finite trajectories.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pontryagin::indirect::{solve_ocp, RunStatus, SolveSettings};
use pontryagin::problem_file::{parse_problem, Problem};
use pontryagin::ScheduleChoice;
use proptest::prelude::*;

/// Quick plain problems of the zoo (each solves in well under a second unedited).
const FILES: [&str; 6] = [
    "zoo/double_integrator_min_time.toml",
    "zoo/rayleigh_bounded.toml",
    "zoo/rayleigh_mixed.toml",
    "zoo/isoperimetric_dido.toml",
    "zoo/bryson_denham_touch.toml",
    "zoo/moon_landing.toml",
];

/// Values that a careless or hostile file puts where a number goes.
const NUMBERS: [&str; 10] = ["0", "-1", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "3.7", "-0.0"];

/// Terms appended inside a formula string.
const TERMS: [&str; 9] = [" + 1/0", " + ln(0)", " + exp(1000)", "*0", " + sqrt(-1)", "^-1", " + 1e308*1e308", " - u^4", " + abs(u)"];

fn text(rel: &str) -> String {
    std::fs::read_to_string(format!("{}/examples/{rel}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Byte ranges of the numbers outside comments (a digit run with its sign, point and
/// exponent) and of the closing quotes of formula strings.
fn sites(s: &str) -> (Vec<(usize, usize)>, Vec<usize>) {
    let (mut numbers, mut quotes) = (Vec::new(), Vec::new());
    let mut offset = 0;
    for line in s.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let b = code.as_bytes();
        let mut i = 0;
        let mut open = None;
        while i < b.len() {
            if b[i] == b'"' {
                match open.take() {
                    None => open = Some(i),
                    Some(_) => quotes.push(offset + i),
                }
                i += 1;
            } else if open.is_none() && b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
                let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                let mut j = i;
                while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.' || b[j] == b'e' || ((b[j] == b'-' || b[j] == b'+') && b[j - 1] == b'e')) {
                    j += 1;
                }
                numbers.push((offset + start, offset + j));
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    (numbers, quotes)
}

fn short_settings() -> SolveSettings {
    let mut s = SolveSettings::default();
    s.bvp.max_nodes = 3000;
    s.bvp.max_refinements = 30;
    s.steps.max_steps = 40;
    s
}

fn all_finite(v: &[Vec<f64>]) -> bool {
    v.iter().flatten().all(|x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn edited_problems_never_panic_nor_converge_to_non_finite(which in 0usize..6, site in 0usize..1000, number in 0usize..10, term in 0usize..9, kind in 0usize..2) {
        let original = text(FILES[which]);
        let (numbers, quotes) = sites(&original);
        let edited = if kind == 0 && !numbers.is_empty() {
            let (a, b) = numbers[site % numbers.len()];
            format!("{}{}{}", &original[..a], NUMBERS[number], &original[b..])
        } else {
            let q = quotes[site % quotes.len()];
            format!("{}{}{}", &original[..q], TERMS[term], &original[q..])
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let ocp = match parse_problem("edited.toml", &edited) {
                Ok(Problem::Ocp(o)) => *o,
                Ok(Problem::Bvp(_)) => return Ok(()),
                Err(e) => {
                    let msg = e.to_string();
                    return if msg.starts_with("error: ") { Ok(()) } else { Err(format!("unrendered error: {msg}")) };
                }
            };
            match solve_ocp(&ocp, &short_settings(), &ScheduleChoice::ProblemDefault, None) {
                Err(e) => if e.to_string().is_empty() { Err("empty refusal".to_owned()) } else { Ok(()) },
                Ok(run) => {
                    if run.status != RunStatus::Solved {
                        return Ok(());
                    }
                    let sol = run.solution.as_ref().ok_or("solved without a solution")?;
                    let finite = sol.cost.is_finite() && sol.final_time.is_finite() && all_finite(&sol.states)
                        && all_finite(&sol.controls) && all_finite(&sol.costates) && sol.parameters.iter().all(|p| p.is_finite());
                    if finite { Ok(()) } else { Err(format!("converged with a non-finite value: J = {}", sol.cost)) }
                }
            }
        }));
        match outcome {
            Err(_) => prop_assert!(false, "panic on:\n{edited}"),
            Ok(Err(m)) => prop_assert!(false, "{m} on:\n{edited}"),
            Ok(Ok(())) => {}
        }
    }
}
