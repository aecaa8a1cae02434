"""MAVSDK-Python against `quadsitl sitl`: mavsdk_server started by the test (by PID, through
the `launch` fixture) on the instance's API port, a System connected to it over gRPC, and a
telemetry recorder that stamps what MAVSDK reports with the simulated time it carries.

Every await here is bounded in wall-clock time; simulated durations are measured on the
ATTITUDE stream's time_boot_ms (MAVSDK's EulerAngle.timestamp_us), which the autopilot fills
with simulated time (SPEC §4).
"""

import asyncio
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

# grpcio's fork support restarts gRPC's poller threads in a forked child; the `launch`
# fixture forks (preexec_fn) and the child closes its inherited descriptors before exec, so
# such a thread can find its epoll descriptor gone and abort the child ("epoll_wait error:
# Bad file descriptor", exit −6, before mavsdk_server prints a line). The tests fork only to
# exec, so they need none of it. Read when grpc is first imported, i.e. by `import mavsdk`.
os.environ.setdefault("GRPC_ENABLE_FORK_SUPPORT", "false")

import mavsdk  # noqa: E402
from mavsdk import System  # noqa: E402

from conftest import tcp_port_free  # noqa: E402

MAVSDK_SERVER = Path(os.path.dirname(mavsdk.__file__)) / "bin" / "mavsdk_server"
# gRPC ports for the tests' mavsdk_servers: this base + instance (+ 400 for a second server
# on the same instance), clear of mavsdk_server's default 50051 and of test_examples.py's
# 50400 + instance.
GRPC_BASE_PORT = 50200
# Earth radius for small offsets (metres per degree of latitude = R·π/180).
EARTH_RADIUS_M = 6_371_000.0


def offset_deg(lat_deg: float, north_m: float, east_m: float) -> tuple[float, float]:
    """(dlat, dlon) in degrees for a small north/east offset at `lat_deg`."""
    dlat = math.degrees(north_m / EARTH_RADIUS_M)
    dlon = math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat_deg))))
    return dlat, dlon


def horizontal_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Horizontal distance between two nearby points, m (equirectangular)."""
    n = math.radians(lat2 - lat1) * EARTH_RADIUS_M
    e = math.radians(lon2 - lon1) * EARTH_RADIUS_M * math.cos(math.radians((lat1 + lat2) / 2))
    return math.hypot(n, e)


def ned_distance_m(a, b) -> float:
    """The distance between two of MAVSDK's local NED positions (anything with north_m,
    east_m and down_m: PositionNed, PositionNedYaw), m."""
    return math.dist((a.north_m, a.east_m, a.down_m), (b.north_m, b.east_m, b.down_m))


def angle_diff_deg(a: float, b: float) -> float:
    """a − b wrapped to −180..180."""
    return (a - b + 180.0) % 360.0 - 180.0


class MavsdkServer:
    """A mavsdk_server process listening for the vehicle on `udpin://0.0.0.0:<api_port>` and
    serving gRPC on 127.0.0.1:<grpc_port>."""

    def __init__(self, proc, grpc_port: int):
        self.proc = proc
        self.grpc_port = grpc_port

    def system(self) -> System:
        return System(mavsdk_server_address="127.0.0.1", port=self.grpc_port)

    def stderr(self) -> str:
        return self.proc.stderr()


def start_mavsdk_server(launch, sitl, second: bool = False) -> MavsdkServer:
    """Starts mavsdk_server for `sitl` through `launch` (so teardown stops it by PID)."""
    port = GRPC_BASE_PORT + sitl.instance + (400 if second else 0)
    if not tcp_port_free(port):
        raise RuntimeError(f"gRPC port {port} for instance {sitl.instance} is in use")
    # Command debugging: every command sent, acknowledged or retried is in its log.
    env = dict(os.environ, MAVSDK_COMMAND_DEBUGGING="1")
    proc = launch([MAVSDK_SERVER, "-p", port, f"udpin://0.0.0.0:{sitl.api_port}"],
                  name=f"mavsdk_server{sitl.instance}{'-2' if second else ''}", env=env)
    return MavsdkServer(proc, port)


async def connect(server: MavsdkServer, timeout_s: float = 10.0) -> System:
    """A System on `server`, once mavsdk_server has discovered the vehicle and serves gRPC
    (mavsdk_server opens its gRPC port only after discovery), then the example's wait for
    `connection_state().is_connected`."""
    drone = server.system()
    t0 = time.monotonic()
    try:
        await asyncio.wait_for(drone.connect(), timeout_s)
    except TimeoutError:
        raise AssertionError(
            f"mavsdk_server served no gRPC within {timeout_s} s wall (it does once it has "
            f"discovered a system); its stderr:\n{server.stderr()[-3000:]}") from None
    left = max(0.5, timeout_s - (time.monotonic() - t0))
    await first(drone.core.connection_state(), lambda s: s.is_connected, left,
                "connection_state().is_connected")
    return drone


async def first(stream, pred, timeout_s: float, what: str):
    """The first item of an async `stream` for which `pred` holds, within `timeout_s` wall
    seconds (AssertionError naming `what` and the last item otherwise)."""
    last = []

    async def scan():
        async for item in stream:
            last[:] = [item]
            if pred(item):
                return item
        raise AssertionError(f"{what}: the stream ended")

    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        seen = f"last seen: {last[0]}" if last else "nothing arrived"
        raise AssertionError(f"{what}: not within {timeout_s} s wall ({seen})") from None
    finally:
        await stream.aclose()


async def bounded(aw, timeout_s: float, what: str):
    """`await aw` within `timeout_s` wall seconds."""
    try:
        return await asyncio.wait_for(aw, timeout_s)
    except TimeoutError:
        raise AssertionError(f"{what}: no answer within {timeout_s} s wall") from None


@dataclass
class Sample:
    t_us: int  # simulated time (latest ATTITUDE time_boot_ms)
    value: object


@dataclass
class Recorder:
    """Latest values of MAVSDK's telemetry streams, each update kept with the simulated time
    it arrived at."""

    drone: System
    t_us: int = -1
    position: list = field(default_factory=list)  # Sample(Position)
    pos_vel: list = field(default_factory=list)  # Sample(PositionVelocityNed)
    attitude: list = field(default_factory=list)  # Sample(EulerAngle)
    flight_mode: list = field(default_factory=list)
    in_air: list = field(default_factory=list)
    armed: list = field(default_factory=list)
    status_text: list = field(default_factory=list)
    tasks: list = field(default_factory=list)

    async def start(self, rate_hz: float | None = 5.0):
        """Subscribes. With `rate_hz`, first asks for ATTITUDE, ATTITUDE_QUATERNION,
        GLOBAL_POSITION_INT and LOCAL_POSITION_NED at that rate per simulated second
        (MAVSDK's set_rate_*, i.e. SET_MESSAGE_INTERVAL): at --speed max their default
        50/50/30/30 Hz arrive some thousand times a wall-clock second, faster than
        mavsdk_server and MAVSDK-Python drain them on a busy machine, and what the test
        reads would fall behind the vehicle."""
        t = self.drone.telemetry
        if rate_hz is not None:
            for set_rate in (t.set_rate_attitude_euler, t.set_rate_attitude_quaternion,
                             t.set_rate_position, t.set_rate_position_velocity_ned):
                await bounded(set_rate(rate_hz), 10.0, set_rate.__name__)
        self.tasks = [asyncio.ensure_future(c) for c in (
            self._attitude(t.attitude_euler()),
            self._record(t.position(), self.position),
            self._record(t.position_velocity_ned(), self.pos_vel),
            self._record(t.flight_mode(), self.flight_mode, changes_only=True),
            self._record(t.in_air(), self.in_air, changes_only=True),
            self._record(t.armed(), self.armed, changes_only=True),
            self._record(t.status_text(), self.status_text),
        )]
        return self

    async def stop(self):
        for task in self.tasks:
            task.cancel()
        await asyncio.gather(*self.tasks, return_exceptions=True)

    async def _attitude(self, stream):
        async for e in stream:
            self.t_us = max(self.t_us, e.timestamp_us)
            self.attitude.append(Sample(self.t_us, e))

    async def _record(self, stream, into, changes_only=False):
        async for v in stream:
            if changes_only and into and into[-1].value == v:
                continue
            into.append(Sample(self.t_us, v))

    @staticmethod
    def latest(samples):
        return samples[-1].value if samples else None

    def since(self, samples, t_us: int):
        return [s for s in samples if s.t_us >= t_us]

    def texts(self) -> list[str]:
        return [f"{s.value.type}: {s.value.text}" for s in self.status_text]

    def describe(self) -> str:
        pv = self.latest(self.pos_vel)
        p = self.latest(self.position)
        att = self.latest(self.attitude)
        return (f"sim t {self.t_us / 1e6:.2f} s, mode {self.latest(self.flight_mode)}, "
                f"in_air {self.latest(self.in_air)}, armed {self.latest(self.armed)}, "
                f"rel alt {p.relative_altitude_m if p else None}, "
                f"ned {pv.position if pv else None}, "
                f"vel {pv.velocity if pv else None}, "
                f"yaw {att.yaw_deg if att else None} deg; STATUSTEXT: {self.texts()[-12:]}")

    async def until(self, pred, timeout_s: float, what: str, sim_s: float | None = None,
                    poll_s: float = 0.005):
        """Waits until `pred()` holds: within `sim_s` simulated seconds when given (the
        measure that matters at any --speed), and always within `timeout_s` wall seconds."""
        end = time.monotonic() + timeout_s
        sim_end = self.t_us + int(sim_s * 1e6) if sim_s is not None and self.t_us >= 0 else None
        while True:
            if pred():
                return
            if sim_end is not None and self.t_us > sim_end:
                raise AssertionError(f"{what}: not within {sim_s} s simulated; "
                                     f"{self.describe()}")
            if time.monotonic() > end:
                raise AssertionError(f"{what}: not within {timeout_s} s wall; {self.describe()}")
            await asyncio.sleep(poll_s)

    async def fresh(self, samples, n: int = 3, timeout_s: float = 10.0, what: str = "samples"):
        """The latest value of `samples` once `n` more have arrived (what the vehicle does now,
        not what a thinned stream last said)."""
        n0 = len(samples)
        await self.until(lambda: len(samples) >= n0 + n, timeout_s, f"{n} fresh {what}")
        return samples[-1].value

    async def sim_sleep(self, seconds: float, timeout_s: float = 30.0):
        """Waits for `seconds` of simulated time (as MAVSDK sees it)."""
        await self.until(lambda: self.t_us >= 0, timeout_s, "first ATTITUDE")
        t_end = self.t_us + int(seconds * 1e6)
        await self.until(lambda: self.t_us >= t_end, timeout_s,
                         f"{seconds} s of simulated time")
