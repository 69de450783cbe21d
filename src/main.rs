//! The `signnav` command line: parse arguments, set up logging, call the library, and
//! map errors to exit codes (0 success, 1 ran and failed, 2 bad input).

use std::process::ExitCode;

fn main() -> ExitCode {
    signnav::cli::main()
}
