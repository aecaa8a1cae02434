"""MAVSDK-Python's own flows against `quadsitl sitl` (SPEC §4): connect, health, action,
mission, offboard, param, telemetry — written as MAVSDK-Python's examples are
(takeoff_and_land.py, mission.py, offboard_velocity_ned.py, offboard_position_ned.py), with
the figures asserted.

Each test starts its own `quadsitl sitl` instance (--speed max, but for the rate count) and
its own mavsdk_server (gRPC port 50200 + instance; 50600 + instance for a second one)
through the `launch` fixture, so both are stopped by PID at teardown, and drives asyncio
itself. Simulated durations are measured on the ATTITUDE stream's time_boot_ms; every await
is bounded in wall-clock time. Run with -s for the figures.
"""

import asyncio
import contextlib
import math
import statistics
import time

import pytest

from mavsdk.mission import MissionItem, MissionPlan
from mavsdk.offboard import OffboardError, OffboardResult, PositionNedYaw, VelocityNedYaw
from mavsdk.param import ParamError
from mavsdk.telemetry import FlightMode

from mavsdk_support import (Recorder, angle_diff_deg, bounded, connect, first, horizontal_m,
                            ned_distance_m, offset_deg, start_mavsdk_server)

HOME_LAT, HOME_LON, HOME_ALT_M = 47.397742, 8.545594, 488.0
# Wall-clock budget for one MAVSDK request (a command, a parameter, a transfer).
REQUEST_S = 10.0


def worst(values) -> float:
    """The largest of `values`; infinite when there are none (nothing observed fails)."""
    return max(values, default=math.inf)


def healthy(h) -> bool:
    return h.is_global_position_ok and h.is_home_position_ok


async def wait_healthy(drone, timeout_s: float = 10.0):
    """The examples' wait: `async for health in drone.telemetry.health(): if
    health.is_global_position_ok and health.is_home_position_ok: break`."""
    return await first(drone.telemetry.health(), healthy, timeout_s,
                       "health: global position ok and home position ok")


async def takeoff_to(drone, rec, alt_m: float):
    """set_takeoff_altitude, arm, takeoff, in_air, then the climb until it settles (2
    simulated seconds with the vertical speed below 0.2 m/s); returns (highest relative
    altitude seen, settled relative altitude, simulated seconds from takeoff to settled)."""
    await bounded(drone.action.set_takeoff_altitude(alt_m), REQUEST_S, "set_takeoff_altitude")
    got = await bounded(drone.action.get_takeoff_altitude(), REQUEST_S, "get_takeoff_altitude")
    assert got == pytest.approx(alt_m, abs=1e-3), f"takeoff altitude reads back {got}"
    await bounded(drone.action.arm(), REQUEST_S, "arm")
    t_takeoff = rec.t_us
    await bounded(drone.action.takeoff(), REQUEST_S, "takeoff")
    await first(drone.telemetry.in_air(), lambda a: a, 20, "in_air after takeoff")

    def settled():
        recent = [s for s in rec.pos_vel if s.t_us >= rec.t_us - 2_000_000]
        return (rec.t_us - t_takeoff > 3_000_000 and len(recent) >= 5
                and -recent[-1].value.position.down_m > 1.0
                and max(abs(s.value.velocity.down_m_s) for s in recent) < 0.2)
    await rec.until(settled, 20, "the takeoff climb settling", sim_s=30)
    highest = max(s.value.relative_altitude_m for s in rec.since(rec.position, t_takeoff))
    return (highest, rec.latest(rec.position).relative_altitude_m,
            (rec.t_us - t_takeoff) / 1e6 - 2.0)


async def land_and_disarm(drone, rec, timeout_s: float = 30.0):
    await bounded(drone.action.land(), REQUEST_S, "land")
    await first(drone.telemetry.in_air(), lambda a: not a, timeout_s, "not in_air after land")
    await first(drone.telemetry.armed(), lambda a: not a, timeout_s, "auto-disarm after landing")


def test_connect_and_health_ok_within_10_s(start_sitl, launch):
    sitl = start_sitl()
    t0 = time.monotonic()
    server = start_mavsdk_server(launch, sitl)

    async def run():
        drone = await connect(server)
        t_connected = time.monotonic() - t0
        h = await first(drone.telemetry.health(), lambda h: healthy(h) and h.is_armable,
                        10.0 - (time.monotonic() - t0),
                        "health: global position ok, home position ok and armable")
        t_healthy = time.monotonic() - t0
        home = await first(drone.telemetry.home(), lambda p: True, 5, "home position")
        info = await bounded(drone.info.get_version(), REQUEST_S, "info.get_version")
        return t_connected, t_healthy, h, home, info

    t_connected, t_healthy, h, home, info = asyncio.run(run())
    print(f"\nconnected after {t_connected:.2f} s wall, health ok after {t_healthy:.2f} s: {h}; "
          f"home {home.latitude_deg:.7f} {home.longitude_deg:.7f} "
          f"{home.absolute_altitude_m:.2f} m AMSL; flight sw "
          f"{info.flight_sw_major}.{info.flight_sw_minor}.{info.flight_sw_patch}")
    assert t_healthy < 10.0
    assert h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok
    assert h.is_magnetometer_calibration_ok and h.is_local_position_ok
    # Home is where the estimate puts the vehicle; the default GPS wanders with σ 1 m per
    # horizontal axis and 2 m vertically (sim-plant's sensor figures): 3.5 σ and 3 σ.
    assert horizontal_m(home.latitude_deg, home.longitude_deg, HOME_LAT, HOME_LON) < 5.0
    assert abs(home.absolute_altitude_m - HOME_ALT_M) < 6.0
    assert abs(home.relative_altitude_m) < 0.5
    assert (info.flight_sw_major, info.flight_sw_minor) >= (1, 14)


def test_action_takeoff_hold_land(start_sitl, launch):
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)

    async def run():
        drone = await connect(server)
        rec = await Recorder(drone).start()
        try:
            await wait_healthy(drone)
            highest, settled, climb_s = await takeoff_to(drone, rec, 5.0)
            modes_after_takeoff = [s.value for s in rec.flight_mode]

            await bounded(drone.action.hold(), REQUEST_S, "hold")
            await rec.until(lambda: rec.latest(rec.flight_mode) == FlightMode.HOLD, 10,
                            "flight mode HOLD")
            t_hold = rec.t_us
            p0 = rec.latest(rec.position)
            await rec.sim_sleep(5.0)
            held = [x for x in rec.since(rec.position, t_hold) if x.t_us <= t_hold + 5_000_000]
            assert held, f"no position update during the 5 s hold; {rec.describe()}"
            drift_h = max(horizontal_m(p0.latitude_deg, p0.longitude_deg,
                                       s.value.latitude_deg, s.value.longitude_deg)
                          for s in held)
            drift_v = max(abs(s.value.relative_altitude_m - p0.relative_altitude_m)
                          for s in held)
            hold_s = (held[-1].t_us - held[0].t_us) / 1e6

            await land_and_disarm(drone, rec)
            landed_alt = (await rec.fresh(rec.position, what="positions")).relative_altitude_m
            modes = [s.value for s in rec.flight_mode]
            return (highest, settled, climb_s, modes_after_takeoff, drift_h, drift_v, hold_s,
                    len(held), landed_alt, modes, rec.texts())
        finally:
            await rec.stop()

    (highest, settled, climb_s, modes_after_takeoff, drift_h, drift_v, hold_s, n_held,
     landed_alt, modes, texts) = asyncio.run(run())
    print(f"\ntakeoff to 5 m: highest {highest:.2f} m, settled {settled:.2f} m after "
          f"{climb_s:.1f} s sim; modes "
          f"{[m.name for m in modes_after_takeoff]}; hold {hold_s:.2f} s sim ({n_held} "
          f"positions): drift {drift_h:.3f} m horizontal, {drift_v:.3f} m vertical; landed at "
          f"{landed_alt:.2f} m; modes {[m.name for m in modes]}; STATUSTEXT {texts}")
    # (MAVSDK's flight_mode comes from HEARTBEAT, 1 Hz of wall-clock time: at --speed max
    # the few simulated seconds of AUTO.TAKEOFF and AUTO.LAND fall between two heartbeats,
    # so only the modes that last are asserted.)
    assert abs(settled - 5.0) <= 0.5
    assert highest <= 5.5, "takeoff overshot 5 m by more than 0.5 m"
    # The positions seen span the 5 s (at --speed max the autopilot thins its streams to a
    # wall-clock budget, so fewer than the 5 Hz asked for may arrive).
    assert hold_s >= 4.5 and n_held >= 10, "hold not observed for 5 simulated seconds"
    assert drift_h <= 0.5 and drift_v <= 0.5
    assert abs(landed_alt) < 0.5


def mission_item(home, north_m: float, east_m: float, alt_m: float, speed: float,
                 fly_through: bool, gimbal_pitch_deg: float = math.nan,
                 camera_action=MissionItem.CameraAction.NONE, loiter_time_s: float = math.nan):
    """((latitude, longitude), MAVSDK MissionItem) `north_m`, `east_m` from `home`, the fields
    not named here unset."""
    dlat, dlon = offset_deg(home.latitude_deg, north_m, east_m)
    lat, lon = home.latitude_deg + dlat, home.longitude_deg + dlon
    nan = math.nan
    return (lat, lon), MissionItem(lat, lon, alt_m, speed, fly_through, gimbal_pitch_deg, nan,
                                   camera_action, loiter_time_s, nan, nan, nan, nan,
                                   MissionItem.VehicleAction.NONE)


@contextlib.asynccontextmanager
async def mission_session(server):
    """A connected, healthy drone, a recorder, and its mission progress as (simulated time,
    current, total) from the start; yields (drone, recorder, progress, where it stands)."""
    drone = await connect(server)
    rec = await Recorder(drone).start()
    progress = []

    async def watch():
        async for p in drone.mission.mission_progress():
            progress.append((rec.t_us, p.current, p.total))
    task = asyncio.ensure_future(watch())
    try:
        await wait_healthy(drone)
        # Where the vehicle stands (home is set where it arms): the mission's reference.
        home = await first(drone.telemetry.position(), lambda p: True, 5, "position")
        yield drone, rec, progress, home
    finally:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)
        await rec.stop()


async def fly_mission(drone, rec, progress, total: int):
    """Arms, starts the uploaded mission and waits until its last item is current (and the
    position stream has caught up); returns (simulated time at the start, what
    is_mission_finished says then)."""
    await bounded(drone.action.arm(), REQUEST_S, "arm")
    t_start = rec.t_us
    await bounded(drone.mission.start_mission(), REQUEST_S, "start_mission")
    await rec.until(lambda: progress and progress[-1][1] == progress[-1][2] == total, 60,
                    f"mission progress {total}/{total} (progress so far {progress})", sim_s=90)
    finished = await bounded(drone.mission.is_mission_finished(), REQUEST_S,
                             "is_mission_finished")
    # The last item's arrival may come before the position stream, thinned at --speed max,
    # has shown the vehicle there (1.4 s of flight missing once): a few fresh positions of it
    # holding at the last waypoint.
    await rec.fresh(rec.position, 3, what="positions after the mission")
    return t_start, finished


def assert_progress_in_order(progress, total: int):
    """Every item of `total` reported current, in order, ending at the last."""
    currents = [c for _, c, _ in progress]
    assert all(t == total for _, _, t in progress)
    assert currents == sorted(currents) and currents[-1] == total
    assert set(range(1, total + 1)) <= set(currents), f"progress skipped items: {currents}"


def same_or_both_nan(a: float, b: float, tol: float = 1e-3) -> bool:
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


def assert_download_is_upload(plan, downloaded):
    """The download is the upload as MAVSDK reads it back (a NaN acceptance radius travels
    as MAVSDK's default: 3 m flown through, 1 m stopped at)."""
    assert len(downloaded.mission_items) == len(plan.mission_items)
    for i, (up, down) in enumerate(zip(plan.mission_items, downloaded.mission_items)):
        assert down.latitude_deg == pytest.approx(up.latitude_deg, abs=2e-7)
        assert down.longitude_deg == pytest.approx(up.longitude_deg, abs=2e-7)
        assert down.relative_altitude_m == pytest.approx(up.relative_altitude_m, abs=1e-3)
        assert down.is_fly_through == up.is_fly_through
        assert down.acceptance_radius_m == pytest.approx(3.0 if up.is_fly_through else 1.0)
        assert math.isnan(down.yaw_deg)
        for name in ("speed_m_s", "loiter_time_s", "gimbal_pitch_deg", "gimbal_yaw_deg"):
            assert same_or_both_nan(getattr(down, name), getattr(up, name)), \
                f"item {i} {name}: uploaded {getattr(up, name)}, downloaded {getattr(down, name)}"
        assert down.vehicle_action == up.vehicle_action
        assert down.camera_action == up.camera_action


def test_mission_square_then_rtl(start_sitl, launch):
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)
    offsets = [(20.0, 0.0), (20.0, 20.0), (0.0, 20.0), (-20.0, 20.0)]  # north, east m
    alt_m, speed = 10.0, 5.0

    async def run():
        async with mission_session(server) as (drone, rec, progress, home):
            points, items = zip(*(mission_item(home, north, east, alt_m, speed, True)
                                  for north, east in offsets))
            plan = MissionPlan(list(items))
            await bounded(drone.mission.set_return_to_launch_after_mission(True), REQUEST_S,
                          "set_return_to_launch_after_mission")
            await bounded(drone.mission.upload_mission(plan), REQUEST_S, "upload_mission")
            downloaded = await bounded(drone.mission.download_mission(), REQUEST_S,
                                       "download_mission")
            rtl_after = await bounded(drone.mission.get_return_to_launch_after_mission(),
                                      REQUEST_S, "get_return_to_launch_after_mission")
            # Downloading re-reads the RTL item MAVSDK appended for
            # set_return_to_launch_after_mission(True).
            assert rtl_after is True
            assert_download_is_upload(plan, downloaded)

            t_start, finished = await fly_mission(drone, rec, progress, 4)
            t_finished = rec.t_us
            await first(drone.telemetry.in_air(), lambda a: not a, 60, "landed after RTL")
            await first(drone.telemetry.armed(), lambda a: not a, 30, "disarmed after RTL")
            landed = await rec.fresh(rec.position, what="positions")
            flown = rec.since(rec.position, t_start)
            flown_pv = rec.since(rec.pos_vel, t_start)
            return (home, points, list(progress), finished,
                    t_start, t_finished, landed, flown, flown_pv,
                    [s.value for s in rec.flight_mode], rec.texts())

    (home, points, progress, finished, t_start, t_finished,
     landed, flown, flown_pv, modes, texts) = asyncio.run(run())

    assert len(flown) >= 10, f"only {len(flown)} positions arrived during the flight"
    dist = [[horizontal_m(lat, lon, s.value.latitude_deg, s.value.longitude_deg) for s in flown]
            for lat, lon in points]
    closest = [min(d) for d in dist]
    # The legs from the second waypoint to the last, located in the position stream itself
    # (at --speed max one gRPC stream may trail another by simulated seconds, so the
    # progress stream's times do not cut this one): at the items' 10 m above home (the
    # climb ends at the first waypoint, RTL climbs right after the last), at most the
    # 5 m/s set.
    i2 = next((i for i, d in enumerate(dist[1]) if d <= 3.5), 0)
    i4 = next((i for i, d in enumerate(dist[-1]) if i >= i2 and d <= 3.5), i2)
    legs = flown[i2:i4 + 1]
    cruise_alts = [s.value.relative_altitude_m for s in legs]
    leg_pv = [s for s in flown_pv if legs[0].t_us <= s.t_us <= legs[-1].t_us]
    speeds = [math.hypot(s.value.velocity.north_m_s, s.value.velocity.east_m_s)
              for s in leg_pv] or [math.nan]
    home_dist = horizontal_m(home.latitude_deg, home.longitude_deg, landed.latitude_deg,
                             landed.longitude_deg)
    print(f"\nmission: progress {progress}; finished {finished}; closest approach to each "
          f"waypoint {[round(c, 2) for c in closest]} m; max ground speed {max(speeds):.2f} "
          f"m/s; altitude {min(cruise_alts):.2f}..{max(cruise_alts):.2f} m from the second "
          f"waypoint to the last ({len(legs)} positions); mission duration "
          f"{(t_finished - t_start) / 1e6:.1f} s sim; landed "
          f"{home_dist:.2f} m from home at {landed.relative_altitude_m:.2f} m; modes "
          f"{[m.name for m in modes]}; STATUSTEXT {texts}")
    assert_progress_in_order(progress, 4)
    assert finished is True
    assert all(c <= 3.0 + 0.5 for c in closest), "a fly-through waypoint was not reached"
    assert len(legs) >= 5 and len(leg_pv) >= 5, "the legs were hardly observed"
    assert max(speeds) <= speed + 0.5, "mission speed above the 5 m/s set"
    assert max(speeds) >= speed - 1.0, "never reached the 5 m/s cruise"
    assert all(abs(a - alt_m) < 1.0 for a in cruise_alts)
    # The return is judged by where the vehicle came down: AUTO.RTL may fall between two
    # wall-clock heartbeats at --speed max (see the action test).
    assert home_dist < 2.0 and abs(landed.relative_altitude_m) < 0.5


def test_mission_with_loiter_time_gimbal_and_camera(start_sitl, launch):
    """loiter_time_s (MAVSDK sends NAV_DELAY after the waypoint), a gimbal pitch
    (DO_GIMBAL_MANAGER_CONFIGURE + PITCHYAW, released after the last item) and a photo
    (IMAGE_START_CAPTURE): accepted, read back as sent, flown in order. The vehicle has no
    gimbal or camera; the delay holds it at its waypoint."""
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)
    alt_m, speed, delay_s = 10.0, 5.0, 3.0

    async def run():
        async with mission_session(server) as (drone, rec, progress, home):
            points, items = zip(
                mission_item(home, 20.0, 0.0, alt_m, speed, False, loiter_time_s=delay_s),
                mission_item(home, 20.0, 20.0, alt_m, speed, True, gimbal_pitch_deg=-45.0,
                             camera_action=MissionItem.CameraAction.TAKE_PHOTO),
                mission_item(home, 0.0, 20.0, alt_m, speed, True))
            plan = MissionPlan(list(items))
            await bounded(drone.mission.upload_mission(plan), REQUEST_S, "upload_mission")
            downloaded = await bounded(drone.mission.download_mission(), REQUEST_S,
                                       "download_mission")
            t_start, finished = await fly_mission(drone, rec, progress, 3)
            return (plan, downloaded, points, list(progress), finished,
                    rec.since(rec.position, t_start), rec.texts())

    plan, downloaded, points, progress, finished, flown, texts = asyncio.run(run())

    # Time within 1 m of the delay's waypoint: MAVSDK's 0.5 s hold there and the 3 s delay,
    # with the way in and out (4.6 to 4.8 s measured; 2.2 s without the delay).
    near = [s.t_us for s in flown
            if horizontal_m(*points[0], s.value.latitude_deg, s.value.longitude_deg) <= 1.0]
    dwell_s = (near[-1] - near[0]) / 1e6 if near else 0.0
    closest = [min(horizontal_m(lat, lon, s.value.latitude_deg, s.value.longitude_deg)
                   for s in flown) for lat, lon in points]
    print(f"\nmission with delay and payload: progress {progress}; finished {finished}; "
          f"{dwell_s:.2f} s sim within 1 m of the delay's waypoint ({len(near)} positions); "
          f"closest approach {[round(c, 2) for c in closest]} m; STATUSTEXT {texts}")
    assert_download_is_upload(plan, downloaded)
    assert_progress_in_order(progress, 3)
    assert finished is True
    assert delay_s + 0.5 <= dwell_s <= delay_s + 3.5, f"held {dwell_s} s at the delay"
    assert closest[0] <= 1.0 and all(c <= 3.0 + 0.5 for c in closest[1:])


def test_offboard_velocity_position_and_setpoint_loss(start_sitl, launch):
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)
    target = PositionNedYaw(20.0, 10.0, -5.0, 90.0)

    async def run():
        drone = await connect(server)
        rec = await Recorder(drone).start()
        figures = {}
        try:
            await wait_healthy(drone)
            loss_t = await bounded(drone.param.get_param_float("COM_OF_LOSS_T"), REQUEST_S,
                                   "get COM_OF_LOSS_T")
            figures["loss_t"] = loss_t
            with pytest.raises(OffboardError) as refused:
                await bounded(drone.offboard.start(), REQUEST_S, "offboard.start (no setpoint)")
            figures["refusal"] = refused.value._result.result
            await takeoff_to(drone, rec, 5.0)

            # offboard_velocity_ned.py: an initial setpoint, start, then fly north at 2 m/s.
            await bounded(drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0)),
                          REQUEST_S, "initial setpoint")
            await bounded(drone.offboard.start(), REQUEST_S, "offboard.start")
            await rec.until(lambda: rec.latest(rec.flight_mode) == FlightMode.OFFBOARD, 10,
                            "flight mode OFFBOARD")
            await bounded(drone.offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0)),
                          REQUEST_S, "set_velocity_ned north 2 m/s")
            # mavsdk_server sends the new setpoint on its own wall-clock period, which at
            # --speed max may be seconds of simulated time after the call returns: the
            # window counts from the vehicle's first move north, not from the call.
            await rec.until(lambda: rec.latest(rec.pos_vel).velocity.north_m_s > 0.3, 10,
                            "a move north after set_velocity_ned")
            t_vel = rec.t_us
            await rec.sim_sleep(5.0)
            late = [s.value.velocity for s in rec.since(rec.pos_vel, t_vel + 3_000_000)]
            figures["vel"] = ([v.north_m_s for v in late], [v.east_m_s for v in late],
                              [v.down_m_s for v in late])

            # offboard_position_ned.py: a position and a heading.
            await bounded(drone.offboard.set_position_ned(target), REQUEST_S,
                          "set_position_ned")
            t_pos = rec.t_us

            def at_target():
                pv, att = rec.latest(rec.pos_vel), rec.latest(rec.attitude)
                p = pv.position
                return (ned_distance_m(p, target) <= 0.5
                        and abs(angle_diff_deg(att.yaw_deg, target.yaw_deg)) <= 5.0)
            await rec.until(at_target, 20, f"offboard position {target}", sim_s=30)
            figures["reach_s"] = (rec.t_us - t_pos) / 1e6
            # Then holds it: 3 simulated seconds after 2 to settle.
            await rec.sim_sleep(2.0)
            t_at = rec.t_us
            await rec.sim_sleep(3.0)
            figures["at_target"] = [ned_distance_m(s.value.position, target)
                                    for s in rec.since(rec.pos_vel, t_at)]
            figures["yaw_err"] = [abs(angle_diff_deg(s.value.yaw_deg, target.yaw_deg))
                                  for s in rec.since(rec.attitude, t_at)]

            # offboard.stop(): MAVSDK stops its setpoints and asks for HOLD.
            await bounded(drone.offboard.stop(), REQUEST_S, "offboard.stop")
            await rec.until(lambda: rec.latest(rec.flight_mode) == FlightMode.HOLD, 10,
                            "HOLD after offboard.stop")
            t_stop = rec.t_us
            p_stop = rec.latest(rec.pos_vel).position
            await rec.sim_sleep(3.0)
            figures["after_stop"] = [ned_distance_m(s.value.position, p_stop)
                                     for s in rec.since(rec.pos_vel, t_stop)]

            # Back to OFFBOARD, then the setpoints stop while in it: mavsdk_server goes away.
            await bounded(drone.offboard.set_position_ned(target), REQUEST_S,
                          "set_position_ned again")
            await bounded(drone.offboard.start(), REQUEST_S, "offboard.start again")
            await rec.until(lambda: rec.latest(rec.flight_mode) == FlightMode.OFFBOARD, 10,
                            "OFFBOARD again")
            await rec.sim_sleep(1.0)
        finally:
            await rec.stop()
        return drone, figures

    async def after_loss(server2, t_kill):
        drone = await connect(server2)
        rec = await Recorder(drone).start()
        try:
            await rec.until(lambda: rec.latest(rec.flight_mode) == FlightMode.HOLD,
                            5, "HOLD after the offboard setpoints stopped")
            t_hold_wall = time.monotonic() - t_kill
            modes = [s.value for s in rec.flight_mode]
            t0 = rec.t_us
            await rec.sim_sleep(10.0)
            held = [s.value.position for s in rec.since(rec.pos_vel, t0)]
            armed = rec.latest(rec.armed)
            in_air = rec.latest(rec.in_air)
            await land_and_disarm(drone, rec)
            return t_hold_wall, modes, held, armed, in_air, rec.texts()
        finally:
            await rec.stop()

    drone, f = asyncio.run(run())
    t_kill = time.monotonic()
    server.proc.stop()
    del drone
    server2 = start_mavsdk_server(launch, sitl, second=True)
    t_hold_wall, modes2, held, armed, in_air, texts2 = asyncio.run(after_loss(server2, t_kill))

    vn, ve, vd = f["vel"]
    spread = [ned_distance_m(p, target) for p in held]
    at_target, yaw_err = worst(f["at_target"]), worst(f["yaw_err"])
    after_stop, after_loss_spread = worst(f["after_stop"]), worst(spread)
    print(f"\noffboard: start without setpoint -> {f['refusal']}; north 2 m/s: vn "
          f"{min(vn, default=math.nan):.2f}..{worst(vn):.2f} (mean "
          f"{statistics.fmean(vn) if vn else math.nan:.3f}), |ve| <= {worst(map(abs, ve)):.2f}, "
          f"|vd| <= {worst(map(abs, vd)):.2f} over {len(vn)} samples; position {target} "
          f"reached in {f['reach_s']:.2f} s sim, then (2 s on) within {at_target:.3f} m and "
          f"{yaw_err:.2f} deg; after stop (HOLD) drift {after_stop:.3f} m; setpoints stopped: "
          f"HOLD seen {t_hold_wall:.2f} s wall later (COM_OF_LOSS_T {f['loss_t']:.1f} s), "
          f"modes seen by the new server {[m.name for m in modes2]}, then over 10 s sim "
          f"({len(held)} positions) within {after_loss_spread:.3f} m of the target; "
          f"STATUSTEXT {texts2}")
    assert f["refusal"] == OffboardResult.Result.NO_SETPOINT_SET
    assert len(vn) >= 5
    assert all(abs(v - 2.0) <= 0.3 for v in vn)
    assert all(abs(v) <= 0.3 for v in ve) and all(abs(v) <= 0.3 for v in vd)
    assert f["reach_s"] < 15.0
    assert at_target <= 0.5 and yaw_err <= 5.0
    assert after_stop <= 0.5
    assert armed is True and in_air is True
    # MAVSDK sees the mode on the 1 Hz heartbeat of a mavsdk_server that first has to
    # discover the vehicle again, hence the slack; the vehicle's own log names the cause.
    assert t_hold_wall <= f["loss_t"] + 3.0
    assert any("offboard" in line.lower() and "lost" in line.lower() and "fail" in line.lower()
               for line in sitl.proc.stderr().splitlines()), "no offboard-loss failsafe notice"
    assert len(held) >= 5 and after_loss_spread <= 0.5


def test_param_get_set_and_range(start_sitl, launch):
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)

    async def run():
        drone = await connect(server)
        texts = []

        async def status_texts():
            async for t in drone.telemetry.status_text():
                texts.append(t.text)

        texts_task = asyncio.ensure_future(status_texts())
        try:
            return await params(drone), texts
        finally:
            texts_task.cancel()
            await asyncio.gather(texts_task, return_exceptions=True)

    async def params(drone):
        p = drone.param
        v0 = await bounded(p.get_param_float("MPC_XY_VEL_MAX"), REQUEST_S, "get MPC_XY_VEL_MAX")
        await bounded(p.set_param_float("MPC_XY_VEL_MAX", 7.5), REQUEST_S, "set MPC_XY_VEL_MAX")
        v1 = await bounded(p.get_param_float("MPC_XY_VEL_MAX"), REQUEST_S, "get MPC_XY_VEL_MAX")
        i0 = await bounded(p.get_param_int("NAV_DLL_ACT"), REQUEST_S, "get NAV_DLL_ACT")
        await bounded(p.set_param_int("NAV_DLL_ACT", 2), REQUEST_S, "set NAV_DLL_ACT")
        i1 = await bounded(p.get_param_int("NAV_DLL_ACT"), REQUEST_S, "get NAV_DLL_ACT")
        errors = {}
        for name, call in (("float 25 m/s", p.set_param_float("MPC_XY_VEL_MAX", 25.0)),
                           ("int 7", p.set_param_int("NAV_DLL_ACT", 7)),
                           ("unknown", p.set_param_float("NO_SUCH_PARAM", 1.0))):
            start = time.monotonic()
            try:
                await bounded(call, REQUEST_S, f"set {name}")
                errors[name] = None
            except ParamError as e:
                errors[name] = (str(e._result.result), round(time.monotonic() - start, 2))
        v2 = await bounded(p.get_param_float("MPC_XY_VEL_MAX"), REQUEST_S, "get MPC_XY_VEL_MAX")
        i2 = await bounded(p.get_param_int("NAV_DLL_ACT"), REQUEST_S, "get NAV_DLL_ACT")
        try:
            await bounded(p.get_param_int("MPC_XY_VEL_MAX"), REQUEST_S, "get float as int")
            wrong_type = None
        except ParamError as e:
            wrong_type = str(e._result.result)
        return v0, v1, v2, i0, i1, i2, errors, wrong_type

    (v0, v1, v2, i0, i1, i2, errors, wrong_type), texts = asyncio.run(run())
    saved = sitl.params_path.read_text() if sitl.params_path.exists() else ""
    print(f"\nMPC_XY_VEL_MAX {v0} -> {v1} (after out-of-range set: {v2}); NAV_DLL_ACT {i0} -> "
          f"{i1} (after out-of-range set: {i2}); refusals {errors}; float read as int: "
          f"{wrong_type}; STATUSTEXT {texts}; parameter file:\n{saved}")
    assert v0 == pytest.approx(12.0)  # PX4's default
    assert v1 == pytest.approx(7.5, abs=1e-6)
    assert i0 == 0
    assert i1 == 2
    assert all(e is not None for e in errors.values()), f"an invalid set succeeded: {errors}"
    assert errors["float 25 m/s"][0] == "VALUE_OUT_OF_RANGE", errors
    assert errors["int 7"][0] == "VALUE_OUT_OF_RANGE", errors
    assert errors["unknown"][0] == "DOES_NOT_EXIST", errors
    assert v2 == pytest.approx(7.5, abs=1e-6) and i2 == 2, "a refused set changed the value"
    # What MAVSDK reports for a refused set, and after how long (wall, printed): it reads
    # PARAM_ERROR (with only the unchanged PARAM_VALUE it reported TIMEOUT once its retries
    # ran out), so each refusal comes back with its reason at the first answer. The vehicle
    # also says why in STATUSTEXT.
    for name in ("MPC_XY_VEL_MAX", "NAV_DLL_ACT", "NO_SUCH_PARAM"):
        assert any(name in t for t in texts), f"no STATUSTEXT names the refused {name}"
    assert wrong_type is not None
    assert "MPC_XY_VEL_MAX" in saved and "NAV_DLL_ACT" in saved


def test_telemetry_rates_and_battery(start_sitl, launch):
    # Rates per simulated second do not depend on --speed; at 10 × the two streams reach
    # MAVSDK-Python as they leave the autopilot. (At max, mavsdk_server's socket overflows
    # now and then on a busy machine and one gRPC stream lags another by tenths of a
    # wall-clock second, i.e. tens of simulated seconds: that measures the client.)
    WINDOW_S = 20.0
    sitl = start_sitl(speed="10")
    server = start_mavsdk_server(launch, sitl)

    async def run():
        drone = await connect(server)
        await wait_healthy(drone)
        battery = await first(drone.telemetry.battery(), lambda b: True, 5, "battery")
        # Only the two streams counted, at their default rates: ATTITUDE carries simulated
        # time (time_boot_ms), GLOBAL_POSITION_INT (MAVSDK's position) is counted against it.
        stamps, positions = [], []

        async def attitude():
            async for e in drone.telemetry.attitude_euler():
                stamps.append(e.timestamp_us)

        async def position():
            async for p in drone.telemetry.position():
                positions.append(stamps[-1] if stamps else -1)

        tasks = [asyncio.ensure_future(attitude()), asyncio.ensure_future(position())]
        try:
            await bounded(_until(lambda: len(stamps) > 0), 10, "first ATTITUDE")
            # A wall-clock second past the subscriptions (mavsdk_server's start-up and any
            # backlog behind), then WINDOW_S simulated seconds (position updates are stamped
            # with the latest ATTITUDE's time).
            await asyncio.sleep(1.0)
            t0 = stamps[-1]
            t1 = t0 + int(WINDOW_S * 1e6)
            await bounded(_until(lambda: stamps[-1] >= t1 + 1_000_000), 30,
                          f"{WINDOW_S + 1} s of simulated time")
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
        att = sorted({t for t in stamps if t0 <= t < t1})
        pos = [t for t in positions if t0 <= t < t1]
        return (battery, len(att) / WINDOW_S, len(pos) / WINDOW_S,
                len(stamps) - len(set(stamps)))

    battery, att_hz, pos_hz, dup = asyncio.run(run())
    print(f"\nover {WINDOW_S} s sim: attitude {att_hz:.1f} Hz ({dup} repeated stamps), position "
          f"{pos_hz:.1f} Hz; battery {battery}")
    # SPEC §4: ATTITUDE 50 Hz, GLOBAL_POSITION_INT 30 Hz per simulated second.
    assert 48.0 <= att_hz <= 52.0
    assert 27.0 <= pos_hz <= 33.0
    # MAVSDK's remaining_percent is 0..100: a fresh pack, on the ground.
    assert 90.0 <= battery.remaining_percent <= 100.0
    assert 12.0 < battery.voltage_v < 17.5, "a 4S pack"


async def _until(pred, poll_s: float = 0.005):
    while not pred():
        await asyncio.sleep(poll_s)


def test_streams_mavsdk_reads_keep_their_real_time_rate_at_speed_max(start_sitl, launch):
    """At --speed max the autopilot thins its streams to a wall-clock budget (ten times the
    real-time load); a client still gets every stream MAVSDK reads at least as often per
    wall-clock second as at real time (GLOBAL_POSITION_INT 30 Hz, EXTENDED_SYS_STATE 2 Hz,
    BATTERY_STATUS 1 Hz, HOME_POSITION 0.5 Hz), or a script waiting on
    position(), landed_state(), battery() or home() stalls."""
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)
    window_s = 4.0
    # 80 % of the real-time rates, for the counting window's edges (at --speed 1 this
    # counts 30.2, 2.2, 1.2 and 0.5 per second).
    floors = {"position": 24.0, "landed_state": 1.6, "battery": 0.8, "home": 0.4}

    async def run():
        drone = await connect(server)
        await wait_healthy(drone)
        t = drone.telemetry
        counts = dict.fromkeys(floors, 0)

        async def count(name, stream):
            async for _ in stream:
                counts[name] += 1

        tasks = [asyncio.ensure_future(count(name, getattr(t, name)())) for name in floors]
        try:
            await asyncio.sleep(1.0)  # subscriptions in place
            start = dict(counts)
            w0 = time.monotonic()
            await asyncio.sleep(window_s)
            wall = time.monotonic() - w0
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
        return {name: (counts[name] - start[name]) / wall for name in floors}

    rates = asyncio.run(run())
    print(f"\nper wall-clock second at --speed max: "
          f"{ {name: round(r, 1) for name, r in rates.items()} }")
    slow = {name: round(r, 2) for name, r in rates.items() if r < floors[name]}
    assert not slow, f"below their real-time rate (per wall second): {slow}; floors {floors}"
