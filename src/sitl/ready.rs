//! Whether some process has opened a local port yet, read from the kernel's socket tables
//! (`/proc/net/{udp,tcp}[6]`), so the launcher can wait for a child without touching its
//! port: a probe datagram or connection would make the prober the child's link partner.

/// The transport of a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    Udp,
    Tcp,
}

/// TCP state LISTEN in the kernel's tables.
const TCP_LISTEN: &str = "0A";

/// True when a socket is bound to local `port` (for TCP: listening on it), on any address;
/// `None` when the tables cannot be read (then nobody can tell, and the caller goes on).
pub fn port_is_open(port: u16, transport: Transport) -> Option<bool> {
    open_ports(transport).map(|open| open.contains(&port))
}

/// Every local port a socket is bound to (for TCP: listening on), read once: what a
/// launcher of many children asks instead of reading the tables once per port.
pub fn open_ports(transport: Transport) -> Option<std::collections::HashSet<u16>> {
    let files: &[&str] = match transport {
        Transport::Udp => &["/proc/net/udp", "/proc/net/udp6"],
        Transport::Tcp => &["/proc/net/tcp", "/proc/net/tcp6"],
    };
    let mut open = None;
    for file in files {
        if let Ok(table) = std::fs::read_to_string(file) {
            open.get_or_insert_with(std::collections::HashSet::new)
                .extend(table_ports(&table, transport));
        }
    }
    open
}

/// The ports of one table's rows (header line, then `sl local_address rem_address st …`
/// rows with addresses as `HEXADDR:HEXPORT`).
fn table_ports(table: &str, transport: Transport) -> impl Iterator<Item = u16> + '_ {
    table.lines().skip(1).filter_map(move |row| {
        let mut fields = row.split_whitespace().skip(1);
        let (Some(local), Some(_remote), Some(state)) =
            (fields.next(), fields.next(), fields.next())
        else {
            return None;
        };
        let port = local
            .rsplit_once(':')
            .and_then(|(_, p)| u16::from_str_radix(p, 16).ok())?;
        (transport == Transport::Udp || state == TCP_LISTEN).then_some(port)
    })
}

/// Whether one table has a socket on `port`.
#[cfg(test)]
fn table_has(table: &str, port: u16, transport: Transport) -> bool {
    table_ports(table, transport).any(|p| p == port)
}

#[cfg(test)]
mod tests {
    use super::*;

    const UDP: &str = "   sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode ref pointer drops\n\
        \x20 75: 0100007F:11D0 00000000:0000 07 00000000:00000000 00:00000000 00000000     0        0 123 2 0000000000000000 0\n";
    const TCP: &str = "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode\n\
        \x20  0: 0100007F:11D1 00000000:0000 0A 00000000:00000000 00:00000000 00000000     0        0 1\n\
        \x20  1: 0100007F:9C40 0100007F:11D2 01 00000000:00000000 00:00000000 00000000     0        0 2\n";

    #[test]
    fn rows_name_their_port_in_hex() {
        assert!(table_has(UDP, 4560, Transport::Udp));
        assert!(!table_has(UDP, 4561, Transport::Udp));
        assert!(table_has(TCP, 4561, Transport::Tcp));
    }

    #[test]
    fn a_tcp_port_counts_only_while_listening() {
        assert!(!table_has(TCP, 40000, Transport::Tcp));
        assert!(!table_has(TCP, 4562, Transport::Tcp));
    }

    #[test]
    fn a_socket_this_process_opens_shows() {
        let socket = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
        let port = socket.local_addr().expect("addr").port();
        assert_eq!(port_is_open(port, Transport::Udp), Some(true));
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("listen");
        let port = listener.local_addr().expect("addr").port();
        assert_eq!(port_is_open(port, Transport::Tcp), Some(true));
    }
}
