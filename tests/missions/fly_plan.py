#!/usr/bin/env python3
"""Fly a QGroundControl .plan with pymavlink alone, as against PX4 SITL: upload its fence,
rally points and mission, arm, start, check that MISSION_ITEM_REACHED comes for every item in
order, and wait for the landing.

    python3 tests/missions/fly_plan.py missions/examples/square.plan
    python3 tests/missions/fly_plan.py missions/examples/fenced.plan --port 14541

Prints each item reached and ends with VERDICT PASS (exit 0) or VERDICT FAIL (exit 1).
"""

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

mav = mavutil.mavlink
PREARM_CHECK = 0x10000000  # SYS_STATUS sensor bit: healthy = ready to arm
FENCE_POLYGON = (mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                 mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION)
FENCE_CIRCLE = (mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION)


def nan_for_none(v):
    return math.nan if v is None else float(v)


def simple_items(items):
    """The plan's items flattened: a survey's or corridor scan's generated items in place."""
    for item in items:
        if item["type"] == "ComplexItem":
            yield from simple_items(item["TransectStyleComplexItem"]["Items"])
        else:
            yield item


def mission_of(plan):
    """(command, frame, params[7]) of each mission item, DO_JUMP's doJumpId made an index."""
    items = list(simple_items(plan["mission"]["items"]))
    index_of = {item["doJumpId"]: k for k, item in enumerate(items) if "doJumpId" in item}
    out = []
    for item in items:
        params = [nan_for_none(p) for p in item["params"]]
        if item["command"] == mav.MAV_CMD_DO_JUMP:
            params[0] = float(index_of[int(params[0])])
        out.append((item["command"], item["frame"], params))
    return out


def fence_of(plan):
    """The fence's items: polygons vertex by vertex, then circles (frame GLOBAL)."""
    fence = plan.get("geoFence", {})
    out = []
    for poly in fence.get("polygons", []):
        cmd = FENCE_POLYGON[bool(poly["inclusion"])]
        out += [(cmd, mav.MAV_FRAME_GLOBAL, [len(poly["polygon"]), 0, 0, 0, lat, lon, 0])
                for lat, lon in poly["polygon"]]
    for c in fence.get("circles", []):
        lat, lon = c["circle"]["center"]
        cmd = FENCE_CIRCLE[bool(c["inclusion"])]
        out.append((cmd, mav.MAV_FRAME_GLOBAL, [c["circle"]["radius"], 0, 0, 0, lat, lon, 0]))
    return out


def rally_of(plan):
    """Rally points, their altitude above home as QGC keeps it."""
    return [(mav.MAV_CMD_NAV_RALLY_POINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, 0, lat, lon, alt])
            for lat, lon, alt in plan.get("rallyPoints", {}).get("points", [])]


def upload(m, items, mission_type, timeout=10.0):
    """The mission protocol's upload; returns the MISSION_ACK's result."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items), mission_type)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                           blocking=True, timeout=1.0)
        if msg is None or getattr(msg, "mission_type", 0) != mission_type:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        cmd, frame, p = items[msg.seq]
        global_frame = frame != mav.MAV_FRAME_MISSION
        x = int(round(p[4] * 1e7)) if global_frame else int(p[4] if math.isfinite(p[4]) else 0)
        y = int(round(p[5] * 1e7)) if global_frame else int(p[5] if math.isfinite(p[5]) else 0)
        m.mav.mission_item_int_send(m.target_system, m.target_component, msg.seq, frame, cmd,
                                    0, 1, p[0], p[1], p[2], p[3], x, y,
                                    p[6] if math.isfinite(p[6]) else 0.0, mission_type)
    raise SystemExit(f"upload of mission type {mission_type}: no MISSION_ACK in {timeout} s")


def command(m, cmd, *params, timeout=5.0):
    """COMMAND_LONG, retried while the vehicle answers TEMPORARILY_REJECTED; returns the ack."""
    params = list(params) + [0.0] * (7 - len(params))
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m.mav.command_long_send(m.target_system, m.target_component, cmd, 0, *params)
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0,
                           condition=f"COMMAND_ACK.command=={cmd}")
        if ack and ack.result != mav.MAV_RESULT_TEMPORARILY_REJECTED:
            return ack
        time.sleep(0.2)
    raise SystemExit(f"command {cmd}: no answer within {timeout} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan", help="a QGroundControl .plan file")
    ap.add_argument("--port", type=int, default=14540, help="the autopilot's API port")
    ap.add_argument("--timeout", type=float, default=120.0, help="wall seconds for the flight")
    args = ap.parse_args()
    with open(args.plan) as f:
        plan = json.load(f)
    mission = mission_of(plan)

    m = mavutil.mavlink_connection(f"udpin:0.0.0.0:{args.port}")
    m.wait_heartbeat(timeout=30)
    print(f"connected to system {m.target_system}")
    for items, kind, name in [(fence_of(plan), mav.MAV_MISSION_TYPE_FENCE, "fence"),
                              (rally_of(plan), mav.MAV_MISSION_TYPE_RALLY, "rally points"),
                              (mission, mav.MAV_MISSION_TYPE_MISSION, "mission")]:
        if items or kind == mav.MAV_MISSION_TYPE_MISSION:
            result = upload(m, items, kind)
            if result != mav.MAV_MISSION_ACCEPTED:
                print(f"the vehicle refused the {name}: MISSION_ACK {result}")
                print("VERDICT FAIL")
                return 1
            print(f"uploaded the {name}: {len(items)} items")

    m.recv_match(type="SYS_STATUS", blocking=True, timeout=30,
                 condition=f"SYS_STATUS.onboard_control_sensors_health & {PREARM_CHECK}")
    for cmd, *params in [(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1), (mav.MAV_CMD_MISSION_START,)]:
        ack = command(m, cmd, *params)
        if ack.result != mav.MAV_RESULT_ACCEPTED:
            print(f"command {cmd} refused: {ack.result}")
            print("VERDICT FAIL")
            return 1
    print("armed, mission started")

    reached, landed = [], False
    end = time.monotonic() + args.timeout
    while time.monotonic() < end and not landed:
        msg = m.recv_match(type=["MISSION_ITEM_REACHED", "EXTENDED_SYS_STATE", "HEARTBEAT",
                                 "STATUSTEXT"], blocking=True, timeout=1.0)
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ITEM_REACHED" and (not reached or reached[-1] != msg.seq):
            reached.append(msg.seq)
            print(f"item {msg.seq} reached")
        elif msg.get_type() == "STATUSTEXT":
            print(f"  vehicle: {msg.text}")
        elif msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == m.target_system:
            armed = msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
            landed = bool(reached) and not armed
    # Every NAV item (MAVLink numbers them below 100; DO items pass at once and need not be
    # reported) reached, the first time each in the plan's order, the loops as flown.
    expected = [k for k, (cmd, _, _) in enumerate(mission) if cmd < 100]
    flown = [s for k, s in enumerate(reached) if s not in reached[:k] and s in expected]
    ok = landed and flown == expected
    print(f"items reached in order: {flown == expected} ({len(reached)} reports); "
          f"landed and disarmed: {landed}")
    print("VERDICT PASS" if ok else "VERDICT FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
