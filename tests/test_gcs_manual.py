"""MANUAL_CONTROL (QGC's virtual joystick or a gamepad) over the API link steers POSCTL, and
sticks that stop arriving count as centred after COM_RC_LOSS_T: the vehicle holds. TIMESYNC
is answered with the simulated clock."""

import time

from gcs_client import Gcs, horizontal_distance_m, mavlink
from test_gcs_pymavlink import ACCEPTED, connect, expect, gcs_for  # noqa: F401


def test_manual_control_steers_posctl_and_lost_sticks_hold(start_sitl, gcs_for):  # noqa: F811
    sitl = start_sitl()
    gcs = connect(sitl, gcs_for)
    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    expect(gcs.takeoff(), ACCEPTED, "takeoff", gcs)
    gcs.wait_altitude(2.0, 3.0, sim_s=20.0)
    gcs.wait_mode("LOITER")
    gcs.set_mode("POSCTL")
    gcs.wait_mode("POSCTL")
    start = gcs.wait_msg("GLOBAL_POSITION_INT")
    # Half stick forward (the vehicle faces north after takeoff), throttle centred, for about
    # 5 simulated seconds, sent every 5 ms of wall time as a joystick would.
    t0, w0 = gcs.sim_s, time.monotonic()
    while gcs.sim_s - t0 < 5.0:
        gcs.m.mav.manual_control_send(sitl.system_id, 500, 0, 500, 0, 0)
        gcs.pump(0.005)
    speed = (gcs.sim_s - t0) / (time.monotonic() - w0)
    moved = gcs.wait_msg("GLOBAL_POSITION_INT")
    north = horizontal_distance_m(start.lat, start.lon, moved.lat, start.lon)
    east = horizontal_distance_m(moved.lat, start.lon, moved.lat, moved.lon)
    speed_n = moved.vx / 100.0
    print(f"POSCTL half stick for {gcs.sim_s - t0:.1f} s sim ({speed:.0f}x real time): "
          f"{north:.1f} m north, {east:.2f} m east, {speed_n:.2f} m/s north")
    assert moved.lat > start.lat and north > 5.0, (north, east)
    assert east < 0.1 * north, (north, east)
    # The sticks stop: after COM_RC_LOSS_T (0.5 s wall) they count as centred and it brakes
    # and holds. TIMESYNC tells the vehicle's simulated clock a full wall second after the
    # last stick; samples are chosen by their own simulated time from 5 s after that, so
    # nothing queued earlier can stand in.
    time.sleep(1.0)
    gcs.m.mav.timesync_send(0, 42)
    now_ms = gcs.wait_msg("TIMESYNC", lambda m: m.ts1 == 42).tc1 // 1_000_000
    a = gcs.wait_msg("GLOBAL_POSITION_INT", lambda m: m.time_boot_ms >= now_ms + 5_000)
    b = gcs.wait_msg("GLOBAL_POSITION_INT", lambda m: m.time_boot_ms >= a.time_boot_ms + 5_000)
    drift = horizontal_distance_m(a.lat, a.lon, b.lat, b.lon)
    print(f"sticks lost: drift {drift:.2f} m over 5 s sim ({a.time_boot_ms} → "
          f"{b.time_boot_ms} ms), mode {gcs.m.flightmode}, v {b.vx} {b.vy} cm/s")
    assert drift < 0.5, drift
    assert abs(b.vx) < 30 and abs(b.vy) < 30, (b.vx, b.vy)


def test_timesync_is_answered_with_the_simulated_clock(start_sitl):
    sitl = start_sitl()
    gcs = Gcs(sitl.api_port, sitl.system_id)
    try:
        gcs.connect()
        gcs.wait_sim(2.0)
        ts1 = 123_456_789
        gcs.m.mav.timesync_send(0, ts1)
        reply = gcs.wait_msg("TIMESYNC", lambda m: m.ts1 == ts1, what="TIMESYNC reply")
        sim_ns = gcs.sim_s * 1e9
        print(f"TIMESYNC tc1 {reply.tc1 / 1e9:.3f} s, simulated clock {gcs.sim_s:.3f} s")
        # tc1 is the vehicle's (simulated) clock, within a few simulated seconds of its
        # time_boot_ms (at 100× real time a millisecond of wall time is 0.1 s simulated).
        assert reply.tc1 > 0 and abs(reply.tc1 - sim_ns) < 5e9, (reply.tc1, sim_ns)
    finally:
        gcs.close()


def _attitude_rate_per_sim_s(port: int, wall_s: float = 1.0) -> tuple[float, float]:
    """(ATTITUDE messages per simulated second, simulated seconds per wall second) seen on
    the API stream, counted from the raw frames (MAVLink 2 header: message id at bytes
    7..10; ATTITUDE's payload starts with time_boot_ms), so the count does not depend on a
    parser keeping up."""
    import socket
    import struct
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 16 << 20)
    s.bind(("127.0.0.1", port))
    s.settimeout(0.5)
    times = []
    end = time.monotonic() + wall_s
    try:
        while time.monotonic() < end:
            try:
                data = s.recv(65536)
            except socket.timeout:
                continue
            # A datagram may carry several frames (up to 1,400 bytes): 10 header bytes, the
            # payload, 2 CRC bytes and, when incompat_flags says signed, 13 signature bytes.
            at = 0
            while at + 12 <= len(data) and data[at] == 0xFD:
                payload_len = data[at + 1]
                assert at + 12 + payload_len <= len(data), "a frame cut off by its datagram"
                msg_id = int.from_bytes(data[at + 7:at + 10], "little")
                if msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE and payload_len >= 4:
                    times.append(struct.unpack_from("<I", data, at + 10)[0])
                at += 12 + payload_len + (13 if data[at + 2] & 1 else 0)
    finally:
        s.close()
    assert len(times) > 10, f"only {len(times)} ATTITUDE"
    span_s = (max(times) - min(times)) / 1e3
    return (len(times) - 1) / span_s, span_s / wall_s


def test_the_stream_budget_thins_defaults_at_speed_and_zero_lifts_it(start_sitl):
    unlimited = start_sitl("--stream-budget", "0")
    rate, speed = _attitude_rate_per_sim_s(unlimited.api_port)
    print(f"--stream-budget 0 at {speed:.0f}x: ATTITUDE {rate:.1f} per simulated second")
    assert abs(rate - 50.0) < 3.0, rate
    unlimited.proc.stop()
    budgeted = start_sitl()
    rate, speed = _attitude_rate_per_sim_s(budgeted.api_port)
    print(f"default budget at {speed:.0f}x: ATTITUDE {rate:.1f} per simulated second")
    # Above ~13× real time the default streams (200 a simulated second) share 2,600
    # messages a wall second: ATTITUDE (50 of the 200) gets 50 × 13 / speed per simulated
    # second. At most one window's budget goes out before the load is first measured.
    if speed > 20:
        expected = 50.0 * 2600.0 / 200.0 / speed
        assert 0.7 * expected < rate < 1.3 * expected + 0.5, (rate, expected, speed)
