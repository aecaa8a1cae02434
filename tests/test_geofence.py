"""Geofence and rally points over the real two-process SITL (`quadsitl sitl --speed max`):
the mission protocol with mission_type FENCE and RALLY as pymavlink speaks it (upload,
download and clear, each type stored apart), a mission refused because a leg crosses the
fence (MISSION_ACK DENIED and a STATUSTEXT naming the item), refused fences leaving the old
one in place; and MAVSDK-Python's geofence plugin uploading a polygon the vehicle then
keeps to: a go-to outside is denied, a pilot's offboard push out of it holds at the edge.

Positions are judged on what the vehicle reports (GLOBAL_POSITION_INT, MAVSDK telemetry):
these tests are about the protocol and the commands; tests/geofence.rs judges the flights
against the truth.
"""

import asyncio
import math

from mavsdk.action import ActionError
from mavsdk.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.offboard import VelocityNedYaw
from mavsdk.telemetry import FlightMode

from gcs_client import Gcs, mavlink, mission_result_name, offset_e7
from mavsdk_support import bounded, connect, first, horizontal_m, offset_deg, start_mavsdk_server

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
GLOBAL_INT = mavlink.MAV_FRAME_GLOBAL_INT
REL_ALT_INT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
VERTEX_IN = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
VERTEX_OUT = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_OUT = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT
REQUEST_S = 10.0


def item(seq, command, lat_e7, lon_e7, z=0.0, param1=0.0, frame=GLOBAL_INT):
    return dict(seq=seq, frame=frame, command=command, param1=param1, x=lat_e7, y=lon_e7, z=z,
                autocontinue=0)


def upload(gcs: Gcs, items: list[dict], mission_type: int):
    """The mission protocol's upload of `mission_type`; the MISSION_ACK that ends it."""
    return gcs.upload(items, mission_type)[0]


def download(gcs: Gcs, mission_type: int) -> list:
    return gcs.download(mission_type)


def clear(gcs: Gcs, mission_type: int):
    return gcs.clear_missions(mission_type)


def accepted(ack, what: str, gcs: Gcs):
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, \
        f"{what}: {mission_result_name(ack.type)}; {gcs.recent_texts()}"


def square(home, half_m: float, command=VERTEX_IN, first_seq=0) -> list[dict]:
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    return [item(first_seq + i, command,
                 *offset_e7(home.latitude, home.longitude, n * half_m, e * half_m), param1=4)
            for i, (n, e) in enumerate(corners)]


def circle(seq, home, north_m, east_m, radius_m, command=CIRCLE_OUT) -> dict:
    return item(seq, command, *offset_e7(home.latitude, home.longitude, north_m, east_m),
                param1=radius_m)


def assert_items_are(got: list, sent: list[dict], mission_type: int):
    assert len(got) == len(sent), f"downloaded {len(got)}, uploaded {len(sent)}"
    for m, it in zip(got, sent):
        for key in ("seq", "command", "x", "y", "frame"):
            assert getattr(m, key) == it[key], f"{key}: {m} vs {it}"
        assert math.isclose(m.param1, it["param1"], abs_tol=1e-4), f"param1: {m} vs {it}"
        assert math.isclose(m.z, it["z"], abs_tol=1e-4), f"z: {m} vs {it}"
        assert m.mission_type == mission_type


def vehicle(start_sitl) -> tuple:
    sitl = start_sitl()
    gcs = Gcs(sitl.api_port, sitl.system_id)
    gcs.connect()
    gcs.quiet()
    gcs.wait_armable()
    return sitl, gcs, gcs.home()


def test_fence_and_rally_round_trip_and_clear_each_type_apart(start_sitl):
    _, gcs, home = vehicle(start_sitl)
    try:
        mission = [dict(seq=0, frame=REL_ALT_INT, command=mavlink.MAV_CMD_NAV_TAKEOFF,
                        param1=0.0, param4=math.nan, x=0, y=0, z=5.0)]
        accepted(upload(gcs, mission, MISSION), "mission", gcs)
        fence = square(home, 40.0) + [circle(4, home, 15.0, 0.0, 5.0)] + \
            square(home, 3.0, VERTEX_OUT, 5)
        # Shift the exclusion square 20 m south, clear of home.
        fence[5:] = [dict(f, x=offset_e7(f["x"], f["y"], -20.0, 0.0)[0]) for f in fence[5:]]
        accepted(upload(gcs, fence, FENCE), "fence", gcs)
        rally = [item(0, RALLY_POINT, *offset_e7(home.latitude, home.longitude, 30, 0), z=10.0,
                      frame=REL_ALT_INT),
                 item(1, RALLY_POINT, *offset_e7(home.latitude, home.longitude, -30, 5),
                      z=home.altitude * 1e-3 + 2.0)]
        accepted(upload(gcs, rally, RALLY), "rally", gcs)
        assert_items_are(download(gcs, FENCE), fence, FENCE)
        assert_items_are(download(gcs, RALLY), rally, RALLY)
        got = download(gcs, MISSION)
        assert [m.command for m in got] == [mavlink.MAV_CMD_NAV_TAKEOFF], \
            "the mission is untouched by the fence and rally uploads"
        print(f"\nround trip: fence of {len(fence)} items (polygon, circle, polygon), "
              f"{len(rally)} rally points, mission of {len(got)}")

        accepted(clear(gcs, FENCE), "clear fence", gcs)
        assert download(gcs, FENCE) == []
        assert len(download(gcs, RALLY)) == 2 and len(download(gcs, MISSION)) == 1
        accepted(clear(gcs, mavlink.MAV_MISSION_TYPE_ALL), "clear all", gcs)
        assert download(gcs, RALLY) == [] and download(gcs, MISSION) == []
    finally:
        gcs.close()


def test_a_mission_whose_leg_crosses_the_fence_is_refused_naming_the_item(start_sitl):
    _, gcs, home = vehicle(start_sitl)
    try:
        # A 60 m square with a 5 m exclusion 15 m north: both waypoints are inside, the leg
        # between them runs through the exclusion.
        fence = square(home, 30.0) + [circle(4, home, 15.0, 0.0, 5.0)]
        accepted(upload(gcs, fence, FENCE), "fence", gcs)
        takeoff = dict(seq=0, frame=REL_ALT_INT, command=mavlink.MAV_CMD_NAV_TAKEOFF,
                       param1=0.0, param4=math.nan, x=0, y=0, z=5.0)
        wp = lambda seq, n, e: dict(seq=seq, frame=REL_ALT_INT,  # noqa: E731
                                    command=mavlink.MAV_CMD_NAV_WAYPOINT, param1=0.0,
                                    param4=math.nan,
                                    x=offset_e7(home.latitude, home.longitude, n, e)[0],
                                    y=offset_e7(home.latitude, home.longitude, n, e)[1], z=5.0)
        good = [takeoff, wp(1, 5.0, 10.0), wp(2, 25.0, 10.0)]
        accepted(upload(gcs, good, MISSION), "a mission around the exclusion", gcs)
        since = len(gcs.texts)
        crossing = [takeoff, wp(1, 5.0, 0.0), wp(2, 25.0, 0.0)]
        ack = upload(gcs, crossing, MISSION)
        text = gcs.wait_whole_text("Mission item", since=since)
        print(f"\ncrossing mission: MISSION_ACK {mission_result_name(ack.type)}, '{text}'")
        assert ack.type == mavlink.MAV_MISSION_DENIED, mission_result_name(ack.type)
        assert text.startswith("Mission item 2: the leg from item 1 leaves the geofence"), text
        after_m = float(text.split("geofence ")[1].split(" m")[0])
        assert abs(after_m - 5.0) <= 1.0, text
        # A waypoint outside the square, as PX4's own check finds it.
        since = len(gcs.texts)
        outside = [takeoff, wp(1, 45.0, 0.0)]
        ack = upload(gcs, outside, MISSION)
        text = gcs.wait_whole_text("Mission item", since=since)
        print(f"outside waypoint: MISSION_ACK {mission_result_name(ack.type)}, '{text}'")
        assert ack.type == mavlink.MAV_MISSION_DENIED
        assert text == "Mission item 1: outside the geofence", text
        # The mission on board is the one accepted.
        got = download(gcs, MISSION)
        assert [(m.x, m.y) for m in got] == [(it["x"], it["y"]) for it in good]
    finally:
        gcs.close()


def test_refused_fences_leave_the_old_one_in_place(start_sitl):
    _, gcs, home = vehicle(start_sitl)
    try:
        old = square(home, 40.0)
        accepted(upload(gcs, old, FENCE), "fence", gcs)
        cases = []
        # Vertex 2 says its polygon has 5 vertices, the others 4.
        mixed = square(home, 20.0)
        mixed[2]["param1"] = 5
        cases.append(("mixed vertex counts", mixed, mavlink.MAV_MISSION_INVALID_PARAM1,
                      "Fence item 2: the polygon begun at item 0 has 2 of its 4 vertices"))
        # A bow tie: its edges cross.
        bow = square(home, 20.0)
        for key in ("x", "y"):
            bow[1][key], bow[2][key] = bow[2][key], bow[1][key]
        cases.append(("crossing edges", bow, mavlink.MAV_MISSION_INVALID,
                      "Fence item 0: fence region 0: edges"))
        # An inclusion 200 m away: home would be outside.
        away = [dict(f, x=offset_e7(f["x"], f["y"], 200.0, 0.0)[0]) for f in square(home, 20.0)]
        cases.append(("home outside", away, mavlink.MAV_MISSION_DENIED,
                      "Fence item 0: fence region 0 leaves home outside the geofence"))
        # A circle of radius 0.
        cases.append(("radius 0", [circle(0, home, 0.0, 0.0, 0.0)],
                      mavlink.MAV_MISSION_INVALID_PARAM1,
                      "Fence item 0: circle radius 0 m is not positive"))
        for what, items, result, said in cases:
            since = len(gcs.texts)
            ack = upload(gcs, items, FENCE)
            assert ack.type == result, f"{what}: {mission_result_name(ack.type)}"
            text = gcs.wait_whole_text("Fence item", since=since)
            print(f"\n{what}: MISSION_ACK {mission_result_name(ack.type)}, '{text}'")
            assert text.startswith(said), f"{what}: {text}"
            assert_items_are(download(gcs, FENCE), old, FENCE)
    finally:
        gcs.close()


def test_mavsdk_geofence_polygon_is_kept_to(start_sitl, launch):
    """MAVSDK's geofence plugin uploads a 40 m square; a go-to outside is denied, a pilot's
    offboard push out of it ends in a hold just past the edge (GF_ACTION's default, 2);
    cleared with clear_geofence, the same go-to is taken."""
    sitl = start_sitl()
    server = start_mavsdk_server(launch, sitl)
    half_m = 20.0

    async def run():
        drone = await connect(server)
        await first(drone.telemetry.health(),
                    lambda h: h.is_global_position_ok and h.is_home_position_ok and h.is_armable,
                    REQUEST_S, "health ok and armable")
        home = await first(drone.telemetry.home(), lambda p: True, 5, "home")
        lat0, lon0 = home.latitude_deg, home.longitude_deg

        def at(n, e):
            dlat, dlon = offset_deg(lat0, n, e)
            return lat0 + dlat, lon0 + dlon

        corners = [Point(*at(n * half_m, e * half_m)) for n, e in
                   ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        await bounded(drone.geofence.upload_geofence(
            GeofenceData([Polygon(corners, FenceType.INCLUSION)], [])), REQUEST_S,
            "upload_geofence")
        back = await bounded(drone.geofence.download_geofence(), REQUEST_S, "download_geofence")
        assert len(back.polygons) == 1 and len(back.polygons[0].points) == 4, back
        for a, b in zip(back.polygons[0].points, corners):
            assert horizontal_m(a.latitude_deg, a.longitude_deg,
                                b.latitude_deg, b.longitude_deg) < 0.02, (a, b)

        await bounded(drone.action.set_takeoff_altitude(5.0), REQUEST_S, "takeoff altitude")
        await bounded(drone.action.arm(), REQUEST_S, "arm")
        await bounded(drone.action.takeoff(), REQUEST_S, "takeoff")
        await first(drone.telemetry.flight_mode(), lambda m: m == FlightMode.HOLD, 30,
                    "hold after takeoff")
        # A go-to 35 m north, outside: denied, as PX4 denies a reposition outside.
        refused = None
        try:
            await bounded(drone.action.goto_location(*at(35.0, 0.0), home.absolute_altitude_m
                                                     + 5.0, 0.0), REQUEST_S, "goto_location")
        except ActionError as e:
            refused = e
        assert refused is not None, "a go-to outside the fence was accepted"
        # The pilot pushes north at 2 m/s in offboard (MAVSDK resends the setpoint): the
        # breach holds the vehicle just past the edge.
        await drone.offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0))
        await bounded(drone.offboard.start(), REQUEST_S, "offboard start")
        await first(drone.telemetry.flight_mode(), lambda m: m == FlightMode.HOLD, 60,
                    "hold at the fence")
        await first(drone.telemetry.velocity_ned(),
                    lambda v: math.hypot(v.north_m_s, v.east_m_s) < 0.1, 30, "stopped")
        p = await first(drone.telemetry.position(), lambda p: True, 5, "position")
        held = math.copysign(horizontal_m(lat0, lon0, p.latitude_deg, lon0),
                             p.latitude_deg - lat0)
        mode = await first(drone.telemetry.flight_mode(), lambda m: True, 5, "flight mode")
        # Cleared, the fence no longer holds the vehicle back: the same go-to is taken.
        await bounded(drone.geofence.clear_geofence(), REQUEST_S, "clear_geofence")
        cleared = await bounded(drone.geofence.download_geofence(), REQUEST_S,
                                "download_geofence after the clear")
        assert not cleared.polygons and not cleared.circles, cleared
        await bounded(drone.action.goto_location(*at(35.0, 0.0), home.absolute_altitude_m + 5.0,
                                                 0.0), REQUEST_S, "goto_location, cleared")
        return refused, held, mode

    refused, held, mode = asyncio.run(run())
    print(f"\nMAVSDK: go-to outside refused ({refused._result.result}); offboard push held "
          f"{held:.2f} m north of home, the edge at {half_m:.0f} m; mode {mode}")
    assert mode == FlightMode.HOLD
    assert half_m - 1.0 < held < half_m + 3.0, held
