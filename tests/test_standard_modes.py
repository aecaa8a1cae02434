"""Standard modes (SPEC §4): AVAILABLE_MODES lists every mode with its PX4 name on
REQUEST_MESSAGE, CURRENT_MODE follows the mode, MAV_CMD_DO_SET_STANDARD_MODE switches it.
pymavlink's common dialect predates these messages; its `all` dialect has them."""

import os
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

AVAILABLE_MODES = 435
CURRENT_MODE = 436
PX4_NAMES = {"POSCTL", "ALTCTL", "AUTO.TAKEOFF", "AUTO.LOITER", "AUTO.MISSION", "AUTO.RTL",
             "AUTO.LAND", "OFFBOARD"}


def test_available_modes_current_mode_and_set_standard_mode(start_sitl):
    sitl = start_sitl()
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{sitl.api_port}", dialect="all",
                                   source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=20)
    m.mav.command_long_send(m.target_system, m.target_component,
                            mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                            AVAILABLE_MODES, 0, 0, 0, 0, 0, 0)
    modes = {}
    end = time.monotonic() + 5
    while time.monotonic() < end and len(modes) < len(PX4_NAMES):
        msg = m.recv_match(type="AVAILABLE_MODES", blocking=True, timeout=1)
        if msg:
            modes[msg.mode_name] = msg
    assert set(modes) == PX4_NAMES, modes.keys()
    assert all(msg.number_modes == len(PX4_NAMES) for msg in modes.values())
    # Standard POSITION_HOLD is PX4's POSCTL; custom modes carry PX4's encoding.
    assert modes["POSCTL"].standard_mode == mavutil.mavlink.MAV_STANDARD_MODE_POSITION_HOLD
    assert modes["AUTO.LOITER"].custom_mode == (4 << 16) | (3 << 24)

    m.mav.command_long_send(m.target_system, m.target_component,
                            mavutil.mavlink.MAV_CMD_DO_SET_STANDARD_MODE, 0,
                            mavutil.mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD, 0, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=5,
                       condition="COMMAND_ACK.command==262")
    assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    end = time.monotonic() + 10
    current = None
    while time.monotonic() < end:
        current = m.recv_match(type="CURRENT_MODE", blocking=True, timeout=1)
        if current and current.standard_mode == mavutil.mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD:
            break
    assert current is not None, "no CURRENT_MODE"
    assert current.standard_mode == mavutil.mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD, current
    assert current.custom_mode == 2 << 16, current
    hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
    assert hb.custom_mode == 2 << 16, hb
    # An unknown standard mode is refused, not guessed.
    m.mav.command_long_send(m.target_system, m.target_component,
                            mavutil.mavlink.MAV_CMD_DO_SET_STANDARD_MODE, 0,
                            200, 0, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=5,
                       condition="COMMAND_ACK.command==262")
    assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_DENIED, ack
