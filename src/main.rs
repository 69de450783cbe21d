//! The `signnav` command line: parse arguments, set up logging, call the library, and
//! map errors to exit codes (0 success, 1 ran and failed, 2 bad input).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`signnav ... | head`) as command-line tools do,
    // instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    cli::main()
}
