//! Stopping a run promptly on SIGINT or SIGTERM, without leaving anything half-written.
//!
//! The binary calls [`install`] once; the long loops (the step loop, the frame loop, the GIF
//! encoder, sweep cases) call [`check`], which turns a pending signal into
//! [`Error::Interrupted`]. The error unwinds like any other failure: staged output directories
//! are removed on drop and an earlier output is left as it was. A second signal while the first
//! is being handled exits at once (exit status 128 + signal), for a user who insists.
//!
//! Without [`install`] (a program using the library, the test suite) no handler is registered and
//! [`check`] never fails. Signals are process-wide by nature, so the pending signal is one atomic
//! per process: the only global state in jetflex.

use std::sync::atomic::{AtomicI32, Ordering};

use crate::error::{Error, Result};

/// The first signal received, 0 while none.
static PENDING: AtomicI32 = AtomicI32::new(0);

/// Registers the handlers for SIGINT and SIGTERM (and ignores SIGXFSZ, so that exceeding a
/// file-size limit is a write error jetflex reports and cleans up after, not a silent death).
pub fn install() -> Result<()> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        for sig in [SIGINT, SIGTERM] {
            // SAFETY: the handler only does async-signal-safe work: atomic operations and
            // `_exit` (signal_hook's `low_level::exit`).
            let registered = unsafe {
                signal_hook::low_level::register(sig, move || {
                    if PENDING
                        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                        .is_err()
                    {
                        signal_hook::low_level::exit(128 + sig);
                    }
                })
            };
            registered.map_err(|source| Error::Io {
                path: "signal handler".into(),
                action: "cannot install the SIGINT/SIGTERM handler",
                source,
            })?;
        }
        // SAFETY: setting a signal's disposition to "ignore" is always sound.
        unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) };
    }
    Ok(())
}

/// Stops the runs in progress as if `signal` had arrived: their next [`check`] fails. For a
/// program that embeds jetflex and handles signals itself (the Python package turns Ctrl-C into
/// this, then raises `KeyboardInterrupt`); it does not exit on a second call.
pub fn request(signal: i32) {
    let _ = PENDING.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
}

/// Forgets a signal once it has been handled, so that the next run starts afresh (the
/// embedder's side of [`request`]; the binary never calls it, it exits).
pub fn clear() {
    PENDING.store(0, Ordering::SeqCst);
}

/// Fails with [`Error::Interrupted`] once a signal has arrived.
pub fn check() -> Result<()> {
    match PENDING.load(Ordering::Relaxed) {
        0 => Ok(()),
        signal => Err(Error::Interrupted { signal }),
    }
}

/// The exit status for a run stopped by `signal`: 128 + the signal number (130 for SIGINT, 143
/// for SIGTERM), as shells report it.
pub fn exit_status(signal: i32) -> u8 {
    u8::try_from(128 + signal).unwrap_or(1)
}

/// `SIGINT`, `SIGTERM`, or `signal N`.
pub fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_status_is_the_shells() {
        assert_eq!(exit_status(2), 130);
        assert_eq!(exit_status(15), 143);
        assert_eq!(signal_name(15), "SIGTERM");
        assert!(check().is_ok(), "nothing pending without a signal");
    }
}
