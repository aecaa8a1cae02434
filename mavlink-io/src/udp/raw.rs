//! `recvfrom` and `sendto` with per-call flags, which std's `UdpSocket` does not offer: a
//! zero-time read or a send that must not block takes `MSG_DONTWAIT` instead of switching
//! the whole socket to non-blocking and back (two `ioctl`s a frame).

use std::io;
use std::mem;
use std::net::{Ipv4Addr, Ipv6Addr, SocketAddr, SocketAddrV4, SocketAddrV6, UdpSocket};
use std::os::fd::{AsRawFd, RawFd};
use std::time::Duration;

/// Receives one datagram into `buf`; with `dontwait`, fails with `WouldBlock` at once when
/// none is waiting, else blocks up to the socket's `SO_RCVTIMEO`. On a socket `connected`
/// to a peer the source is that peer, and the kernel is not asked to copy it out.
pub(super) fn recv_from(
    socket: &UdpSocket,
    buf: &mut [u8],
    dontwait: bool,
    connected: Option<SocketAddr>,
) -> io::Result<(usize, SocketAddr)> {
    let flags = if dontwait { libc::MSG_DONTWAIT } else { 0 };
    // SAFETY: all-zero bytes are a valid `sockaddr_storage` (plain integers and arrays).
    let mut storage: libc::sockaddr_storage = unsafe { mem::zeroed() };
    let mut len = socklen_of::<libc::sockaddr_storage>();
    let (addr, addr_len): (*mut libc::sockaddr, *mut libc::socklen_t) = match connected {
        Some(_) => (std::ptr::null_mut(), std::ptr::null_mut()),
        None => ((&raw mut storage).cast(), &raw mut len),
    };
    // SAFETY: `buf` is valid for writes of `buf.len()` bytes and `storage` (when passed) for
    // `len` bytes, all borrowed mutably for the whole call; null asks for no address. The fd
    // stays open while `socket` is borrowed.
    let ret = unsafe {
        libc::recvfrom(
            socket.as_raw_fd(),
            buf.as_mut_ptr().cast(),
            buf.len(),
            flags,
            addr,
            addr_len,
        )
    };
    // A negative count (only ever -1) is the error; any other fits in a usize.
    let Ok(n) = usize::try_from(ret) else {
        return Err(io::Error::last_os_error());
    };
    let from = match connected {
        Some(peer) => peer,
        None => socket_addr_from(&storage, len)?,
    };
    // Without MSG_TRUNC the count never exceeds the buffer; clamp anyway, it is cheap.
    Ok((n.min(buf.len()), from))
}

/// Sockets one [`wait_readable`] watches at most.
pub(super) const MAX_WAIT_SOCKETS: usize = 8;

/// The error of a wait asked to watch more than [`MAX_WAIT_SOCKETS`].
pub(super) fn too_many_sockets() -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("at most {MAX_WAIT_SOCKETS} sockets in one wait"),
    )
}

/// Waits up to `timeout` until any of `sockets` has a datagram to read, with the clock's
/// precision: `ppoll` sleeps on a high-resolution timer, where a read's `SO_RCVTIMEO` counts
/// scheduler ticks and rounds a short wait up to two of them (8 ms at 250 Hz). Returns which
/// are readable, bit `i` for `sockets[i]` (their fds); 0 when none became readable in time (or a signal
/// woke the wait: the caller's loop looks again).
pub(super) fn wait_readable(sockets: &[RawFd], timeout: Duration) -> io::Result<u64> {
    if sockets.len() > MAX_WAIT_SOCKETS {
        return Err(too_many_sockets());
    }
    let mut fds = [libc::pollfd {
        fd: -1,
        events: libc::POLLIN,
        revents: 0,
    }; MAX_WAIT_SOCKETS];
    for (fd, &socket) in fds.iter_mut().zip(sockets) {
        fd.fd = socket;
    }
    let ts = libc::timespec {
        tv_sec: libc::time_t::try_from(timeout.as_secs()).unwrap_or(libc::time_t::MAX),
        // Below 10⁹: fits any `c_long`.
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `fds` holds `sockets.len()` initialised pollfds (read and written by the call)
    // and `ts` is only read; a null signal mask leaves the mask as it is. A closed fd would
    // only be reported as such (POLLNVAL), never written through.
    let ret = unsafe {
        libc::ppoll(
            fds.as_mut_ptr(),
            sockets.len() as libc::nfds_t,
            &raw const ts,
            std::ptr::null(),
        )
    };
    if ret < 0 {
        let err = io::Error::last_os_error();
        return if err.kind() == io::ErrorKind::Interrupted {
            Ok(0)
        } else {
            Err(err)
        };
    }
    // Readable, or an error pending on the socket (the next read reports it).
    let ready = libc::POLLIN | libc::POLLERR | libc::POLLHUP;
    Ok(fds[..sockets.len()]
        .iter()
        .enumerate()
        .filter(|(_, fd)| fd.revents & ready != 0)
        .fold(0, |bits, (i, _)| bits | 1 << i))
}

/// Sends one datagram without ever blocking (a full send buffer is `WouldBlock`): to `to`,
/// or with `None` to the socket's connected peer, whose route the kernel keeps.
pub(super) fn send_to(socket: &UdpSocket, buf: &[u8], to: Option<SocketAddr>) -> io::Result<usize> {
    let target = to.map(sockaddr_from);
    let (addr, len): (*const libc::sockaddr, libc::socklen_t) = match &target {
        Some((storage, len)) => ((&raw const *storage).cast(), *len),
        None => (std::ptr::null(), 0),
    };
    // SAFETY: `buf` is valid for reads of `buf.len()` bytes and `addr`, when not null, points
    // at an initialised address of `len` bytes (`len` ≤ its size) that outlives the call;
    // the kernel only reads them.
    let ret = unsafe {
        libc::sendto(
            socket.as_raw_fd(),
            buf.as_ptr().cast(),
            buf.len(),
            libc::MSG_DONTWAIT,
            addr,
            len,
        )
    };
    usize::try_from(ret).map_err(|_| io::Error::last_os_error())
}

/// The C address for `addr`, in a `sockaddr_storage` with the length of its actual type.
fn sockaddr_from(addr: SocketAddr) -> (libc::sockaddr_storage, libc::socklen_t) {
    // SAFETY: all-zero bytes are a valid `sockaddr_storage`; zero is also what the padding
    // (`sin_zero`) and, on the BSDs, the unused length byte should be.
    let mut storage: libc::sockaddr_storage = unsafe { mem::zeroed() };
    match addr {
        SocketAddr::V4(v4) => {
            // SAFETY: as above, for the smaller `sockaddr_in`.
            let mut sin: libc::sockaddr_in = unsafe { mem::zeroed() };
            sin.sin_family = libc::AF_INET as libc::sa_family_t;
            sin.sin_port = v4.port().to_be();
            // The octets are already in network order; keep them as they lie in memory.
            sin.sin_addr = libc::in_addr {
                s_addr: u32::from_ne_bytes(v4.ip().octets()),
            };
            // SAFETY: `sockaddr_storage` is larger than and aligned for every socket
            // address type, so a `sockaddr_in` fits at its start.
            unsafe { (&raw mut storage).cast::<libc::sockaddr_in>().write(sin) };
            (storage, socklen_of::<libc::sockaddr_in>())
        }
        SocketAddr::V6(v6) => {
            // SAFETY: as above, for `sockaddr_in6`.
            let mut sin6: libc::sockaddr_in6 = unsafe { mem::zeroed() };
            sin6.sin6_family = libc::AF_INET6 as libc::sa_family_t;
            sin6.sin6_port = v6.port().to_be();
            sin6.sin6_addr = libc::in6_addr {
                s6_addr: v6.ip().octets(),
            };
            // Passed through as they are, the way std converts them.
            sin6.sin6_flowinfo = v6.flowinfo();
            sin6.sin6_scope_id = v6.scope_id();
            // SAFETY: as for `sockaddr_in` above.
            unsafe { (&raw mut storage).cast::<libc::sockaddr_in6>().write(sin6) };
            (storage, socklen_of::<libc::sockaddr_in6>())
        }
    }
}

/// The Rust address the kernel wrote into `storage` (`len` bytes of it).
fn socket_addr_from(
    storage: &libc::sockaddr_storage,
    len: libc::socklen_t,
) -> io::Result<SocketAddr> {
    let len = len as usize;
    match libc::c_int::from(storage.ss_family) {
        libc::AF_INET if len >= mem::size_of::<libc::sockaddr_in>() => {
            // SAFETY: the family says the kernel wrote a `sockaddr_in`, `len` says all of it;
            // `sockaddr_storage` is aligned for it, and every bit pattern is a valid one.
            let sin =
                unsafe { &*(storage as *const libc::sockaddr_storage).cast::<libc::sockaddr_in>() };
            let ip = Ipv4Addr::from(sin.sin_addr.s_addr.to_ne_bytes());
            Ok(SocketAddrV4::new(ip, u16::from_be(sin.sin_port)).into())
        }
        libc::AF_INET6 if len >= mem::size_of::<libc::sockaddr_in6>() => {
            // SAFETY: as for `sockaddr_in` above, for a `sockaddr_in6`.
            let sin6 = unsafe {
                &*(storage as *const libc::sockaddr_storage).cast::<libc::sockaddr_in6>()
            };
            let ip = Ipv6Addr::from(sin6.sin6_addr.s6_addr);
            Ok(SocketAddrV6::new(
                ip,
                u16::from_be(sin6.sin6_port),
                sin6.sin6_flowinfo,
                sin6.sin6_scope_id,
            )
            .into())
        }
        family => Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("datagram source of address family {family} ({len} bytes)"),
        )),
    }
}

/// The size of a socket address type as the kernel takes it (all are well under 2³²).
fn socklen_of<T>() -> libc::socklen_t {
    mem::size_of::<T>() as libc::socklen_t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(addr: SocketAddr) -> SocketAddr {
        let (storage, len) = sockaddr_from(addr);
        socket_addr_from(&storage, len).expect("a known family")
    }

    #[test]
    fn addresses_survive_the_c_form() {
        for addr in [
            "127.0.0.1:14550",
            "0.0.0.0:0",
            "255.255.255.255:65535",
            "192.168.1.20:1",
            "[::1]:14540",
            "[::]:0",
            "[fe80::1%3]:4560",
            "[2001:db8::ff00:42:8329]:65535",
        ] {
            let addr: SocketAddr = addr.parse().unwrap();
            assert_eq!(round_trip(addr), addr);
        }
        let v6 = SocketAddrV6::new("2001:db8::1".parse().unwrap(), 5760, 0x000a_bcde, 7);
        assert_eq!(round_trip(v6.into()), SocketAddr::V6(v6));
    }

    #[test]
    fn the_c_form_is_in_network_order() {
        let (storage, len) = sockaddr_from("10.1.2.3:258".parse().unwrap());
        assert_eq!(len as usize, mem::size_of::<libc::sockaddr_in>());
        // SAFETY: `sockaddr_from` wrote a `sockaddr_in` for an IPv4 address.
        let sin = unsafe { &*(&raw const storage).cast::<libc::sockaddr_in>() };
        assert_eq!(sin.sin_port.to_ne_bytes(), [1, 2]);
        assert_eq!(sin.sin_addr.s_addr.to_ne_bytes(), [10, 1, 2, 3]);
    }

    #[test]
    fn short_or_unknown_addresses_are_errors_not_panics() {
        let (storage, len) = sockaddr_from("127.0.0.1:1".parse().unwrap());
        assert!(socket_addr_from(&storage, len - 1).is_err());
        let (storage, len) = sockaddr_from("[::1]:1".parse().unwrap());
        assert!(socket_addr_from(&storage, len - 1).is_err());
        // SAFETY: all-zero bytes are a valid `sockaddr_storage` (family AF_UNSPEC).
        let unspec: libc::sockaddr_storage = unsafe { mem::zeroed() };
        assert!(socket_addr_from(&unspec, socklen_of::<libc::sockaddr_storage>()).is_err());
    }

    #[test]
    fn dontwait_reads_and_sends_on_a_blocking_socket() {
        let a = UdpSocket::bind("127.0.0.1:0").unwrap();
        let b = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut buf = [0u8; 16];
        let err = recv_from(&b, &mut buf, true, None).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::WouldBlock);
        assert_eq!(
            send_to(&a, b"ping", Some(b.local_addr().unwrap())).unwrap(),
            4
        );
        b.set_read_timeout(Some(std::time::Duration::from_secs(2)))
            .unwrap();
        let (n, from) = recv_from(&b, &mut buf, false, None).unwrap();
        assert_eq!((&buf[..n], from), (&b"ping"[..], a.local_addr().unwrap()));
    }
}
