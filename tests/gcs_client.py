"""A pymavlink ground station for the autopilot's API and GCS links (SPEC §4).

`Gcs` wraps one `mavutil` UDP connection (`udpin:127.0.0.1:PORT`, system 255, component
190, as MAVSDK and QGC sit) and keeps what a test needs to judge a flight: the simulated
clock (the newest `time_boot_ms` seen), every STATUSTEXT, COMMAND_ACK and HEARTBEAT with the
simulated and wall-clock instants it arrived, and the newest message of each type. Everything
goes through pymavlink's own API: `recv_match`, `mav.*_send`, `set_mode`, `param_set_send`,
`flightmode`, `motors_armed`.

Waits name a simulated-time budget (what the vehicle is given to do something) and a
wall-clock cap (so a stalled simulation fails instead of hanging); both are reported when a
wait fails, with the vehicle's latest STATUSTEXTs.
"""

import math
import os

# MAVLink 2 framing; must be set before pymavlink is first imported.
os.environ.setdefault("MAVLINK20", "1")

import socket  # noqa: E402
import struct  # noqa: E402
import time  # noqa: E402
from collections import deque  # noqa: E402
from dataclasses import dataclass  # noqa: E402

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

GCS_SYSTEM_ID = 255
# MAV_COMP_ID_MISSIONPLANNER: where QGC and MAVSDK sit.
GCS_COMPONENT_ID = 190
AUTOPILOT_COMPONENT_ID = 1
EARTH_RADIUS_M = 6_378_137.0
# SYS_STATUS bit: the vehicle would pass its pre-arm checks now.
SENSOR_PREARM_CHECK = mavlink.MAV_SYS_STATUS_PREARM_CHECK
SENSOR_GPS = mavlink.MAV_SYS_STATUS_SENSOR_GPS

# Streams a test client turns off (`Gcs.quiet`); GLOBAL_POSITION_INT (the simulated clock
# and the position, slowed to 10 Hz), SYS_STATUS, EXTENDED_SYS_STATE, HOME_POSITION,
# MISSION_CURRENT, SYSTEM_TIME and BATTERY_STATUS stay.
POSITION_INTERVAL_US = 100_000
QUIET = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
    mavlink.MAVLINK_MSG_ID_ALTITUDE,
    mavlink.MAVLINK_MSG_ID_VFR_HUD,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
    mavlink.MAVLINK_MSG_ID_ESTIMATOR_STATUS,
)


def result_name(result: int) -> str:
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name if entry else str(result)


def mission_result_name(result: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry else str(result)


def int_as_param_float(value: int) -> float:
    """An INT32 parameter value as PX4 sends it: the integer's four bytes in the float field."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def param_float_as_int(value: float) -> int:
    return struct.unpack("<i", struct.pack("<f", value))[0]


def horizontal_distance_m(lat1_e7: int, lon1_e7: int, lat2_e7: int, lon2_e7: int) -> float:
    """Flat-Earth distance between two 1e7-degree positions (fine over a few hundred m)."""
    lat1, lat2 = lat1_e7 * 1e-7, lat2_e7 * 1e-7
    dn = math.radians(lat2 - lat1) * EARTH_RADIUS_M
    de = math.radians((lon2_e7 - lon1_e7) * 1e-7) * EARTH_RADIUS_M * math.cos(math.radians(lat1))
    return math.hypot(dn, de)


def offset_e7(lat_e7: int, lon_e7: int, north_m: float, east_m: float) -> tuple[int, int]:
    """The 1e7-degree position `north_m`, `east_m` from a 1e7-degree position."""
    lat = lat_e7 * 1e-7
    dlat = math.degrees(north_m / EARTH_RADIUS_M)
    dlon = math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat))))
    return round((lat + dlat) * 1e7), round(lon_e7 + dlon * 1e7)


@dataclass
class Seen:
    """A message and when it arrived: simulated ms (the newest time_boot_ms then) and wall;
    `n` numbers the messages received."""

    msg: object
    sim_ms: int | None
    wall: float
    n: int = 0


class WaitFailed(AssertionError):
    pass


class Gcs:
    """A pymavlink client of one autopilot link."""

    def __init__(self, listen_port: int, target_system: int, peer: tuple[str, int] | None = None):
        """Listens on 127.0.0.1:`listen_port` (where the autopilot's stream goes). Messages
        from systems other than `target_system` are dropped. With `peer`, everything is sent
        to that address only (pymavlink's udpin otherwise writes to every address it heard
        from, and other vehicles may stream to a shared port)."""
        self.m = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{listen_port}", source_system=GCS_SYSTEM_ID,
            source_component=GCS_COMPONENT_ID, dialect="common")
        # At --speed max the streams arrive at thousands of messages per wall second.
        self.m.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.foreign_datagrams = 0
        if peer is not None:
            port = self.m.port
            self.m.write = lambda buf: port.sendto(buf, peer)
            self.m.recv = self._recv_from_peer_only(peer)
        self.m.target_system = target_system
        self.m.target_component = AUTOPILOT_COMPONENT_ID
        self.target_system = target_system
        self.sim_ms: int | None = None
        self.texts: list[Seen] = []
        self.acks: list[Seen] = []
        self.heartbeats: list[Seen] = []
        self.last: dict[str, Seen] = {}
        self.counts: dict[str, int] = {}
        self.foreign = 0
        self.unknown = 0
        self.n = 0
        # The latest messages, for waits that must see what arrived since a mark (an answer
        # may come before the ACK of the command that asked for it).
        self.log: deque[Seen] = deque(maxlen=20_000)

    def _recv_from_peer_only(self, peer):
        """A `mavudp.recv` that drops datagrams from anyone but `peer` before pymavlink
        parses them: other vehicles stream to a shared GCS port at ~100 x their rates, more
        than pymavlink decodes beside our own vehicle's stream."""
        port = self.m.port

        def recv(n=None):
            while True:
                try:
                    data, addr = port.recvfrom(65535)
                except (BlockingIOError, InterruptedError):
                    return ""
                if addr == peer:
                    return data
                self.foreign_datagrams += 1
        return recv

    def close(self):
        self.m.close()

    # --- receiving -------------------------------------------------------------------------

    @property
    def sim_s(self) -> float:
        return (self.sim_ms or 0) * 1e-3

    def recv(self, timeout_s: float):
        """The next message from the vehicle (None when nothing came within `timeout_s`)."""
        end = time.monotonic() + timeout_s
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            msg = self.m.recv_match(blocking=True, timeout=left)
            if msg is None:
                return None
            if self._note(msg):
                return msg

    def _note(self, msg) -> bool:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return False
        if msg.get_msgId() < 0:
            # A message pymavlink's dialect does not know (e.g. CURRENT_MODE, 436, in
            # 2.4.50): it cannot decode it, nor tell who sent it.
            self.unknown += 1
            return False
        if msg.get_srcSystem() != self.target_system:
            self.foreign += 1
            return False
        t = getattr(msg, "time_boot_ms", None)
        if t is not None and (self.sim_ms is None or t > self.sim_ms):
            self.sim_ms = t
        self.n += 1
        seen = Seen(msg, self.sim_ms, time.monotonic(), self.n)
        self.log.append(seen)
        self.last[kind] = seen
        self.counts[kind] = self.counts.get(kind, 0) + 1
        if kind == "STATUSTEXT":
            self.texts.append(seen)
        elif kind == "COMMAND_ACK":
            self.acks.append(seen)
        elif kind == "HEARTBEAT":
            self.heartbeats.append(seen)
        return True

    def pump(self, wall_s: float):
        """Receive whatever arrives for `wall_s` wall-clock seconds."""
        end = time.monotonic() + wall_s
        while (left := end - time.monotonic()) > 0:
            self.recv(left)

    def drain(self):
        """Read what is queued now, without waiting."""
        while self.recv(0.001) is not None:
            pass

    def lost(self) -> int:
        """Messages lost on the way (pymavlink's sequence gaps, less the messages it could
        not decode, which it leaves out of its sequence count)."""
        return self.m.mav_loss - self.unknown

    def recent_texts(self, n: int = 12) -> list[str]:
        return [f"[{s.sim_ms} ms] {s.msg.text}" for s in self.texts[-n:]]

    def texts_since(self, index: int) -> list[str]:
        return [s.msg.text for s in self.texts[index:]]

    def mark(self) -> int:
        """A point in the message log for `since=`."""
        return self.n

    def wait(self, check, what: str, sim_s: float | None = None, wall_s: float = 30.0,
             since: int | None = None):
        """Receive until `check(msg)` returns something truthy and return that; fail after
        `sim_s` simulated seconds (from the first clocked message) or `wall_s` wall seconds.
        With `since` (a `mark()`), messages already received after the mark are checked
        first."""
        if since is not None:
            for seen in list(self.log):
                if seen.n > since and (got := check(seen.msg)):
                    return got
        wall_end = time.monotonic() + wall_s
        sim_start = self.sim_ms
        while True:
            left = wall_end - time.monotonic()
            if left <= 0:
                self._fail(what, f"{wall_s} s wall clock", sim_start)
            msg = self.recv(min(left, 0.5))
            if msg is None:
                continue
            if sim_start is None:
                sim_start = self.sim_ms
            got = check(msg)
            if got:
                return got
            if sim_s is not None and sim_start is not None and self.sim_ms is not None \
                    and self.sim_ms - sim_start > sim_s * 1e3:
                self._fail(what, f"{sim_s} s simulated", sim_start)

    def _fail(self, what: str, budget: str, sim_start):
        sim = "" if sim_start is None or self.sim_ms is None else \
            f" (simulated {sim_start / 1e3:.2f} → {self.sim_ms / 1e3:.2f} s)"
        raise WaitFailed(f"{what}: not within {budget}{sim}; latest STATUSTEXT: "
                         f"{self.recent_texts()}; counts: {dict(sorted(self.counts.items()))}; "
                         f"lost: {self.lost()}")

    def wait_msg(self, kind: str, cond=None, what: str | None = None, sim_s: float | None = None,
                 wall_s: float = 30.0, since: int | None = None):
        """The next `kind` message for which `cond(msg)` holds (from `since`, a `mark()`,
        if given)."""
        return self.wait(
            lambda m: m if m.get_type() == kind and (cond is None or cond(m)) else None,
            what or f"{kind}{'' if cond is None else ' matching the condition'}",
            sim_s=sim_s, wall_s=wall_s, since=since)

    def wait_text(self, *needles: str, since: int = 0, sim_s: float | None = None,
                  wall_s: float = 10.0) -> Seen:
        """The first STATUSTEXT from index `since` on containing any of `needles`
        (case-insensitive)."""
        low = [n.lower() for n in needles]

        def found():
            for s in self.texts[since:]:
                if any(n in s.msg.text.lower() for n in low):
                    return s
            return None

        if (s := found()) is not None:
            return s
        return self.wait(lambda m: m.get_type() == "STATUSTEXT" and found(),
                         f"STATUSTEXT containing one of {needles}", sim_s=sim_s, wall_s=wall_s)

    def wait_whole_text(self, start: str, since: int = 0, wall_s: float = 10.0) -> str:
        """The first STATUSTEXT from index `since` on that begins with `start`, joined with
        the chunks that follow it (same `id`, `chunk_seq` in order, up to the one with a NUL:
        a short last chunk)."""
        first = self.wait_text(start, since=since, wall_s=wall_s)
        if first.msg.id == 0:
            return first.msg.text

        def joined():
            parts = {s.msg.chunk_seq: s.msg.text for s in self.texts[since:]
                     if s.msg.id == first.msg.id}
            text = ""
            for seq in range(len(parts)):
                if seq not in parts:
                    return None
                text += parts[seq]
                if len(parts[seq]) < 50:
                    return text
            return None

        return self.wait(lambda m: joined(), f"the rest of STATUSTEXT {first.msg.text!r}",
                         wall_s=wall_s)

    def wait_sim(self, seconds: float, wall_s: float = 30.0):
        """Let `seconds` of simulated time pass (receiving all the while)."""
        start = self.sim_ms
        if start is None:
            self.wait(lambda m: self.sim_ms is not None, "a clocked message", wall_s=wall_s)
            start = self.sim_ms
        self.wait(lambda m: self.sim_ms - start >= seconds * 1e3,
                  f"{seconds} s of simulated time", wall_s=wall_s)

    def connect(self, wall_s: float = 10.0):
        """Until the vehicle's stream arrives (pymavlink's udpin writes only to addresses it
        has heard from)."""
        self.wait(lambda m: True, "any message from the vehicle", wall_s=wall_s)

    def wait_heartbeat(self, cond=None, what: str = "HEARTBEAT", wall_s: float = 5.0):
        return self.wait_msg("HEARTBEAT", cond, what=what, wall_s=wall_s)

    # --- commands ------------------------------------------------------------------------

    def _wait_ack(self, command: int, seen: int, wall_s: float):
        def match(_msg):
            for s in self.acks[seen:]:
                if s.msg.command == command:
                    return s.msg
            return None

        if (ack := match(None)) is not None:
            return ack
        return self.wait(match, f"COMMAND_ACK for command {command}", wall_s=wall_s)

    def command_long(self, command: int, *params: float, wall_s: float = 5.0):
        """COMMAND_LONG (param1..7; missing ones 0) through `mav.command_long_send`; returns
        the COMMAND_ACK for it."""
        p = list(params) + [0.0] * (7 - len(params))
        seen = len(self.acks)
        self.m.mav.command_long_send(self.target_system, AUTOPILOT_COMPONENT_ID, command, 0, *p)
        return self._wait_ack(command, seen, wall_s)

    def command_int(self, command: int, frame: int, params=(0.0, 0.0, 0.0, 0.0), x: int = 0,
                    y: int = 0, z: float = 0.0, wall_s: float = 5.0):
        """COMMAND_INT through `mav.command_int_send`; returns the COMMAND_ACK for it."""
        seen = len(self.acks)
        self.m.mav.command_int_send(self.target_system, AUTOPILOT_COMPONENT_ID, frame, command,
                                    0, 0, *params, x, y, z)
        return self._wait_ack(command, seen, wall_s)

    def set_mode(self, name: str, wall_s: float = 5.0):
        """pymavlink's `set_mode` (DO_SET_MODE for a PX4 vehicle); returns the COMMAND_ACK."""
        assert name in self.m.mode_mapping(), \
            f"{name} is not in pymavlink's PX4 mode mapping {sorted(self.m.mode_mapping())}"
        seen = len(self.acks)
        self.m.set_mode(name)
        return self._wait_ack(mavlink.MAV_CMD_DO_SET_MODE, seen, wall_s)

    def arm(self, force: bool = False):
        return self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1,
                                 21196 if force else 0)

    def disarm(self, force: bool = False):
        return self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                 21196 if force else 0)

    def set_message_interval(self, msg_id: int, interval_us: float):
        return self.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)

    def quiet(self, keep: tuple[int, ...] = (), also: tuple[int, ...] = ()):
        """Turns off the streams [`QUIET`] lists (but those in `keep`): at --speed max the
        default set comes at ~100 x its simulated rates, more than pymavlink decodes, and
        what it cannot read the socket drops (HEARTBEATs among it)."""
        intervals = {i: -1 for i in QUIET + also if i not in keep}
        if mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT not in also:
            intervals[mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT] = POSITION_INTERVAL_US
        # Until the streams are quiet the client may fall behind and its socket drop
        # datagrams, ACKs among them: ask again (as ground stations retry commands) for the
        # ones not acknowledged. Each ACK names only the command, so one at a time.
        for msg_id, interval in intervals.items():
            for attempt in range(4):
                seen = len(self.acks)
                self.m.mav.command_long_send(
                    self.target_system, AUTOPILOT_COMPONENT_ID,
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, attempt, msg_id, interval, 0, 0, 0, 0, 0)
                try:
                    ack = self._wait_ack(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, seen, 1.0)
                except WaitFailed:
                    continue
                assert ack.result == mavlink.MAV_RESULT_ACCEPTED, \
                    f"SET_MESSAGE_INTERVAL {msg_id} {interval}: {result_name(ack.result)}"
                break
            else:
                raise WaitFailed(f"no COMMAND_ACK for SET_MESSAGE_INTERVAL {msg_id} in 4 tries")
        self.drain()

    def wait_armable(self, wall_s: float = 20.0):
        """Until SYS_STATUS says the pre-arm checks pass."""
        return self.wait_msg(
            "SYS_STATUS", lambda m: m.onboard_control_sensors_health & SENSOR_PREARM_CHECK,
            what="SYS_STATUS with PREARM_CHECK healthy", wall_s=wall_s)

    def wait_armed(self, armed: bool, wall_s: float = 5.0):
        """The next HEARTBEAT whose SAFETY_ARMED flag is `armed` (they come at 1 Hz wall)."""
        return self.wait_heartbeat(
            lambda m: bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED) == armed,
            what=f"HEARTBEAT {'armed' if armed else 'disarmed'}", wall_s=wall_s)

    def wait_mode(self, name: str, wall_s: float = 5.0):
        """The next HEARTBEAT that pymavlink decodes as mode `name`."""
        self.wait_heartbeat(lambda m: self.m.flightmode == name,
                            what=f"HEARTBEAT in {name} (pymavlink flightmode)", wall_s=wall_s)

    # --- the mission protocol (mission_type MISSION, FENCE or RALLY) ---------------------

    def send_mission_item(self, it: dict, mission_type: int):
        """MISSION_ITEM_INT from a dict of its fields (seq, frame, command, param1..4, x, y, z;
        current 0, autocontinue 1, param2..4 0 unless given)."""
        self.m.mav.mission_item_int_send(
            self.target_system, AUTOPILOT_COMPONENT_ID, it["seq"], it["frame"], it["command"],
            it.get("current", 0), it.get("autocontinue", 1), it["param1"], it.get("param2", 0.0),
            it.get("param3", 0.0), it.get("param4", 0.0), it["x"], it["y"], it["z"],
            mission_type)

    def upload(self, items: list[dict], mission_type: int,
               drop_first_request_of: int | None = None):
        """The mission protocol's upload of `mission_type` (the first request for seq
        `drop_first_request_of` left unanswered); returns (MISSION_ACK, [(seq, wall) of each
        request])."""
        requests = []
        dropped = False
        self.drain()
        self.m.mav.mission_count_send(self.target_system, AUTOPILOT_COMPONENT_ID, len(items),
                                      mission_type)
        while True:
            m = self.wait(lambda m: m if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_ACK")
                          and m.mission_type == mission_type else None,
                          "MISSION_REQUEST_INT or MISSION_ACK", wall_s=3.0)
            if m.get_type() == "MISSION_ACK":
                return m, requests
            requests.append((m.seq, self.last["MISSION_REQUEST_INT"].wall))
            assert (m.target_system, m.target_component) == (GCS_SYSTEM_ID, GCS_COMPONENT_ID), m
            if m.seq == drop_first_request_of and not dropped:
                dropped = True
                continue
            assert 0 <= m.seq < len(items), f"requested seq {m.seq} of {len(items)}"
            self.send_mission_item(items[m.seq], mission_type)

    def download(self, mission_type: int) -> list:
        """The mission protocol's download of `mission_type`: its MISSION_ITEM_INTs."""
        self.drain()
        self.m.mav.mission_request_list_send(self.target_system, AUTOPILOT_COMPONENT_ID,
                                             mission_type)
        count = self.wait_msg("MISSION_COUNT", lambda m: m.mission_type == mission_type,
                              wall_s=3.0).count
        got = []
        for seq in range(count):
            self.m.mav.mission_request_int_send(self.target_system, AUTOPILOT_COMPONENT_ID, seq,
                                                mission_type)
            got.append(self.wait_msg(
                "MISSION_ITEM_INT", lambda m, s=seq: m.seq == s and m.mission_type == mission_type,
                what=f"MISSION_ITEM_INT {seq} of mission_type {mission_type}", wall_s=3.0))
        self.m.mav.mission_ack_send(self.target_system, AUTOPILOT_COMPONENT_ID,
                                    mavlink.MAV_MISSION_ACCEPTED, mission_type)
        return got

    def clear_missions(self, mission_type: int):
        """MISSION_CLEAR_ALL for `mission_type`; returns its MISSION_ACK."""
        self.drain()
        self.m.mav.mission_clear_all_send(self.target_system, AUTOPILOT_COMPONENT_ID,
                                          mission_type)
        return self.wait_msg("MISSION_ACK", lambda m: m.mission_type == mission_type,
                             what="MISSION_ACK for MISSION_CLEAR_ALL", wall_s=3.0)

    # --- parameters ----------------------------------------------------------------------

    def param_set(self, name: str, value: float, param_type: int, wall_s: float = 5.0):
        """`param_set_send`; returns the PARAM_VALUE echo for `name`. An INT32 value is
        given as the integer and sent bytewise, as PX4's clients send it."""
        wire = int_as_param_float(int(value)) \
            if param_type == mavlink.MAV_PARAM_TYPE_INT32 else float(value)
        self.m.param_set_send(name, wire, param_type)
        return self.wait_msg("PARAM_VALUE", lambda m: m.param_id == name,
                             what=f"PARAM_VALUE for {name}", wall_s=wall_s)

    def param_read(self, name: str, wall_s: float = 5.0):
        self.m.param_fetch_one(name)
        return self.wait_msg("PARAM_VALUE", lambda m: m.param_id == name,
                             what=f"PARAM_VALUE for {name}", wall_s=wall_s)

    @staticmethod
    def param_value(msg) -> float:
        """A PARAM_VALUE's value in its own type (INT32 decoded bytewise)."""
        if msg.param_type == mavlink.MAV_PARAM_TYPE_INT32:
            return param_float_as_int(msg.param_value)
        return msg.param_value

    # --- flying --------------------------------------------------------------------------

    def home(self, wall_s: float = 10.0):
        """The next HOME_POSITION (asked for by REQUEST_MESSAGE)."""
        seen, mark = len(self.acks), self.mark()
        self.m.mav.command_long_send(self.target_system, AUTOPILOT_COMPONENT_ID,
                                     mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                     mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
        home = self.wait_msg("HOME_POSITION", what="HOME_POSITION", wall_s=wall_s, since=mark)
        ack = self._wait_ack(mavlink.MAV_CMD_REQUEST_MESSAGE, seen, wall_s)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, result_name(ack.result)
        return home

    def position(self, wall_s: float = 5.0):
        """The next GLOBAL_POSITION_INT."""
        return self.wait_msg("GLOBAL_POSITION_INT", wall_s=wall_s)

    def takeoff(self, wall_s: float = 5.0):
        """NAV_TAKEOFF with all-NaN parameters (MAVSDK's), returning the COMMAND_ACK."""
        return self.command_long(mavlink.MAV_CMD_NAV_TAKEOFF, *([math.nan] * 7), wall_s=wall_s)

    def wait_altitude(self, low_m: float, high_m: float, sim_s: float, wall_s: float = 60.0):
        """The first GLOBAL_POSITION_INT with relative_alt in [low_m, high_m]."""
        return self.wait_msg(
            "GLOBAL_POSITION_INT", lambda m: low_m <= m.relative_alt * 1e-3 <= high_m,
            what=f"relative_alt in {low_m}..{high_m} m", sim_s=sim_s, wall_s=wall_s)

    def collect(self, kind: str, sim_s: float, wall_s: float = 60.0) -> list[Seen]:
        """Every `kind` message during the next `sim_s` simulated seconds."""
        got: list[Seen] = []
        if self.sim_ms is None:
            self.wait(lambda m: self.sim_ms is not None, "a clocked message", wall_s=wall_s)
        start = self.sim_ms

        def check(m):
            if m.get_type() == kind:
                got.append(self.last[kind])
            return self.sim_ms - start >= sim_s * 1e3

        self.wait(check, f"{sim_s} s of {kind}", wall_s=wall_s)
        return got

    def take_off_and_hold(self, sim_s: float = 30.0):
        """Arm and take off to MIS_TAKEOFF_ALT as MAVSDK does; returns once in AUTO.LOITER
        near the altitude. The caller's test asserts the details; this is a shortcut for
        tests about other things."""
        self.wait_armable()
        ack = self.arm()
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, \
            f"arm: {result_name(ack.result)}; {self.recent_texts()}"
        ack = self.takeoff()
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, \
            f"takeoff: {result_name(ack.result)}; {self.recent_texts()}"
        self.wait_text("takeoff complete", sim_s=sim_s, wall_s=60.0)
        self.wait_mode("LOITER")
