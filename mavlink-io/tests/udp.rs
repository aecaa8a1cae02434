//! UDP links on loopback: exchange, partner learning, PX4-style remote, refusals, signing.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use common::*;
use mavlink_io::{LinkError, Sequencer, Signing, UdpLink};

const WAIT: Duration = Duration::from_secs(2);

fn link(sys: u8) -> (UdpLink, SocketAddr) {
    let link = UdpLink::bind("127.0.0.1:0".parse().unwrap(), Sequencer::new(sys, 1)).unwrap();
    let addr = link.local_addr().unwrap();
    (link, addr)
}

#[test]
fn loopback_send_and_recv() {
    let (mut a, a_addr) = link(1);
    let (mut b, _) = link(2);
    let b_addr = b.local_addr().unwrap();
    a.send_to(b_addr, &hil_sensor(4000, 0)).unwrap();
    let (from, h, m) = b.recv(WAIT).unwrap().expect("a frame");
    assert_eq!(from, a_addr);
    assert_eq!((h.system_id, h.component_id, h.sequence), (1, 1, 0));
    assert_eq!(m, hil_sensor(4000, 0));
    assert_eq!(a.tx_stats().frames_sent, 1);
}

#[test]
fn first_writer_becomes_partner_and_stays() {
    let (mut plant, plant_addr) = link(1);
    let (mut autopilot, autopilot_addr) = link(2);
    let (mut other, _) = link(3);
    assert_eq!(plant.partner(), None);
    assert!(matches!(plant.send(&heartbeat()), Err(LinkError::NoPeer)));

    autopilot.send_to(plant_addr, &heartbeat()).unwrap();
    assert!(plant.recv(WAIT).unwrap().is_some());
    assert_eq!(plant.partner(), Some(autopilot_addr));

    other.send_to(plant_addr, &command_long()).unwrap();
    let (from, _, _) = plant.recv(WAIT).unwrap().expect("command");
    assert_ne!(from, autopilot_addr);
    assert_eq!(
        plant.partner(),
        Some(autopilot_addr),
        "a second peer does not take over"
    );

    plant.send(&hil_sensor(1, 0)).unwrap();
    let (from, _, m) = autopilot.recv(WAIT).unwrap().expect("stream to partner");
    assert_eq!((from, m), (plant_addr, hil_sensor(1, 0)));
}

#[test]
fn a_connected_link_hears_only_its_remote_and_names_it() {
    let (mut plant, plant_addr) = link(1);
    let (autopilot, autopilot_addr) = link(2);
    let (mut stranger, _) = link(3);
    let mut autopilot = autopilot.with_remote(plant_addr).connect_remote().unwrap();
    autopilot.send(&heartbeat()).unwrap();
    let (from, _, _) = plant.recv(WAIT).unwrap().expect("the connected send");
    assert_eq!(from, autopilot_addr);

    // A stranger's datagram is dropped by the kernel; the plant's comes through, named.
    stranger.send_to(autopilot_addr, &command_long()).unwrap();
    plant.send(&hil_sensor(4000, 0)).unwrap();
    let (from, _, m) = autopilot.recv(WAIT).unwrap().expect("the plant's frame");
    assert_eq!((from, m), (plant_addr, hil_sensor(4000, 0)));
    assert!(autopilot.recv(Duration::from_millis(50)).unwrap().is_none());
}

#[test]
fn garbage_does_not_make_a_partner() {
    let (mut l, addr) = link(1);
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    raw.send_to(&[0xFD, 0x09, 0x00, 0x12, 0x34], addr).unwrap();
    raw.send_to(b"hello", addr).unwrap();
    let deadline = Instant::now() + WAIT;
    while l.rx_stats().garbage_bytes < 10 && Instant::now() < deadline {
        l.poll(Duration::from_millis(20), &mut |_, _, _| {
            panic!("no frame expected")
        })
        .unwrap();
    }
    assert_eq!(l.rx_stats().garbage_bytes, 10);
    assert_eq!(l.rx_stats().truncated, 1);
    assert_eq!(l.partner(), None);
}

#[test]
fn configured_remote_gets_the_stream_until_a_partner_writes() {
    let (mut gcs, gcs_addr) = link(255);
    let (mut api, api_addr) = link(254);
    let (vehicle, _) = link(1);
    let mut vehicle = vehicle.with_remote(gcs_addr);
    assert_eq!(vehicle.destination(), Some(gcs_addr));
    vehicle.send(&heartbeat()).unwrap();
    assert!(gcs.recv(WAIT).unwrap().is_some(), "speaks first, PX4-style");

    let vehicle_addr = vehicle.local_addr().unwrap();
    api.send_to(vehicle_addr, &heartbeat()).unwrap();
    assert!(vehicle.recv(WAIT).unwrap().is_some());
    assert_eq!(
        vehicle.destination(),
        Some(api_addr),
        "the writer is the partner now"
    );
}

#[test]
fn several_frames_in_one_datagram_come_out_in_order() {
    let (mut l, addr) = link(1);
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut buf = Vec::new();
    for t in 0..3 {
        mavlink_io::encode(header(t as u8), &hil_sensor(t, 0), &mut buf);
    }
    raw.send_to(&buf, addr).unwrap();
    for t in 0..3u64 {
        let wait = if t == 0 { WAIT } else { Duration::ZERO };
        let (_, h, m) = l.recv(wait).unwrap().expect("queued frame");
        assert_eq!((u64::from(h.sequence), m), (t, hil_sensor(t, 0)));
    }
    assert!(l.recv(Duration::ZERO).unwrap().is_none());
}

#[test]
fn poll_respects_its_timeout() {
    let (mut l, _) = link(1);
    let t0 = Instant::now();
    assert_eq!(
        l.poll(Duration::from_millis(30), &mut |_, _, _| {})
            .unwrap(),
        0
    );
    let waited = t0.elapsed();
    assert!(waited >= Duration::from_millis(25), "{waited:?}");
    assert!(waited < Duration::from_millis(500), "{waited:?}");
    assert_eq!(l.poll(Duration::ZERO, &mut |_, _, _| {}).unwrap(), 0);
}

#[test]
fn a_wait_on_time_ends_on_time_not_on_a_scheduler_tick() {
    // A read's SO_RCVTIMEO counts ticks: at 250 Hz a 2 ms wait takes 8 ms. ppoll keeps to
    // the clock, so of five 2 ms waits the middle one ends well before a tick's rounding.
    let (mut l, _) = link(1);
    let mut waits: Vec<Duration> = (0..5)
        .map(|_| {
            let t0 = Instant::now();
            let got = l.poll_one_on_time(Duration::from_millis(2), &mut |_, _, _| {});
            assert_eq!(got.unwrap(), 0);
            t0.elapsed()
        })
        .collect();
    waits.sort();
    assert!(waits[0] >= Duration::from_millis(2), "{waits:?}");
    assert!(waits[2] < Duration::from_millis(6), "{waits:?}");
    // What comes within the wait is read at once.
    let (mut peer, _) = link(2);
    peer.send_to(l.local_addr().unwrap(), &hil_sensor(4000, 0))
        .unwrap();
    let mut frames = Vec::new();
    let n = l
        .poll_one_on_time(WAIT, &mut |_, _, m| frames.push(m))
        .unwrap();
    assert_eq!((n, frames), (1, vec![hil_sensor(4000, 0)]));
}

#[test]
fn a_wait_on_several_links_says_which_spoke() {
    let (a, _) = link(1);
    let (mut b, _) = link(2);
    let (mut peer, _) = link(3);
    // Nothing comes: the wait ends after its time-out with no link named.
    let t0 = Instant::now();
    assert_eq!(
        UdpLink::wait_any([&a, &b], Duration::from_millis(20)).unwrap(),
        0
    );
    assert!(t0.elapsed() >= Duration::from_millis(20));
    // A datagram to the second link: bit 1, and it is there to read.
    peer.send_to(b.local_addr().unwrap(), &hil_sensor(8000, 0))
        .unwrap();
    assert_eq!(UdpLink::wait_any([&a, &b], WAIT).unwrap(), 0b10);
    let (_, _, m) = b.recv(Duration::ZERO).unwrap().expect("the frame");
    assert_eq!(m, hil_sensor(8000, 0));
    // More links than one wait takes: an error, not a wait on some of them.
    let many: Vec<UdpLink> = (0..9).map(|i| link(10 + i).0).collect();
    assert!(UdpLink::wait_any(&many, Duration::ZERO).is_err());
}

#[test]
fn unknown_command_gets_unsupported_ack_to_its_sender() {
    let (mut vehicle, addr) = link(1);
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    raw.set_read_timeout(Some(WAIT)).unwrap();
    let mut cmd = vec![0xFD, 33, 0, 0, 9, 255, 190, 76, 0, 0];
    let mut payload = [0u8; 33];
    payload[28..30].copy_from_slice(&45_678u16.to_le_bytes());
    payload[30] = 1;
    cmd.extend_from_slice(&payload);
    let crc = mavlink_io::mavlink::calculate_crc(&cmd[1..], 152);
    cmd.extend_from_slice(&crc.to_le_bytes());
    raw.send_to(&cmd, addr).unwrap();
    let deadline = Instant::now() + WAIT;
    while vehicle.rx_stats().unknown_command == 0 && Instant::now() < deadline {
        vehicle
            .poll(Duration::from_millis(20), &mut |_, _, _| {})
            .unwrap();
    }
    let mut ack = [0u8; 300];
    let (n, from) = raw.recv_from(&mut ack).expect("an ACK comes back");
    assert_eq!(from, addr);
    assert_eq!(
        &ack[7..13],
        &[77, 0, 0, 0x6E, 0xB2, 3],
        "COMMAND_ACK 45678 UNSUPPORTED"
    );
    assert_eq!(&ack[18..20], &[255, 190], "addressed to the sender");
    assert!(n >= 22);
}

#[test]
fn signed_link_drops_unsigned_commands() {
    let key = [3u8; 32];
    let (mut vehicle, vehicle_addr) = link(1);
    let (mut gcs, _) = link(255);
    let (mut stranger, _) = link(254);
    vehicle.set_signing(Some(Signing::new(key, 0)));
    gcs.set_signing(Some(Signing::new(key, 1)));
    gcs.send_to(vehicle_addr, &command_long()).unwrap();
    stranger.send_to(vehicle_addr, &command_long()).unwrap();
    stranger.send_to(vehicle_addr, &heartbeat()).unwrap();
    let mut got = Vec::new();
    let deadline = Instant::now() + WAIT;
    while got.len() < 2 && Instant::now() < deadline {
        vehicle
            .poll(Duration::from_millis(20), &mut |from, _, m| {
                got.push((from, m))
            })
            .unwrap();
    }
    assert_eq!(got.len(), 2, "signed command and unsigned heartbeat");
    assert!(got.iter().any(|(_, m)| same(m, &command_long())));
    assert_eq!(vehicle.rx_stats().unsigned_dropped, 1);
}

#[test]
fn ipv6_loopback_exchange_learns_the_v6_partner() {
    let any: SocketAddr = "[::1]:0".parse().unwrap();
    let (Ok(mut plant), Ok(mut autopilot)) = (
        UdpLink::bind(any, Sequencer::new(1, 51)),
        UdpLink::bind(any, Sequencer::new(1, 1)),
    ) else {
        eprintln!("no IPv6 loopback here: skipped");
        return;
    };
    let plant_addr = plant.local_addr().unwrap();
    let autopilot_addr = autopilot.local_addr().unwrap();
    autopilot.send_to(plant_addr, &heartbeat()).unwrap();
    let (from, _, _) = plant.recv(WAIT).unwrap().expect("a frame over ::1");
    assert_eq!(from, autopilot_addr);
    assert_eq!(plant.partner(), Some(autopilot_addr));
    plant.send(&hil_sensor(4000, 0)).unwrap();
    let (from, _, m) = autopilot.recv(WAIT).unwrap().expect("the answer");
    assert_eq!((from, m), (plant_addr, hil_sensor(4000, 0)));
    assert!(plant.recv(Duration::ZERO).unwrap().is_none());
}

#[test]
fn a_batch_goes_out_packed_into_full_datagrams_in_order() {
    let (a, _) = link(1);
    // A plain socket on the other end, to see the datagrams themselves.
    let raw = UdpSocket::bind("127.0.0.1:0").unwrap();
    raw.set_read_timeout(Some(WAIT)).unwrap();
    let mut a = a.with_remote(raw.local_addr().unwrap());
    // HIL_SENSOR frames are 77 bytes here: 18 fit in 1,400 bytes, so 40 take three datagrams.
    let msgs: Vec<_> = (0..40).map(|i| hil_sensor(1000 * (i + 1), 0)).collect();
    a.send_batch(&msgs).unwrap();
    assert_eq!(a.tx_stats().frames_sent, 40);
    let mut buf = [0u8; 4096];
    let mut sizes = Vec::new();
    let mut decoded = Vec::new();
    for _ in 0..3 {
        let (n, _) = raw.recv_from(&mut buf).unwrap();
        sizes.push(n);
        let mut stats = mavlink_io::RxStats::default();
        mavlink_io::decode_datagram(&buf[..n], &mut stats, &mut |_h, m| decoded.push(m));
    }
    assert_eq!(decoded, msgs, "every frame, in order");
    let frame = sizes[2] / 4;
    assert_eq!(
        sizes,
        [18 * frame, 18 * frame, 4 * frame],
        "frames of {frame} bytes"
    );
    assert!(
        sizes[0] <= mavlink_io::MAX_BATCH_BYTES && sizes[0] + frame > mavlink_io::MAX_BATCH_BYTES
    );
}
