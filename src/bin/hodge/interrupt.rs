//! SIGINT and SIGTERM: one process-wide flag, and a stop within a second that leaves no
//! temporary file.
//!
//! [`install`] runs first in `main`, before any other thread exists. On Linux it blocks both
//! signals in the main thread (every thread started later, rayon's included, inherits the mask)
//! and starts one thread that waits for them with `sigwait`, so nothing runs in signal-handler
//! context. When a signal comes the thread sets the flag ([`requested`]), gives the command
//! [`set_grace`] to finish on its own (a command that polls the flag, as `smooth` does between
//! steps, writes what it has and calls [`exit`]), and then ends the process itself: it deletes
//! every listed temporary file and staging folder ([`hodge::io::atomic::remove_temporaries`],
//! which also stops any further rename) and exits with 128 + the signal (130 for SIGINT, 143
//! for SIGTERM). Files already renamed into place (smooth's frames, the lines of its log, a
//! finished export) stay. A signal that was ignored when hodge started (SIGINT for a job
//! started in the background by a shell) stays ignored.
//!
//! Elsewhere the `ctrlc` crate (with its `termination` feature) sets the flag and ends the
//! process the same way, with 130 for both signals.

use std::sync::atomic::{AtomicI32, AtomicU64, Ordering};
use std::time::Duration;

/// The signal received (0: none yet).
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// How long the command may take to finish on its own after a signal, in milliseconds.
static GRACE_MS: AtomicU64 = AtomicU64::new(0);

/// Whether SIGINT or SIGTERM has been received.
pub fn requested() -> bool {
    SIGNAL.load(Ordering::SeqCst) != 0
}

/// Give the command up to `grace` after a signal to stop on its own (it polls [`requested`]
/// and calls [`exit`]) before the process is ended for it. The default is none.
pub fn set_grace(grace: Duration) {
    GRACE_MS.store(grace.as_millis() as u64, Ordering::SeqCst);
}

/// The exit status for the signal received: 128 + its number.
pub fn exit_code() -> i32 {
    128 + SIGNAL.load(Ordering::SeqCst).max(2)
}

fn signal_name() -> &'static str {
    match SIGNAL.load(Ordering::SeqCst) {
        15 => "SIGTERM",
        _ => "SIGINT",
    }
}

/// End the process after a signal: delete the listed temporary paths, say so, exit 128 + the
/// signal.
pub fn exit() -> ! {
    hodge::io::atomic::remove_temporaries();
    eprintln!("hodge: interrupted by {}", signal_name());
    std::process::exit(exit_code())
}

fn on_signal(sig: i32) -> ! {
    SIGNAL.store(sig, Ordering::SeqCst);
    let grace = GRACE_MS.load(Ordering::SeqCst);
    if grace > 0 {
        std::thread::sleep(Duration::from_millis(grace));
    }
    exit()
}

/// Install the handling of SIGINT and SIGTERM. Call it first in `main`, before any thread is
/// started.
#[cfg(target_os = "linux")]
pub fn install() {
    // SAFETY: plain libc calls on a local, initialised signal set; the dispositions are only
    // queried (a null new action).
    let set = unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for sig in [libc::SIGINT, libc::SIGTERM] {
            let mut old: libc::sigaction = std::mem::zeroed();
            libc::sigaction(sig, std::ptr::null(), &mut old);
            if old.sa_sigaction != libc::SIG_IGN {
                libc::sigaddset(&mut set, sig);
            }
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        set
    };
    let _ = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            let mut sig: libc::c_int = 0;
            loop {
                // SAFETY: `set` is an initialised signal set and `sig` a valid output.
                if unsafe { libc::sigwait(&set, &mut sig) } == 0 {
                    on_signal(sig);
                }
            }
        });
}

/// Install the handling of SIGINT and SIGTERM (through `ctrlc`, exit status 130).
#[cfg(not(target_os = "linux"))]
pub fn install() {
    let _ = ctrlc::set_handler(|| on_signal(2));
}

/// Die quietly of SIGPIPE when stdout is closed early (`hodge info big.obj | head -3`), as
/// `cat` does, instead of the Rust runtime's default of ignoring it, which makes `println!`
/// panic with "failed printing to stdout". Files are written to temporary names and renamed
/// into place, so the early end leaves no half-written output (at most a temporary file, as
/// after kill -9).
pub fn default_sigpipe() {
    #[cfg(target_os = "linux")]
    // SAFETY: setting a signal's disposition to its default at the start of main, before
    // any other thread exists, races with nothing.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
