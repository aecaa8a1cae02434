//! The view's HTTP server: the page's files, the replay's scene, and the live WebSocket, on
//! a single-threaded tokio runtime in a thread of its own. The port is bound before the
//! thread starts, so a port in use is the caller's error at once, not a thread's later.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::http::{StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde::Deserialize;

use crate::live::LiveFeed;
use crate::page;
use crate::scene::{Home, PageConfig, PageKind, Scene};

/// How often a page is sent the live state, wall clock: what a browser draws, not what the
/// simulation makes.
const PAGE_PERIOD: Duration = Duration::from_millis(33);

/// How long requests in flight may take to finish once the server is stopped.
const STOP_GRACE: Duration = Duration::from_millis(200);

/// Why the view could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("the view cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("the view cannot start its thread: {0}")]
    Thread(std::io::Error),
    #[error("the page's content cannot be encoded: {0}")]
    Encode(serde_json::Error),
}

/// What the page shows.
pub enum Content {
    /// A recorded flight, handed whole to the page.
    Replay(Scene),
    /// The state publishers keep putting into the feed, every position measured from
    /// `home` (told to launchers that join the page).
    Live { feed: LiveFeed, home: Home },
}

/// Counters a test or a user can read at `/stats.json`.
#[derive(Debug, Default)]
struct Stats {
    /// WebSocket messages from pages that were not a known request (ignored), and frames
    /// the protocol refuses.
    junk: AtomicU64,
    /// Pages connected now.
    pages: AtomicU64,
    /// Live updates sent, over all pages.
    updates: AtomicU64,
}

struct Shared {
    /// The page's kind (and a live page's home) and a replay's scene, encoded once.
    config: String,
    scene: Option<String>,
    live: Option<LiveFeed>,
    stats: Stats,
}

/// A running view server; it stops when dropped.
pub struct ViewServer {
    addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ViewServer {
    /// Binds `addr` and serves `content` from a new thread.
    pub fn start(addr: SocketAddr, content: Content) -> Result<ViewServer, ViewError> {
        let listener =
            std::net::TcpListener::bind(addr).map_err(|source| ViewError::Bind { addr, source })?;
        let addr = listener
            .local_addr()
            .map_err(|source| ViewError::Bind { addr, source })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| ViewError::Bind { addr, source })?;
        let (config, scene, live) = match content {
            Content::Replay(scene) => (
                PageConfig {
                    kind: PageKind::Replay,
                    home: None,
                },
                Some(serde_json::to_string(&scene).map_err(ViewError::Encode)?),
                None,
            ),
            Content::Live { feed, home } => (
                PageConfig {
                    kind: PageKind::Live,
                    home: Some(home),
                },
                None,
                Some(feed),
            ),
        };
        let shared = Arc::new(Shared {
            config: serde_json::to_string(&config).map_err(ViewError::Encode)?,
            scene,
            live,
            stats: Stats::default(),
        });
        let (stop, stopped) = tokio::sync::oneshot::channel();
        let thread = std::thread::Builder::new()
            .name("view".into())
            .spawn(move || serve(listener, shared, stopped))
            .map_err(ViewError::Thread)?;
        Ok(ViewServer {
            addr,
            stop: Some(stop),
            thread: Some(thread),
        })
    }

    /// Where the page is.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address for a browser.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Blocks until the server's thread ends (it does not by itself).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn serve(
    listener: std::net::TcpListener,
    shared: Arc<Shared>,
    stopped: tokio::sync::oneshot::Receiver<()>,
) {
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("quadsitl: view: cannot start its runtime: {e}");
            return;
        }
    };
    runtime.block_on(async move {
        let listener = match tokio::net::TcpListener::from_std(listener) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("quadsitl: view: {e}");
                return;
            }
        };
        let app = Router::new()
            .route("/config.json", get(config))
            .route("/scene.json", get(scene))
            .route("/stats.json", get(stats))
            .route("/ws", get(websocket))
            .route("/publish", axum::routing::post(publish))
            .fallback(get(file))
            .with_state(shared);
        // A stop closes the listener at once and lets requests in flight finish for
        // STOP_GRACE; an open WebSocket (a page still connected) is then dropped with the
        // runtime, so a stop never waits on a browser.
        let (stopping, mut stop_seen) = tokio::sync::watch::channel(false);
        let graceful = {
            let mut seen = stopping.subscribe();
            async move {
                let _ = seen.wait_for(|s| *s).await;
            }
        };
        let serving = axum::serve(listener, app).with_graceful_shutdown(graceful);
        let stop = async {
            let _ = stopped.await;
            let _ = stopping.send(true);
            let _ = stop_seen.wait_for(|s| *s).await;
            tokio::time::sleep(STOP_GRACE).await;
        };
        tokio::select! {
            served = serving => {
                if let Err(e) = served {
                    eprintln!("quadsitl: view: {e}");
                }
            }
            () = stop => {}
        }
    });
}

fn json(body: String) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

async fn config(State(s): State<Arc<Shared>>) -> Response {
    json(s.config.clone())
}

async fn scene(State(s): State<Arc<Shared>>) -> Response {
    match &s.scene {
        Some(scene) => json(scene.clone()),
        None => (StatusCode::NOT_FOUND, "a live view has no recorded scene").into_response(),
    }
}

async fn stats(State(s): State<Arc<Shared>>) -> Response {
    let st = &s.stats;
    json(
        serde_json::json!({
            "junk": st.junk.load(Ordering::Relaxed),
            "pages": st.pages.load(Ordering::Relaxed),
            "updates": st.updates.load(Ordering::Relaxed),
        })
        .to_string(),
    )
}

/// A joining launcher's vehicle state (`sitl --view-join`), into the live feed; a body that
/// is not a [`crate::Publish`] is refused (400) and counted as junk.
async fn publish(State(s): State<Arc<Shared>>, body: axum::body::Bytes) -> Response {
    let Some(feed) = &s.live else {
        return (StatusCode::NOT_FOUND, "a replay takes no vehicles").into_response();
    };
    match serde_json::from_slice::<crate::scene::Publish>(&body) {
        Ok(p) => {
            feed.apply(p);
            StatusCode::NO_CONTENT.into_response()
        }
        Err(e) => {
            s.stats.junk.fetch_add(1, Ordering::Relaxed);
            (StatusCode::BAD_REQUEST, e.to_string()).into_response()
        }
    }
}

async fn file(uri: Uri) -> Response {
    match page::asset(uri.path()) {
        Some(a) => ([(header::CONTENT_TYPE, a.content_type)], a.body).into_response(),
        None => (StatusCode::NOT_FOUND, "no such file").into_response(),
    }
}

async fn websocket(ws: WebSocketUpgrade, State(s): State<Arc<Shared>>) -> Response {
    ws.on_upgrade(move |socket| page_session(socket, s))
}

/// What a page may send.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum Request {
    /// Answered with `{"type":"pong"}`: the page checks the link is alive.
    Ping,
}

/// One page's WebSocket: the live state at [`PAGE_PERIOD`] whenever it changed; what the
/// page sends is answered when known, counted as junk otherwise.
async fn page_session(mut socket: WebSocket, shared: Arc<Shared>) {
    shared.stats.pages.fetch_add(1, Ordering::Relaxed);
    let mut ticks = tokio::time::interval(PAGE_PERIOD);
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut cursor = crate::live::Cursor::default();
    loop {
        tokio::select! {
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Text(t))) => {
                    if let Ok(Request::Ping) = serde_json::from_str::<Request>(t.as_str()) {
                        if socket.send(Message::Text(r#"{"type":"pong"}"#.into())).await.is_err() {
                            break;
                        }
                    } else {
                        shared.stats.junk.fetch_add(1, Ordering::Relaxed);
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    shared.stats.junk.fetch_add(1, Ordering::Relaxed);
                }
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                // A frame the protocol refuses (text that is not UTF-8, a message too big)
                // is junk too; RFC 6455 (§8.1) fails the connection there, and the
                // WebSocket ends with it. A connection that broke is not junk.
                Some(Err(e)) => {
                    if refused_frame(e) {
                        shared.stats.junk.fetch_add(1, Ordering::Relaxed);
                    }
                    break;
                }
                Some(Ok(Message::Close(_))) | None => break,
            },
            _ = ticks.tick() => {
                let Some(feed) = &shared.live else { continue };
                let Some(update) = cursor.update(feed) else { continue };
                if socket.send(Message::Text(update.into())).await.is_err() {
                    break;
                }
                shared.stats.updates.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    shared.stats.pages.fetch_sub(1, Ordering::Relaxed);
}

/// Whether a WebSocket's read failed on a frame the protocol refuses (text that is not
/// UTF-8, a message too big, a malformed frame), rather than in the connection under it.
fn refused_frame(e: axum::Error) -> bool {
    use tungstenite::error::{Error, ProtocolError};
    match e.into_inner().downcast::<Error>().map(|e| *e) {
        Ok(Error::Utf8(_) | Error::Capacity(_) | Error::AttackAttempt) => true,
        Ok(Error::Protocol(p)) => !matches!(p, ProtocolError::ResetWithoutClosingHandshake),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use std::io::{Read, Write};
    use std::net::{Ipv4Addr, TcpStream};

    use super::*;
    use crate::scene::{Sample, VehicleModel};

    fn get(addr: SocketAddr, path: &str) -> String {
        let mut s = TcpStream::connect(addr).expect("connect");
        write!(
            s,
            "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
        )
        .expect("send");
        let mut out = String::new();
        s.read_to_string(&mut out).expect("read");
        out
    }

    fn local() -> SocketAddr {
        SocketAddr::from((Ipv4Addr::LOCALHOST, 0))
    }

    #[test]
    fn serves_the_page_its_bundle_and_the_replay_scene() {
        let server = ViewServer::start(local(), Content::Replay(Scene::default())).expect("start");
        let page = get(server.addr(), "/");
        assert!(
            page.starts_with("HTTP/1.1 200") && page.contains("/view.js"),
            "{page}"
        );
        let bundle = get(server.addr(), "/three.bundle.js");
        assert!(bundle.contains("text/javascript") && bundle.contains("three.js 0.187.0"));
        assert!(get(server.addr(), "/three-LICENSE").contains("MIT"));
        assert!(get(server.addr(), "/config.json").contains(r#"{"kind":"replay"}"#));
        assert!(get(server.addr(), "/scene.json").contains(r#""tracks":[]"#));
        assert!(get(server.addr(), "/nothing").starts_with("HTTP/1.1 404"));
    }

    fn live() -> Content {
        Content::Live {
            feed: LiveFeed::new(),
            home: Home {
                lat_deg: 47.397742,
                lon_deg: 8.545594,
                alt_amsl_m: 488.0,
            },
        }
    }

    #[test]
    fn a_live_page_says_its_home() {
        let server = ViewServer::start(local(), live()).expect("start");
        let response = get(server.addr(), "/config.json");
        let body = response.split_once("\r\n\r\n").expect("a body").1;
        let config: PageConfig = serde_json::from_str(body).expect("json");
        assert_eq!(config.kind, PageKind::Live);
        let home = config.home.expect("a home");
        assert_eq!(
            [home.lat_deg, home.lon_deg, home.alt_amsl_m],
            [47.397742, 8.545594, 488.0]
        );
    }

    #[test]
    fn a_port_in_use_is_an_error_naming_it() {
        let first = ViewServer::start(local(), live()).expect("start");
        let e = ViewServer::start(first.addr(), live())
            .err()
            .expect("the port is taken")
            .to_string();
        assert!(
            e.contains(&first.addr().to_string()) && e.contains("in use"),
            "{e}"
        );
    }

    #[test]
    fn a_page_is_sent_only_what_changed() {
        let feed = LiveFeed::new();
        let mut cursor = crate::live::Cursor::default();
        assert!(cursor.update(&feed).is_none(), "nothing published yet");
        feed.add_vehicle(VehicleModel {
            system_id: 3,
            airframe: "quad-x".into(),
            rotors: Vec::new(),
        });
        let sample = |t_s| Sample {
            t_s,
            system_id: 3,
            position_ned_m: [1.0, 2.0, -3.0],
            attitude: [1.0, 0.0, 0.0, 0.0],
            motors: Vec::new(),
            rotor_failed: Vec::new(),
            mode: "POSCTL".into(),
            armed: true,
            failsafe: false,
        };
        feed.publish(sample(1.0));
        feed.publish(sample(2.0));
        let first: serde_json::Value =
            serde_json::from_str(&cursor.update(&feed).expect("new")).expect("json");
        assert_eq!(first["vehicles"][0]["system_id"], 3);
        // Only the latest of the two samples: the page gets the state, not a backlog.
        assert_eq!(first["samples"].as_array().map(Vec::len), Some(1));
        assert_eq!(first["samples"][0]["t_s"], 2.0);
        assert!(cursor.update(&feed).is_none(), "unchanged");
        feed.publish(sample(3.0));
        let next: serde_json::Value =
            serde_json::from_str(&cursor.update(&feed).expect("new")).expect("json");
        assert!(next.get("vehicles").is_none() && next.get("missions").is_none());
        assert_eq!(next["samples"][0]["t_s"], 3.0);
        // Each vehicle's plan is its own: a new one is sent once, even one of as many
        // points as the last, and another vehicle's plan neither replaces it nor sends it
        // again.
        let mission = |north_m| crate::scene::Mission {
            waypoints_ned_m: vec![[north_m, 0.0, -5.0]],
            ..Default::default()
        };
        let sent_missions = |cursor: &mut crate::live::Cursor| -> Vec<(u64, f64)> {
            let update: serde_json::Value =
                serde_json::from_str(&cursor.update(&feed).expect("new")).expect("json");
            update["missions"]
                .as_array()
                .map(|all| {
                    all.iter()
                        .map(|m| {
                            let id = m["system_id"].as_u64().expect("an id");
                            let points = m["mission"]["waypoints_ned_m"].as_array();
                            let north = points
                                .and_then(|p| p.first())
                                .map_or(f64::NAN, |p| p[0].as_f64().expect("a number"));
                            (id, north)
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        feed.set_mission(3, mission(10.0));
        assert_eq!(sent_missions(&mut cursor), [(3, 10.0)]);
        feed.set_mission(3, mission(20.0));
        assert_eq!(sent_missions(&mut cursor), [(3, 20.0)]);
        // A joining launcher's plan comes with its post.
        feed.apply(crate::scene::Publish {
            mission: Some(crate::scene::VehicleMission {
                system_id: 4,
                mission: mission(30.0),
            }),
            ..Default::default()
        });
        assert_eq!(sent_missions(&mut cursor), [(4, 30.0)]);
        feed.publish(sample(4.0));
        assert_eq!(sent_missions(&mut cursor), [], "unchanged: not sent again");
        // A page that connects now is sent both; a cleared plan is sent empty.
        let mut late = crate::live::Cursor::default();
        assert_eq!(sent_missions(&mut late), [(3, 20.0), (4, 30.0)]);
        feed.set_mission(4, crate::scene::Mission::default());
        let cleared = sent_missions(&mut late);
        assert!(
            cleared.len() == 1 && cleared[0].0 == 4 && cleared[0].1.is_nan(),
            "{cleared:?}"
        );
    }
}
