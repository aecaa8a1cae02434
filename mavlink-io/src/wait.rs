//! How long a socket read may block, changed only when the caller asks for something new.

use std::io;
use std::net::TcpStream;
use std::time::Duration;

/// The blocking calls of a std socket (only TCP streams switch modes; UDP links pass
/// `MSG_DONTWAIT` per call instead).
pub(crate) trait Blocking {
    /// `set_nonblocking` of the socket.
    fn nonblocking(&self, on: bool) -> io::Result<()>;
    /// `set_read_timeout` of the socket.
    fn read_timeout(&self, timeout: Option<Duration>) -> io::Result<()>;
}

impl Blocking for TcpStream {
    fn nonblocking(&self, on: bool) -> io::Result<()> {
        self.set_nonblocking(on)
    }
    fn read_timeout(&self, timeout: Option<Duration>) -> io::Result<()> {
        self.set_read_timeout(timeout)
    }
}

/// The socket's current blocking setup, cached so a steady poll loop makes no extra syscalls.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct WaitState {
    nonblocking: Option<bool>,
    timeout: Option<Duration>,
}

impl WaitState {
    /// Sets up the next read to wait at most `timeout` (zero: not at all).
    pub(crate) fn arm(&mut self, sock: &impl Blocking, timeout: Duration) -> io::Result<()> {
        if timeout.is_zero() {
            // std refuses a zero read timeout; non-blocking is the zero wait.
            return self.set_nonblocking(sock, true);
        }
        self.set_nonblocking(sock, false)?;
        if self.timeout != Some(timeout) {
            sock.read_timeout(Some(timeout))?;
            self.timeout = Some(timeout);
        }
        Ok(())
    }

    /// Puts the socket back in blocking mode (before a TCP write, which must not stop halfway).
    pub(crate) fn blocking(&mut self, sock: &impl Blocking) -> io::Result<()> {
        self.set_nonblocking(sock, false)
    }

    fn set_nonblocking(&mut self, sock: &impl Blocking, on: bool) -> io::Result<()> {
        if self.nonblocking != Some(on) {
            sock.nonblocking(on)?;
            self.nonblocking = Some(on);
        }
        Ok(())
    }
}

/// Read errors that only mean "nothing arrived in time".
pub(crate) fn is_idle(err: &io::Error) -> bool {
    matches!(
        err.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}
