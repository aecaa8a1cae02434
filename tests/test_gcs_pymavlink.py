"""The autopilot's API and GCS links as a pymavlink ground station sees them (SPEC §4, §6).

Every test starts its own `quadsitl sitl --speed max` (plant and autopilot as two processes,
lockstep as fast as the CPU allows) on a fresh instance, and talks to it over loopback UDP
with pymavlink, as a script written against a PX4 SITL would. The vehicle's own behaviour is
judged in simulated time (the newest `time_boot_ms` the vehicle sent); the links' own timers
(heartbeats, mission-transfer retries) in wall-clock time, as SPEC §4 asks.
"""

import math
import random
import socket
import statistics
import time

import pytest

from conftest import port_free
from gcs_client import (
    Gcs,
    horizontal_distance_m,
    int_as_param_float,
    mavlink,
    mission_result_name,
    offset_e7,
    param_float_as_int,
    result_name,
)

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
TEMPORARILY_REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
UNSUPPORTED = mavlink.MAV_RESULT_UNSUPPORTED
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32
REL_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
MISSION = mavlink.MAV_MISSION_TYPE_MISSION
ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
NAN = math.nan

# Parameter defaults the assertions below rest on (autopilot/src/params).
MIS_TAKEOFF_ALT_M = 2.5
COM_DISARM_LAND_S = 2.0
NAV_ACC_RAD_M = 2.0
# PX4's main/sub mode numbers for AUTO.LOITER (px4_custom_mode.h).
PX4_AUTO, PX4_AUTO_LOITER = 4, 3
# The mission protocol's item time-out (mavlink.io: 250 ms, wall clock on our side).
ITEM_RETRY_S = 0.25
# The API link's local port (SPEC §2).
API_LOCAL_BASE = 14580
GCS_LOCAL_BASE = 18570
GCS_REMOTE_PORT = 14550


def expect(ack, result: int, what: str, gcs: Gcs):
    assert ack.result == result, (
        f"{what}: COMMAND_ACK {result_name(ack.result)}, expected {result_name(result)}; "
        f"STATUSTEXT: {gcs.recent_texts()}")
    # SPEC §4: the ACK is addressed to the sender.
    assert (ack.target_system, ack.target_component) == (255, 190), \
        f"{what}: ACK addressed to {ack.target_system}/{ack.target_component}, not 255/190"


def child_pids(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(p) for p in f.read().split()]
    except FileNotFoundError:
        return []


def running(pid: int) -> bool:
    """Alive and not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except FileNotFoundError:
        return False


def assert_all_alive(sitl, children: list[int]):
    assert sitl.proc.alive(), f"the launcher died: {sitl.proc.stderr()[-2000:]}"
    dead = [p for p in children if not running(p)]
    assert not dead, f"children {dead} of {children} died; launcher log:\n" \
                     f"{sitl.proc.stderr()[-2000:]}"


@pytest.fixture
def gcs_for():
    """Returns connect(sitl) -> Gcs on the sitl's API port; every client closed at teardown."""
    made: list[Gcs] = []

    def make(sitl, **kw) -> Gcs:
        g = Gcs(sitl.api_port, sitl.system_id, **kw)
        made.append(g)
        return g

    yield make
    for g in made:
        g.close()


def connect(sitl, gcs_for, also_quiet=()) -> Gcs:
    """A client on the sitl's API port that has heard its first HEARTBEAT and turned off
    the streams it does not read (`Gcs.quiet`)."""
    gcs = gcs_for(sitl)
    gcs.connect()
    gcs.quiet(also=also_quiet)
    gcs.wait_heartbeat()
    return gcs


@pytest.fixture
def vehicle(start_sitl, gcs_for):
    """A default SITL and a quiet client on its API port."""
    sitl = start_sitl()
    return sitl, connect(sitl, gcs_for)


# --- 1. HEARTBEAT ----------------------------------------------------------------------------

def test_heartbeat_is_a_px4_quadrotor_at_1hz_wall_with_modes_and_arming_decoded(vehicle):
    sitl, gcs = vehicle
    hb = gcs.heartbeats[-1].msg
    assert hb.get_srcSystem() == sitl.instance + 1 and hb.get_srcComponent() == 1
    assert gcs.foreign == 0, "messages from another system id arrived on this API port"
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR, hb
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4, hb
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, hb
    assert not hb.base_mode & ARMED_FLAG, f"SAFETY_ARMED set before arming: {hb}"
    assert (hb.custom_mode >> 16) & 0xFF == PX4_AUTO and hb.custom_mode >> 24 == PX4_AUTO_LOITER
    assert gcs.m.flightmode == "LOITER"
    assert not gcs.m.motors_armed()

    # 1 Hz of wall-clock time although the simulation runs many times faster.
    gcs.drain()
    n0, sim0, t0 = len(gcs.heartbeats), gcs.sim_ms, time.monotonic()
    gcs.pump(3.0)
    wall = time.monotonic() - t0
    beats = len(gcs.heartbeats) - n0
    sim_elapsed = (gcs.sim_ms - sim0) / 1e3
    print(f"heartbeats: {beats} in {wall:.2f} s wall, {sim_elapsed:.1f} s simulated "
          f"(speed {sim_elapsed / wall:.0f}x)")
    assert 2 <= beats <= 4, f"{beats} HEARTBEATs in {wall:.2f} s wall"
    assert sim_elapsed > 10.0, \
        f"only {sim_elapsed:.1f} s simulated in 3 s: the 1 Hz check proves nothing"

    # Modes set with pymavlink's own set_mode come back decoded by its PX4 mapping.
    for name in ("POSCTL", "ALTCTL", "LOITER"):
        expect(gcs.set_mode(name), ACCEPTED, f"set_mode {name}", gcs)
        gcs.wait_mode(name)

    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    hb = gcs.wait_armed(True)
    assert gcs.m.motors_armed() and gcs.m.flightmode == "LOITER"
    assert hb.system_status == mavlink.MAV_STATE_ACTIVE, hb
    expect(gcs.disarm(), ACCEPTED, "disarm on the ground", gcs)
    hb = gcs.wait_armed(False)
    assert not gcs.m.motors_armed()
    assert hb.system_status == mavlink.MAV_STATE_STANDBY, hb


# --- 2. Parameters ---------------------------------------------------------------------------

def test_param_list_sends_every_index_once_with_a_consistent_count(vehicle):
    _, gcs = vehicle
    gcs.drain()
    got: dict[int, list] = {}
    counts = set()
    gcs.m.param_fetch_all()

    def complete(m):
        if m.get_type() == "PARAM_VALUE":
            got.setdefault(m.param_index, []).append(m)
            counts.add(m.param_count)
        return counts and len(got) >= max(counts)

    gcs.wait(complete, "every PARAM_VALUE of the list", wall_s=10.0)
    gcs.pump(0.5)  # anything sent twice would arrive by now
    assert len(counts) == 1, f"param_count differs between messages: {counts}"
    count = counts.pop()
    assert count > 50, f"only {count} parameters"
    assert sorted(got) == list(range(count)), f"indices missing: {set(range(count)) - set(got)}"
    twice = {i: len(v) for i, v in got.items() if len(v) > 1}
    assert not twice, f"indices sent more than once: {twice}"
    names = [v[0].param_id for v in got.values()]
    assert len(set(names)) == count, "parameter names repeat"
    for name in ("MPC_XY_VEL_MAX", "NAV_DLL_ACT", "MIS_TAKEOFF_ALT", "COM_DISARM_LAND",
                 "RTL_RETURN_ALT", "SYS_FAILURE_EN"):
        assert name in names, f"{name} not in the list"
    types = {v[0].param_id: v[0].param_type for v in got.values()}
    assert types["MPC_XY_VEL_MAX"] == REAL32 and types["NAV_DLL_ACT"] == INT32
    print(f"{count} parameters")


def test_param_set_echoes_value_and_type_and_refusals_keep_the_old_value(vehicle):
    _, gcs = vehicle
    v = gcs.param_set("MPC_XY_VEL_MAX", 7.5, REAL32)
    assert v.param_type == REAL32 and v.param_value == pytest.approx(7.5, abs=1e-6), v
    v = gcs.param_set("NAV_DLL_ACT", 2, INT32)
    assert v.param_type == INT32, v
    assert param_float_as_int(v.param_value) == 2, \
        f"NAV_DLL_ACT echoed as {v.param_value!r} (bits {param_float_as_int(v.param_value)})"
    v = gcs.param_read("NAV_DLL_ACT")
    assert v.param_type == INT32 and Gcs.param_value(v) == 2

    refusals = [
        ("MPC_XY_VEL_MAX", 25.0, REAL32, "MPC_XY_VEL_MAX"),   # range 0..20
        ("MPC_XY_VEL_MAX", NAN, REAL32, "MPC_XY_VEL_MAX"),
        ("MPC_XY_VEL_MAX", math.inf, REAL32, "MPC_XY_VEL_MAX"),
        ("NAV_DLL_ACT", 7, INT32, "NAV_DLL_ACT"),              # range 0..3
    ]
    for name, value, ptype, needle in refusals:
        since = len(gcs.texts)
        wire = int_as_param_float(value) if ptype == INT32 else value
        gcs.m.param_set_send(name, wire, ptype)
        text = gcs.wait_text(needle, since=since, wall_s=5.0)
        v = gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, wall_s=5.0)
        kept = 7.5 if name == "MPC_XY_VEL_MAX" else 2
        assert Gcs.param_value(v) == pytest.approx(kept), \
            f"{name}={value}: refused ({text.msg.text!r}) but echoed {Gcs.param_value(v)}"
        print(f"{name}={value} refused: {text.msg.text!r}")

    since = len(gcs.texts)
    gcs.m.param_set_send("NO_SUCH_PARAM", 1.0, REAL32)
    text = gcs.wait_text("NO_SUCH_PARAM", since=since, wall_s=5.0)
    print(f"unknown name refused: {text.msg.text!r}")
    for name, kept in (("MPC_XY_VEL_MAX", 7.5), ("NAV_DLL_ACT", 2)):
        assert Gcs.param_value(gcs.param_read(name)) == pytest.approx(kept), name


def test_params_persist_across_a_restart(start_sitl, gcs_for):
    sitl = start_sitl()
    gcs = connect(sitl, gcs_for)
    assert gcs.param_set("MPC_XY_VEL_MAX", 6.25, REAL32).param_value == pytest.approx(6.25)
    assert Gcs.param_value(gcs.param_set("NAV_DLL_ACT", 3, INT32)) == 3
    gcs.pump(0.3)
    code = sitl.proc.stop()
    assert code == 0, f"the launcher exited with {code} on SIGTERM:\n{sitl.proc.stderr()}"
    saved = sitl.params_path.read_text()
    assert "MPC_XY_VEL_MAX" in saved and "NAV_DLL_ACT" in saved, saved

    again = start_sitl(params=sitl.params_path)
    assert again.instance != sitl.instance
    gcs2 = connect(again, gcs_for)
    v = gcs2.param_read("MPC_XY_VEL_MAX")
    assert v.param_type == REAL32 and v.param_value == pytest.approx(6.25), v
    v = gcs2.param_read("NAV_DLL_ACT")
    assert v.param_type == INT32 and Gcs.param_value(v) == 3, v


# --- 3. Arming refusals ----------------------------------------------------------------------

def test_failure_injection_is_gated_and_arming_without_gps_is_refused_with_a_reason(vehicle):
    _, gcs = vehicle
    gcs.wait_armable()
    inject = mavlink.MAV_CMD_INJECT_FAILURE
    gps, off, ok = mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OFF, \
        mavlink.FAILURE_TYPE_OK

    since = len(gcs.texts)
    expect(gcs.command_long(inject, gps, off, 0), DENIED, "INJECT_FAILURE with SYS_FAILURE_EN=0",
           gcs)
    gcs.wait_text("SYS_FAILURE_EN", since=since)
    # Nothing was cut: the vehicle stays armable.
    gcs.wait_sim(2.0)
    gcs.wait_armable()

    assert Gcs.param_value(gcs.param_set("SYS_FAILURE_EN", 1, INT32)) == 1
    expect(gcs.command_long(inject, gps, off, 0), ACCEPTED, "INJECT_FAILURE GPS off", gcs)
    # The GPS health bit goes once fixes stop (the vehicle finds out by itself).
    gcs.wait_msg("SYS_STATUS", lambda m: not m.onboard_control_sensors_health
                 & mavlink.MAV_SYS_STATUS_SENSOR_GPS, what="SYS_STATUS without GPS health",
                 sim_s=10.0)
    since = len(gcs.texts)
    ack = gcs.arm()
    assert ack.result in (TEMPORARILY_REJECTED, DENIED), \
        f"arm without GPS: {result_name(ack.result)}; {gcs.recent_texts()}"
    text = gcs.wait_text("gps", "position", since=since)
    print(f"arm without GPS: {result_name(ack.result)}, {text.msg.text!r}")
    hb = gcs.wait_heartbeat()
    assert not hb.base_mode & ARMED_FLAG, "armed although the arm command was refused"

    # GPS back: the same command is accepted, so the refusal was about the GPS.
    expect(gcs.command_long(inject, gps, ok, 0), ACCEPTED, "INJECT_FAILURE GPS ok", gcs)
    gcs.wait_armable(wall_s=30.0)
    expect(gcs.arm(), ACCEPTED, "arm with GPS back", gcs)
    gcs.wait_armed(True)


# --- 4. Take-off, hold, land ----------------------------------------------------------------

def test_takeoff_holds_refuses_air_disarm_lands_and_disarms(vehicle):
    _, gcs = vehicle
    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    gcs.wait_armed(True)
    since = len(gcs.texts)
    expect(gcs.takeoff(), ACCEPTED, "NAV_TAKEOFF all NaN", gcs)
    climb: list[float] = []

    def climbed(m):
        if m.get_type() == "GLOBAL_POSITION_INT":
            climb.append(m.relative_alt * 1e-3)
        return m.get_type() == "STATUSTEXT" and "takeoff complete" in m.text.lower()

    gcs.wait(climbed, "STATUSTEXT 'Takeoff complete'", sim_s=20.0)
    t_done = gcs.sim_s
    gcs.wait_mode("LOITER")
    # The climb settles onto the altitude: hold from 3 s after the take-off completes.
    settle = gcs.collect("GLOBAL_POSITION_INT", 3.0)
    climb += [s.msg.relative_alt * 1e-3 for s in settle]
    hold = gcs.collect("GLOBAL_POSITION_INT", 10.0)
    alts = [s.msg.relative_alt * 1e-3 for s in hold]
    first = hold[0].msg
    drift = max(horizontal_distance_m(first.lat, first.lon, s.msg.lat, s.msg.lon) for s in hold)
    print(f"takeoff complete at {t_done:.1f} s sim; peak {max(climb):.2f} m; hold over "
          f"{(hold[-1].sim_ms - hold[0].sim_ms) / 1e3:.1f} s: {min(alts):.2f}..{max(alts):.2f} m "
          f"(mean {statistics.fmean(alts):.2f}), horizontal drift {drift:.2f} m, "
          f"{len(hold)} samples")
    assert len(hold) >= 80, f"only {len(hold)} GLOBAL_POSITION_INT in 10 s simulated (10 Hz)"
    assert max(climb) <= MIS_TAKEOFF_ALT_M + 0.5, f"overshoot to {max(climb):.2f} m"
    assert all(abs(a - MIS_TAKEOFF_ALT_M) <= 0.5 for a in alts), \
        f"hold left {MIS_TAKEOFF_ALT_M}±0.5 m: {min(alts):.2f}..{max(alts):.2f}"
    assert drift <= 1.0, f"drifted {drift:.2f} m while holding"
    assert "takeoff complete" in " ".join(gcs.texts_since(since)).lower()

    # Disarming in the air without force is refused; it keeps flying.
    since = len(gcs.texts)
    expect(gcs.disarm(), DENIED, "disarm in the air", gcs)
    text = gcs.wait_text("land", since=since)
    print(f"disarm in the air: {text.msg.text!r}")
    gcs.wait_sim(1.0)
    assert gcs.wait_heartbeat().base_mode & ARMED_FLAG, "disarmed in the air"
    assert abs(gcs.position().relative_alt * 1e-3 - MIS_TAKEOFF_ALT_M) <= 0.5

    since = len(gcs.texts)
    expect(gcs.command_long(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, NAN, NAN, NAN, NAN), ACCEPTED,
           "NAV_LAND", gcs)
    t_land = gcs.sim_s
    low: list = []

    def on_ground(m):
        if m.get_type() == "GLOBAL_POSITION_INT" and m.relative_alt < 200 and not low:
            low.append(gcs.sim_s)
        return m.get_type() == "EXTENDED_SYS_STATE" and m.landed_state == ON_GROUND

    gcs.wait(on_ground, "EXTENDED_SYS_STATE ON_GROUND", sim_s=30.0)
    t_ground = gcs.sim_s
    disarmed = gcs.wait_text("disarmed", since=since, sim_s=COM_DISARM_LAND_S + 5.0)
    t_disarm = disarmed.sim_ms / 1e3
    # Where it was when it disarmed (the next HEARTBEAT is a wall second, ~100 s simulated,
    # later).
    final = gcs.last["GLOBAL_POSITION_INT"].msg.relative_alt * 1e-3
    hb = gcs.wait_heartbeat()
    assert not hb.base_mode & ARMED_FLAG, f"STATUSTEXT {disarmed.msg.text!r} but HEARTBEAT armed"
    print(f"land: commanded {t_land:.2f} s, below 0.2 m at {low[0] if low else None}, "
          f"ON_GROUND {t_ground:.2f} s, disarmed {t_disarm:.2f} s "
          f"({t_disarm - t_ground:.2f} s after ON_GROUND), final {final:.2f} m")
    # ON_GROUND is reported at 2 Hz, so it is first seen up to 0.5 s after the detector's
    # verdict that starts the COM_DISARM_LAND timer.
    assert COM_DISARM_LAND_S - 0.6 <= t_disarm - t_ground <= COM_DISARM_LAND_S + 0.25, \
        f"disarmed {t_disarm - t_ground:.2f} s after ON_GROUND (COM_DISARM_LAND {COM_DISARM_LAND_S})"
    assert abs(final) <= 0.3, f"disarmed at {final:.2f} m"


def test_qgc_style_takeoff_climbs_to_the_amsl_altitude_in_param7(vehicle):
    _, gcs = vehicle
    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    home = gcs.home()
    target_amsl = home.altitude * 1e-3 + 5.0
    # QGC's take-off: pitch -1, yaw NaN, lat/lon NaN, AMSL altitude.
    expect(gcs.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, -1, 0, 0, NAN, NAN, NAN, target_amsl),
           ACCEPTED, "NAV_TAKEOFF param7 AMSL", gcs)
    gcs.wait_text("takeoff complete", sim_s=20.0, wall_s=30.0)
    gcs.wait_mode("LOITER")
    gcs.collect("GLOBAL_POSITION_INT", 3.0)
    hold = gcs.collect("GLOBAL_POSITION_INT", 5.0)
    rel = [s.msg.relative_alt * 1e-3 for s in hold]
    amsl = [s.msg.alt * 1e-3 for s in hold]
    print(f"home {home.altitude * 1e-3:.2f} m AMSL, target {target_amsl:.2f}; hold "
          f"{min(rel):.2f}..{max(rel):.2f} m relative, {min(amsl):.2f}..{max(amsl):.2f} AMSL")
    assert all(abs(a - 5.0) <= 0.5 for a in rel), f"relative {min(rel):.2f}..{max(rel):.2f}"
    assert all(abs(a - target_amsl) <= 0.5 for a in amsl), f"AMSL {min(amsl):.2f}..{max(amsl):.2f}"


@pytest.mark.parametrize("unit, kind, fault, bit", [
    (mavlink.FAILURE_UNIT_SENSOR_GYRO, "gyro", mavlink.FAILURE_TYPE_GARBAGE,
     mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO),
    (mavlink.FAILURE_UNIT_SENSOR_ACCEL, "accel", mavlink.FAILURE_TYPE_STUCK,
     mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL),
], ids=["gyro-garbage", "accel-stuck"])
def test_a_lone_imu_broken_over_mavlink_is_said_and_the_vehicle_lands_on_the_model(
        vehicle, unit, kind, fault, bit):
    """INJECT_FAILURE on instance 1 of the only IMU (quad-x, the default) in a hold: the
    vehicle finds it, says so with its simulated time, drops SYS_STATUS's health bit, lands
    in AUTO.LAND on the airframe's model of what it lost and disarms. (The in-process test
    measures the detection to the frame and the touchdown against the truth.)"""
    _, gcs = vehicle
    gcs.take_off_and_hold()
    assert Gcs.param_value(gcs.param_set("SYS_FAILURE_EN", 1, INT32)) == 1
    since = len(gcs.texts)
    injected_ms = gcs.sim_ms
    expect(gcs.command_long(mavlink.MAV_CMD_INJECT_FAILURE, unit, fault, 1), ACCEPTED,
           f"INJECT_FAILURE {kind} 1", gcs)
    said = gcs.wait_text(f"{kind} 1 failed", since=since, sim_s=2.0)
    print(f"\nlone {kind}: {said.msg.text!r}, {(said.sim_ms - injected_ms) / 1e3:.2f} s "
          f"of telemetry after the command went")
    assert said.sim_ms - injected_ms <= 1000, "said within a second of simulated time"
    # Longer than one STATUSTEXT: its chunks follow (id and chunk_seq, as PX4 sends them).
    gcs.wait_text("airframe's model of it, landing", since=since, sim_s=2.0)
    gcs.wait_msg("SYS_STATUS", lambda m: not m.onboard_control_sensors_health & bit,
                 what=f"SYS_STATUS without {kind} health", sim_s=2.0)
    # By STATUSTEXT: at --speed max the 1 Hz (wall) HEARTBEAT may come only after it is down.
    gcs.wait_text("Mode: AUTO.LAND", since=since, sim_s=2.0)
    gcs.wait_text("Disarmed (landed)", since=since, sim_s=60.0, wall_s=60.0)
    gcs.wait_armed(False)
    print(f"then: {gcs.texts_since(since)}")


# --- 5. Return to launch ---------------------------------------------------------------------

def test_rtl_climbs_to_return_alt_flies_home_lands_and_disarms(vehicle):
    _, gcs = vehicle
    assert gcs.param_set("RTL_RETURN_ALT", 10.0, REAL32).param_value == pytest.approx(10.0)
    gcs.take_off_and_hold()
    home = gcs.home()
    lat, lon = offset_e7(home.latitude, home.longitude, 20.0, 0.0)
    z = home.altitude * 1e-3 + MIS_TAKEOFF_ALT_M
    ack = gcs.command_int(mavlink.MAV_CMD_DO_REPOSITION, mavlink.MAV_FRAME_GLOBAL_INT,
                          params=(-1, mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, NAN),
                          x=lat, y=lon, z=z)
    expect(ack, ACCEPTED, "DO_REPOSITION 20 m north", gcs)
    there = gcs.wait_msg(
        "GLOBAL_POSITION_INT", lambda m: horizontal_distance_m(m.lat, m.lon, lat, lon) <= 1.0,
        what="within 1 m of the reposition target", sim_s=40.0)
    away = horizontal_distance_m(home.latitude, home.longitude, there.lat, there.lon)
    print(f"repositioned {away:.1f} m from home at {there.relative_alt * 1e-3:.2f} m")
    assert away >= 19.0

    since = len(gcs.texts)
    expect(gcs.command_long(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH), ACCEPTED, "RTL", gcs)
    track: list[tuple[float, float, float]] = []  # (sim s, distance to home, relative alt)

    def landed(m):
        if m.get_type() == "GLOBAL_POSITION_INT":
            track.append((gcs.sim_s,
                          horizontal_distance_m(home.latitude, home.longitude, m.lat, m.lon),
                          m.relative_alt * 1e-3))
        return m.get_type() == "EXTENDED_SYS_STATE" and m.landed_state == ON_GROUND

    gcs.wait(landed, "RTL landing (ON_GROUND)", sim_s=90.0)
    # Where it touched down (judged before the wall-clock waits below let the simulation
    # run on for minutes with the vehicle on the ground).
    final = gcs.last["GLOBAL_POSITION_INT"].msg
    final_d = horizontal_distance_m(home.latitude, home.longitude, final.lat, final.lon)
    gcs.wait_text("disarmed", since=since, sim_s=COM_DISARM_LAND_S + 5.0)
    assert not gcs.wait_heartbeat().base_mode & ARMED_FLAG
    peak = max(a for _, _, a in track)
    near = next(((t, d, a) for t, d, a in track if d <= 2.0), None)
    print(f"RTL: peak {peak:.2f} m, first within 2 m of home at {near}, landed "
          f"{final_d:.2f} m from home, took {track[-1][0] - track[0][0]:.1f} s sim")
    assert 9.5 <= peak <= 10.5, f"return altitude {peak:.2f} m, RTL_RETURN_ALT 10"
    assert near is not None and near[2] >= 9.0, f"came home at {near} (not at return altitude)"
    assert final_d <= 1.0, f"landed {final_d:.2f} m from home"
    assert abs(final.relative_alt * 1e-3) <= 0.3


# --- 6. Missions -----------------------------------------------------------------------------

def item(seq: int, command: int, x: int = 0, y: int = 0, z: float = 0.0,
         params=(0.0, 0.0, 0.0, NAN), frame: int = REL_ALT_INT) -> dict:
    return dict(seq=seq, frame=frame, command=command, current=0, autocontinue=1,
                param1=params[0], param2=params[1], param3=params[2], param4=params[3],
                x=x, y=y, z=z)


def wait_request(gcs: Gcs, wall_s: float = 3.0):
    return gcs.wait_msg("MISSION_REQUEST_INT", lambda m: m.mission_type == MISSION,
                        what="MISSION_REQUEST_INT", wall_s=wall_s)


def wait_mission_ack(gcs: Gcs, wall_s: float = 3.0):
    return gcs.wait_msg("MISSION_ACK", lambda m: m.mission_type == MISSION,
                        what="MISSION_ACK", wall_s=wall_s)


def upload(gcs: Gcs, items: list[dict], drop_first_request_of: int | None = None):
    """The mission protocol's upload; returns (MISSION_ACK, [(seq, wall) of each request])."""
    return gcs.upload(items, MISSION, drop_first_request_of)


def upload_accepted(gcs: Gcs, items: list[dict], drop_first_request_of: int | None = None):
    """`upload`, which must end in MISSION_ACK ACCEPTED; returns the requests."""
    ack, requests = upload(gcs, items, drop_first_request_of)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, mission_result_name(ack.type)
    return requests


def download(gcs: Gcs) -> list:
    return gcs.download(MISSION)


def same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-4)


def assert_mission_is(got: list, items: list[dict]):
    assert len(got) == len(items), f"downloaded {len(got)} items, uploaded {len(items)}"
    for m, it in zip(got, items):
        for key in ("seq", "frame", "command", "autocontinue", "x", "y"):
            assert getattr(m, key) == it[key], f"item {it['seq']} {key}: {m} vs {it}"
        for key in ("param1", "param2", "param3", "param4", "z"):
            assert same(getattr(m, key), it[key]), f"item {it['seq']} {key}: {m} vs {it}"
        assert m.mission_type == MISSION


def survey(home, alt: float = 5.0) -> list[dict]:
    """Take off, two waypoints and a timed loiter around home, back, land."""
    n1 = offset_e7(home.latitude, home.longitude, 15.0, 0.0)
    ne = offset_e7(home.latitude, home.longitude, 15.0, 10.0)
    return [
        item(0, mavlink.MAV_CMD_NAV_TAKEOFF, z=alt),
        item(1, mavlink.MAV_CMD_NAV_WAYPOINT, *n1, z=alt),
        item(2, mavlink.MAV_CMD_NAV_LOITER_TIME, *ne, z=alt, params=(2.0, 0.0, 0.0, NAN)),
        item(3, mavlink.MAV_CMD_NAV_WAYPOINT, home.latitude, home.longitude, z=alt),
        item(4, mavlink.MAV_CMD_NAV_LAND),
    ]


def armable_with_survey(gcs: Gcs):
    """Once the vehicle is armable: its home, and the survey from there, uploaded."""
    gcs.wait_armable()
    home = gcs.home()
    items = survey(home)
    upload_accepted(gcs, items)
    return home, items


def test_mission_round_trip_lost_item_retry_and_refusals_keep_the_old_mission(vehicle):
    _, gcs = vehicle
    home, first = armable_with_survey(gcs)
    assert_mission_is(download(gcs), first)

    # A lost item: the first request for seq 1 goes unanswered; it is asked for again
    # after the protocol's 250 ms and the upload completes.
    second = survey(home, alt=8.0)[:2] + [survey(home, alt=8.0)[3]] + \
        [item(3, mavlink.MAV_CMD_NAV_LAND)]
    second[2]["seq"] = 2
    requests = upload_accepted(gcs, second, drop_first_request_of=1)
    seqs = [s for s, _ in requests]
    assert seqs == [0, 1, 1, 2, 3], f"requests {seqs}"
    delay = requests[2][1] - requests[1][1]
    print(f"item 1 re-requested after {delay * 1e3:.0f} ms wall")
    assert ITEM_RETRY_S - 0.05 <= delay <= ITEM_RETRY_S + 0.25, \
        f"re-requested after {delay:.3f} s (protocol: {ITEM_RETRY_S} s)"
    assert_mission_is(download(gcs), second)

    lat, lon = offset_e7(home.latitude, home.longitude, 10.0, 0.0)
    bad = [
        ("frame LOCAL_NED", item(1, mavlink.MAV_CMD_NAV_WAYPOINT, 10, 0, 5.0,
                                 frame=mavlink.MAV_FRAME_LOCAL_NED),
         mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        ("latitude 95°", item(1, mavlink.MAV_CMD_NAV_WAYPOINT, 950_000_000, lon, 5.0),
         mavlink.MAV_MISSION_INVALID_PARAM5_X),
        ("NAV_SPLINE_WAYPOINT", item(1, mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, lat, lon, 5.0),
         mavlink.MAV_MISSION_UNSUPPORTED),
        ("DO_PARACHUTE", item(1, mavlink.MAV_CMD_DO_PARACHUTE, params=(1.0, 0.0, 0.0, 0.0),
                              frame=mavlink.MAV_FRAME_MISSION),
         mavlink.MAV_MISSION_UNSUPPORTED),
    ]
    for what, bad_item, expected in bad:
        items = [item(0, mavlink.MAV_CMD_NAV_TAKEOFF, z=5.0), bad_item,
                 item(2, mavlink.MAV_CMD_NAV_LAND)]
        ack, requests = upload(gcs, items)
        assert ack.type == expected, \
            f"{what}: MISSION_ACK {mission_result_name(ack.type)}, expected " \
            f"{mission_result_name(expected)}"
        assert [s for s, _ in requests] == [0, 1], f"{what}: requests {requests}"
        # The upload is over: no more requests for it.
        gcs.pump(0.6)
        assert gcs.last["MISSION_REQUEST_INT"].wall == requests[-1][1], \
            f"{what}: requests went on after the refusal"
        print(f"{what}: {mission_result_name(ack.type)}")

    gcs.drain()
    gcs.m.mav.mission_count_send(gcs.target_system, 1, 65535, MISSION)
    ack = wait_mission_ack(gcs)
    assert ack.type == mavlink.MAV_MISSION_NO_SPACE, mission_result_name(ack.type)
    gcs.pump(0.6)
    assert gcs.last["MISSION_REQUEST_INT"].wall < gcs.last["MISSION_ACK"].wall, \
        "count 65535 was refused but items were requested"

    assert_mission_is(download(gcs), second)


@pytest.mark.timeout(240)
def test_mission_flight_reports_current_and_reached_in_order(vehicle):
    _, gcs = vehicle
    home, items = armable_with_survey(gcs)
    wps = {1: (items[1]["x"], items[1]["y"]), 2: (items[2]["x"], items[2]["y"]),
           3: (items[3]["x"], items[3]["y"])}
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    since = len(gcs.texts)
    expect(gcs.set_mode("MISSION"), ACCEPTED, "set_mode MISSION", gcs)

    reached: list[tuple[int, float]] = []       # (seq, sim s)
    current: list[int] = []                     # MISSION_CURRENT seq, on change
    states: set[int] = set()
    closest = {k: math.inf for k in wps}
    # Simulated times of the position samples within reach of the loiter item (2).
    near_loiter: list[float] = []
    pos = None
    reached_at: dict[int, float] = {}           # distance to the waypoint when reported

    def done(m):
        nonlocal pos
        kind = m.get_type()
        if kind == "GLOBAL_POSITION_INT":
            pos = m
            for k, (la, lo) in wps.items():
                d = horizontal_distance_m(la, lo, m.lat, m.lon)
                closest[k] = min(closest[k], d)
                if k == 2 and d <= NAV_ACC_RAD_M + 0.5:
                    near_loiter.append(gcs.sim_s)
        elif kind == "MISSION_ITEM_REACHED":
            reached.append((m.seq, gcs.sim_s))
            if m.seq in wps and pos is not None:
                reached_at[m.seq] = horizontal_distance_m(*wps[m.seq], pos.lat, pos.lon)
        elif kind == "MISSION_CURRENT":
            if not current or current[-1] != m.seq:
                current.append(m.seq)
            states.add(m.mission_state)
        elif kind == "STATUSTEXT" and "disarmed" in m.text.lower():
            return True
        return False

    try:
        gcs.wait(done, "mission flown to the landing and disarmed", sim_s=120.0, wall_s=120.0)
    finally:
        print(f"MISSION_ITEM_REACHED {reached}; MISSION_CURRENT seqs {current}; states "
              f"{sorted(states)}; closest approach {closest}; distance when reported "
              f"{reached_at}; STATUSTEXT {gcs.texts_since(since)}")
    # Every item is reported once, in order, the landing too (PX4 reports it on touchdown).
    after = gcs.wait_msg("MISSION_CURRENT", wall_s=5.0)
    print(f"MISSION_CURRENT after the landing: seq {after.seq}, mission_state "
          f"{after.mission_state}, total {after.total}")
    seqs = [s for s, _ in reached]
    assert seqs == [0, 1, 2, 3, 4], f"MISSION_ITEM_REACHED {seqs}"
    assert current == sorted(current) and current[0] == 0 and current[-1] == 4, \
        f"MISSION_CURRENT went {current}"
    assert set(range(5)) <= set(current), f"MISSION_CURRENT skipped items: {current}"
    assert mavlink.MISSION_STATE_ACTIVE in states, f"mission_state never ACTIVE: {states}"
    for k, d in closest.items():
        assert d <= NAV_ACC_RAD_M + 0.5, f"passed waypoint {k} at {d:.2f} m"
    for k, d in reached_at.items():
        assert d <= NAV_ACC_RAD_M + 0.5, f"item {k} reported reached {d:.2f} m from it"
    # It waited at the loiter item (param1 2 s): passing through its acceptance radius at
    # cruise speed takes about 1 s.
    dwell = near_loiter[-1] - near_loiter[0] if near_loiter else 0.0
    print(f"within {NAV_ACC_RAD_M + 0.5} m of the loiter item for {dwell:.2f} s")
    assert dwell >= 2.0 - 0.1, f"stayed {dwell:.2f} s at the 2 s loiter item"
    final = pos  # where it was when it disarmed
    d = horizontal_distance_m(home.latitude, home.longitude, final.lat, final.lon)
    assert d <= NAV_ACC_RAD_M, f"landed {d:.2f} m from the last waypoint (home)"
    assert not gcs.wait_heartbeat().base_mode & ARMED_FLAG
    assert after.mission_state == mavlink.MISSION_STATE_COMPLETE, \
        f"mission_state {after.mission_state} after the last item (COMPLETE is " \
        f"{mavlink.MISSION_STATE_COMPLETE})"


# --- 7. Bad input ----------------------------------------------------------------------------

def v2_frame(msgid: int, payload: bytes, seq: int = 0, crc: bytes | None = None) -> bytes:
    header = bytes([0xFD, len(payload), 0, 0, seq & 0xFF, 255, 190]) + \
        msgid.to_bytes(3, "little")
    return header + payload + (crc if crc is not None else b"\x00\x00")


def garbage(rng: random.Random, valid: bytes) -> bytes:
    kind = rng.randrange(6)
    if kind == 0:
        return rng.randbytes(rng.randint(1, 300))
    if kind == 1:  # truncated
        return valid[:rng.randint(1, len(valid) - 1)]
    if kind == 2:  # bad CRC
        return valid[:-2] + bytes(b ^ 0xFF for b in valid[-2:])
    if kind == 3:  # an id no dialect has, with a checksum that cannot be checked
        return v2_frame(rng.choice((9999, 50000, 0xFFFFFF)), rng.randbytes(rng.randint(0, 255)),
                        crc=rng.randbytes(2))
    if kind == 4:  # a header promising more than comes, then the next magic
        return bytes([0xFD, 255]) + rng.randbytes(20) + bytes([0xFE, 200]) + rng.randbytes(10)
    return bytes([0xFD]) * rng.randint(1, 64)  # magic bytes only


def udp_queue(port: int) -> tuple[int, int]:
    """(bytes waiting, datagrams dropped so far) of the 127.0.0.1 UDP socket bound to `port`,
    from /proc/net/udp."""
    with open("/proc/net/udp") as f:
        for line in f.read().splitlines()[1:]:
            fields = line.split()
            if fields[1] == f"0100007F:{port:04X}":
                return int(fields[4].split(":")[1], 16), int(fields[-1])
    raise AssertionError(f"no UDP socket on 127.0.0.1:{port}")


def wait_read(port: int, wall_s: float = 10.0) -> int:
    """Until the autopilot has read everything queued on its socket (a datagram sent while
    the queue is full is dropped by the kernel, before the autopilot could see it); returns
    the datagrams the kernel dropped so far."""
    end = time.monotonic() + wall_s
    while (queue := udp_queue(port))[0] > 0:
        assert time.monotonic() < end, f"the autopilot left {queue[0]} bytes unread for {wall_s} s"
        time.sleep(0.005)
    return queue[1]


def send_all(sock: socket.socket, to, datagrams) -> int:
    """Sends each datagram, waiting out a full send buffer; returns how many were sent."""
    sent = 0
    for d in datagrams:
        while True:
            try:
                sock.sendto(d, to)
                sent += 1
                break
            except BlockingIOError:
                time.sleep(0.0002)
    return sent


def test_garbage_and_a_flood_on_the_api_port_leave_a_hovering_vehicle_flying(vehicle):
    sitl, gcs = vehicle
    children = child_pids(sitl.proc.pid)
    assert len(children) == 2, f"launcher children {children}"
    gcs.take_off_and_hold()
    gcs.collect("GLOBAL_POSITION_INT", 3.0)
    before = statistics.fmean(s.msg.relative_alt * 1e-3
                              for s in gcs.collect("GLOBAL_POSITION_INT", 1.0))
    to = ("127.0.0.1", API_LOCAL_BASE + sitl.instance)
    sock = gcs.m.port  # the link partner's own socket
    rng = random.Random(20240611)
    valid = gcs.m.mav.param_request_read_encode(
        sitl.system_id, 1, b"MPC_XY_VEL_MAX", -1).pack(gcs.m.mav)

    # Assorted bad input, each kind many times, plus datagrams of 8 KB and 65507 bytes.
    bad = [garbage(rng, valid) for _ in range(3000)]
    bad += [rng.randbytes(8192), bytes([0xFD]) * 65507, rng.randbytes(65507),
            (valid[:-3]) * (65507 // (len(valid) - 3))]
    send_all(sock, to, bad)
    dropped = wait_read(to[1])
    print(f"assorted bad input: {len(bad)} datagrams, {dropped} dropped by the kernel "
          f"(the autopilot's socket full)")
    gcs.drain()
    expect(gcs.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE,
                            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION), ACCEPTED,
           "REQUEST_MESSAGE after bad input", gcs)

    # The flood: 20,000 garbage datagrams and 5,000 valid PARAM_REQUEST_READ within 1 s.
    flood = []
    for i in range(25_000):
        flood.append(valid if i % 5 == 4 else garbage(rng, valid))
    answered_before = gcs.counts.get("PARAM_VALUE", 0)
    sim_before = gcs.sim_ms
    t0 = time.monotonic()
    sent = 0
    for k in range(100):  # paced over 1 s: 250 datagrams every 10 ms
        sent += send_all(sock, to, flood[k * 250:(k + 1) * 250])
        time.sleep(max(0.0, t0 + (k + 1) * 0.01 - time.monotonic()))
    flood_s = time.monotonic() - t0
    gcs.pump(1.0)
    dropped = wait_read(to[1]) - dropped
    answered = gcs.counts.get("PARAM_VALUE", 0) - answered_before
    print(f"flood: {sent} datagrams in {flood_s:.2f} s wall, {dropped} dropped by the kernel; "
          f"{answered} of 5000 PARAM_REQUEST_READ answered (that the client read)")
    assert flood_s <= 1.5, f"the flood took {flood_s:.2f} s to send"
    assert answered > 0, "no PARAM_REQUEST_READ of the flood was answered"

    # Afterwards: it answers, it keeps simulating, it flies what it flew.
    expect(gcs.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE,
                            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION), ACCEPTED,
           "REQUEST_MESSAGE after the flood", gcs)
    assert gcs.sim_ms > sim_before, "the simulation did not advance"
    gcs.wait_sim(2.0, wall_s=20.0)
    after = statistics.fmean(s.msg.relative_alt * 1e-3
                             for s in gcs.collect("GLOBAL_POSITION_INT", 1.0))
    print(f"relative_alt {before:.2f} m before, {after:.2f} m after")
    assert abs(after - before) <= 0.5, f"altitude {before:.2f} → {after:.2f} m"
    hb = gcs.wait_heartbeat()
    assert hb.base_mode & ARMED_FLAG and gcs.m.flightmode == "LOITER", \
        f"after the flood: armed {bool(hb.base_mode & ARMED_FLAG)}, mode {gcs.m.flightmode}"
    assert_all_alive(sitl, children)


def test_nan_and_infinite_command_parameters_are_denied_and_unknown_commands_unsupported(
        vehicle):
    sitl, gcs = vehicle
    children = child_pids(sitl.proc.pid)
    gcs.take_off_and_hold()
    att = mavlink.MAVLINK_MSG_ID_ATTITUDE
    expect(gcs.set_message_interval(att, 100_000), ACCEPTED, "ATTITUDE at 10 Hz", gcs)
    gcs.collect("GLOBAL_POSITION_INT", 2.0)
    start = gcs.position()
    C = mavlink
    cases = [
        ("ARM param1 NaN", C.MAV_CMD_COMPONENT_ARM_DISARM, (NAN, 0)),
        ("ARM param1 inf", C.MAV_CMD_COMPONENT_ARM_DISARM, (math.inf, 0)),
        ("DISARM param1 -inf", C.MAV_CMD_COMPONENT_ARM_DISARM, (-math.inf, 0)),
        ("TAKEOFF param7 inf", C.MAV_CMD_NAV_TAKEOFF, (NAN,) * 6 + (math.inf,)),
        ("TAKEOFF param7 -inf", C.MAV_CMD_NAV_TAKEOFF, (NAN,) * 6 + (-math.inf,)),
        ("DO_REPOSITION lat NaN", C.MAV_CMD_DO_REPOSITION, (-1, 1, 0, NAN, NAN, 8.5, 500.0)),
        ("DO_REPOSITION lon inf", C.MAV_CMD_DO_REPOSITION, (-1, 1, 0, NAN, 47.4, math.inf,
                                                            500.0)),
        ("SET_MESSAGE_INTERVAL id NaN", C.MAV_CMD_SET_MESSAGE_INTERVAL, (NAN, 100000)),
        ("SET_MESSAGE_INTERVAL interval inf", C.MAV_CMD_SET_MESSAGE_INTERVAL,
         (C.MAVLINK_MSG_ID_ATTITUDE, math.inf)),
        ("SET_MESSAGE_INTERVAL interval NaN", C.MAV_CMD_SET_MESSAGE_INTERVAL,
         (C.MAVLINK_MSG_ID_ATTITUDE, NAN)),
    ]
    for what, command, params in cases:
        since = len(gcs.texts)
        expect(gcs.command_long(command, *params), DENIED, what, gcs)
        text = gcs.wait(lambda m: len(gcs.texts) > since and gcs.texts[since],
                        f"a STATUSTEXT saying why {what} was refused", wall_s=3.0)
        print(f"{what}: DENIED, {text.msg.text!r}")
    for what, command in (("command id 12345 (no dialect has it)", 12345),
                          ("DO_PARACHUTE", C.MAV_CMD_DO_PARACHUTE)):
        expect(gcs.command_long(command, 1), UNSUPPORTED, what, gcs)

    # Nothing of that moved it: still holding where it was, armed, in AUTO.LOITER, and the
    # ATTITUDE stream still at the 10 Hz set before the refused intervals.
    gcs.collect("GLOBAL_POSITION_INT", 1.0)
    now = gcs.position()
    moved = horizontal_distance_m(start.lat, start.lon, now.lat, now.lon)
    dz = abs(now.relative_alt - start.relative_alt) * 1e-3
    print(f"after the refusals: moved {moved:.2f} m, altitude changed {dz:.2f} m")
    assert moved <= 1.0 and dz <= 0.5, f"moved {moved:.2f} m, {dz:.2f} m vertically"
    rate, _ = attitude_rate(gcs, 5.0)
    assert 9.0 <= rate <= 11.0, f"ATTITUDE at {rate:.1f} Hz after the refused intervals"
    hb = gcs.wait_heartbeat()
    assert hb.base_mode & ARMED_FLAG and gcs.m.flightmode == "LOITER"
    assert_all_alive(sitl, children)


# --- 8. Message intervals and requests -------------------------------------------------------

def attitude_rate(gcs: Gcs, sim_s: float) -> tuple[float, list[int]]:
    got = gcs.collect("ATTITUDE", sim_s)
    t = [s.msg.time_boot_ms for s in got]
    return (len(t) - 1) / ((t[-1] - t[0]) / 1e3), [b - a for a, b in zip(t, t[1:])]


def test_set_message_interval_sets_the_attitude_rate_per_simulated_second(start_sitl, gcs_for):
    # ATTITUDE alone (with SYSTEM_TIME and the slow streams) so that 50 Hz at --speed max
    # stays within what the client decodes: its own time_boot_ms is the clock.
    sitl = start_sitl()
    gcs = connect(sitl, gcs_for, also_quiet=(mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,))
    att = mavlink.MAVLINK_MSG_ID_ATTITUDE
    expect(gcs.set_message_interval(att, 100_000), ACCEPTED, "ATTITUDE at 10 Hz", gcs)
    mark = gcs.mark()
    expect(gcs.command_long(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, att), ACCEPTED,
           "GET_MESSAGE_INTERVAL", gcs)
    mi = gcs.wait_msg("MESSAGE_INTERVAL", lambda m: m.message_id == att, wall_s=3.0,
                      since=mark)
    assert mi.interval_us == 100_000, mi
    gcs.wait_sim(0.5)
    rate, gaps = attitude_rate(gcs, 20.0)
    print(f"ATTITUDE at {rate:.2f} Hz simulated (gaps {min(gaps)}..{max(gaps)} ms, "
          f"median {statistics.median(gaps)})")
    assert 9.0 <= rate <= 11.0, f"ATTITUDE at {rate:.2f} Hz, asked 10"
    assert statistics.median(gaps) == pytest.approx(100, abs=5)

    expect(gcs.set_message_interval(att, 0), ACCEPTED, "ATTITUDE default", gcs)
    gcs.wait_sim(0.5)
    rate, _ = attitude_rate(gcs, 5.0)
    print(f"ATTITUDE back at {rate:.2f} Hz (default 50)")
    assert 45.0 <= rate <= 55.0, f"default ATTITUDE rate {rate:.2f} Hz"

    expect(gcs.set_message_interval(att, -1), ACCEPTED, "ATTITUDE off", gcs)
    gcs.wait_sim(0.5)
    n = gcs.counts.get("ATTITUDE", 0)
    gcs.wait_sim(5.0)
    assert gcs.counts.get("ATTITUDE", 0) == n, "ATTITUDE still streams after interval -1"


def test_request_message_autopilot_version_advertises_capabilities(vehicle):
    _, gcs = vehicle
    mark = gcs.mark()
    expect(gcs.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE,
                            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION), ACCEPTED,
           "REQUEST_MESSAGE AUTOPILOT_VERSION", gcs)
    v = gcs.wait_msg("AUTOPILOT_VERSION", wall_s=3.0, since=mark)
    need = {
        "MISSION_INT": mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        "COMMAND_INT": mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        "PARAM_ENCODE_BYTEWISE": mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
        "MAVLINK2": mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
    }
    missing = [name for name, bit in need.items() if not v.capabilities & bit]
    assert not missing, f"capabilities {v.capabilities:#x} lack {missing}"
    sw = v.flight_sw_version
    print(f"capabilities {v.capabilities:#x}, flight_sw_version "
          f"{sw >> 24}.{(sw >> 16) & 0xFF}.{(sw >> 8) & 0xFF}, uid {v.uid:#x}")
    assert sw >= (1 << 24) | (4 << 16) | (1 << 8), f"version {sw:#x} below 1.4.1"
    mark = gcs.mark()
    expect(gcs.command_long(mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1), ACCEPTED,
           "REQUEST_AUTOPILOT_CAPABILITIES", gcs)
    again = gcs.wait_msg("AUTOPILOT_VERSION", wall_s=3.0, since=mark)
    assert again.uid == v.uid and again.capabilities == v.capabilities


# --- 9. The shared GCS port ------------------------------------------------------------------

# Binds the one GCS port every vehicle streams to (14550): it must never run beside another
# test or a ground station that uses it. The suite runs tests serially; under pytest-xdist,
# run it with `-m gcs_port -p no:xdist` on its own.
@pytest.mark.gcs_port
def test_gcs_port_gets_heartbeats_and_command_acks(start_sitl):
    if not port_free(GCS_REMOTE_PORT):
        pytest.fail(f"UDP 127.0.0.1:{GCS_REMOTE_PORT} is in use (a ground station or another "
                    "test?): this test needs it to itself", pytrace=False)
    sitl = start_sitl()
    # Commands go to this vehicle's GCS link only, not to every vehicle streaming here.
    gcs = Gcs(GCS_REMOTE_PORT, sitl.system_id,
              peer=("127.0.0.1", GCS_LOCAL_BASE + sitl.instance))
    try:
        gcs.connect()
        gcs.quiet()
        hb = gcs.wait_heartbeat()
        assert hb.type == mavlink.MAV_TYPE_QUADROTOR and hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
        gcs.drain()
        n0, t0 = len(gcs.heartbeats), time.monotonic()
        gcs.pump(3.0)
        beats = len(gcs.heartbeats) - n0
        print(f"GCS port: {beats} heartbeats in {time.monotonic() - t0:.2f} s wall; "
              f"{gcs.foreign_datagrams} datagrams from other vehicles dropped unread")
        assert 2 <= beats <= 4, f"{beats} HEARTBEATs in 3 s on the GCS port"
        mark = gcs.mark()
        expect(gcs.command_long(mavlink.MAV_CMD_REQUEST_MESSAGE,
                                mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION), ACCEPTED,
               "REQUEST_MESSAGE on the GCS link", gcs)
        gcs.wait_msg("AUTOPILOT_VERSION", wall_s=3.0, since=mark)
        expect(gcs.set_mode("POSCTL"), ACCEPTED, "set_mode POSCTL on the GCS link", gcs)
        gcs.wait_mode("POSCTL")
    finally:
        gcs.close()


# --- 10. Numbers no command may take (issue 12) ---------------------------------------------

INT32_MAX, INT32_MIN = 2**31 - 1, -2**31
INF = math.inf


def home_fields(h) -> tuple[int, int, int]:
    return h.latitude, h.longitude, h.altitude


def test_set_home_refuses_what_is_not_a_home_and_says_why(vehicle):
    """DO_SET_HOME: param1 exactly 0 or 1; with 0 a location that is given, on the globe and
    within COM_HOME_MAX_D of the vehicle. Every refusal leaves HOME_POSITION as it was;
    a near home is taken, and param1 1 puts it back here."""
    _, gcs = vehicle
    gcs.wait_armable()
    before = home_fields(gcs.home())
    lat, lon = before[0] / 1e7, before[1] / 1e7
    amsl = before[2] / 1e3
    home = mavlink.MAV_CMD_DO_SET_HOME
    glob = mavlink.MAV_FRAME_GLOBAL_INT
    refused = [
        ("param1 1e38, the rest 0", lambda: gcs.command_long(home, 1e38)),
        ("param1 0.5", lambda: gcs.command_long(home, 0.5, 0, 0, 0, lat, lon, amsl)),
        ("all NaN", lambda: gcs.command_long(home, *[NAN] * 7)),
        ("all +inf", lambda: gcs.command_long(home, *[INF] * 7)),
        ("all -inf", lambda: gcs.command_long(home, *[-INF] * 7)),
        ("location NaN", lambda: gcs.command_long(home, 0, 0, 0, 0, NAN, NAN, amsl)),
        ("altitude NaN", lambda: gcs.command_long(home, 0, 0, 0, 0, lat, lon, NAN)),
        ("latitude 91", lambda: gcs.command_long(home, 0, 0, 0, 0, 91.0, lon, amsl)),
        ("COMMAND_INT x INT32_MAX (not set)",
         lambda: gcs.command_int(home, glob, (0, 0, 0, 0), INT32_MAX, before[1], amsl)),
        ("COMMAND_INT y INT32_MIN, NaN params",
         lambda: gcs.command_int(home, glob, (NAN, NAN, NAN, NAN), INT32_MAX, INT32_MIN, NAN)),
        ("COMMAND_INT x, y INT32_MAX",
         lambda: gcs.command_int(home, glob, (0, 0, 0, 0), INT32_MAX, INT32_MAX, amsl)),
    ]
    for what, send in refused:
        ack = send()
        assert ack.result == DENIED, f"DO_SET_HOME {what}: {result_name(ack.result)}"
        assert home_fields(gcs.home()) == before, f"DO_SET_HOME {what} moved home"
    # 0°, 0° (the Gulf of Guinea from Zurich): beyond COM_HOME_MAX_D, and said.
    since = len(gcs.texts)
    ack = gcs.command_long(home, 0, 0, 0, 0, 0.0, 0.0, 0.0)
    assert ack.result == DENIED, f"DO_SET_HOME at 0°, 0°: {result_name(ack.result)}"
    said = gcs.wait_text("km away, more than", since=since)
    print(f"\nfar home: {said.msg.text!r}")
    assert home_fields(gcs.home()) == before
    # 100 m north is a home; param1 1 brings it back here.
    north = offset_e7(before[0], before[1], 100.0, 0.0)
    ack = gcs.command_int(home, glob, (0, 0, 0, 0), north[0], north[1], amsl)
    assert ack.result == ACCEPTED, f"DO_SET_HOME 100 m north: {result_name(ack.result)}"
    moved = gcs.home()
    assert (moved.latitude, moved.longitude) == north
    ack = gcs.command_long(home, 1, 0, 0, 0, NAN, NAN, NAN)
    assert ack.result == ACCEPTED, f"DO_SET_HOME here: {result_name(ack.result)}"
    back = gcs.home()
    here = gcs.position()
    d = horizontal_distance_m(here.lat, here.lon, back.latitude, back.longitude)
    assert d < 0.5, f"home set here is {d:.2f} m from the vehicle's position"


def test_every_command_refuses_numbers_it_cannot_take(vehicle):
    """Each of SPEC §4's commands with NaN, ±inf, INT32_MAX or an out-of-range value where a
    number is needed: DENIED (never ACCEPTED), and the vehicle still disarmed and armable
    after all of them. Where MAVLink gives NaN a meaning (a takeoff's default altitude, a
    reposition's kept yaw or altitude), it is not in this table."""
    _, gcs = vehicle
    gcs.wait_armable()
    C = mavlink
    glob = C.MAV_FRAME_GLOBAL_INT
    home = gcs.home()
    lat, lon = home.latitude, home.longitude
    long_cases = [
        ("ARM_DISARM param1 NaN", C.MAV_CMD_COMPONENT_ARM_DISARM, [NAN]),
        ("ARM_DISARM param1 +inf", C.MAV_CMD_COMPONENT_ARM_DISARM, [INF]),
        ("ARM_DISARM param1 -inf", C.MAV_CMD_COMPONENT_ARM_DISARM, [-INF]),
        ("ARM_DISARM param1 2", C.MAV_CMD_COMPONENT_ARM_DISARM, [2.0]),
        ("ARM_DISARM param1 INT32_MAX", C.MAV_CMD_COMPONENT_ARM_DISARM, [float(INT32_MAX)]),
        ("NAV_TAKEOFF altitude +inf", C.MAV_CMD_NAV_TAKEOFF, [NAN] * 6 + [INF]),
        ("NAV_TAKEOFF altitude -inf", C.MAV_CMD_NAV_TAKEOFF, [NAN] * 6 + [-INF]),
        ("NAV_TAKEOFF altitude 1e9", C.MAV_CMD_NAV_TAKEOFF, [NAN] * 6 + [1e9]),
        ("DO_SET_MODE base NaN", C.MAV_CMD_DO_SET_MODE, [NAN, 4, 3]),
        ("DO_SET_MODE main mode +inf", C.MAV_CMD_DO_SET_MODE, [1, INF, 3]),
        ("DO_SET_MODE main mode 99", C.MAV_CMD_DO_SET_MODE, [1, 99, 0]),
        ("DO_SET_MODE base INT32_MAX", C.MAV_CMD_DO_SET_MODE, [float(INT32_MAX), 4, 3]),
        ("DO_SET_STANDARD_MODE NaN", C.MAV_CMD_DO_SET_STANDARD_MODE, [NAN]),
        ("DO_SET_STANDARD_MODE +inf", C.MAV_CMD_DO_SET_STANDARD_MODE, [INF]),
        ("DO_SET_STANDARD_MODE 99", C.MAV_CMD_DO_SET_STANDARD_MODE, [99.0]),
        ("MISSION_START first +inf", C.MAV_CMD_MISSION_START, [INF]),
        ("MISSION_START first 1.5", C.MAV_CMD_MISSION_START, [1.5]),
        ("MISSION_START first 70000", C.MAV_CMD_MISSION_START, [70000.0]),
        ("DO_REPOSITION latitude NaN", C.MAV_CMD_DO_REPOSITION,
         [-1, 0, 0, NAN, NAN, lon / 1e7, 20.0]),
        ("DO_REPOSITION latitude +inf", C.MAV_CMD_DO_REPOSITION,
         [-1, 0, 0, NAN, INF, lon / 1e7, 20.0]),
        ("DO_REPOSITION yaw -inf", C.MAV_CMD_DO_REPOSITION,
         [-1, 0, 0, -INF, lat / 1e7, lon / 1e7, 20.0]),
        ("DO_REPOSITION yaw 1000°", C.MAV_CMD_DO_REPOSITION,
         [-1, 0, 0, 1000, lat / 1e7, lon / 1e7, 20.0]),
        ("DO_REPOSITION altitude +inf", C.MAV_CMD_DO_REPOSITION,
         [-1, 0, 0, NAN, lat / 1e7, lon / 1e7, INF]),
        ("DO_CHANGE_SPEED type NaN", C.MAV_CMD_DO_CHANGE_SPEED, [NAN, 5.0]),
        ("DO_CHANGE_SPEED type 0.5", C.MAV_CMD_DO_CHANGE_SPEED, [0.5, 5.0]),
        ("DO_CHANGE_SPEED type -1", C.MAV_CMD_DO_CHANGE_SPEED, [-1.0, 5.0]),
        ("DO_CHANGE_SPEED speed NaN", C.MAV_CMD_DO_CHANGE_SPEED, [1.0, NAN]),
        ("DO_CHANGE_SPEED speed +inf", C.MAV_CMD_DO_CHANGE_SPEED, [1.0, INF]),
        ("DO_CHANGE_SPEED speed 1000", C.MAV_CMD_DO_CHANGE_SPEED, [1.0, 1000.0]),
        ("DO_CHANGE_SPEED speed INT32_MAX", C.MAV_CMD_DO_CHANGE_SPEED, [1.0, float(INT32_MAX)]),
        ("SET_MESSAGE_INTERVAL id NaN", C.MAV_CMD_SET_MESSAGE_INTERVAL, [NAN, 1000]),
        ("SET_MESSAGE_INTERVAL id -1", C.MAV_CMD_SET_MESSAGE_INTERVAL, [-1, 1000]),
        ("SET_MESSAGE_INTERVAL id 1.5", C.MAV_CMD_SET_MESSAGE_INTERVAL, [1.5, 1000]),
        ("SET_MESSAGE_INTERVAL id INT32_MAX", C.MAV_CMD_SET_MESSAGE_INTERVAL,
         [float(INT32_MAX), 1000]),
        ("SET_MESSAGE_INTERVAL interval +inf", C.MAV_CMD_SET_MESSAGE_INTERVAL, [30, INF]),
        ("SET_MESSAGE_INTERVAL interval NaN", C.MAV_CMD_SET_MESSAGE_INTERVAL, [30, NAN]),
        ("SET_MESSAGE_INTERVAL interval -2", C.MAV_CMD_SET_MESSAGE_INTERVAL, [30, -2]),
        ("GET_MESSAGE_INTERVAL id NaN", C.MAV_CMD_GET_MESSAGE_INTERVAL, [NAN]),
        ("REQUEST_MESSAGE id NaN", C.MAV_CMD_REQUEST_MESSAGE, [NAN]),
        ("REQUEST_MESSAGE id -inf", C.MAV_CMD_REQUEST_MESSAGE, [-INF]),
        ("REQUEST_MESSAGE id INT32_MAX", C.MAV_CMD_REQUEST_MESSAGE, [float(INT32_MAX)]),
        ("INJECT_FAILURE with SYS_FAILURE_EN 0", C.MAV_CMD_INJECT_FAILURE, [NAN, NAN, NAN]),
    ]
    int_cases = [
        ("DO_REPOSITION x INT32_MAX (not set)", C.MAV_CMD_DO_REPOSITION,
         (-1, 0, 0, NAN), INT32_MAX, lon, 20.0),
        ("DO_REPOSITION y INT32_MIN", C.MAV_CMD_DO_REPOSITION, (-1, 0, 0, NAN), lat, INT32_MIN, 20.0),
        ("DO_REPOSITION z +inf", C.MAV_CMD_DO_REPOSITION, (-1, 0, 0, NAN), lat, lon, INF),
    ]
    results = []
    for what, command, params in long_cases:
        results.append((what, gcs.command_long(command, *params).result))
    for what, command, params, x, y, z in int_cases:
        results.append((what, gcs.command_int(command, glob, params, x, y, z).result))
    wrong = [(w, result_name(r)) for w, r in results if r != DENIED]
    print(f"\n{len(results)} commands with numbers they cannot take: "
          f"{len(results) - len(wrong)} DENIED; not DENIED: {wrong}")
    assert not wrong, f"not DENIED: {wrong}"
    hb = gcs.wait_heartbeat()
    assert not hb.base_mode & ARMED_FLAG
    assert home_fields(gcs.home()) == home_fields(home), "home moved"
    gcs.wait_armable()


def test_mission_set_current_past_the_end_is_answered_and_changes_nothing(vehicle):
    """The deprecated MISSION_SET_CURRENT message (QGC and older scripts) with a seq past
    the mission's end: a STATUSTEXT that the item is not in the list, as PX4 says it, and
    MISSION_CURRENT as it was; one in range is taken."""
    _, gcs = vehicle
    home = gcs.home()
    alt = 10.0
    items = [item(k, mavlink.MAV_CMD_NAV_WAYPOINT,
                  *offset_e7(home.latitude, home.longitude, 10.0 * (k + 1), 0.0), z=alt)
             for k in range(3)]
    upload_accepted(gcs, items)

    def mission_current():
        mark = gcs.mark()
        gcs.m.mav.command_long_send(gcs.target_system, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT, 0, 0, 0, 0, 0, 0)
        return gcs.wait_msg("MISSION_CURRENT", since=mark, wall_s=3.0)

    before = mission_current()
    for seq in (3, 7, 65535):
        since = len(gcs.texts)
        gcs.m.mav.mission_set_current_send(gcs.target_system, 1, seq)
        said = gcs.wait_text("not in the list", since=since)
        assert f"{seq} not in the list (3 items)" in said.msg.text, said.msg.text
        now = mission_current()
        assert (now.seq, now.total) == (before.seq, before.total), \
            f"MISSION_SET_CURRENT {seq} moved MISSION_CURRENT {before.seq} -> {now.seq}"
    print(f"\nMISSION_SET_CURRENT past the end: {said.msg.text!r}; MISSION_CURRENT stays "
          f"{before.seq} of {before.total}")
    gcs.m.mav.mission_set_current_send(gcs.target_system, 1, 2)
    gcs.wait(lambda m: m.get_type() == "MISSION_CURRENT" and m.seq == 2,
             "MISSION_CURRENT 2 after setting it", wall_s=5.0)


def test_a_refused_param_set_gets_param_error_a_reason_and_the_old_value_on_every_resend(
        vehicle):
    """PARAM_SET out of range, of a fraction for an integer and of an unknown name: PARAM_ERROR
    (MAVLink's code, to the sender), the STATUSTEXT with the reason, and (for a parameter
    that exists) the unchanged PARAM_VALUE, on each of three resends alike."""
    _, gcs = vehicle
    old = gcs.param_read("MPC_XY_VEL_MAX").param_value
    old_dll = gcs.param_read("NAV_DLL_ACT").param_value  # INT32, bytewise in the float
    cases = [
        ("MPC_XY_VEL_MAX", 25.0, REAL32, mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE, old),
        # MAV_PARAM_ERROR_TYPE_MISMATCH (7): newer than pymavlink 2.4's common.xml.
        ("NAV_DLL_ACT", 1.5, REAL32, 7, old_dll),
        ("NO_SUCH_PARAM", 1.0, REAL32, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST, None),
    ]
    for name, value, ty, code, keeps in cases:
        for attempt in range(3):
            mark, since = gcs.mark(), len(gcs.texts)
            gcs.m.mav.param_set_send(gcs.target_system, 1, name.encode(), value, ty)
            err = gcs.wait_msg("PARAM_ERROR", since=mark, wall_s=3.0)
            got = err.param_id if isinstance(err.param_id, str) else err.param_id.decode()
            assert got.rstrip("\x00") == name, err
            assert err.error == code, f"{name}: PARAM_ERROR {err.error}, not {code}"
            assert (err.target_system, err.target_component) == (255, 190), err
            gcs.wait_text(name, since=since)
            if name != "NO_SUCH_PARAM":
                v = gcs.wait_msg("PARAM_VALUE", lambda m, n=name: m.param_id == n,
                                 since=mark, wall_s=3.0)
                if keeps is not None:
                    assert v.param_value == keeps, f"{name} changed: {v}"
    print(f"\nrefused PARAM_SETs: PARAM_ERROR codes {[c[3] for c in cases]}, each of three "
          f"resends answered")
