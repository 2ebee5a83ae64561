//! IPOPT must print nothing to stdout (print_level 0 and `sb = yes` for the banner).
//! A single test in its own binary: it redirects file descriptor 1 while IPOPT runs, and
//! no other test may print meanwhile.
#![cfg(all(feature = "ipopt", unix))]

use std::ffi::{c_int, c_void};
use std::io::{Read, Seek, SeekFrom};
use std::os::fd::AsRawFd;

use pontryagin::test_models::Hs071;
use pontryagin::direct::{solve_nlp, NlpSettings, NlpStatus};

extern "C" {
    fn dup(fd: c_int) -> c_int;
    fn dup2(old: c_int, new: c_int) -> c_int;
    fn close(fd: c_int) -> c_int;
    /// `fflush(NULL)` flushes every C stdio stream (IPOPT writes through printf).
    fn fflush(stream: *mut c_void) -> c_int;
}

const STDOUT: c_int = 1;

/// Runs `f` with fd 1 redirected to a temporary file and returns what was written.
fn capture_stdout(f: impl FnOnce()) -> String {
    let path = std::env::temp_dir().join(format!("pontryagin-ipopt-quiet-{}.txt", std::process::id()));
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(true)
        .read(true)
        .write(true)
        .open(&path)
        .unwrap();
    // SAFETY: plain POSIX calls on valid descriptors.
    let saved = unsafe { dup(STDOUT) };
    assert!(saved >= 0);
    unsafe {
        fflush(std::ptr::null_mut());
        assert!(dup2(file.as_raw_fd(), STDOUT) >= 0);
    }
    f();
    unsafe {
        fflush(std::ptr::null_mut());
        dup2(saved, STDOUT);
        close(saved);
    }
    let mut out = String::new();
    file.seek(SeekFrom::Start(0)).unwrap();
    file.read_to_string(&mut out).unwrap();
    let _ = std::fs::remove_file(&path);
    out
}

#[test]
fn ipopt_prints_nothing_by_default_and_capture_works() {
    let mut status = None;
    let quiet = capture_stdout(|| status = Some(solve_nlp(&Hs071, &NlpSettings::default()).unwrap().status));
    assert_eq!(status, Some(NlpStatus::Solved));
    assert_eq!(quiet, "", "IPOPT printed to stdout");
    // The capture itself works: with print_level 5 IPOPT writes its iteration log.
    let settings = NlpSettings { print_level: 5, ..NlpSettings::default() };
    let loud = capture_stdout(|| {
        let _ = solve_nlp(&Hs071, &settings).unwrap();
    });
    assert!(loud.contains("iter"), "expected an iteration log, got {loud:?}");
    assert!(!loud.contains("This program contains Ipopt"), "banner not suppressed");
}
