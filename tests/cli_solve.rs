//! `pontryagin solve`: the examples from a zero guess with automatic steps (costs against
//! bench/reference/direct_reference.json), the output folder, --json/--quiet, and a
//! continuation that cannot reach c = 1.

use std::path::{Path, PathBuf};
use std::process::Command;

/// direct_reference.json "one_link_fda".best_cost (the same FDA problem, dt = 0.001).
const ONE_LINK_FDA: f64 = 2.1212368823308;
/// direct_reference.json "one_link".best_cost (x2 <= 0.4 exactly): the FDA's own offset.
const ONE_LINK_TRUE: f64 = 2.1212365605905;
/// direct_reference.json "van_der_pol_fda".best_cost.
const VDP_FDA: f64 = 2.9538783579200;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pontryagin"))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pontryagin-cli-solve-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn one_link_from_zero_guess() {
    let dir = out_dir("one-link");
    let out =
        bin().args(["solve", "--quiet", "--json", "--out"]).arg(&dir).arg(example("one_link.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = summary(&dir);
    assert_eq!(printed, s);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - ONE_LINK_FDA).abs() <= 1e-5, "J = {cost}");
    // The FDA (dt = 0.001) optimum lies above the true constrained optimum by ~3.2e-7.
    assert!(cost - ONE_LINK_TRUE > 0.0 && cost - ONE_LINK_TRUE < 1e-5, "gap {}", cost - ONE_LINK_TRUE);
    assert_eq!(f(&s, "final_time"), 2.0);
    assert!(s["parameters"].as_object().unwrap().is_empty());
    let speed = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "speed").unwrap();
    assert!(f(speed, "max_value") <= 1e-6, "max(x2) - 0.4 = {}", speed["max_value"]);
    assert!(f(&s, "max_violation") <= 1e-6);
    // One active arc of x2 <= 0.4, around t in [0.21, 0.73] (paper Fig. 4).
    let arcs = speed["active_arcs"].as_array().unwrap();
    assert_eq!(arcs.len(), 1, "{arcs:?}");
    assert!((arcs[0][0].as_f64().unwrap() - 0.21).abs() < 0.02, "{arcs:?}");
    assert!((arcs[0][1].as_f64().unwrap() - 0.73).abs() < 0.02, "{arcs:?}");
    assert_eq!(f(&s, "c"), 1.0);
    let steps = s["homotopy_steps"].as_u64().unwrap() as usize;
    assert!((2..=12).contains(&steps), "{steps} steps");
    let nodes = s["mesh_nodes"].as_u64().unwrap() as usize;
    assert!((100..2000).contains(&nodes), "{nodes} nodes");
    assert!(f(&s, "wall_time_s") > 0.0);
    assert!(s.get("message").is_none());
    // Files: solution.csv columns and rows, one CSV per converged step, the plots.
    let csv = std::fs::read_to_string(dir.join("solution.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,x1,x2,u,lambda_x1,lambda_x2,mu["), "{header}");
    assert!(header.ends_with(",H"), "{header}");
    assert_eq!(csv.lines().count(), nodes + 1);
    let step_files = std::fs::read_dir(dir.join("homotopy"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("step_"))
        .count();
    assert_eq!(step_files, steps);
    for p in ["states.svg", "controls.svg", "costates.svg", "phase.svg"] {
        let svg = std::fs::read_to_string(dir.join(p)).unwrap();
        assert!(svg.contains("<svg"), "{p}");
        if p != "costates.svg" {
            assert!(svg.contains("rgb(200,200,200)") || svg.contains("#C8C8C8"), "{p}: no grey intermediates");
        }
    }
    assert!(std::fs::read_to_string(dir.join("states.svg")).unwrap().contains("x2 &lt;= 0.4"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn van_der_pol_from_zero_guess_c_then_dt() {
    let dir = out_dir("vdp");
    let out = bin().args(["solve", "--quiet", "--out"]).arg(&dir).arg(example("van_der_pol.toml")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty() && out.stderr.is_empty(), "--quiet printed something");
    let s = summary(&dir);
    assert_eq!(s["status"], "converged");
    let cost = f(&s, "cost");
    assert!((cost - VDP_FDA).abs() <= 1e-5, "J = {cost}");
    let floor = s["constraints"].as_array().unwrap().iter().find(|c| c["name"] == "floor").unwrap();
    assert!(f(floor, "max_value") <= 1e-6);
    assert!(std::fs::read_to_string(dir.join("phase.svg")).unwrap().contains("x1 &gt;= -0.4"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Minimum effort double integrator whose dynamics are NaN beyond c = 0.55 (sqrt of a
/// negative number): the continuation cannot reach c = 1.
const UNREACHABLE: &str = r#"
[ocp]
name = "unreachable"
t0 = 0.0
tf = 1.0

[states]
x = { initial = 0.0, final = 1.0 }
v = { initial = 0.0, final = 0.0 }

[controls]
u = {}

[dynamics]
x = "v"
v = "u + sqrt(0.55 - c) - sqrt(0.55)"

[cost]
running = "0.5*u^2"

[homotopy.schedules]
auto = [ { parameter = "c", from = 0.0, to = 1.0 } ]
"#;

#[test]
fn continuation_that_cannot_reach_one_reports_the_last_converged_step() {
    let dir = out_dir("unreachable");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("unreachable.toml");
    std::fs::write(&file, UNREACHABLE).unwrap();
    let out = bin().args(["solve", "--json", "--out"]).arg(dir.join("out")).arg(&file).output().unwrap();
    assert!(!out.status.success());
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s, summary(&dir.join("out")));
    assert_eq!(s["status"], "step_below_minimum");
    let reached = s["reached"]["value"].as_f64().unwrap();
    assert!(reached <= 0.55 && reached > 0.55 - 1e-3, "reached c = {reached}");
    assert_eq!(f(&s, "c"), reached);
    assert_eq!(s["reached"]["parameter"], "c");
    assert_eq!(s["reached"]["bvp_status"], "non_finite");
    let message = s["message"].as_str().unwrap();
    assert!(message.contains("minimum") && message.contains("non_finite"), "{message}");
    // The reported solution is the one at `reached`: x'' = u + sqrt(0.55 - c) - sqrt(0.55)
    // with minimum effort, rest to rest over x = 1: J = 6 + d^2/2, d = sqrt(0.55 - c) - sqrt(0.55)
    // (a constant force is absorbed by u = u0 - d with u0 = 6 - 12t, and int (u0 - d)^2/2 dt).
    let d = (0.55 - reached).sqrt() - 0.55f64.sqrt();
    let expected = 6.0 + 0.5 * d * d;
    assert!((f(&s, "cost") - expected).abs() < 1e-6, "J = {} vs {expected}", s["cost"]);
    let steps = s["homotopy_steps"].as_u64().unwrap() as usize;
    assert!(s["homotopy_attempts"].as_u64().unwrap() as usize > steps);
    let step_files = std::fs::read_dir(dir.join("out").join("homotopy")).unwrap().count();
    assert_eq!(step_files, steps + 1, "step files + steps.csv");
    assert!(dir.join("out").join("solution.csv").exists() && dir.join("out").join("states.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_schedule_is_a_clear_error() {
    let out = bin()
        .args(["solve", "--schedule", "nope", "--out"])
        .arg(out_dir("nope"))
        .arg(example("one_link.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no homotopy schedule named `nope`") && err.contains("auto, paper"), "{err}");
}
