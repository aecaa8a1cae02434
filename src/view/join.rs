//! `sitl --view-join PORT`: this launcher's vehicle shown on another launcher's live page.
//! The state goes to that view's `/publish` as HTTP POSTs on one kept-alive loopback
//! connection, at most at the page's rate (the latest sample and the events since, and the
//! plan the vehicle holds when it changed), so a fast simulation costs the same few posts a
//! second. The vehicle's truth and plan are measured from the page's home, which the view
//! tells in its `/config.json`: read before every new connection, since the view may have
//! restarted with another.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use airframe::frames::Geodetic;
use viewer::{Event, Mission, PageConfig, PageKind, Publish, Sample, VehicleMission, VehicleModel};

use crate::cli::Home;

/// The page's own rate: posting faster would only be dropped there.
const POST_PERIOD: Duration = Duration::from_millis(33);
const IO_TIMEOUT: Duration = Duration::from_secs(2);

/// The vehicle's state on its way to the view at `addr`.
pub struct Poster {
    addr: SocketAddr,
    stream: Option<BufReader<TcpStream>>,
    /// The page's home, which the sample and the plan are measured from.
    home: Geodetic,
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
    /// Checks that a live view answers at `addr` and learns its home, then posts there.
    pub fn connect(addr: SocketAddr, vehicle: VehicleModel) -> Result<Poster, String> {
        let home = live_home(addr).map_err(|e| format!("--view-join: {e}"))?;
        Ok(Poster {
            addr,
            stream: None,
            home,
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

    /// Where the page's positions are measured from.
    pub fn home(&self) -> Geodetic {
        self.home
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

    /// Posts what is new, if a page period has passed since the last post. Returns the
    /// page's home when a new connection finds it moved: the sample and the plan measured
    /// from the old one are dropped, to be given again from the new.
    pub fn flush(&mut self) -> Option<Geodetic> {
        let now = Instant::now();
        if self.last_post.is_some_and(|t| now - t < POST_PERIOD)
            || (self.sample.is_none()
                && self.events.is_empty()
                && self.vehicle_sent
                && (self.mission_sent || self.mission.is_none()))
        {
            return None;
        }
        self.last_post = Some(now);
        let mut moved = None;
        if self.stream.is_none() {
            match live_home(self.addr) {
                Ok(home) if home != self.home => {
                    tracing::info!(
                        target: "quadsitl",
                        "--view-join {}: the page's home is now {:.7}, {:.7}, {} m; \
                         the vehicle is measured from it",
                        self.addr, home.lat_deg, home.lon_deg, home.alt_amsl_m
                    );
                    self.home = home;
                    self.sample = None;
                    self.mission = None;
                    moved = Some(home);
                }
                Ok(_) => {}
                Err(e) => {
                    self.failed(&e);
                    return None;
                }
            }
        }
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
            Err(e) => self.failed(&format!("posting to {}: {e}", self.addr)),
        }
        moved
    }

    /// The host view may be gone or restarting: said once, tried again on a new connection
    /// later.
    fn failed(&mut self, e: &str) {
        if !self.said_error {
            tracing::warn!(target: "quadsitl", "--view-join: {e}");
            self.said_error = true;
        }
        self.stream = None;
        self.vehicle_sent = false;
        self.mission_sent = false;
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

/// The home of the live view at `addr`, from its `/config.json`, or why it has none to give.
fn live_home(addr: SocketAddr) -> Result<Geodetic, String> {
    let body = get(addr, "/config.json").map_err(|e| format!("no view answers on {addr}: {e}"))?;
    // What a stranger answered, shown on one line and short.
    let answer: String = body
        .lines()
        .next()
        .unwrap_or("")
        .chars()
        .take(200)
        .collect();
    let config = serde_json::from_str::<PageConfig>(&body)
        .ok()
        .filter(|c| c.kind == PageKind::Live)
        .ok_or_else(|| format!("the view on {addr} is not a live view (it answers {answer})"))?;
    let home = config
        .home
        .ok_or_else(|| format!("the view on {addr} does not say its home (it answers {answer})"))?;
    Home::checked(home.lat_deg, home.lon_deg, home.alt_amsl_m)
        .map(|h| h.0)
        .map_err(|e| format!("the view on {addr} gives a home that cannot be: {e}"))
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

#[cfg(test)]
mod tests {
    use super::*;
    use viewer::{Content, LiveFeed, ViewServer};

    const A: Geodetic = Geodetic {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_amsl_m: 488.0,
    };
    /// About 111 m north of A and higher.
    const B: Geodetic = Geodetic {
        lat_deg: 47.398742,
        lon_deg: 8.545594,
        alt_amsl_m: 500.0,
    };

    fn serve(addr: SocketAddr, home: Geodetic) -> (ViewServer, LiveFeed) {
        let feed = LiveFeed::new();
        let content = Content::Live {
            feed: feed.clone(),
            home: crate::view::page_home(&home),
        };
        (ViewServer::start(addr, content).expect("a view"), feed)
    }

    fn vehicle() -> VehicleModel {
        VehicleModel {
            system_id: 7,
            airframe: "quad-x".into(),
            rotors: Vec::new(),
        }
    }

    fn sample(t_s: f64) -> Sample {
        Sample {
            t_s,
            system_id: 7,
            position_ned_m: [1.0, 2.0, -3.0],
            attitude: [1.0, 0.0, 0.0, 0.0],
            motors: Vec::new(),
            rotor_failed: Vec::new(),
            mode: String::new(),
            armed: false,
            failsafe: false,
        }
    }

    /// Flushes once a page period has passed.
    fn flush_later(poster: &mut Poster) -> Option<Geodetic> {
        std::thread::sleep(POST_PERIOD + Duration::from_millis(5));
        poster.flush()
    }

    #[test]
    fn a_guest_learns_the_pages_home_and_learns_it_again_from_a_restarted_view() {
        let (first, feed) = serve(SocketAddr::from(([127, 0, 0, 1], 0)), A);
        let addr = first.addr();
        let mut poster = Poster::connect(addr, vehicle()).expect("a live view");
        assert_eq!(poster.home(), A);
        poster.sample(sample(1.0));
        assert_eq!(poster.flush(), None, "the same home");
        assert_eq!(feed.latest(7).map(|s| s.t_s), Some(1.0));

        // The view restarts on the same port with another home: the post on the old
        // connection fails, the next connection reads the new home, and what was measured
        // from the old one is not posted.
        drop(first);
        let (_second, feed) = serve(addr, B);
        poster.sample(sample(2.0));
        assert_eq!(
            flush_later(&mut poster),
            None,
            "the old connection's post fails"
        );
        poster.sample(sample(3.0));
        assert_eq!(flush_later(&mut poster), Some(B));
        assert_eq!(poster.home(), B);
        assert_eq!(
            feed.latest(7),
            None,
            "a sample from the old home is dropped"
        );
        poster.sample(sample(4.0));
        assert_eq!(flush_later(&mut poster), None, "measured from it since");
        assert_eq!(feed.latest(7).map(|s| s.t_s), Some(4.0));
    }

    #[test]
    fn a_view_that_is_not_live_is_refused_on_one_line_naming_it() {
        let replay = ViewServer::start(
            SocketAddr::from(([127, 0, 0, 1], 0)),
            Content::Replay(viewer::Scene::default()),
        )
        .expect("a view");
        let e = Poster::connect(replay.addr(), vehicle())
            .err()
            .expect("refused");
        assert!(
            e.starts_with("--view-join: ")
                && e.contains(&replay.addr().to_string())
                && e.contains("not a live view")
                && !e.contains('\n'),
            "{e}"
        );
    }
}
