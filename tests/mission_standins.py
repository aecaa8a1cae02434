"""Stand-in vehicles for `quadsitl mission`: just enough of PX4's and ArduPilot's mission
protocol, as each behaves on the wire, to upload to and download from without a real
autopilot.

PX4 numbers a mission from its first item (seq 0). ArduPilot's seq 0 is home: an upload's
item 0 is taken and replaced by the vehicle's own home, and a download's item 0 is that home
(AP_Mission keeps home in slot 0). Both answer MISSION_COUNT with MISSION_REQUEST_INT for
each item in turn and a MISSION_ACK at the end, MISSION_REQUEST_LIST with MISSION_COUNT and
MISSION_REQUEST_INT with the item, and MISSION_CLEAR_ALL with a MISSION_ACK; every message
to another system is ignored, as a vehicle sharing a link with others does.
"""

import os
import socket
import threading
import time

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

MISSION, FENCE, RALLY = (mavlink.MAV_MISSION_TYPE_MISSION, mavlink.MAV_MISSION_TYPE_FENCE,
                         mavlink.MAV_MISSION_TYPE_RALLY)
# ArduPilot's home: what its item 0 always says, whatever an upload sent there.
ARDUPILOT_HOME = (-353632620, 1491652370, 584.0)


class StandIn:
    """One vehicle (system `system_id`, component 1) writing to 127.0.0.1:`port` from its
    own socket, or with `tcp`, serving TCP on that port to one client at a time (as a SITL's
    `tcp:` port does); its protocol served on a thread until `close`."""

    def __init__(self, port: int, system_id: int, ardupilot: bool = False, tcp: bool = False):
        self.system_id = system_id
        self.ardupilot = ardupilot
        self.dest = ("127.0.0.1", port)
        self.server = None
        self.stream = None
        if tcp:
            self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self.server.bind(self.dest)
            self.server.listen(1)
            self.server.settimeout(0.05)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=1)
        self.mav.robust_parsing = True
        # What the vehicle holds, per mission type: MISSION_ITEM_INT messages in order.
        self.stored = {MISSION: [self._home(0)] if ardupilot else [], FENCE: [], RALLY: []}
        # What each upload sent, as received (ArduPilot's item 0 included).
        self.received: dict[int, list] = {}
        self.acks: list[tuple[int, int]] = []
        self._upload = None  # (mission_type, count, items so far)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def close(self):
        self._stop.set()
        self._thread.join(2.0)
        for s in (self.sock, self.stream, self.server):
            if s is not None:
                s.close()

    def _home(self, seq: int):
        lat, lon, alt = ARDUPILOT_HOME
        return self.mav.mission_item_int_encode(
            0, 0, seq, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1,
            0, 0, 0, 0, lat, lon, alt, MISSION)

    def _send(self, msg):
        try:
            if self.server is None:
                self.sock.sendto(msg.pack(self.mav), self.dest)
            elif self.stream is not None:
                self.stream.sendall(msg.pack(self.mav))
        except OSError:
            pass  # nobody listening yet, or the client left

    def _recv(self) -> bytes | None:
        """What arrived within 50 ms, if anything."""
        if self.server is None:
            data, self.dest = self.sock.recvfrom(65536)  # answer where the ground station is
            return data
        if self.stream is None:
            self.stream, _ = self.server.accept()
            self.stream.settimeout(0.05)
            return None
        data = self.stream.recv(65536)
        if not data:  # the client closed: wait for the next
            self.stream.close()
            self.stream = None
        return data or None

    def _heartbeat(self):
        autopilot = (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if self.ardupilot
                     else mavlink.MAV_AUTOPILOT_PX4)
        self._send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_QUADROTOR, autopilot, 0, 0,
                                             mavlink.MAV_STATE_STANDBY))

    def _run(self):
        next_beat = 0.0
        while not self._stop.is_set():
            if time.monotonic() >= next_beat:
                self._heartbeat()
                next_beat = time.monotonic() + 0.2
            try:
                data = self._recv()
            except (socket.timeout, OSError):
                continue
            if data is None:
                continue
            try:
                msgs = self.mav.parse_buffer(data) or []
            except mavlink.MAVError:
                continue
            for m in msgs:
                if getattr(m, "target_system", self.system_id) == self.system_id:
                    self._on(m)

    def _on(self, m):
        kind = m.get_type()
        to = (m.get_srcSystem(), m.get_srcComponent())
        if kind == "MISSION_COUNT":
            self._upload = (m.mission_type, m.count, [])
            self._request_next(to)
        elif kind == "MISSION_ITEM_INT" and self._upload is not None:
            mission_type, count, items = self._upload
            if m.mission_type == mission_type and m.seq == len(items):
                items.append(m)
                self._request_next(to)
        elif kind == "MISSION_REQUEST_LIST":
            count = len(self.stored[m.mission_type])
            self._send(self.mav.mission_count_encode(*to, count, m.mission_type))
        elif kind == "MISSION_REQUEST_INT":
            items = self.stored[m.mission_type]
            if m.seq < len(items):
                item = items[m.seq]
                self._send(self.mav.mission_item_int_encode(
                    *to, m.seq, item.frame, item.command, 0, item.autocontinue, item.param1,
                    item.param2, item.param3, item.param4, item.x, item.y, item.z,
                    m.mission_type))
        elif kind == "MISSION_ACK":
            self.acks.append((m.mission_type, m.type))
        elif kind == "MISSION_CLEAR_ALL":
            types = (MISSION, FENCE, RALLY) if m.mission_type == 255 else (m.mission_type,)
            for t in types:
                self.stored[t] = [self._home(0)] if (self.ardupilot and t == MISSION) else []
            self._send(self.mav.mission_ack_encode(*to, mavlink.MAV_MISSION_ACCEPTED,
                                                   m.mission_type))

    def _request_next(self, to):
        mission_type, count, items = self._upload
        if len(items) < count:
            self._send(self.mav.mission_request_int_encode(*to, len(items), mission_type))
            return
        self.received[mission_type] = list(items)
        if self.ardupilot and mission_type == MISSION:
            items = [self._home(0)] + items[1:] if items else [self._home(0)]
        self.stored[mission_type] = list(items)
        self._upload = None
        self._send(self.mav.mission_ack_encode(*to, mavlink.MAV_MISSION_ACCEPTED, mission_type))
