//! `sitl --view-join PORT`: this launcher's vehicle shown on another launcher's live page.
//! The state goes to that view's `/publish` as HTTP POSTs on one kept-alive loopback
//! connection, at most at the page's rate (the latest sample and the events since, and the
//! plan the vehicle holds when it changed), so a fast simulation costs the same few posts a
//! second.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use viewer::{Event, Mission, Publish, Sample, VehicleMission, VehicleModel};

/// The page's own rate: posting faster would only be dropped there.
const POST_PERIOD: Duration = Duration::from_millis(33);
const IO_TIMEOUT: Duration = Duration::from_secs(2);

/// The vehicle's state on its way to the view at `addr`.
pub struct Poster {
    addr: SocketAddr,
    stream: Option<BufReader<TcpStream>>,
    vehicle: VehicleModel,
    /// The vehicle goes first on every new connection (the view may have restarted)…
    vehicle_sent: bool,
    /// …and its plan with it, as last drawn.
    mission: Option<Mission>,
    mission_sent: bool,
    sample: Option<Sample>,
    events: Vec<Event>,
    last_post: Option<Instant>,
    said_error: bool,
}

impl Poster {
    /// Checks that a live view answers at `addr`, then posts there.
    pub fn connect(addr: SocketAddr, vehicle: VehicleModel) -> Result<Poster, String> {
        let config = get(addr, "/config.json")
            .map_err(|e| format!("--view-join: no view answers on {addr}: {e}"))?;
        if !config.contains(r#""kind":"live""#) {
            return Err(format!(
                "--view-join: the view on {addr} is not a live view (it answers {config})"
            ));
        }
        Ok(Poster {
            addr,
            stream: None,
            vehicle,
            vehicle_sent: false,
            mission: None,
            mission_sent: false,
            sample: None,
            events: Vec::new(),
            last_post: None,
            said_error: false,
        })
    }

    pub fn sample(&mut self, s: Sample) {
        self.sample = Some(s);
    }

    pub fn event(&mut self, e: Event) {
        self.events.push(e);
    }

    /// The plan the vehicle holds, as the page draws it.
    pub fn mission(&mut self, m: Mission) {
        self.mission = Some(m);
        self.mission_sent = false;
    }

    /// Posts what is new, if a page period has passed since the last post.
    pub fn flush(&mut self) {
        let now = Instant::now();
        if self.last_post.is_some_and(|t| now - t < POST_PERIOD)
            || (self.sample.is_none()
                && self.events.is_empty()
                && self.vehicle_sent
                && (self.mission_sent || self.mission.is_none()))
        {
            return;
        }
        self.last_post = Some(now);
        let body = Publish {
            vehicle: (!self.vehicle_sent).then(|| self.vehicle.clone()),
            sample: self.sample.take(),
            events: std::mem::take(&mut self.events),
            mission: self
                .mission
                .as_ref()
                .filter(|_| !self.mission_sent)
                .map(|m| VehicleMission {
                    system_id: self.vehicle.system_id,
                    mission: m.clone(),
                }),
        };
        match self.post(&body) {
            Ok(()) => {
                self.vehicle_sent = true;
                self.mission_sent = true;
                self.said_error = false;
            }
            Err(e) => {
                // The host view may be gone or restarting: said once, tried again later.
                if !self.said_error {
                    tracing::warn!(target: "quadsitl", "--view-join {}: {e}", self.addr);
                    self.said_error = true;
                }
                self.stream = None;
                self.vehicle_sent = false;
                self.mission_sent = false;
            }
        }
    }

    fn post(&mut self, body: &Publish) -> std::io::Result<()> {
        let json = serde_json::to_vec(body).map_err(std::io::Error::other)?;
        if self.stream.is_none() {
            let s = TcpStream::connect_timeout(&self.addr, IO_TIMEOUT)?;
            s.set_read_timeout(Some(IO_TIMEOUT))?;
            s.set_write_timeout(Some(IO_TIMEOUT))?;
            self.stream = Some(BufReader::new(s));
        }
        let Some(stream) = self.stream.as_mut() else {
            unreachable!("connected above")
        };
        let head = format!(
            "POST /publish HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\n\r\n",
            self.addr,
            json.len()
        );
        let s = stream.get_mut();
        s.write_all(head.as_bytes())?;
        s.write_all(&json)?;
        let status = read_response(stream)?;
        if status.contains(" 204 ") || status.contains(" 200 ") {
            Ok(())
        } else {
            Err(std::io::Error::other(format!(
                "the view answered {}",
                status.trim()
            )))
        }
    }
}

/// The status line of one HTTP/1.1 response, its headers and body read past.
fn read_response(stream: &mut BufReader<TcpStream>) -> std::io::Result<String> {
    let mut status = String::new();
    stream.read_line(&mut status)?;
    let mut length = 0usize;
    loop {
        let mut line = String::new();
        if stream.read_line(&mut line)? == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some((name, value)) = line.split_once(':')
            && name.eq_ignore_ascii_case("content-length")
        {
            length = value.trim().parse().unwrap_or(0);
        }
    }
    let mut body = vec![0u8; length];
    stream.read_exact(&mut body)?;
    Ok(status)
}

/// One GET on its own connection: the body.
fn get(addr: SocketAddr, path: &str) -> std::io::Result<String> {
    let mut s = TcpStream::connect_timeout(&addr, IO_TIMEOUT)?;
    s.set_read_timeout(Some(IO_TIMEOUT))?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )?;
    let mut out = String::new();
    s.read_to_string(&mut out)?;
    Ok(out
        .split_once("\r\n\r\n")
        .map_or(out.clone(), |(_, b)| b.to_string()))
}
