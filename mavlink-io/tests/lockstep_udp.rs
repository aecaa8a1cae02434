//! SPEC §3 lockstep over real UDP sockets, with answers lost on purpose.

mod common;

use std::time::{Duration, Instant};

use common::*;
use mavlink_io::{
    AnswerVerdict, LockstepClient, LockstepServer, Message, SensorVerdict, Sequencer, UdpLink,
};

#[test]
fn lost_answers_are_recovered_by_resend_and_no_frame_steps_twice() {
    let any = "127.0.0.1:0".parse().unwrap();
    let mut plant = UdpLink::bind(any, Sequencer::new(1, 51)).unwrap();
    let mut autopilot = UdpLink::bind(any, Sequencer::new(1, 1)).unwrap();
    let plant_addr = plant.local_addr().unwrap();
    autopilot.send_to(plant_addr, &heartbeat()).unwrap(); // the autopilot writes first

    let mut server = LockstepServer::new();
    let mut client = LockstepClient::<Message>::new();
    let mut answers_seen = 0u32;
    let mut stepped = Vec::new();
    let frames = 40u64;
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut t = 0u64;
    let mut outbox = Vec::new();
    let mut duplicates = 0u64;

    while server.counters().accepted < frames && Instant::now() < deadline {
        if server.can_advance() {
            t += 4000;
            // Before the partner is known, the plant waits for the autopilot's heartbeat.
            if plant.partner().is_none() {
                plant
                    .poll(Duration::from_millis(50), &mut |_, _, _| {})
                    .unwrap();
                t -= 4000;
                continue;
            }
            plant.send(&hil_sensor(t, 0)).unwrap();
            server.publish(t, Instant::now());
        } else if server.should_resend(Instant::now()) {
            plant.send(&hil_sensor(t, 0)).unwrap();
            server.mark_sent(Instant::now());
        }

        autopilot
            .poll(Duration::from_millis(2), &mut |_, _, m| {
                let Message::HIL_SENSOR(s) = m else { return };
                let answer = match client.on_sensor_frame(s.time_usec) {
                    SensorVerdict::New => {
                        stepped.push(s.time_usec);
                        let a = actuators(s.time_usec);
                        client.store_answer(s.time_usec, a.clone());
                        a
                    }
                    SensorVerdict::Repeat(a) => a,
                    SensorVerdict::Pending | SensorVerdict::Stale => return,
                };
                answers_seen += 1;
                // Lose every third answer on the way back.
                if !answers_seen.is_multiple_of(3) {
                    outbox.push(answer);
                }
            })
            .unwrap();
        for a in outbox.drain(..) {
            autopilot.send(&a).unwrap();
        }

        plant
            .poll(Duration::from_millis(2), &mut |_, _, m| {
                if let Message::HIL_ACTUATOR_CONTROLS(a) = m
                    && server.on_answer(a.time_usec) == AnswerVerdict::Duplicate
                {
                    duplicates += 1;
                }
            })
            .unwrap();
    }

    let c = server.counters();
    assert_eq!(c.accepted, frames, "{c:?}");
    assert!(c.resends > 0, "lost answers forced resends: {c:?}");
    let mut unique = stepped.clone();
    unique.dedup();
    assert_eq!(unique, stepped, "no frame stepped twice");
    assert_eq!(stepped.len() as u64, frames);
    assert!(client.counters().repeats > 0);
    assert_eq!(duplicates, c.duplicates);
}
