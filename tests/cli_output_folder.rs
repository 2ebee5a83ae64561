//! Output folders are transactions (issue #16): a failed run replaces the earlier run's
//! results with its own, `--out` is checked before the solve, a second run on a folder in
//! use is refused, and SIGINT stops the continuation and writes the last converged solution
//! with status `interrupted`.

mod cli_common;

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use cli_common::{bin, example, read_json, stderr};

fn out_dir(tag: &str) -> std::path::PathBuf {
    cli_common::out_dir("outfolder", tag)
}

/// Two states, converges in well under a second: writes phase.svg.
const TWO_STATES: &str = "[ocp]\nname = \"two\"\ntf = 1.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\
    v = { initial = 0.0, final = 0.0 }\n\n[controls]\nu = {}\n\n[dynamics]\nx = \"v\"\nv = \"u\"\n\n\
    [cost]\nrunning = \"u^2\"\n";

/// One state whose dynamics are NaN for every c: the first step of the schedule fails, so
/// the run has no solution at all.
const NEVER: &str = "[ocp]\nname = \"never\"\ntf = 1.0\n\n[states]\nx = { initial = 0.0, final = 1.0 }\n\n\
    [controls]\nu = {}\n\n[dynamics]\nx = \"u + sqrt(-1 - c - x^2)\"\n\n[cost]\nrunning = \"u^2\"\n\n\
    [homotopy.schedules]\nauto = [ { parameter = \"c\", from = 0.0, to = 1.0 } ]\n";

fn solve(file: &Path, out: &Path) -> std::process::Output {
    bin().args(["solve", "--quiet", "--out"]).arg(out).arg(file).output().unwrap()
}

#[test]
fn a_failed_run_replaces_the_earlier_results() {
    let dir = out_dir("replace");
    std::fs::create_dir_all(&dir).unwrap();
    let (two, never, out) = (dir.join("two.toml"), dir.join("never.toml"), dir.join("out"));
    std::fs::write(&two, TWO_STATES).unwrap();
    std::fs::write(&never, NEVER).unwrap();
    assert!(solve(&two, &out).status.success());
    assert_eq!(read_json(&out.join("summary.json"))["status"], "converged");
    assert!(out.join("phase.svg").exists() && out.join("solution.csv").exists());
    let failed = solve(&never, &out);
    assert!(!failed.status.success());
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["problem"], "never");
    assert_eq!(s["status"], "failed");
    assert!(s["message"].as_str().unwrap().contains("non_finite"), "{s}");
    for stale in ["phase.svg", "solution.csv", "states.svg"] {
        assert!(!out.join(stale).exists(), "{stale} of the earlier run survived");
    }
    assert!(stderr(&failed).contains("summary.json"), "{}", stderr(&failed));
    // Nothing but the folder and its lock is left next to it.
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.contains(".tmp-") && !n.contains(".old-")), "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_out_that_is_a_file_is_refused_before_the_solve() {
    let dir = out_dir("file");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("taken");
    std::fs::write(&out, "not a folder").unwrap();
    // The constrained two-link problem takes tens of seconds; the refusal comes first.
    let start = Instant::now();
    let r = solve(&example("two_link_tocp_constrained.toml"), &out);
    assert!(!r.status.success());
    assert!(stderr(&r).contains("is a file"), "{}", stderr(&r));
    assert!(start.elapsed() < Duration::from_secs(5), "refused only after {:?}", start.elapsed());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "not a folder");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A long solve holds its folder: a second run there is refused; SIGINT then stops the
/// first, which writes its last converged step with status `interrupted` and exit 130.
#[test]
fn a_busy_folder_is_refused_and_sigint_keeps_the_last_solution() {
    let dir = out_dir("sigint");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    let first = bin()
        .args(["solve", "--quiet", "--out"])
        .arg(&out)
        .arg(example("two_link_tocp_constrained.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Time for the first continuation steps (c = 0 converges in well under a second).
    std::thread::sleep(Duration::from_secs(4));
    std::fs::write(dir.join("two.toml"), TWO_STATES).unwrap();
    let second = solve(&dir.join("two.toml"), &out);
    assert!(!second.status.success());
    assert!(stderr(&second).contains("another pontryagin run"), "{}", stderr(&second));
    let kill = std::process::Command::new("kill").arg("-INT").arg(first.id().to_string()).status().unwrap();
    assert!(kill.success());
    let r = first.wait_with_output().unwrap();
    assert_eq!(r.status.code(), Some(130), "{}", stderr(&r));
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert_eq!(s["problem"], "two_link_tocp_constrained");
    assert!(s["homotopy_steps"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["cost"].as_f64().unwrap().is_finite());
    assert!(out.join("solution.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
