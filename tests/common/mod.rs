//! What the integration tests that run the `signnav` binary share: a runner bounded in
//! wall time whose pipes are drained as the child writes (so a chatty command cannot
//! block), with its stdout sent where the test says.

#![allow(dead_code)] // each test binary uses its own part

use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where the child's stdout goes.
#[derive(Clone, Copy, Debug)]
pub enum Stdout {
    Piped,
    /// `> /dev/full`: every write fails with ENOSPC.
    Full,
    /// `>&-`: fd 1 closed before signnav starts.
    Closed,
}

/// Runs signnav from the repository root with its stdout sent to `stdout`, killed
/// (and the test failed) after 120 s.
pub fn signnav_to(stdout: Stdout, args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_signnav"));
    cmd.args(args)
        .current_dir(root())
        .env("SIGNNAV_MODELS", root().join(".cache/models"))
        .stderr(Stdio::piped());
    match stdout {
        Stdout::Piped => {
            cmd.stdout(Stdio::piped());
        }
        Stdout::Full => {
            cmd.stdout(std::fs::File::create("/dev/full").expect("open /dev/full"));
        }
        Stdout::Closed => {
            cmd.stdout(Stdio::null());
            // SAFETY: close(2) between fork and exec touches no memory of the parent.
            unsafe {
                cmd.pre_exec(|| {
                    libc::close(1);
                    Ok(())
                });
            }
        }
    }
    let mut child = cmd.spawn().expect("run signnav");
    // Drained as it comes: a command that prints more than a pipe holds must not block.
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return Output {
                status,
                stdout: out.join().expect("stdout"),
                stderr: err.join().expect("stderr"),
            };
        }
        if started.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("signnav {args:?} did not end within 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs signnav with its stdout piped.
pub fn signnav(args: &[&str]) -> Output {
    signnav_to(Stdout::Piped, args)
}
