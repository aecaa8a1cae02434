//! `sitl --view`: the live page of the running vehicle, served by the launcher.
//!
//! One loopback UDP socket of the launcher's hears both sources, in a thread of its own:
//! the plant's truth (HIL_STATE_QUATERNION, and ESC_STATUS whose 0 rpm on an armed vehicle is
//! a stopped rotor), asked for by SET_MESSAGE_INTERVAL as any peer of the plant may (SPEC
//! §3); and what the vehicle believes and does (HEARTBEAT's mode and arming, SERVO_OUTPUT_RAW,
//! STATUSTEXT, MISSION_ITEM_REACHED) from the autopilot's extra telemetry output, which the
//! launcher points here with `autopilot --view-link`; and the plan it holds, downloaded
//! over that link whenever MISSION_CURRENT's plan ids change ([`super::plan_fetch`]) and
//! drawn as this vehicle's, in the frame its truth is measured in: the page's home (a
//! joining launcher's is the host page's, [`super::join`]). The truth is asked at 25 Hz
//! of simulated time, or less often when the simulation runs fast enough that the page, sent
//! only each vehicle's latest state at its own rate, would drop most of it
//! ([`super::truth_pace`]): nothing here is on the lockstep path or can slow it.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use airframe::frames::Geodetic;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    ESC_STATUS_DATA, HEARTBEAT_DATA, HIL_STATE_QUATERNION_DATA, MavCmd, MavModeFlag, MavState,
};
use mavlink_io::units::{deg_from_e7, m_from_mm};
use mavlink_io::{Message, Sequencer, UdpLink, command_long};
use viewer::{Content, Event, EventKind, LiveFeed, Sample, ViewServer};

use super::join::Poster;
use super::plan_fetch::PlanFetch;
use super::truth_pace::TruthPace;
use crate::mavlink_client::TextChunks;
use crate::ports;
use crate::sitl::child;

/// How long one wait on the socket blocks, so a stop is seen soon.
const POLL: Duration = Duration::from_millis(50);
/// This listener's MAVLink identity: a ground-station-like peer (MAV_COMP_ID_MISSIONPLANNER).
const SYSTEM_ID: u8 = 255;
const COMPONENT_ID: u8 = 190;

/// Where the vehicle's state goes.
enum Target {
    /// This launcher's own page.
    Local(LiveFeed),
    /// Another launcher's (`--view-join`).
    Remote(Box<Poster>),
}

impl Target {
    fn publish(&mut self, sample: &Sample) {
        match self {
            Target::Local(feed) => feed.publish(sample.clone()),
            Target::Remote(poster) => poster.sample(sample.clone()),
        }
    }

    fn event(&mut self, event: Event) {
        match self {
            Target::Local(feed) => feed.event(event),
            Target::Remote(poster) => poster.event(event),
        }
    }

    /// Sends what waits; the page's home when it moved (a joined view restarted with
    /// another).
    fn flush(&mut self) -> Option<Geodetic> {
        match self {
            Target::Local(_) => None,
            Target::Remote(poster) => poster.flush(),
        }
    }

    /// The plan vehicle `system_id` holds.
    fn set_mission(&mut self, system_id: u8, mission: viewer::Mission) {
        match self {
            Target::Local(feed) => feed.set_mission(system_id, mission),
            Target::Remote(poster) => poster.mission(mission),
        }
    }
}

/// A running live view: the server (or the view joined), and the thread feeding it.
pub struct LiveView {
    /// None when the page is served elsewhere: another launcher's (`--view-join`), or
    /// another vehicle's of this swarm.
    server: Option<(ViewServer, LiveFeed)>,
    url: String,
    system_id: u8,
    link: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl LiveView {
    /// Serves the view on `addr` and listens for vehicle `instance`'s telemetry; `home` is
    /// where the plant's ground truth is measured from, and the page tells it to launchers
    /// that join.
    pub fn start(
        addr: SocketAddr,
        instance: u16,
        airframe: &airframe::Airframe,
        home: Geodetic,
    ) -> Result<LiveView, String> {
        let feed = LiveFeed::new();
        feed.add_vehicle(super::vehicle_model(ports::system_id(instance), airframe));
        let server = child::spawning_on_the_first_cpu(|| {
            let content = Content::Live {
                feed: feed.clone(),
                home: super::page_home(&home),
            };
            ViewServer::start(addr, content).map_err(|e| e.to_string())
        })?;
        let url = server.url();
        let target = Target::Local(feed.clone());
        LiveView::listen(Some((server, feed)), url, target, instance, airframe, home)
    }

    /// Shows vehicle `instance` on the page `host` serves from this launcher (a swarm's
    /// vehicles on one page).
    pub fn beside(
        host: &LiveView,
        instance: u16,
        airframe: &airframe::Airframe,
        home: Geodetic,
    ) -> Result<LiveView, String> {
        let (_, feed) = host
            .server
            .as_ref()
            .ok_or("the view beside which to show it is served elsewhere")?;
        feed.add_vehicle(super::vehicle_model(ports::system_id(instance), airframe));
        let target = Target::Local(feed.clone());
        LiveView::listen(None, host.url.clone(), target, instance, airframe, home)
    }

    /// Shows vehicle `instance` on the live view another launcher serves at `host`, its
    /// truth and plan measured from that page's home, so it is drawn where it is beside the
    /// host's vehicle.
    pub fn join(
        host: SocketAddr,
        instance: u16,
        airframe: &airframe::Airframe,
    ) -> Result<LiveView, String> {
        let model = super::vehicle_model(ports::system_id(instance), airframe);
        let poster = Poster::connect(host, model)?;
        let home = poster.home();
        let url = format!("http://{host}/");
        LiveView::listen(
            None,
            url,
            Target::Remote(Box::new(poster)),
            instance,
            airframe,
            home,
        )
    }

    fn listen(
        server: Option<(ViewServer, LiveFeed)>,
        url: String,
        target: Target,
        instance: u16,
        airframe: &airframe::Airframe,
        home: Geodetic,
    ) -> Result<LiveView, String> {
        let system_id = ports::system_id(instance);
        let local = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 0);
        let socket = UdpLink::bind(local, Sequencer::new(SYSTEM_ID, COMPONENT_ID))
            .map_err(|e| format!("the view's telemetry socket: {e}"))?;
        let link = socket
            .local_addr()
            .map_err(|e| format!("the view's telemetry socket: {e}"))?;
        let stop = Arc::new(AtomicBool::new(false));
        let mut listener = Listener {
            socket,
            target,
            plant: SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), ports::hil_port(instance)),
            home,
            channels: super::rotor_channels(airframe),
            rpm: Vec::new(),
            sample: Sample {
                t_s: 0.0,
                system_id,
                position_ned_m: [0.0; 3],
                attitude: [1.0, 0.0, 0.0, 0.0],
                motors: vec![0.0; airframe.rotors.len()],
                rotor_failed: vec![false; airframe.rotors.len()],
                mode: String::new(),
                armed: false,
                failsafe: false,
            },
            truth_pace: TruthPace::default(),
            texts: TextChunks::default(),
            autopilot: None,
            plan: PlanFetch::new((system_id, crate::gcs::AUTOPILOT_COMPONENT_ID), SYSTEM_ID),
            plan_drawn: false,
            to_autopilot: Vec::new(),
        };
        let stopping = stop.clone();
        // On the first CPU, as the server's (see `spawning_on_the_first_cpu`).
        let thread = child::spawning_on_the_first_cpu(|| {
            std::thread::Builder::new()
                .name("view-telemetry".into())
                .spawn(move || listener.run(&stopping))
        })
        .map_err(|e| format!("the view cannot start its thread: {e}"))?;
        Ok(LiveView {
            server,
            url,
            system_id,
            link,
            stop,
            thread: Some(thread),
        })
    }

    /// Where the autopilot sends its view telemetry (`--view-link`).
    pub fn link_addr(&self) -> SocketAddr {
        self.link
    }

    /// The plan the page draws for this vehicle until it holds one (on a page served
    /// here).
    pub fn set_mission(&self, mission: viewer::Mission) {
        if let Some((_, feed)) = &self.server {
            feed.set_mission(self.system_id, mission);
        }
    }

    /// Where the page is served (None for a joined view).
    pub fn addr(&self) -> Option<SocketAddr> {
        self.server.as_ref().map(|(s, _)| s.addr())
    }

    /// The page's address.
    pub fn url(&self) -> &str {
        &self.url
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Listener {
    socket: UdpLink,
    target: Target,
    plant: SocketAddr,
    /// The page's home: the truth and the plan are measured from it.
    home: Geodetic,
    /// Each rotor's HIL channel, in the page's rotor order.
    channels: Vec<usize>,
    /// The ESCs' latest rpm, by channel.
    rpm: Vec<i32>,
    /// The vehicle's state as last heard, published on each truth sample.
    sample: Sample,
    /// When to ask for the truth, and at what interval: as fast as the page can use it.
    truth_pace: TruthPace,
    texts: TextChunks,
    /// Where the autopilot's view telemetry comes from (its plan is asked for there).
    autopilot: Option<SocketAddr>,
    /// The plan's download.
    plan: PlanFetch,
    /// Whether a fetched plan was drawn yet: until the vehicle holds one, a plan the
    /// launcher drew itself (`fly`'s) stays.
    plan_drawn: bool,
    to_autopilot: Vec<Message>,
}

impl Listener {
    fn run(&mut self, stop: &AtomicBool) {
        let mut heard = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            self.ask_for_truth();
            // Junk and other peers' messages are the codec's to drop; a socket error is
            // waited out (the view is a courtesy and never stops the SITL).
            if self
                .socket
                .poll(POLL, &mut |from, _, msg| heard.push((from, msg)))
                .is_err()
            {
                std::thread::sleep(POLL);
            }
            for (from, msg) in heard.drain(..) {
                self.on_message(from, msg);
            }
            self.plan.tick(Instant::now(), &mut self.to_autopilot);
            self.send_to_autopilot();
            if let Some(home) = self.target.flush() {
                self.home = home;
                self.draw_plan();
            }
        }
    }

    /// SET_MESSAGE_INTERVAL for the truth and the ESCs, while the truth does not come (or
    /// comes, stretched, no more).
    fn ask_for_truth(&mut self) {
        if let Some(interval_us) = self.truth_pace.ask_now(Instant::now()) {
            self.ask_truth_every(interval_us);
        }
    }

    /// SET_MESSAGE_INTERVAL for the truth and the ESCs at `interval_us` of simulated time.
    fn ask_truth_every(&mut self, interval_us: u64) {
        let target = (
            self.sample.system_id,
            crate::plant_server::PLANT_COMPONENT_ID,
        );
        for id in [HIL_STATE_QUATERNION_DATA::ID, ESC_STATUS_DATA::ID] {
            let ask = command_long(
                target,
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
                [id as f32, interval_us as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
            );
            let _ = self.socket.send_to(self.plant, &ask);
        }
    }

    fn on_message(&mut self, from: SocketAddr, msg: Message) {
        let from_plant = from == self.plant;
        if !from_plant && matches!(msg, Message::HEARTBEAT(_)) {
            self.autopilot = Some(from);
        }
        if !from_plant
            && self
                .plan
                .on_message(&msg, Instant::now(), &mut self.to_autopilot)
        {
            self.draw_plan();
        }
        match msg {
            Message::HIL_STATE_QUATERNION(t) if from_plant => self.on_truth(&t),
            Message::ESC_STATUS(e) if from_plant => self.on_escs(&e),
            Message::HEARTBEAT(hb) if !from_plant => self.on_heartbeat(&hb),
            Message::SERVO_OUTPUT_RAW(o) if !from_plant => {
                let commands = crate::gcs::messages::motor_commands(&o);
                for (slot, &channel) in self.sample.motors.iter_mut().zip(&self.channels) {
                    *slot = commands
                        .get(channel)
                        .copied()
                        .flatten()
                        .map_or(0.0, |u| u.clamp(0.0, 1.0));
                }
            }
            Message::STATUSTEXT(t) if !from_plant => {
                if let Some(text) = self.texts.take(&t) {
                    self.event(EventKind::Text, text);
                }
            }
            Message::MISSION_ITEM_REACHED(r) if !from_plant => {
                self.event(
                    EventKind::ItemReached,
                    format!("mission item {} reached", r.seq),
                );
            }
            _ => {}
        }
    }

    /// The requests of the plan's download, to the autopilot once it is heard.
    fn send_to_autopilot(&mut self) {
        if let Some(to) = self.autopilot {
            for m in &self.to_autopilot {
                let _ = self.socket.send_to(to, m);
            }
        }
        self.to_autopilot.clear();
    }

    fn draw_plan(&mut self) {
        let plan = self.plan.plan();
        let empty = plan.mission.items.is_empty() && plan.fence.is_empty() && plan.rally.is_empty();
        if empty && !self.plan_drawn {
            return;
        }
        self.plan_drawn = true;
        let drawn = super::plan::drawn(&plan.mission, &plan.fence, &plan.rally, &self.home);
        self.target.set_mission(self.sample.system_id, drawn);
    }

    fn on_truth(&mut self, t: &HIL_STATE_QUATERNION_DATA) {
        if let Some(interval_us) = self.truth_pace.on_truth(Instant::now(), t.time_usec) {
            self.ask_truth_every(interval_us);
        }
        let at = Geodetic {
            lat_deg: deg_from_e7(t.lat),
            lon_deg: deg_from_e7(t.lon),
            alt_amsl_m: m_from_mm(t.alt),
        };
        self.sample.t_s = t.time_usec as f64 * 1e-6;
        self.sample.position_ned_m = self.home.ned_to(&at).into();
        self.sample.attitude = t.attitude_quaternion.map(f64::from);
        let armed = self.sample.armed;
        for (failed, &channel) in self.sample.rotor_failed.iter_mut().zip(&self.channels) {
            *failed = armed && self.rpm.get(channel) == Some(&0);
        }
        self.target.publish(&self.sample);
    }

    fn on_escs(&mut self, e: &ESC_STATUS_DATA) {
        for (k, &rpm) in e.rpm.iter().enumerate() {
            let channel = usize::from(e.index) + k;
            if channel >= self.rpm.len() {
                self.rpm.resize(channel + 1, -1);
            }
            self.rpm[channel] = rpm;
        }
    }

    fn on_heartbeat(&mut self, hb: &HEARTBEAT_DATA) {
        let mode = crate::gcs::px4_mode::mode_from_custom_word(hb.custom_mode)
            .map_or_else(String::new, |m| m.name().to_string());
        let armed = hb
            .base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
        let failsafe = matches!(
            hb.system_status,
            MavState::MAV_STATE_CRITICAL | MavState::MAV_STATE_EMERGENCY
        );
        if mode != self.sample.mode {
            self.event(EventKind::Mode, format!("mode {mode}"));
        }
        if armed != self.sample.armed {
            self.event(
                EventKind::Arming,
                if armed { "armed" } else { "disarmed" }.into(),
            );
        }
        if failsafe && !self.sample.failsafe {
            self.event(EventKind::Failsafe, "failsafe".into());
        }
        self.sample.mode = mode;
        self.sample.armed = armed;
        self.sample.failsafe = failsafe;
    }

    fn event(&mut self, kind: EventKind, text: String) {
        let event = Event {
            t_s: self.sample.t_s,
            system_id: self.sample.system_id,
            kind,
            text,
        };
        self.target.event(event);
    }
}
