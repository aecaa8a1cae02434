"""Fixtures for the process-level tests: the built binary, per-test instances (and so ports),
processes started and stopped by PID, and plants with a paired test-side HIL client.
"""

import os

# pymavlink reads this when first imported: MAVLink 2 framing, with dialect common chosen
# explicitly where a codec is made (hil_client.py).
os.environ["MAVLINK20"] = "1"

import ctypes  # noqa: E402
import itertools  # noqa: E402
import signal  # noqa: E402
import socket  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from hil_client import HilClient, MavPeer  # noqa: E402
from physics import Airframe  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
HIL_BASE_PORT = 4560
# Instances for tests start here (0.. are left to people running a SITL by hand); pytest-xdist
# workers, if ever used, get disjoint blocks.
FIRST_TEST_INSTANCE = 20
INSTANCES_PER_WORKER = 40
MAX_INSTANCE = 199
# Flags every plant test starts with: lockstep as fast as possible, exact sensors, full pack,
# 10 m above home, level, at rest, rotors at hover speed.
PLANT_TEST_FLAGS = ["--speed", "max", "--sensors", "ideal", "--disable", "battery",
                    "--init", "pd=-10"]


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    """Keep each phase's report on the item so fixtures can tell a failed test at teardown."""
    report = yield
    setattr(item, f"report_{report.when}", report)
    return report


def _failed(request) -> bool:
    return any(getattr(request.node, f"report_{when}", None) is not None
               and getattr(request.node, f"report_{when}").failed for when in ("setup", "call"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def quadsitl_bin(repo_root) -> Path:
    """The release binary ($QUADSITL_BIN, else $CARGO_TARGET_DIR or target/, then
    release/quadsitl); fails clearly when it is not built."""
    target = repo_root / os.environ.get("CARGO_TARGET_DIR", "target")
    path = Path(os.environ.get("QUADSITL_BIN", target / "release" / "quadsitl"))
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"{path} is missing or not executable: run `cargo build --release` "
                    "(tests/run.sh does) before pytest", pytrace=False)
    return path


@pytest.fixture(scope="session")
def quad_x(repo_root) -> Airframe:
    return Airframe.load(repo_root, "quad-x")


def port_free(port: int) -> bool:
    """Whether 127.0.0.1:`port` can be bound now, by UDP and by TCP."""
    for kind in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                return False
    return True


def tcp_port_free(port: int) -> bool:
    """No one listens on `port` (connections of an earlier test in TIME_WAIT do not count:
    gRPC and the 3-D view bind with SO_REUSEADDR too)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


_worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw")
_instances = itertools.count(
    FIRST_TEST_INSTANCE + INSTANCES_PER_WORKER * (int(_worker) if _worker.isdigit() else 0))


@pytest.fixture
def alloc_instance():
    """Returns a function giving a fresh --instance whose HIL port (4560+I) is free now."""
    def alloc() -> int:
        for instance in _instances:
            if instance > MAX_INSTANCE:
                break
            if port_free(HIL_BASE_PORT + instance):
                return instance
        raise RuntimeError("no free quadsitl instance left for tests")
    return alloc


def _die_with_parent():
    # Linux PR_SET_PDEATHSIG: if pytest itself is killed, the child gets SIGTERM instead of
    # living on. The fixture below still stops every child by PID in the normal case.
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)


class Proc:
    """A process started by a test, its output in files under the test's tmp dir."""

    def __init__(self, args, name: str, log_dir: Path, env=None, cwd: Path = REPO_ROOT):
        self.args = [str(a) for a in args]
        self.name = name
        self.stdout_path = log_dir / f"{name}.stdout"
        self.stderr_path = log_dir / f"{name}.stderr"
        with open(self.stdout_path, "wb") as out, open(self.stderr_path, "wb") as err:
            self.popen = subprocess.Popen(
                self.args, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                cwd=cwd, env=env, preexec_fn=_die_with_parent)
        self.pid = self.popen.pid
        self.stopped_by_test = False

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def wait_stderr_line(self, timeout_s: float = 10.0) -> str:
        """Wait for the first complete line on stderr (the plant's 'waiting' line)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            text = self.stderr()
            if "\n" in text:
                return text.split("\n", 1)[0]
            if not self.alive():
                raise AssertionError(
                    f"{self.name} exited with {self.popen.returncode} before printing a line; "
                    f"stderr:\n{text}")
            time.sleep(0.01)
        raise AssertionError(f"{self.name} printed no line to stderr within {timeout_s} s")

    def stop(self, grace_s: float = 5.0):
        """SIGTERM by PID, wait, SIGKILL if still running; returns the exit code."""
        self.stopped_by_test = True
        if self.popen.poll() is None:
            os.kill(self.pid, signal.SIGTERM)
            try:
                self.popen.wait(grace_s)
            except subprocess.TimeoutExpired:
                os.kill(self.pid, signal.SIGKILL)
                self.popen.wait(grace_s)
        return self.popen.returncode


@pytest.fixture
def launch(request, tmp_path):
    """Returns launch(args, name) -> Proc; every process it started is stopped at teardown."""
    procs: list[Proc] = []

    def start(args, name: str | None = None, env=None, cwd: Path = REPO_ROOT) -> Proc:
        proc = Proc(args, name or f"proc{len(procs)}", tmp_path, env, cwd)
        procs.append(proc)
        return proc

    yield start
    failed = _failed(request)
    for proc in reversed(procs):
        died = None if proc.stopped_by_test else proc.popen.poll()
        code = proc.stop()
        if failed or died is not None:
            tail = "\n".join(proc.stderr().splitlines()[-30:])
            print(f"--- {proc.name} (pid {proc.pid}, exit {code}"
                  f"{', had already exited' if died is not None else ''}): "
                  f"{' '.join(proc.args)}\n--- stderr tail:\n{tail}")


class Plant:
    """A running `quadsitl plant` and its HIL port."""

    def __init__(self, proc: Proc, instance: int):
        self.proc = proc
        self.instance = instance
        self.port = HIL_BASE_PORT + instance


@pytest.fixture
def start_plant(quadsitl_bin, launch, alloc_instance):
    """Returns start(*extra_flags) -> Plant, started with PLANT_TEST_FLAGS on a fresh
    instance, once it has printed its 'waiting for an autopilot' line."""
    def start(*extra: str, flags=PLANT_TEST_FLAGS) -> Plant:
        instance = alloc_instance()
        proc = launch([quadsitl_bin, "plant", "--instance", instance, *flags, *extra],
                      name=f"plant{instance}")
        proc.wait_stderr_line()
        return Plant(proc, instance)
    return start


@pytest.fixture
def peers():
    """Returns make(cls, port) -> a MavPeer/HilClient closed at teardown."""
    made: list[MavPeer] = []

    def make(cls, port: int, **kw):
        peer = cls(port, **kw)
        made.append(peer)
        return peer

    yield make
    for peer in made:
        peer.close()


@pytest.fixture
def hil(start_plant, peers):
    """Returns connect(*extra_flags, controls=, armed=) -> (Plant, HilClient): a plant started
    with the test flags and a HIL client paired with it (its first frame answered with
    `controls`, the next one received, not yet answered)."""
    def connect(*extra: str, controls=(0.0, 0.0, 0.0, 0.0), armed=False) -> tuple[Plant, HilClient]:
        plant = start_plant(*extra)
        client = peers(HilClient, plant.port)
        client.connect(controls=controls, armed=armed)
        return plant, client
    return connect


def api_port(instance: int) -> int:
    """Where the autopilot's API stream goes (SPEC §2): 14540+I up to 9, 15000+I above."""
    return 14540 + instance if instance <= 9 else 15000 + instance


def gcs_local_port(instance: int) -> int:
    """The autopilot's own GCS port (18570+I)."""
    return 18570 + instance


class Sitl:
    """A running `quadsitl sitl` (plant and autopilot) on its own instance."""

    def __init__(self, proc: Proc, instance: int, params_path: Path):
        self.proc = proc
        self.instance = instance
        self.system_id = instance + 1
        self.api_port = api_port(instance)
        self.hil_port = HIL_BASE_PORT + instance
        self.params_path = params_path

    def wait_ready(self, timeout_s: float = 20.0):
        """Until the launcher says where to connect (both children are up)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if "MAVSDK udpin://" in self.proc.stderr():
                return
            if not self.proc.alive():
                raise AssertionError(f"sitl exited with {self.proc.popen.returncode}:\n"
                                     f"{self.proc.stderr()}")
            time.sleep(0.02)
        raise AssertionError(f"sitl not ready within {timeout_s} s:\n{self.proc.stderr()}")


def _api_port_free(instance: int) -> bool:
    return all(port_free(p) for p in (api_port(instance), 14580 + instance,
                                       gcs_local_port(instance), HIL_BASE_PORT + instance))


@pytest.fixture
def start_sitl(quadsitl_bin, launch, alloc_instance, tmp_path):
    """Returns start(*extra_flags, speed="max") -> Sitl: the whole SITL on a fresh instance
    (its parameter file in the test's tmp dir), once the launcher says where to connect.
    `instance` asks for that one (its ports must be free); `cwd` is the SITL's working
    directory (the repository's by default)."""
    def start(*extra: str, speed: str = "max", params: Path | None = None,
              instance: int | None = None, cwd: Path = REPO_ROOT) -> Sitl:
        if instance is None:
            instance = alloc_instance()
            while not _api_port_free(instance):
                instance = alloc_instance()
        elif not _api_port_free(instance):
            pytest.fail(f"instance {instance}: its ports are in use", pytrace=False)
        params_path = params or tmp_path / f"params-{instance}.toml"
        proc = launch([quadsitl_bin, "sitl", "--instance", instance, "--speed", speed,
                       "--params", params_path, *extra], name=f"sitl{instance}", cwd=cwd)
        sitl = Sitl(proc, instance, params_path)
        sitl.wait_ready()
        return sitl
    return start
