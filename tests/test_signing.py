"""MAVLink 2 signing on the API link (SPEC §4): with a key, unsigned and wrongly signed
messages other than HEARTBEAT are dropped; signed ones are answered, and the autopilot signs
what it sends; SETUP_SIGNING signed with the current key installs a new one."""

import os
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

KEY_HEX = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff"
KEY = bytes.fromhex(KEY_HEX)
AUTOPILOT_VERSION = 148


def _connect(sitl):
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{sitl.api_port}",
                                   source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=20), "no heartbeat"
    return m


def _request_version(m, timeout_s=1.5):
    """REQUEST_MESSAGE AUTOPILOT_VERSION; the ACK, or None when nothing answered."""
    m.mav.command_long_send(m.target_system, m.target_component,
                            mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                            AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    return m.recv_match(type="COMMAND_ACK", blocking=True, timeout=timeout_s,
                        condition="COMMAND_ACK.command==512")


def test_signed_link_drops_unsigned_and_answers_signed(start_sitl):
    sitl = start_sitl("--signing-key", KEY_HEX)
    m = _connect(sitl)
    # Unsigned: dropped, no answer.
    assert _request_version(m) is None, "an unsigned command was answered"
    # A wrong key: dropped too.
    m.setup_signing(bytes(32 * [7]), sign_outgoing=True)
    assert _request_version(m) is None, "a wrongly signed command was answered"
    # The right key: answered, and the autopilot's own frames are signed.
    m.setup_signing(KEY, sign_outgoing=True)
    ack = _request_version(m, timeout_s=5)
    assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    hb = m.recv_match(type="ATTITUDE", blocking=True, timeout=5)
    assert hb is not None and hb._signed, "telemetry is not signed"


def test_setup_signing_replaces_the_key(start_sitl):
    sitl = start_sitl("--signing-key", KEY_HEX)
    m = _connect(sitl)
    m.setup_signing(KEY, sign_outgoing=True)
    assert _request_version(m, timeout_s=5) is not None
    new_key = bytes(range(32))
    m.mav.setup_signing_send(m.target_system, m.target_component, new_key,
                             int((time.time() - 1420070400) * 1e5))
    time.sleep(0.5)
    # The old key no longer opens the link; the new one does.
    assert _request_version(m) is None, "the old key still works"
    m.setup_signing(new_key, sign_outgoing=True)
    ack = _request_version(m, timeout_s=5)
    assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack


def test_without_a_key_setup_signing_is_accepted(start_sitl):
    sitl = start_sitl()
    m = _connect(sitl)
    assert _request_version(m, timeout_s=5) is not None, "unsigned link should answer"
    m.mav.setup_signing_send(m.target_system, m.target_component, KEY, 0)
    time.sleep(0.5)
    assert _request_version(m) is None, "unsigned commands still answered after SETUP_SIGNING"
    m.setup_signing(KEY, sign_outgoing=True)
    assert _request_version(m, timeout_s=5) is not None
