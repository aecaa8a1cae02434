#!/usr/bin/env python3
"""Take off, hold, land with pymavlink — against `cargo run --release` as against PX4 SITL.

    python3 examples/pymavlink_fly.py            # the default instance: udpin 14540
    python3 examples/pymavlink_fly.py --port 15020 --hold 5
"""

import argparse
import math
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

PREARM_CHECK = 0x10000000  # SYS_STATUS sensor bit: healthy = ready to arm


def drain(m):
    """Reads what queued up while the script was busy: a full socket buffer would drop the
    reply to the next command."""
    while m.recv_msg() is not None:
        pass


def command(m, cmd, *params, timeout=5.0):
    """COMMAND_LONG, retried while the vehicle answers TEMPORARILY_REJECTED; returns the ack."""
    params = list(params) + [0.0] * (7 - len(params))
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        drain(m)
        m.mav.command_long_send(m.target_system, m.target_component, cmd, 0, *params)
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0,
                           condition=f"COMMAND_ACK.command=={cmd}")
        if ack and ack.result != mavutil.mavlink.MAV_RESULT_TEMPORARILY_REJECTED:
            return ack
        time.sleep(0.2)
    raise SystemExit(f"command {cmd}: no acceptance within {timeout} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, default=14540, help="the autopilot's API port")
    ap.add_argument("--hold", type=float, default=5.0, help="seconds to hold at altitude")
    args = ap.parse_args()

    m = mavutil.mavlink_connection(f"udpin:0.0.0.0:{args.port}")
    m.wait_heartbeat(timeout=30)
    print(f"connected to system {m.target_system}, mode {m.flightmode}")

    m.recv_match(type="SYS_STATUS", blocking=True, timeout=30,
                 condition=f"SYS_STATUS.onboard_control_sensors_health & {PREARM_CHECK}")
    ack = command(m, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    m.motors_armed_wait()
    print("armed")

    # All-NaN takeoff: MIS_TAKEOFF_ALT (2.5 m) above where the vehicle stands, as MAVSDK sends it.
    ack = command(m, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 7))
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    while True:
        pos = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=30)
        if pos.relative_alt > 2000:
            break
    print(f"airborne at {pos.relative_alt / 1000:.1f} m, mode {m.flightmode}")

    time.sleep(args.hold)
    drain(m)
    pos = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
    print(f"held at {pos.relative_alt / 1000:.1f} m")

    ack = command(m, mavutil.mavlink.MAV_CMD_NAV_LAND)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    m.motors_disarmed_wait()
    print("landed and disarmed")


if __name__ == "__main__":
    sys.exit(main())
