//! Everything signnav prints on stdout goes through here, so a write that fails (a full
//! disk, `> /dev/full`, a closed stdout, `>&-`) ends the run with exit 1 and one line
//! instead of a panic in `println!` (exit 101) or a report silently lost.
//!
//! Why a closed stdout needs its own check: before `main`, Rust's runtime reopens a
//! closed fd 1 onto /dev/null, so a report written to a closed stdout would vanish with
//! exit 0. A constructor that runs before the runtime's start (an `.init_array` entry, as
//! the `ctor` crate makes) records whether fd 1 was open when the process began. A broken
//! pipe (`signnav ... | head`) still ends the process quietly through SIGPIPE, as other
//! command-line tools do (see `main.rs`).

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether fd 1 was closed when the process started (before the runtime reopened it).
static CLOSED_AT_START: AtomicBool = AtomicBool::new(false);

#[cfg(target_os = "linux")]
#[used]
#[link_section = ".init_array"]
static RECORD_STDOUT_AT_START: extern "C" fn() = record_stdout_at_start;

#[cfg(target_os = "linux")]
extern "C" fn record_stdout_at_start() {
    // SAFETY: F_GETFD only reads the descriptor's flags; no memory is passed, and an
    // atomic store needs no initialised runtime.
    let closed = unsafe { libc::fcntl(libc::STDOUT_FILENO, libc::F_GETFD) } == -1;
    CLOSED_AT_START.store(closed, Ordering::Relaxed);
}

/// A write to stdout that failed.
#[derive(Debug, thiserror::Error)]
#[error("writing to stdout: {0}")]
pub struct StdoutError(String);

/// Whether fd 1 is open (false under `>&-`).
pub(crate) fn is_open() -> bool {
    if CLOSED_AT_START.load(Ordering::Relaxed) {
        return false;
    }
    #[cfg(unix)]
    {
        // SAFETY: F_GETFD only reads the descriptor's flags; no memory is passed.
        unsafe { libc::fcntl(libc::STDOUT_FILENO, libc::F_GETFD) != -1 }
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// Writes `text` to stdout and flushes it, or says why it could not.
pub(crate) fn write_str(text: &str) -> Result<(), StdoutError> {
    if !is_open() {
        return Err(StdoutError("stdout is closed".into()));
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| StdoutError(e.to_string()))
}

/// `println!` that returns a [`StdoutError`] instead of panicking: `outln!("{x}")?`.
macro_rules! outln {
    () => {
        $crate::cli::stdout::write_str("\n")
    };
    ($($arg:tt)*) => {
        $crate::cli::stdout::write_str(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` that returns a [`StdoutError`] instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::stdout::write_str(&format!($($arg)*))
    };
}

pub(crate) use {out, outln};

#[cfg(test)]
mod tests {
    #[test]
    fn the_test_harness_has_an_open_stdout() {
        assert!(super::is_open());
    }
}
