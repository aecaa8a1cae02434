"""The README's scripts run as written: examples/pymavlink_fly.py and examples/mavsdk_fly.py
fly take-off → hold → land against a real `quadsitl sitl` at --speed max."""

import os
import signal
import sys
import time
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent


def _pids_with(args: list[str]) -> list[int]:
    """PIDs whose command line contains every string of `args`."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        words = [w.decode(errors="replace") for w in cmdline]
        if all(any(a == w for w in words) for a in args):
            found.append(int(entry.name))
    return found


def _run_example(launch, script: str, *args: str, timeout_s: float = 120.0):
    proc = launch([sys.executable, REPO_ROOT / "examples" / script, *args],
                  name=script.removesuffix(".py"))
    end = time.monotonic() + timeout_s
    while proc.alive() and time.monotonic() < end:
        time.sleep(0.1)
    assert not proc.alive(), f"{script} did not finish within {timeout_s} s:\n" + \
        proc.stdout_path.read_text() + proc.stderr()
    return proc.popen.returncode, proc.stdout_path.read_text(), proc.stderr()


def test_pymavlink_example_flies(start_sitl, launch):
    sitl = start_sitl()
    code, out, err = _run_example(launch, "pymavlink_fly.py", "--port", str(sitl.api_port),
                                  "--hold", "2")
    assert code == 0, out + err
    lines = out.splitlines()
    for expected in ("connected to system", "armed", "airborne at", "held at",
                     "landed and disarmed"):
        assert any(expected in line for line in lines), out
    held = next(line for line in lines if line.startswith("held at"))
    assert abs(float(held.split()[2]) - 2.5) < 0.5, held


def test_mavsdk_example_flies(start_sitl, launch):
    sitl = start_sitl()
    grpc = 50400 + sitl.instance
    try:
        code, out, err = _run_example(launch, "mavsdk_fly.py", "--port", str(sitl.api_port),
                                      "--grpc", str(grpc), "--hold", "2")
    finally:
        # MAVSDK-Python starts mavsdk_server itself; stop any it left behind, by PID.
        for pid in _pids_with(["-p", str(grpc)]):
            os.kill(pid, signal.SIGKILL)
    assert code == 0, out + err
    for expected in ("connected", "position estimate ok", "airborne at",
                     "landed and disarmed"):
        assert expected in out, out
