//! Ctrl-C (SIGINT), SIGTERM (what Slurm and Kubernetes send) and SIGHUP: the
//! first one only raises a flag that runs check at every step, so that they end
//! cleanly with complete files; the exit code then is 128 + the signal's number.

use std::sync::Once;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use nix::sys::signal::{SaFlags, SigAction, SigHandler, SigSet, Signal, sigaction};

/// The signals that stop a run cleanly.
const SIGNALS: [Signal; 3] = [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP];

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// The number of the first signal received, 0 before.
static RECEIVED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: nix::libc::c_int) {
    // Only atomics here: they are async-signal-safe.
    let _ = RECEIVED.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Installs the handlers (once per process) and gives the flag they raise.
pub fn interrupt_flag() -> &'static AtomicBool {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let action = SigAction::new(SigHandler::Handler(on_signal), SaFlags::SA_RESTART, SigSet::empty());
        for signal in SIGNALS {
            // SAFETY: the handler only stores into atomics. Without it the signal
            // still ends the process, only without complete files.
            let _ = unsafe { sigaction(signal, &action) };
        }
    });
    &INTERRUPTED
}

/// The first signal received (SIGINT before any).
pub fn received() -> Signal {
    Signal::try_from(RECEIVED.load(Ordering::SeqCst)).unwrap_or(Signal::SIGINT)
}
