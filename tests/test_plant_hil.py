"""The plant on its own over the HIL link (SPEC §3, §5, §6), flown by a test-side autopilot.

Each test starts `quadsitl plant` on its own instance with `--speed max --sensors ideal
--disable battery --init pd=-10` (10 m above home, 498 m AMSL, level, at rest, rotors at
hover speed), pairs a HilClient with it and measures in simulated time (the frames'
time_usec). Ground truth is HIL_STATE_QUATERNION, asked for every frame. Run with -s to see
the measured figures.
"""

import math
import random
import statistics
import time

from hil_client import MavPeer, HilClient, mavlink
from physics import G, euler_deg, isa

FRAME_US = 4000  # HIL_SENSOR at 250 Hz
HOME_LAT_E7, HOME_LON_E7, HOME_ALT_M = 473977420, 85455940, 488.0
START_ALT_M = HOME_ALT_M + 10.0
ACCEL_BITS, GYRO_BITS, MAG_BITS, BARO_BITS = 0x7, 0x38, 0x1C0, 0x1A00


def _start_with_truth(hil, *extra, **first):
    plant, client = hil(*extra, **first)
    ack = client.request_ground_truth(FRAME_US)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"SET_MESSAGE_INTERVAL result {ack.result}"
    return plant, client


def _truth_between(client, t0, t1):
    return [client.truth[t] for t in sorted(client.truth) if t0 <= t <= t1]


def _speed_mps(s):
    return math.sqrt(s.vx ** 2 + s.vy ** 2 + s.vz ** 2) / 100.0


def _accel_norm(f):
    return math.sqrt(f.xacc ** 2 + f.yacc ** 2 + f.zacc ** 2)


def _payload(msg):
    d = msg.to_dict()
    d.pop("mavpackettype")
    return d


def test_armed_hover_holds_altitude_level_and_still(hil, quad_x):
    u = quad_x.hover_command(START_ALT_M)
    plant, c = _start_with_truth(hil, controls=[u] * 4, armed=True)
    wall0 = time.monotonic()
    frames = c.fly(3.0, [u] * 4, armed=True)
    wall_s = time.monotonic() - wall0
    c.pump(0.05)  # ground truth still in flight for the last frames
    t0, t_end = frames[0].time_usec, frames[-1].time_usec
    truth = _truth_between(c, t0, t_end)
    assert len(truth) >= 0.9 * len(frames), f"{len(truth)} truth samples for {len(frames)} frames"
    alt0 = truth[0].alt / 1000.0
    dalt_max = max(abs(s.alt / 1000.0 - alt0) for s in truth)
    dalt_end = truth[-1].alt / 1000.0 - alt0
    speed_max = max(_speed_mps(s) for s in truth)
    tilt_max = max(max(abs(a) for a in euler_deg(s.attitude_quaternion)[:2]) for s in truth)
    late = [f for f in frames if f.time_usec >= t_end - 500_000]
    zacc = statistics.fmean(f.zacc for f in late)
    xy_acc = max(max(abs(f.xacc), abs(f.yacc)) for f in late)
    p_hpa = isa(START_ALT_M)[1] / 100.0
    baro = [f for f in late if f.fields_updated & BARO_BITS][-1]  # the newest baro sample
    print(f"\nhover u={u:.6f} ({quad_x.hover_omega(START_ALT_M):.1f} rad/s at rho="
          f"{isa(START_ALT_M)[2]:.5f}) over {(t_end - t0) / 1e6:.3f} s sim, "
          f"{len(frames)} frames: start alt {alt0:.3f} m, dalt end {dalt_end * 1000:+.0f} mm, "
          f"max |dalt| {dalt_max * 1000:.0f} mm, max |v| {speed_max:.3f} m/s, "
          f"max tilt {tilt_max:.3f} deg, zacc {zacc:.4f} (|x,y| <= {xy_acc:.4f}) m/s^2, "
          f"baro {baro.abs_pressure:.2f} hPa (ISA {p_hpa:.2f})")
    # Reported, not asserted (the machine is noisy): the wall time of a lockstep frame with
    # this Python client answering, ground truth asked every frame.
    print(f"python HIL client: {len(frames)} frames in {wall_s:.3f} s wall, "
          f"{wall_s / len(frames) * 1e6:.1f} µs a frame")
    assert abs(alt0 - START_ALT_M) < 0.01, "--init pd=-10 over home 488 m should start at 498 m"
    assert dalt_max < 0.05
    assert speed_max < 0.05
    assert tilt_max < 0.5
    assert abs(zacc + G) < 0.05 and xy_acc < 0.05
    assert abs(baro.abs_pressure - p_hpa) < 0.2

    # fields_updated honest: accel and gyro every frame, mag and baro at 50 Hz, nothing else.
    fu = [f.fields_updated for f in frames]
    assert all(x & (ACCEL_BITS | GYRO_BITS) == ACCEL_BITS | GYRO_BITS for x in fu)
    assert all(x & ~(ACCEL_BITS | GYRO_BITS | MAG_BITS | BARO_BITS) == 0 for x in fu)
    assert all(x & MAG_BITS in (0, MAG_BITS) and x & BARO_BITS in (0, BARO_BITS) for x in fu)
    n_mag = sum(1 for x in fu if x & MAG_BITS)
    n_baro = sum(1 for x in fu if x & BARO_BITS)
    assert all(f.id == 0 for f in frames)
    # HIL_GPS at 10 Hz of simulated time, fix 3, at home, 498 m.
    gps = {g.msg.time_usec: g.msg for g in c.gps if t0 <= g.msg.time_usec <= t_end}
    gps_times = sorted(gps)
    print(f"fields_updated: {n_mag} mag and {n_baro} baro updates in {len(frames)} frames; "
          f"{len(gps_times)} GPS fixes, spacing {set(b - a for a, b in zip(gps_times, gps_times[1:]))} us")
    assert abs(n_mag - 150) <= 2 and abs(n_baro - 150) <= 2
    assert 29 <= len(gps_times) <= 31
    assert all(b - a == 100_000 for a, b in zip(gps_times, gps_times[1:]))
    fix = gps[gps_times[-1]]
    assert fix.fix_type == 3
    assert abs(fix.lat - HOME_LAT_E7) <= 10 and abs(fix.lon - HOME_LON_E7) <= 10
    assert abs(fix.alt / 1000.0 - START_ALT_M) < 0.05


def test_disarmed_rotors_spin_down_and_it_falls(hil, quad_x):
    plant, c = _start_with_truth(hil)
    u = quad_x.hover_command(START_ALT_M)
    frames = c.fly(1.0, [u] * 4, armed=False)
    c.pump(0.05)
    t0, t_end = frames[0].time_usec, frames[-1].time_usec
    truth = _truth_between(c, t0, t_end)
    first, last = truth[0], c.truth_at(t_end)
    model = quad_x.disarmed_fall(START_ALT_M, (t_end - t0) / 1e6 + 0.01)

    def predicted(t_usec):  # (t, descent, down speed, specific force) at that frame time
        return model[(t_usec - t0) // 100]

    descent = (first.alt - last.alt) / 1000.0
    descent_model = predicted(last.time_usec)[1] - predicted(first.time_usec)[1]
    vz, vz_model = last.vz / 100.0, predicted(last.time_usec)[2]
    early = [f for f in frames if 150_000 <= f.time_usec - t0 <= 250_000]
    late = [f for f in frames if f.time_usec - t0 >= 900_000]
    a_early = statistics.fmean(_accel_norm(f) for f in early)
    a_late = statistics.fmean(_accel_norm(f) for f in late)
    a_late_model = statistics.fmean(predicted(f.time_usec)[3] for f in late)
    print(f"\ndisarmed fall over {(last.time_usec - first.time_usec) / 1e6:.3f} s sim: "
          f"descent {descent:.3f} m (model {descent_model:.3f}, free fall without drag or "
          f"spin-down {0.5 * G * ((last.time_usec - first.time_usec) / 1e6) ** 2:.3f}), "
          f"vz {vz:.2f} m/s (model {vz_model:.2f}); |accel| {a_early:.3f} m/s^2 at 0.15-0.25 s, "
          f"{a_late:.3f} at 0.9-1.0 s (model: linear drag only, {a_late_model:.3f})")
    assert descent > 3.0
    assert abs(descent - descent_model) < 0.15
    assert abs(vz - vz_model) < 0.2
    # Free fall once the rotors have stopped: the accelerometer reads only the body's drag
    # (quad-x's linear drag is 0.10 N/(m/s), so about 1.3 m/s² at 9 m/s), never gravity.
    assert a_early < 0.5
    assert abs(a_late - a_late_model) < 0.3
    assert a_late < 0.2 * G


def test_dropped_answer_is_resent_and_no_frame_is_integrated_twice(hil, quad_x):
    u = quad_x.hover_command(START_ALT_M)
    # A differential yaw command so the state changes every frame (gyro z ramps up): a frame
    # integrated twice would show in every later sample.
    controls = [u + 0.02, u + 0.02, u - 0.02, u - 0.02]

    ref_plant, ref = hil()
    reference = {f.time_usec: _payload(f) for f in ref.fly(0.4, controls)}
    ref_plant.proc.stop()

    plant, c = hil()
    c.fly(0.2, controls)
    held = c.wait_frame()
    copies = c.hold(repeats=3)
    walls = [held.wall] + [f.wall for f in copies]
    gaps_ms = [(b - a) * 1000 for a, b in zip(walls, walls[1:])]
    c.step(controls)
    after = c.wait_frame().msg.time_usec
    c.fly(0.2, controls)
    diffs = {b - a for a, b in zip(c.stepped, c.stepped[1:])}
    first_copy = {}
    for f in c.frames:
        first_copy.setdefault(f.msg.time_usec, f.msg)
    unanswered = set(first_copy) - set(c.stepped)
    compared = [t for t in c.stepped if t in reference]
    mismatched = [t for t in compared if _payload(first_copy[t]) != reference[t]]
    print(f"\nheld frame {held.msg.time_usec}: resent {len(copies)} times, gaps "
          f"{', '.join(f'{g:.1f}' for g in gaps_ms)} ms wall; next frame {after} "
          f"(+{after - held.msg.time_usec} us); {len(c.stepped)} frames stepped, steps {diffs} us, "
          f"{len(c.stale)} stale; {len(compared)} frames compared with an unbroken run, "
          f"{len(mismatched)} differ")
    assert all(_payload(f.msg) == _payload(held.msg) for f in copies), "a resend changed values"
    assert min(gaps_ms) >= 19.5, "resent before 20 ms of silence"
    assert gaps_ms[0] < 200, "resend came far later than 20 ms"
    assert after == held.msg.time_usec + FRAME_US
    assert diffs == {FRAME_US}
    assert not c.stale
    # Every frame received was answered once, but for the newest one, sent after our last answer.
    assert len(unanswered) <= 1 and all(t > max(c.stepped) for t in unanswered)
    assert len(compared) >= 90 and not mismatched, f"first differing frame {mismatched[:1]}"


def _assert_front_right_thrust_gone(c, quad_x, u, t_inj, how):
    """Fly on from the frame at `t_inj` (held, unanswered) with motor 1 off from there: the
    vehicle loses a quarter of its thrust and rolls right, pitches down and yaws left."""
    frames = c.fly(0.3, [u] * 4)
    c.pump(0.05)
    s0, s1, s3 = (c.truth_at(t_inj + dt) for dt in (0, 100_000, 300_000))
    descent = (s0.alt - s3.alt) / 1000.0
    t, tau = (s3.time_usec - s0.time_usec) / 1e6, quad_x.tau_motor_s
    # A quarter of the weight gone (after the motor lag) pulls down at least g/4 while the
    # other three keep their thrust, less if the tilt only adds to it; 80 % of that level-
    # attitude figure, and never more than free fall.
    descent_min = 0.8 * (G / 4) * (t * t / 2 - tau * t / 2)
    descent_max = 0.5 * G * t * t
    sf = [f for f in frames if 150_000 <= f.time_usec - t_inj <= 250_000]
    zacc = statistics.fmean(f.zacc for f in sf)
    rates = [(s.rollspeed, s.pitchspeed, s.yawspeed) for s in (s1, s3)]
    roll3, pitch3, _ = euler_deg(s3.attitude_quaternion)
    print(f"\nmotor 1 off ({how}) at t={t_inj / 1e6:.3f} s: descent {descent:.3f} m in {t:.3f} s "
          f"(bounds {descent_min:.3f}..{descent_max:.3f}), vz {s3.vz / 100:.2f} m/s; body zacc "
          f"{zacc:.3f} m/s^2 at +0.15..0.25 s (3/4 g = {-0.75 * G:.3f}); rates p,q,r at +0.1 s "
          f"{rates[0][0]:+.2f} {rates[0][1]:+.2f} {rates[0][2]:+.2f}, at +0.3 s {rates[1][0]:+.2f} "
          f"{rates[1][1]:+.2f} {rates[1][2]:+.2f} rad/s; roll {roll3:.1f} pitch {pitch3:.1f} deg")
    assert descent_min < descent < descent_max
    assert abs(zacc + 0.75 * G) < 0.3, "three rotors' thrust is 3/4 of the weight"
    p1, q1, r1 = rates[0]
    p3, q3, r3 = rates[1]
    assert p1 > 0.3 and p3 > 3.0, "right side lost lift: rolls right"
    assert q1 < -0.3 and q3 < -1.5, "front lost lift: pitches nose-down"
    assert r1 < -0.3 and r3 < -0.3, "CCW rotor's nose-right reaction gone: yaws left"


def test_motor_off_takes_front_right_thrust_away(hil, quad_x, peers):
    plant, c = _start_with_truth(hil)
    u = quad_x.hover_command(START_ALT_M)
    c.fly(0.5, [u] * 4)
    t_inj = c.wait_frame().msg.time_usec  # held: the failure applies from this frame on
    ack = c.inject_failure(mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OFF, 1)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"INJECT_FAILURE result {ack.result}"
    _assert_front_right_thrust_gone(c, quad_x, u, t_inj, "INJECT_FAILURE")

    other = peers(MavPeer, plant.port, system_id=245, component_id=190)
    bad = other.inject_failure(250, mavlink.FAILURE_TYPE_OFF, 0)
    c.pump(0.05)
    print(f"unknown failure unit 250 from another peer: result {bad.result}")
    assert bad.result not in (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_IN_PROGRESS)
    assert [a.command for a in c.acks].count(mavlink.MAV_CMD_INJECT_FAILURE) == 1, \
        "the other peer's ACK went to the autopilot too"


def test_scheduled_motor_off_takes_front_right_thrust_away_at_its_time(hil, quad_x):
    plant, c = _start_with_truth(hil, "--fault", "motor1-off@0.5")
    u = quad_x.hover_command(START_ALT_M)
    t_fault = 500_000
    before = []
    while c.wait_frame().msg.time_usec < t_fault:
        before.append(c.step([u] * 4))
    assert c.wait_frame().msg.time_usec == t_fault, "frames come every 4 ms from 0"
    # Full thrust up to the last frame before: the fault did not come early.
    late = [f for f in before if f.time_usec >= t_fault - 100_000]
    zacc = statistics.fmean(f.zacc for f in late)
    print(f"\nbefore 0.5 s: body zacc {zacc:.4f} m/s^2 over the last 0.1 s")
    assert abs(zacc + G) < 0.05
    _assert_front_right_thrust_gone(c, quad_x, u, t_fault, "--fault motor1-off@0.5")
    expected = "plant: fault applied at t = 0.500 s: Rotor { index: 0, health: Off } (scheduled)"
    assert expected in plant.proc.stderr(), plant.proc.stderr()


def _north_east_error_m(fix, truth):
    """A fix's horizontal offset from the truth at its time, m (a local sphere is exact
    enough for offsets of tens of metres)."""
    r = 6_371_000.0
    north = math.radians((fix.lat - truth.lat) * 1e-7) * r
    east = math.radians((fix.lon - truth.lon) * 1e-7) * r * math.cos(math.radians(fix.lat * 1e-7))
    return north, east


def test_gps_wrong_reports_fixes_50_m_north_until_ok(hil, quad_x):
    # --sensors ideal: no latency, no noise, so a fix is the truth at its own time.
    plant, c = _start_with_truth(hil)
    u = quad_x.hover_command(START_ALT_M)

    def errors(duration_s):
        t0 = c.wait_frame().msg.time_usec
        c.fly(duration_s, [u] * 4)
        c.pump(0.05)
        # The held frame at t0 went out before any command sent while it was held.
        fixes = [g.msg for g in c.gps if g.msg.time_usec > t0]
        assert len(fixes) >= 4, f"{len(fixes)} fixes in {duration_s} s"
        return [(*_north_east_error_m(f, c.truth_at(f.time_usec, 0)),
                 (f.alt - c.truth_at(f.time_usec, 0).alt) / 1000.0) for f in fixes]

    normal = errors(0.5)
    ack = c.inject_failure(mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_WRONG, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"GPS WRONG result {ack.result}"
    wrong = errors(0.5)
    ack = c.inject_failure(mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OK, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED, f"GPS OK result {ack.result}"
    back = errors(0.5)
    show = lambda es: ", ".join(f"({n:+.2f} N, {e:+.2f} E)" for n, e, _ in es[:3])
    print(f"\nfix - truth before: {show(normal)}; after WRONG: {show(wrong)}; after OK: "
          f"{show(back)}")
    for n, e, d in normal + back:
        assert abs(n) < 0.05 and abs(e) < 0.05 and abs(d) < 0.002
    for n, e, d in wrong:
        assert abs(n - 50.0) < 0.5 and abs(e) < 0.05 and abs(d) < 0.002, (n, e, d)
    assert all(f.fix_type == 3 for f in (g.msg for g in c.gps)), "the fix stays a 3D fix"

    # What the plant does not have: an instance it lacks is UNSUPPORTED (SPEC §5), a motor
    # it lacks DENIED (as before).
    for unit, kind, instance, result in [
        (mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_WRONG, 2,
         mavlink.MAV_RESULT_UNSUPPORTED),
        (mavlink.FAILURE_UNIT_SENSOR_GYRO, mavlink.FAILURE_TYPE_OFF, 2,
         mavlink.MAV_RESULT_UNSUPPORTED),
        (mavlink.FAILURE_UNIT_SENSOR_MAG, mavlink.FAILURE_TYPE_WRONG, 0,
         mavlink.MAV_RESULT_UNSUPPORTED),
        (mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OFF, 5,
         mavlink.MAV_RESULT_DENIED),
    ]:
        ack = c.inject_failure(unit, kind, instance)
        assert ack.result == result, f"unit {unit} type {kind} instance {instance}: {ack.result}"
    still = errors(0.5)
    assert all(abs(n) < 0.05 for n, _, _ in still), "a refused command changed the fixes"


def _junk(mav, rng: random.Random) -> list[bytes]:
    """Datagrams that are not valid MAVLink to the plant: noise, cut frames, wrong CRCs,
    oversized and unknown frames. The well-formed ones, had the plant taken them, would stop
    all motors or command full throttle."""
    valid = [
        mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0).pack(mav),
        mav.command_long_encode(0, 0, mavlink.MAV_CMD_INJECT_FAILURE, 0,
                                mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OFF,
                                0, 0, 0, 0, 0).pack(mav),
        mav.hil_actuator_controls_encode(10 ** 12, [1.0] * 16, 129, 1).pack(mav),
    ]
    out = [b"", bytes([0xFD]), bytes([0xFE]), b"\xfd" * 9000, bytes(range(256)) * 4]
    for n in (1, 3, 9, 12, 64, 280, 1400):
        out.append(rng.randbytes(n))
        out.append(b"\xfd" + rng.randbytes(n))
        out.append(b"\xfe" + rng.randbytes(n))
    for frame in valid:
        out += [frame[:k] for k in (1, 5, 10, len(frame) - 3, len(frame) - 1)]
        out.append(frame[:-2] + bytes([frame[-2] ^ 0xFF, frame[-1] ^ 0x55]))  # bad CRC
        mid = len(frame) // 2
        out.append(frame[:mid] + bytes([frame[mid] ^ 0x01]) + frame[mid + 1:])  # bit flip
        out.append(frame[:1] + bytes([255]) + frame[2:])  # claims a longer payload
        out.append(frame[:-2] + bytes([frame[-2] ^ 0x0F]) + frame[-1:] + rng.randbytes(20))
    # An unknown message id 0xABCDEF with a made-up CRC.
    out.append(bytes([0xFD, 4, 0, 0, 0, 200, 1, 0xEF, 0xCD, 0xAB, 1, 2, 3, 4, 0x12, 0x34]))
    return out


def test_bad_datagrams_neither_crash_nor_stall_lockstep(start_plant, peers, quad_x):
    plant = start_plant()
    intruder = peers(MavPeer, plant.port, system_id=200, component_id=1)
    junk = _junk(intruder.mav, random.Random(20240))
    half = len(junk) // 2
    for d in junk[:half]:  # before any autopilot paired: none of this may pair
        intruder.send_raw(d)
    c = peers(HilClient, plant.port)
    u = quad_x.hover_command(START_ALT_M)
    c.connect(controls=[u] * 4, armed=True)
    ack = c.request_ground_truth(FRAME_US)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    c.fly(0.1, [u] * 4)
    for d in junk:  # one bad datagram between each pair of frames
        intruder.send_raw(d)
        c.step([u] * 4)
    during = len(c.stepped)
    frames = c.fly(0.5, [u] * 4)
    c.pump(0.05)
    intruder.pump(0.05)
    truth = _truth_between(c, c.stepped[0], c.stepped[-1])
    dalt = max(abs(s.alt - truth[0].alt) for s in truth) / 1000.0
    print(f"\n{len(junk)} bad datagrams ({half} before pairing): plant alive "
          f"{plant.proc.alive()}, {len(c.stepped)} frames stepped ({len(frames)} after the junk), "
          f"steps {set(b - a for a, b in zip(c.stepped, c.stepped[1:]))} us, max |dalt| "
          f"{dalt * 1000:.0f} mm, intruder got {dict(intruder.counts)}")
    assert plant.proc.alive()
    assert during > len(junk) and len(frames) >= 125
    assert all(b - a == FRAME_US for a, b in zip(c.stepped, c.stepped[1:]))
    assert dalt < 0.05, "a corrupt frame changed the flight"
    assert intruder.counts["HIL_SENSOR"] == 0


def test_second_peer_cannot_take_over_lockstep(hil, peers, quad_x):
    plant, c = hil()
    u = quad_x.hover_command(START_ALT_M)
    c.fly(0.1, [u] * 4)
    held = c.wait_frame().msg.time_usec
    other = peers(MavPeer, plant.port, system_id=2, component_id=1)
    other.heartbeat()
    other.send(other.mav.hil_actuator_controls_encode(held, [1.0] * 16, 129, 1))
    copies = c.hold(repeats=2)
    other.pump(0.05)
    newer = [f.msg.time_usec for f in c.frames if f.msg.time_usec > held]
    c.fly(0.2, [u] * 4)
    print(f"\nother peer answered held frame {held}: plant resent it {len(copies)} times to us, "
          f"{len(newer)} newer frames while held, other peer got {dict(other.counts)}; "
          f"{len(c.stepped)} frames stepped after")
    assert not newer, "the plant stepped on another peer's HIL_ACTUATOR_CONTROLS"
    assert other.counts["HIL_SENSOR"] == 0
    assert all(b - a == FRAME_US for a, b in zip(c.stepped, c.stepped[1:]))
