//! SIGINT and SIGTERM become a request to stop, read by the process's own loop (the launcher's
//! supervision, the autopilot's serve loop, which closes its logs first).

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal that asked the launcher to stop, 0 while none has.
static REQUESTED: AtomicI32 = AtomicI32::new(0);

/// Only an atomic store: the one thing a signal handler may safely do here.
extern "C" fn on_signal(signal: libc::c_int) {
    REQUESTED.store(signal, Ordering::SeqCst);
}

/// Route SIGINT and SIGTERM to the stop request (the children get the default handling back
/// at exec, so Ctrl-C still stops them directly too).
pub fn install() -> std::io::Result<()> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value, and the
        // handler only stores to an atomic.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Set by SIGUSR1: a measurement window starts (the plant forgets the frame lags so far).
static WINDOW: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_window(_: libc::c_int) {
    WINDOW.store(1, Ordering::SeqCst);
}

/// Route SIGUSR1 to [`window_started`] (`quadsitl bench --swarm` sends it to the plants
/// when its measurement begins).
pub fn install_window() -> std::io::Result<()> {
    // SAFETY: as in `install`.
    let rc = unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_window as extern "C" fn(libc::c_int) as libc::sighandler_t;
        action.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut action.sa_mask);
        libc::sigaction(libc::SIGUSR1, &action, std::ptr::null_mut())
    };
    if rc != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// Whether SIGUSR1 came since the last call.
pub fn window_started() -> bool {
    WINDOW.swap(0, Ordering::SeqCst) != 0
}

/// The signal that asked to stop, if one has.
pub fn requested() -> Option<libc::c_int> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}
