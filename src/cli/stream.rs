//! Writes to stdout and stderr that report failure instead of panicking (`println!`
//! panics on a closed pipe or a full disk): `check FILE | head -1`, `> /dev/full` and
//! `2> /dev/full` end the command with a clean exit status ([`exit_code`]).

use std::fmt;
use std::io::{self, Write};
use std::process::ExitCode;

/// Exit status after a write to stdout/stderr failed for another reason than a closed
/// pipe (BSD `sysexits.h` `EX_IOERR`).
pub const EXIT_IO_ERROR: u8 = 74;
/// Exit status when stdout was closed by its reader (128 + SIGPIPE, as a process killed by
/// the signal reports it).
pub const EXIT_BROKEN_PIPE: u8 = 141;

/// A write to stdout or stderr failed.
#[derive(Debug)]
pub struct StreamError {
    /// `stdout` or `stderr`.
    pub stream: &'static str,
    /// The OS error.
    pub source: io::Error,
}

impl fmt::Display for StreamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write to {}", self.stream)
    }
}

impl std::error::Error for StreamError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

fn write_to(mut w: impl Write, stream: &'static str, args: fmt::Arguments<'_>) -> Result<(), StreamError> {
    w.write_fmt(args).and_then(|()| w.flush()).map_err(|source| StreamError { stream, source })
}

/// Writes `args` to stdout.
///
/// # Errors
/// [`StreamError`].
pub fn out(args: fmt::Arguments<'_>) -> Result<(), StreamError> {
    write_to(io::stdout().lock(), "stdout", args)
}

/// Writes `args` to stderr.
///
/// # Errors
/// [`StreamError`].
pub fn err(args: fmt::Arguments<'_>) -> Result<(), StreamError> {
    write_to(io::stderr().lock(), "stderr", args)
}

/// `println!` to stdout through [`out`]; evaluates to `Result<(), StreamError>`.
macro_rules! outln {
    ($($arg:tt)*) => { $crate::cli::stream::out(format_args!("{}\n", format_args!($($arg)*))) };
}
/// `eprintln!` through [`err`]; evaluates to `Result<(), StreamError>`.
macro_rules! errln {
    ($($arg:tt)*) => { $crate::cli::stream::err(format_args!("{}\n", format_args!($($arg)*))) };
}
pub(crate) use {errln, outln};

/// The exit status of a command that failed with `e`, after reporting it on stderr (if
/// stderr can still be written): a closed stdout ends quietly.
pub fn exit_code(e: &anyhow::Error) -> ExitCode {
    match e.chain().find_map(|c| c.downcast_ref::<StreamError>()) {
        Some(s) if s.stream == "stdout" && s.source.kind() == io::ErrorKind::BrokenPipe => ExitCode::from(EXIT_BROKEN_PIPE),
        Some(_) => {
            let _ = err(format_args!("error: {e:#}\n"));
            ExitCode::from(EXIT_IO_ERROR)
        }
        None => {
            let _ = err(format_args!("{e:#}\n"));
            ExitCode::FAILURE
        }
    }
}
