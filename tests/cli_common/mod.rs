//! Helpers shared by the tests of the `pontryagin` binary (tests/cli_*.rs): the binary, the
//! example files, a fresh output folder per test, JSON reading.
#![allow(dead_code)] // each test file uses a subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `pontryagin` binary built for these tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pontryagin"))
}

/// Runs the binary with `args`.
pub fn run<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    bin().args(args).output().expect("run the pontryagin binary")
}

/// Runs `pontryagin <name> examples/<file> --out <out> <extra...>`.
pub fn subcommand(name: &str, file: &str, out: &Path, extra: &[&str]) -> Output {
    bin().arg(name).arg(example(file)).arg("--out").arg(out).args(extra).output().expect("run the pontryagin binary")
}

/// `examples/<name>` of this crate.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}

/// A fresh (removed if present, not created) folder under the temp dir, unique per test
/// file (`suite`), test (`tag`) and process.
pub fn out_dir(suite: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pontryagin-{suite}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The JSON file at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parse {}: {e}", path.display()))
}

/// The number `v[key]`.
pub fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
