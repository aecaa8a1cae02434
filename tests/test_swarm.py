"""`quadsitl swarm`: 20 vehicles at real time, each flown through its own API port with
pymavlink (arm, take off, land, disarm), while one listener on the GCS port 14550 — as one
QGroundControl would — hears every vehicle's HEARTBEAT, each with its own system id, and
counts what the port carries against the swarm's 10,000 messages a second.

The swarm has its own block of instances, 170..=189: above the fixtures' (20 up, 40 per
worker) and below the bench's 190. It binds 14550, so it runs alone (SPEC §4), like every
test marked gcs_port.
"""

import math
import socket
import threading
import time

import pytest

from conftest import HIL_BASE_PORT, api_port, gcs_local_port, port_free
from gcs_client import Gcs, mavlink, result_name

INSTANCES = range(170, 190)
GCS_REMOTE_PORT = 14550
GCS_PORT_MSGS_PER_S = 10_000
MIS_TAKEOFF_ALT_M = 2.5
COM_DISARM_LAND_S = 2.0
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
HEARTBEAT_ID = mavlink.MAVLINK_MSG_ID_HEARTBEAT


def _frames(datagram: bytes):
    """(system id, message id) of each MAVLink frame in a datagram, read from the headers
    alone: the listener must keep up with twenty vehicles' streams in Python."""
    i = 0
    while i + 8 <= len(datagram):
        magic, length = datagram[i], datagram[i + 1]
        if magic == 0xFD and i + 10 <= len(datagram):
            signed = datagram[i + 2] & 0x01
            msg_id = datagram[i + 7] | datagram[i + 8] << 8 | datagram[i + 9] << 16
            yield datagram[i + 5], msg_id
            i += 12 + length + (13 if signed else 0)
        elif magic == 0xFE:
            yield datagram[i + 3], datagram[i + 5]
            i += 8 + length
        else:
            return


class PortListener:
    """What arrives on the GCS port: every message counted, each system's heartbeats."""

    def __init__(self, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.messages: dict[int, int] = {}
        self.heartbeats: dict[int, int] = {}
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while self.running:
            try:
                data = self.sock.recv(65535)
            except socket.timeout:
                continue
            for system_id, msg_id in _frames(data):
                self.messages[system_id] = self.messages.get(system_id, 0) + 1
                if msg_id == HEARTBEAT_ID:
                    self.heartbeats[system_id] = self.heartbeats.get(system_id, 0) + 1

    def count(self, systems) -> int:
        """Messages heard so far from `systems`."""
        return sum(n for s, n in list(self.messages.items()) if s in systems)

    def close(self):
        self.running = False
        self.thread.join(2.0)
        self.sock.close()


def _expect(ack, what: str, gcs: Gcs):
    assert ack.result == ACCEPTED, \
        f"{what}: COMMAND_ACK {result_name(ack.result)}; STATUSTEXT: {gcs.recent_texts()}"


def _fly(instance: int, results: dict):
    """Arm, take off to MIS_TAKEOFF_ALT, land and disarm vehicle `instance` through its API
    port; its outcome (a summary or the error) goes into `results`."""
    gcs = None
    try:
        gcs = Gcs(api_port(instance), instance + 1)
        gcs.connect(wall_s=30.0)
        gcs.quiet()
        gcs.wait_armable(wall_s=60.0)
        _expect(gcs.arm(), "arm", gcs)
        _expect(gcs.takeoff(), "takeoff", gcs)
        top = gcs.wait_altitude(MIS_TAKEOFF_ALT_M - 0.3, MIS_TAKEOFF_ALT_M + 0.5, sim_s=30.0)
        since = len(gcs.texts)
        _expect(gcs.command_long(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, *([math.nan] * 4)),
                "NAV_LAND", gcs)
        gcs.wait(lambda m: m.get_type() == "EXTENDED_SYS_STATE" and m.landed_state == ON_GROUND,
                 "EXTENDED_SYS_STATE ON_GROUND", sim_s=30.0, wall_s=60.0)
        gcs.wait_text("disarmed", since=since, sim_s=COM_DISARM_LAND_S + 5.0, wall_s=30.0)
        final_m = gcs.last["GLOBAL_POSITION_INT"].msg.relative_alt * 1e-3
        results[instance] = ("landed", top.relative_alt * 1e-3, final_m, gcs.sim_s)
    except Exception as e:  # noqa: BLE001 — whatever failed is this vehicle's result
        results[instance] = ("failed", f"{type(e).__name__}: {e}")
    finally:
        if gcs is not None:
            gcs.close()


@pytest.mark.gcs_port
def test_twenty_vehicles_at_real_time_fly_and_all_are_heard_on_14550(quadsitl_bin, launch,
                                                                    tmp_path):
    busy = [p for i in INSTANCES
            for p in (HIL_BASE_PORT + i, api_port(i), 14580 + i, gcs_local_port(i))
            if not port_free(p)]
    if not port_free(GCS_REMOTE_PORT):
        busy.append(GCS_REMOTE_PORT)
    if busy:
        pytest.fail(f"UDP ports {busy} are in use: this test needs instances "
                    f"{INSTANCES[0]}..={INSTANCES[-1]} and 14550 to itself", pytrace=False)
    listener = PortListener(GCS_REMOTE_PORT)
    try:
        # Its parameter files (quadsitl-params-I.toml) go into the test's own directory.
        swarm = launch([quadsitl_bin, "swarm", f"--instances={INSTANCES[0]}..={INSTANCES[-1]}",
                        "--speed", "1", "--layout", "grid:5m"], name="swarm", cwd=tmp_path)
        end = time.monotonic() + 30.0
        while swarm.stdout_path.read_text().count("\n") < 2 + len(INSTANCES):
            assert swarm.alive(), f"the swarm exited: {swarm.stderr()[-3000:]}"
            assert time.monotonic() < end, f"no table within 30 s: {swarm.stderr()[-3000:]}"
            time.sleep(0.1)
        table = swarm.stdout_path.read_text()
        assert f"{len(INSTANCES)} vehicles running" in table, table
        ours = {i + 1 for i in INSTANCES}
        t0, n0 = time.monotonic(), listener.count(ours)

        results: dict = {}
        threads = [threading.Thread(target=_fly, args=(i, results)) for i in INSTANCES]
        for t in threads:
            t.start()
        for t in threads:
            t.join(150.0)
        wall_s = time.monotonic() - t0
        rate = (listener.count(ours) - n0) / wall_s
        failed = {i: r for i, r in results.items() if r[0] != "landed"}
        missing = [i for i in INSTANCES if i not in results]
        print(f"{len(results) - len(failed)} of {len(INSTANCES)} landed in {wall_s:.1f} s wall; "
              f"14550: {rate:.0f} messages/s, heartbeats per system {listener.heartbeats}")
        for i, r in sorted(results.items()):
            print(f"  instance {i}: {r}")
        assert not missing, f"instances {missing} did not finish within 150 s"
        assert not failed, f"{len(failed)} vehicles did not take off and land: {failed}"
        for i, (_, top_m, final_m, _) in results.items():
            assert final_m < 0.3, f"instance {i} disarmed {final_m:.2f} m up"
        assert swarm.alive(), f"the swarm exited: {swarm.stderr()[-3000:]}"
    finally:
        listener.close()

    # Every vehicle was heard on the one GCS port, each under its own system id (wall-clock
    # heartbeats at 1 Hz: at least a few each over the flight). A vehicle someone else runs
    # on this machine may stream here too: it is named, not counted.
    heard = set(listener.heartbeats)
    assert ours <= heard, f"not heard on 14550: {sorted(ours - heard)}"
    if heard - ours:
        print(f"also heard on 14550, not ours: systems {sorted(heard - ours)}")
    few = {s: n for s, n in listener.heartbeats.items() if s in ours and n < 5}
    assert not few, f"systems with fewer than 5 heartbeats in {wall_s:.0f} s: {few}"
    assert rate <= GCS_PORT_MSGS_PER_S, f"14550 carried {rate:.0f} messages/s"
    # Stopped as Ctrl-C stops it: every vehicle was alive, so exit 0.
    assert swarm.stop() == 0, swarm.stderr()[-3000:]
