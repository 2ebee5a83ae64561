//! A closed or full stdout/stderr ends a command with a clean exit status, never a panic
//! (exit 101) (issue #16).

mod cli_common;

use std::fs::OpenOptions;
use std::process::Stdio;

use cli_common::{bin, example};

/// Exit status after a failed write that is not a closed pipe (`EX_IOERR`).
const EXIT_IO_ERROR: i32 = 74;

fn dev_full() -> std::fs::File {
    OpenOptions::new().write(true).open("/dev/full").expect("/dev/full")
}

#[test]
fn a_full_stdout_is_an_io_error_with_a_message() {
    for args in [&["check"][..], &["derive"][..], &["derive", "--latex"][..]] {
        let out = bin()
            .args(args)
            .arg(example("one_link.toml"))
            .stdout(dev_full())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(EXIT_IO_ERROR), "{args:?}: {err}");
        assert!(err.contains("cannot write to stdout: No space left on device"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_full_stderr_does_not_panic() {
    // A file that does not parse: the diagnostics go to stderr, which is full.
    let dir = cli_common::out_dir("streams", "stderr");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[ocp]\nname = 1\n").unwrap();
    let out = bin().arg("check").arg(&bad).stderr(dev_full()).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    // A failed solve reports on stderr too.
    let out = bin().args(["solve", "--quiet", "--out"]).arg(dir.join("out")).arg(&bad).stderr(dev_full()).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let mut child = bin()
        .arg("derive")
        .arg(example("two_link_tocp.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before the output is written
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // 141 = 128 + SIGPIPE when the write came after the close, 0 when it came first.
    assert!(matches!(out.status.code(), Some(0 | 141)), "{:?}: {err}", out.status);
    assert!(err.is_empty(), "{err}");
}
