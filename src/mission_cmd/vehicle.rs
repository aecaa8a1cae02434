//! The vehicle `quadsitl mission` talks to: the link its `--connect` URL names, the vehicle
//! chosen from the HEARTBEATs heard there, and what a refusal prints.

use std::io::{IsTerminal, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::time::{Duration, Instant};

use mavlink_io::Message;

use super::{EXIT_BAD_INPUT, EXIT_NO_VEHICLE, EXIT_REFUSED, Failed};
use crate::cli::{ConnectUrl, VehicleLinkArgs};
use crate::mavlink_client::plan::Flavour;
use crate::mavlink_client::{Connection, Heard, TextChunks};

/// After the first vehicle is heard, others on the same link are listened for this long
/// (a little over one heartbeat period) before the only one heard is taken.
const LISTEN_FOR_OTHERS: Duration = Duration::from_millis(1100);
/// A refusal's STATUSTEXT may trail its MISSION_ACK by this long.
const TEXT_AFTER_REFUSAL: Duration = Duration::from_millis(300);

/// A connection to the chosen vehicle.
pub struct Vehicle {
    pub conn: Connection,
    pub system: u8,
    pub flavour: Flavour,
}

impl Vehicle {
    /// The vehicle `link` names: exit 2 for a link that cannot be opened or several
    /// vehicles without `--target-system`, 3 when none is heard within the timeout.
    pub fn connect(link: &VehicleLinkArgs) -> Result<Vehicle, Failed> {
        let timeout = Duration::from_secs_f64(link.timeout);
        let bad = |e: crate::mavlink_client::ClientError| Failed(EXIT_BAD_INPUT, e.to_string());
        let mut conn = match link.connect {
            ConnectUrl::UdpIn(local) => Connection::listen(local, None).map_err(bad)?,
            ConnectUrl::UdpOut(remote) => {
                let any = match remote.ip() {
                    IpAddr::V4(ip) if ip.is_loopback() => IpAddr::V4(Ipv4Addr::LOCALHOST),
                    IpAddr::V4(_) => IpAddr::V4(Ipv4Addr::UNSPECIFIED),
                    IpAddr::V6(_) => IpAddr::V6(Ipv6Addr::UNSPECIFIED),
                };
                Connection::listen(SocketAddr::new(any, 0), Some(remote)).map_err(bad)?
            }
            // A server that does not accept is a vehicle that does not answer.
            ConnectUrl::Tcp(server) => Connection::connect_tcp(server)
                .map_err(|e| Failed(EXIT_NO_VEHICLE, format!("{}: {e}", url(&link.connect))))?,
        };
        let heard = hear(&mut conn, link.target_system, timeout).map_err(bad)?;
        let chosen = match (link.target_system, heard.as_slice()) {
            (_, []) => {
                return Err(Failed(
                    EXIT_NO_VEHICLE,
                    format!(
                        "no vehicle heard on {} within {} s",
                        url(&link.connect),
                        link.timeout
                    ),
                ));
            }
            (Some(want), _) => *heard.iter().find(|v| v.system == want).ok_or_else(|| {
                Failed(
                    EXIT_NO_VEHICLE,
                    format!(
                        "system {want} not heard on {} within {} s (heard: {})",
                        url(&link.connect),
                        link.timeout,
                        ids(&heard)
                    ),
                )
            })?,
            (None, [only]) => *only,
            (None, _) => {
                return Err(Failed(
                    EXIT_BAD_INPUT,
                    format!(
                        "several vehicles on {}: systems {}; choose one with --target-system",
                        url(&link.connect),
                        ids(&heard)
                    ),
                ));
            }
        };
        conn.choose(&chosen);
        Ok(Vehicle {
            conn,
            system: chosen.system,
            flavour: Flavour::of(chosen.autopilot),
        })
    }

    /// A refusal (`what`), with what the vehicle said about it (its STATUSTEXTs since the
    /// transfer began, chunks joined).
    pub fn refusal(&mut self, what: &str) -> Failed {
        let mut chunks = TextChunks::default();
        let mut texts = Vec::new();
        let deadline = Instant::now() + TEXT_AFTER_REFUSAL;
        while Instant::now() < deadline {
            let polled = self.conn.poll(Duration::from_millis(20), &mut |_, m| {
                if let Message::STATUSTEXT(t) = m
                    && let Some(text) = chunks.take(t)
                {
                    texts.push(text);
                }
            });
            if polled.is_err() {
                break;
            }
        }
        let mut line = what.to_string();
        for t in texts {
            line.push_str(&format!("\nquadsitl mission: the vehicle says: {t}"));
        }
        Failed(EXIT_REFUSED, line)
    }
}

/// Vehicles heard within `timeout`: as soon as `want` is heard, or [`LISTEN_FOR_OTHERS`]
/// after the first when none is named.
fn hear(
    conn: &mut Connection,
    want: Option<u8>,
    timeout: Duration,
) -> Result<Vec<Heard>, crate::mavlink_client::ClientError> {
    let deadline = Instant::now() + timeout;
    let mut heard: Vec<Heard> = Vec::new();
    let mut until = deadline;
    let mut first_heard = false;
    loop {
        let now = Instant::now();
        if now >= until {
            return Ok(heard);
        }
        for v in conn.hear_vehicles((until - now).min(Duration::from_millis(50)))? {
            if !heard.iter().any(|h| h.system == v.system) {
                heard.push(v);
            }
        }
        match want {
            Some(s) if heard.iter().any(|h| h.system == s) => return Ok(heard),
            None if !heard.is_empty() && !first_heard => {
                first_heard = true;
                until = deadline.min(Instant::now() + LISTEN_FOR_OTHERS);
            }
            _ => {}
        }
    }
}

fn ids(heard: &[Heard]) -> String {
    heard
        .iter()
        .map(|v| v.system.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn url(c: &ConnectUrl) -> String {
    match c {
        ConnectUrl::UdpIn(a) => format!("udpin:{a}"),
        ConnectUrl::UdpOut(a) => format!("udpout:{a}"),
        ConnectUrl::Tcp(a) => format!("tcp:{a}"),
    }
}

/// The upload's progress on one `\r`-rewritten stderr line, only when stderr is a terminal.
pub struct Progress {
    on: bool,
    /// The part whose line is drawn.
    shown: Option<String>,
}

impl Progress {
    pub fn on_stderr() -> Progress {
        Progress {
            on: std::io::stderr().is_terminal(),
            shown: None,
        }
    }

    /// `sent` of `total` items of `part` are sent.
    pub fn show(&mut self, part: &str, sent: usize, total: usize) {
        if !self.on || total == 0 {
            return;
        }
        if self.shown.as_deref().is_some_and(|p| p != part) {
            self.finish();
        }
        const WIDTH: usize = 30;
        let filled = (sent.min(total) * WIDTH) / total;
        eprint!(
            "\r{part:>12} [{}{}] {sent}/{total}",
            "#".repeat(filled),
            " ".repeat(WIDTH - filled)
        );
        let _ = std::io::stderr().flush();
        self.shown = Some(part.to_string());
    }

    /// Ends the line, if one was drawn.
    pub fn finish(&mut self) {
        if self.shown.take().is_some() {
            eprintln!();
        }
    }
}
