//! Which telemetry goes out when, per link: the SPEC §4 default rates per simulated second,
//! changed by SET_MESSAGE_INTERVAL, and [`build`], which makes any streamed message from
//! the vehicle's status (also for REQUEST_MESSAGE).
//!
//! HEARTBEAT is not scheduled here: the server sends it at 1 Hz of wall-clock time (SPEC
//! §4). MISSION_CURRENT is scheduled here but built by the server from the mission
//! transfer state ([`build`] returns `None` for it).

use autopilot::status::VehicleStatus;
use mavlink_io::Message;
use mavlink_io::mavlink::MessageData;
use mavlink_io::mavlink::dialects::common::{
    ALTITUDE_DATA, ATTITUDE_DATA, ATTITUDE_QUATERNION_DATA, BATTERY_STATUS_DATA, CURRENT_MODE_DATA,
    ESTIMATOR_STATUS_DATA, EXTENDED_SYS_STATE_DATA, GLOBAL_POSITION_INT_DATA, GPS_RAW_INT_DATA,
    HEARTBEAT_DATA, HOME_POSITION_DATA, LOCAL_POSITION_NED_DATA, MISSION_CURRENT_DATA,
    SERVO_OUTPUT_RAW_DATA, SYS_STATUS_DATA, SYSTEM_TIME_DATA, VFR_HUD_DATA,
};

use super::{messages, px4_mode};

/// Why SET_MESSAGE_INTERVAL was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StreamError {
    /// Not a message this link streams (the caller answers UNSUPPORTED).
    #[error("message {0} is not streamed")]
    NotStreamed(u32),
    /// An interval below −1 µs (the caller answers DENIED).
    #[error("interval {0} µs is not −1, 0 or positive")]
    BadInterval(i32),
}

/// µs between messages at `hz_x10` / 10 per simulated second.
const fn every(hz_x10: u64) -> u64 {
    10_000_000 / hz_x10
}

/// The streams and their default intervals (SPEC §4; rates ×10 so 0.5 Hz is whole).
/// CURRENT_MODE at 0.5 Hz (and on change) is what the standard-modes protocol asks for.
const DEFAULTS: [(u32, u64); 16] = [
    (SYS_STATUS_DATA::ID, every(20)),
    (ATTITUDE_DATA::ID, every(500)),
    (ATTITUDE_QUATERNION_DATA::ID, every(500)),
    (LOCAL_POSITION_NED_DATA::ID, every(300)),
    (GLOBAL_POSITION_INT_DATA::ID, every(300)),
    (GPS_RAW_INT_DATA::ID, every(50)),
    (VFR_HUD_DATA::ID, every(50)),
    (ALTITUDE_DATA::ID, every(100)),
    (HOME_POSITION_DATA::ID, every(5)),
    (EXTENDED_SYS_STATE_DATA::ID, every(20)),
    (BATTERY_STATUS_DATA::ID, every(10)),
    (ESTIMATOR_STATUS_DATA::ID, every(20)),
    (SERVO_OUTPUT_RAW_DATA::ID, every(100)),
    (MISSION_CURRENT_DATA::ID, every(10)),
    (SYSTEM_TIME_DATA::ID, every(10)),
    (CURRENT_MODE_DATA::ID, every(5)),
];

/// One stream's schedule.
#[derive(Debug, Clone, Copy)]
struct Stream {
    id: u32,
    /// µs between messages; `None`: disabled.
    interval_us: Option<u64>,
    /// Simulated time the next one is due, µs; `None`: due on the next call, and the phase
    /// starts there (new, or just (re)configured).
    next_us: Option<u64>,
    /// Due on the next call without moving the phase (the content changed).
    pending: bool,
}

/// The telemetry schedule of one link, in simulated time.
#[derive(Debug, Clone)]
pub struct Streams {
    streams: [Stream; DEFAULTS.len()],
}

impl Default for Streams {
    fn default() -> Self {
        Self::new()
    }
}

impl Streams {
    /// Every stream at its default rate, each due on the first call.
    pub fn new() -> Self {
        Self {
            streams: DEFAULTS.map(|(id, interval)| Stream {
                id,
                interval_us: Some(interval),
                next_us: None,
                pending: false,
            }),
        }
    }

    /// Only the streams `ids` at their default rates, the rest disabled (a client may still
    /// enable them by SET_MESSAGE_INTERVAL).
    pub fn only(ids: &[u32]) -> Self {
        let mut streams = Self::new();
        for s in &mut streams.streams {
            if !ids.contains(&s.id) {
                s.interval_us = None;
            }
        }
        streams
    }

    fn stream_mut(&mut self, msg_id: u32) -> Option<&mut Stream> {
        self.streams.iter_mut().find(|s| s.id == msg_id)
    }

    /// SET_MESSAGE_INTERVAL: −1 disables, 0 restores the default, > 0 sets the interval in
    /// simulated µs. A (re)enabled stream is due on the next call.
    pub fn set_interval(&mut self, msg_id: u32, interval_us: i32) -> Result<(), StreamError> {
        let default = DEFAULTS
            .iter()
            .find(|(id, _)| *id == msg_id)
            .map(|&(_, d)| d)
            .ok_or(StreamError::NotStreamed(msg_id))?;
        let interval = match interval_us {
            -1 => None,
            0 => Some(default),
            i if i > 0 => Some(i as u64),
            i => return Err(StreamError::BadInterval(i)),
        };
        let s = self
            .stream_mut(msg_id)
            .ok_or(StreamError::NotStreamed(msg_id))?;
        s.interval_us = interval;
        s.next_us = None;
        Ok(())
    }

    /// The interval for GET_MESSAGE_INTERVAL / MESSAGE_INTERVAL: µs, −1 when disabled,
    /// `None` for a message not streamed here.
    pub fn interval_us(&self, msg_id: u32) -> Option<i64> {
        let s = self.streams.iter().find(|s| s.id == msg_id)?;
        Some(s.interval_us.map_or(-1, |i| i as i64))
    }

    /// Calls `out` with each message id due at `sim_us`. Each stream keeps its own phase
    /// (so a 30 Hz stream sends 30 a second from 250 Hz frames); one that fell more than a
    /// period behind (a pause, a jump in time) sends once and restarts its phase from now,
    /// never a burst.
    pub fn due(&mut self, sim_us: u64, out: &mut impl FnMut(u32)) {
        for s in &mut self.streams {
            let Some(interval) = s.interval_us else {
                continue;
            };
            // Time ran backwards (a new run on the same link): restart the phase.
            let ran_backwards = s
                .next_us
                .is_some_and(|n| n > sim_us.saturating_add(interval));
            if ran_backwards {
                s.next_us = None;
            }
            let on_phase = s.next_us.is_none_or(|n| sim_us >= n);
            if !(on_phase || s.pending) {
                continue;
            }
            out(s.id);
            s.pending = false;
            if on_phase {
                let next = s.next_us.unwrap_or(sim_us).saturating_add(interval);
                s.next_us = Some(if next <= sim_us {
                    sim_us.saturating_add(interval)
                } else {
                    next
                });
            }
        }
    }

    /// Makes a stream due on the next call (HOME_POSITION when home moves, MISSION_CURRENT
    /// when the item changes, CURRENT_MODE on a mode change); its phase is kept. Nothing for
    /// a disabled or unknown stream.
    pub fn mark_changed(&mut self, msg_id: u32) {
        if let Some(s) = self.stream_mut(msg_id) {
            s.pending = s.interval_us.is_some();
        }
    }
}

/// Builds message `msg_id` from the vehicle's status (`unix_us`: the wall clock the edge
/// read, for SYSTEM_TIME). `None` for a message with nothing to say yet (no origin, home or
/// battery), for MISSION_CURRENT (the server builds it from the mission state), and for
/// ids not built from the status (AUTOPILOT_VERSION, AVAILABLE_MODES: see
/// [`super::service`] and [`super::px4_mode`]).
pub fn build(msg_id: u32, status: &VehicleStatus, unix_us: u64) -> Option<Message> {
    Some(match msg_id {
        HEARTBEAT_DATA::ID => messages::heartbeat(status),
        SYS_STATUS_DATA::ID => messages::sys_status(status),
        ATTITUDE_DATA::ID => messages::attitude(status),
        ATTITUDE_QUATERNION_DATA::ID => messages::attitude_quaternion(status),
        LOCAL_POSITION_NED_DATA::ID => messages::local_position_ned(status),
        GLOBAL_POSITION_INT_DATA::ID => return messages::global_position_int(status),
        GPS_RAW_INT_DATA::ID => messages::gps_raw_int(status),
        VFR_HUD_DATA::ID => messages::vfr_hud(status),
        ALTITUDE_DATA::ID => messages::altitude(status),
        HOME_POSITION_DATA::ID => return messages::home_position(status),
        EXTENDED_SYS_STATE_DATA::ID => messages::extended_sys_state(status),
        BATTERY_STATUS_DATA::ID => return messages::battery_status(status),
        ESTIMATOR_STATUS_DATA::ID => messages::estimator_status(status),
        SERVO_OUTPUT_RAW_DATA::ID => messages::servo_output_raw(status),
        SYSTEM_TIME_DATA::ID => messages::system_time(status, unix_us),
        CURRENT_MODE_DATA::ID => px4_mode::current_mode(status.mode, None),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gcs::fixture::status;
    use mavlink_io::mavlink::Message as _;

    /// Counts per id over `secs` simulated seconds of 250 Hz frames.
    fn run(streams: &mut Streams, from_us: u64, secs: u64) -> std::collections::HashMap<u32, u32> {
        let mut counts = std::collections::HashMap::new();
        let frames = secs * 250;
        for k in 0..frames {
            streams.due(from_us + k * 4000, &mut |id| {
                *counts.entry(id).or_insert(0) += 1
            });
        }
        counts
    }

    #[test]
    fn default_rates_over_ten_simulated_seconds() {
        let mut s = Streams::new();
        let counts = run(&mut s, 1_000_000, 10);
        let want = [
            (SYS_STATUS_DATA::ID, 20.0),
            (ATTITUDE_DATA::ID, 500.0),
            (ATTITUDE_QUATERNION_DATA::ID, 500.0),
            (LOCAL_POSITION_NED_DATA::ID, 300.0),
            (GLOBAL_POSITION_INT_DATA::ID, 300.0),
            (GPS_RAW_INT_DATA::ID, 50.0),
            (VFR_HUD_DATA::ID, 50.0),
            (ALTITUDE_DATA::ID, 100.0),
            (HOME_POSITION_DATA::ID, 5.0),
            (EXTENDED_SYS_STATE_DATA::ID, 20.0),
            (BATTERY_STATUS_DATA::ID, 10.0),
            (ESTIMATOR_STATUS_DATA::ID, 20.0),
            (SERVO_OUTPUT_RAW_DATA::ID, 100.0),
            (MISSION_CURRENT_DATA::ID, 10.0),
            (SYSTEM_TIME_DATA::ID, 10.0),
        ];
        for (id, n) in want {
            let got = f64::from(counts.get(&id).copied().unwrap_or(0));
            assert!((got - n).abs() <= 1.0, "id {id}: {got} in 10 s, want {n}");
        }
        assert_eq!(counts.get(&HOME_POSITION_DATA::ID), Some(&5));
        assert!(!counts.contains_key(&HEARTBEAT_DATA::ID));
    }

    #[test]
    fn frames_between_due_times_change_nothing() {
        // At 1 kHz frames most calls fall between two due times; the counts are those of
        // 250 Hz frames.
        let mut fast = Streams::new();
        let mut counts = std::collections::HashMap::new();
        for k in 0..10_000u64 {
            fast.due(1_000_000 + k * 1000, &mut |id| {
                *counts.entry(id).or_insert(0) += 1
            });
        }
        let slow = run(&mut Streams::new(), 1_000_000, 10);
        for (id, n) in slow {
            let got: u32 = counts.get(&id).copied().unwrap_or(0);
            assert!(
                got.abs_diff(n) <= 1,
                "id {id}: {got} at 1 kHz, {n} at 250 Hz"
            );
        }
    }

    #[test]
    fn only_the_streams_named_go_and_a_client_may_enable_the_rest() {
        let mut s = Streams::only(&[SERVO_OUTPUT_RAW_DATA::ID, MISSION_CURRENT_DATA::ID]);
        let counts = run(&mut s, 1_000_000, 10);
        let mut ids: Vec<u32> = counts.keys().copied().collect();
        ids.sort();
        assert_eq!(
            ids,
            vec![SERVO_OUTPUT_RAW_DATA::ID, MISSION_CURRENT_DATA::ID]
        );
        assert_eq!(counts[&SERVO_OUTPUT_RAW_DATA::ID], 100);
        s.set_interval(ATTITUDE_DATA::ID, 0).unwrap();
        assert_eq!(s.interval_us(ATTITUDE_DATA::ID), Some(20_000));
    }

    #[test]
    fn set_interval_disables_restores_and_sets() {
        let mut s = Streams::new();
        let att = ATTITUDE_DATA::ID;
        assert_eq!(s.interval_us(att), Some(20_000));
        s.set_interval(att, -1).unwrap();
        assert_eq!(s.interval_us(att), Some(-1));
        assert!(!run(&mut s, 0, 2).contains_key(&att));
        s.mark_changed(att); // disabled stays disabled
        assert!(!run(&mut s, 2_000_000, 1).contains_key(&att));

        s.set_interval(att, 100_000).unwrap();
        assert_eq!(s.interval_us(att), Some(100_000));
        let n = run(&mut s, 3_000_000, 10)[&att];
        assert!((99..=101).contains(&n), "{n}");

        s.set_interval(att, 0).unwrap();
        assert_eq!(s.interval_us(att), Some(20_000));

        assert_eq!(
            s.set_interval(HEARTBEAT_DATA::ID, 1000),
            Err(StreamError::NotStreamed(0))
        );
        assert_eq!(
            s.set_interval(9999, 1000),
            Err(StreamError::NotStreamed(9999))
        );
        assert_eq!(s.set_interval(att, -2), Err(StreamError::BadInterval(-2)));
        assert_eq!(s.interval_us(9999), None);
    }

    #[test]
    fn no_burst_after_a_pause_and_changes_are_due_at_once() {
        let mut s = Streams::new();
        run(&mut s, 0, 1);
        // A 5 s hold: one ATTITUDE when it resumes, then 50 Hz again.
        let mut n = 0;
        s.due(6_000_000, &mut |id| n += u32::from(id == ATTITUDE_DATA::ID));
        assert_eq!(n, 1);
        n = 0;
        s.due(6_004_000, &mut |id| n += u32::from(id == ATTITUDE_DATA::ID));
        assert_eq!(n, 0);

        let mut got = Vec::new();
        s.mark_changed(HOME_POSITION_DATA::ID);
        s.due(6_008_000, &mut |id| got.push(id));
        assert!(got.contains(&HOME_POSITION_DATA::ID));
        got.clear();
        s.due(6_012_000, &mut |id| got.push(id));
        assert!(!got.contains(&HOME_POSITION_DATA::ID));

        // Time going backwards (a new run) does not stall the streams.
        let counts = run(&mut s, 0, 1);
        assert!(counts[&ATTITUDE_DATA::ID] >= 49);
    }

    #[test]
    fn build_makes_every_scheduled_message_but_mission_current() {
        let st = status();
        for (id, _) in DEFAULTS {
            let m = build(id, &st, 1_700_000_000_000_000);
            if id == MISSION_CURRENT_DATA::ID {
                assert!(m.is_none());
            } else {
                let m = m.unwrap_or_else(|| panic!("id {id}"));
                assert_eq!(m.message_id(), id);
            }
        }
        assert!(build(HEARTBEAT_DATA::ID, &st, 0).is_some());
        assert!(build(9999, &st, 0).is_none());
    }
}
