//! SIGINT, SIGTERM and SIGHUP, caught from the first moment of a run: a command that can
//! stop cleanly (a mission writes its partial report, a bench the episodes it finished)
//! claims the stop flag before it loads anything, so a signal during loading is not lost;
//! for a command that has not claimed it, a signal ends the process at once with the
//! shell's status (128 + the signal), as if no handler were installed.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Set once a signal came.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// Whether the running command stops on [`stop_flag`] by itself.
static CLAIMED: AtomicBool = AtomicBool::new(false);

fn flag() -> &'static Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// Starts the thread that waits for the signals (once, before the command runs).
pub(crate) fn install() {
    let stop = Arc::clone(flag());
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            else {
                return;
            };
            runtime.block_on(async {
                use tokio::signal::unix::{signal, SignalKind};
                let (Ok(mut int), Ok(mut term), Ok(mut hup)) = (
                    signal(SignalKind::interrupt()),
                    signal(SignalKind::terminate()),
                    signal(SignalKind::hangup()),
                ) else {
                    return;
                };
                let mut seen = 0;
                loop {
                    let signo = tokio::select! {
                        _ = int.recv() => libc::SIGINT,
                        _ = term.recv() => libc::SIGTERM,
                        _ = hup.recv() => libc::SIGHUP,
                    };
                    seen += 1;
                    // Unclaimed, or asked twice: end now, as without a handler.
                    if !CLAIMED.load(Ordering::SeqCst) || seen > 1 {
                        std::process::exit(128 + signo);
                    }
                    tracing::warn!("stopping (signal {signo}); a second one ends the run at once");
                    stop.store(true, Ordering::SeqCst);
                }
            });
        });
    if let Err(e) = spawned {
        tracing::warn!("no signal handler ({e}): a signal will end the run without a summary");
    }
}

/// The flag set on SIGINT, SIGTERM or SIGHUP, claimed by a command that stops on it
/// cleanly (and already set if a signal came before the claim).
pub(crate) fn stop_flag() -> Arc<AtomicBool> {
    CLAIMED.store(true, Ordering::SeqCst);
    Arc::clone(flag())
}
