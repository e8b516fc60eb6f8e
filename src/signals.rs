//! SIGINT and SIGTERM during a run: the handler only records the signal; the run loop
//! sees it at the end of its step ([`requested`]), writes a checkpoint when its engines can,
//! stops both engines, writes `summary.json` with `"status": "interrupted"` and exits with
//! 128 + the signal number (130 for SIGINT, 143 for SIGTERM), as a shell reports a process
//! killed by it. Blocking waits for a child's frame give up at once ([`waits_give_up`]) in a
//! run that cannot checkpoint, so an interrupt never waits for a stalled child's deadline;
//! a run that can lets the step under way finish on the first signal (its checkpoint needs
//! the end of a step) and gives up at once on the second.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU32, Ordering};

use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};

/// The signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);
/// How many signals have arrived.
static COUNT: AtomicU32 = AtomicU32::new(0);
/// The run finishes its step on the first signal (it checkpoints).
static FINISH_STEP: AtomicBool = AtomicBool::new(false);

extern "C" fn record(signal: nix::libc::c_int) {
    // Async-signal-safe: atomic stores.
    RECEIVED.store(signal, Ordering::SeqCst);
    COUNT.fetch_add(1, Ordering::SeqCst);
}

/// Whether the run finishes the step under way on the first signal (a run that writes a
/// checkpoint then) or gives up its waits at once.
pub fn finish_step_on_first_signal(on: bool) {
    FINISH_STEP.store(on, Ordering::SeqCst);
}

/// Whether a wait for a child's frame gives up now: a signal is pending and the run does
/// not finish its step ([`finish_step_on_first_signal`]), or a second signal has come.
pub fn waits_give_up() -> bool {
    requested().is_some()
        && (!FINISH_STEP.load(Ordering::SeqCst) || COUNT.load(Ordering::SeqCst) >= 2)
}

/// Route SIGINT and SIGTERM to the recorder (for the rest of the process).
pub fn install() -> nix::Result<()> {
    let action = SigAction::new(
        SigHandler::Handler(record),
        SaFlags::empty(),
        SigSet::empty(),
    );
    for s in [Signal::SIGINT, Signal::SIGTERM] {
        // SAFETY: the handler does one atomic store, which is async-signal-safe.
        unsafe { sigaction(s, &action) }?;
    }
    Ok(())
}

/// The interrupting signal, once one has arrived.
pub fn requested() -> Option<Signal> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Signal::try_from(s).ok(),
    }
}

/// Take the pending signal (none is pending afterwards): the run writes its last
/// checkpoint, whose exchanges with the engines must not give up at once, then puts it
/// back with [`raise`].
pub fn take() -> Option<Signal> {
    match RECEIVED.swap(0, Ordering::SeqCst) {
        0 => None,
        s => Signal::try_from(s).ok(),
    }
}

/// Record `signal` as received (after [`take`]), unless another has arrived since.
pub fn raise(signal: Signal) {
    let _ = RECEIVED.compare_exchange(0, signal as i32, Ordering::SeqCst, Ordering::SeqCst);
}

/// The exit code of a run ended by `signal`: 128 + its number.
pub fn exit_code(signal: Signal) -> i32 {
    128 + signal as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_follow_the_shell_convention() {
        assert_eq!(exit_code(Signal::SIGINT), 130);
        assert_eq!(exit_code(Signal::SIGTERM), 143);
    }
}
