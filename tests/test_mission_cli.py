"""`quadsitl mission upload|download|clear` run as a user runs them: against the SITL (a
round trip equal to the file, a refusal that leaves the old mission, clear, nobody there)
and against pymavlink stand-ins numbering missions as PX4 and ArduPilot do on the wire
(tests/mission_standins.py), two of them sharing one port for --target-system."""

import json
import socket
import subprocess

import pytest

from conftest import REPO_ROOT
from mission_standins import ARDUPILOT_HOME, FENCE, MISSION, RALLY, StandIn

EXAMPLES = REPO_ROOT / "missions" / "examples"
# A plan's coordinates go over the wire as 1e7 degrees, its altitudes as float32.
DEG_TOL = 1.5e-7
ALT_TOL = 1e-3


def run(quadsitl_bin, *args, timeout_s=30):
    p = subprocess.run([str(quadsitl_bin), "mission", *map(str, args)], capture_output=True,
                       text=True, timeout=timeout_s)
    return p.returncode, p.stderr


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def plan_parts(path):
    """(mission items as (command, params), fence polygons and circles, rally points)."""
    d = json.loads(path.read_text())
    items = [(i["command"], i["params"]) for i in d["mission"]["items"]]
    return items, d["geoFence"]["polygons"], d["geoFence"]["circles"], d["rallyPoints"]["points"]


def near(x, y, tol, what):
    if x is None or y is None:
        assert x is None and y is None, f"{what}: {x} != {y}"
    else:
        assert abs(x - y) <= tol, f"{what}: {x} != {y} (tolerance {tol})"


def assert_same_plan(a, b):
    ia, pa, ca, ra = plan_parts(a)
    ib, pb, cb, rb = plan_parts(b)
    assert [c for c, _ in ia] == [c for c, _ in ib], "commands differ"
    for n, ((c, x), (_, y)) in enumerate(zip(ia, ib)):
        for k in (0, 1, 2, 6):  # param4 (yaw) may be null in one, NaN in the other
            near(x[k], y[k], ALT_TOL, f"item {n} ({c}) param{k + 1}")
        for k in (4, 5):
            near(x[k], y[k], DEG_TOL, f"item {n} ({c}) param{k + 1}")
    assert [p["inclusion"] for p in pa] == [p["inclusion"] for p in pb]
    for p, q in zip(pa, pb):
        assert len(p["polygon"]) == len(q["polygon"])
        for u, v in zip(p["polygon"], q["polygon"]):
            near(u[0], v[0], DEG_TOL, "vertex lat")
            near(u[1], v[1], DEG_TOL, "vertex lon")
    assert len(pa) == len(pb) and len(ca) == len(cb) and len(ra) == len(rb)
    for p, q in zip(ca, cb):
        assert p["inclusion"] == q["inclusion"]
        near(p["circle"]["center"][0], q["circle"]["center"][0], DEG_TOL, "circle lat")
        near(p["circle"]["center"][1], q["circle"]["center"][1], DEG_TOL, "circle lon")
        near(p["circle"]["radius"], q["circle"]["radius"], ALT_TOL, "circle radius")
    for p, q in zip(ra, rb):
        near(p[0], q[0], DEG_TOL, "rally lat")
        near(p[1], q[1], DEG_TOL, "rally lon")
        near(p[2], q[2], ALT_TOL, "rally alt")


def test_round_trip_refusal_and_clear_against_the_sitl(quadsitl_bin, start_sitl, tmp_path):
    sitl = start_sitl()
    url = f"udpin:127.0.0.1:{sitl.api_port}"
    fenced = EXAMPLES / "fenced.plan"
    code, err = run(quadsitl_bin, "upload", fenced, "--connect", url)
    assert code == 0, err
    assert "uploaded 7 mission items, 2 fence regions, 1 rally points" in err
    assert "\r" not in err, "no progress bar when stderr is not a terminal"

    back = tmp_path / "back.plan"
    code, err = run(quadsitl_bin, "download", back, "--connect", url)
    assert code == 0, err
    assert_same_plan(fenced, back)
    # PX4 keeps home apart from the mission: the download's planned home is HOME_POSITION,
    # the SITL's default home as its estimator set it (GPS noise: metres).
    home = json.loads(back.read_text())["mission"]["plannedHomePosition"]
    near(home[0], 47.397742, 5e-5, "home lat")
    near(home[1], 8.545594, 5e-5, "home lon")
    near(home[2], 488.0, 5.0, "home alt")

    # square.plan has no fence, so the vehicle keeps fenced.plan's, which the square leaves:
    # the vehicle refuses, and keeps the mission it had.
    code, err = run(quadsitl_bin, "upload", EXAMPLES / "square.plan", "--connect", url)
    assert code == 1, err
    assert "refused the mission: MAV_MISSION_DENIED" in err
    assert "the vehicle says: Mission item 1: outside the geofence" in err
    again = tmp_path / "again.plan"
    assert run(quadsitl_bin, "download", again, "--connect", url)[0] == 0
    assert_same_plan(fenced, again)

    code, err = run(quadsitl_bin, "clear", "--connect", url)
    assert code == 0, err
    empty = tmp_path / "empty.waypoints"
    code, err = run(quadsitl_bin, "download", empty, "--connect", url)
    assert code == 0, err
    assert "downloaded 0 mission items, 0 fence regions, 0 rally points" in err
    assert empty.read_text().startswith("QGC WPL 110\n")


def test_nobody_on_the_port_is_exit_3_within_the_timeout(quadsitl_bin):
    port = free_udp_port()
    code, err = run(quadsitl_bin, "clear", "--connect", f"udpin:127.0.0.1:{port}",
                    "--timeout", "1", timeout_s=5)
    assert code == 3, err
    assert f"no vehicle heard on udpin:127.0.0.1:{port} within 1 s" in err
    # Nobody serving TCP there either.
    code, err = run(quadsitl_bin, "clear", "--connect", f"tcp:127.0.0.1:{port}",
                    "--timeout", "1", timeout_s=5)
    assert code == 3, err
    assert f"tcp:127.0.0.1:{port}:" in err, err


def test_bad_arguments_are_exit_2(quadsitl_bin, tmp_path):
    assert run(quadsitl_bin, "upload", tmp_path / "none.plan", "--timeout", "1")[0] == 2
    code, err = run(quadsitl_bin, "clear", "--connect", "tcp:127.0.0.1")
    assert code == 2 and "is not HOST:PORT" in err, err


@pytest.fixture
def standins():
    made = []

    def make(port, system_id, ardupilot=False, tcp=False):
        s = StandIn(port, system_id, ardupilot, tcp)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


def e7(deg):
    return round(deg * 1e7)


def test_upload_and_download_as_px4_numbers_items(quadsitl_bin, standins, tmp_path):
    port = free_udp_port()
    px4 = standins(port, 7)
    fenced = EXAMPLES / "fenced.plan"
    code, err = run(quadsitl_bin, "upload", fenced, "--connect", f"udpin:127.0.0.1:{port}")
    assert code == 0, err
    items, _, _, rally = plan_parts(fenced)
    got = px4.received[MISSION]
    assert [m.seq for m in got] == list(range(len(items)))
    assert [m.command for m in got] == [c for c, _ in items]
    assert got[1].x == e7(items[1][1][4]) and got[1].y == e7(items[1][1][5])
    assert len(px4.received[FENCE]) == 4 + 1  # the polygon's vertices and the circle
    assert len(px4.received[RALLY]) == 1 and px4.received[RALLY][0].x == e7(rally[0][0])

    back = tmp_path / "px4.plan"
    code, err = run(quadsitl_bin, "download", back, "--connect", f"udpin:127.0.0.1:{port}")
    assert code == 0, err
    assert_same_plan(fenced, back)


def test_upload_and_download_as_ardupilot_numbers_items(quadsitl_bin, standins, tmp_path):
    port = free_udp_port()
    ap = standins(port, 1, ardupilot=True)
    plan = EXAMPLES / "figure_eight.plan"  # loops flown twice by DO_JUMP
    code, err = run(quadsitl_bin, "upload", plan, "--connect", f"udpin:127.0.0.1:{port}")
    assert code == 0, err
    items, _, _, _ = plan_parts(plan)
    got = ap.received[MISSION]
    assert len(got) == len(items) + 1
    assert [m.seq for m in got] == list(range(len(items) + 1))
    home = json.loads(plan.read_text())["mission"]["plannedHomePosition"]
    assert got[0].command == 16 and (got[0].x, got[0].y) == (e7(home[0]), e7(home[1]))
    assert [m.command for m in got[1:]] == [c for c, _ in items]
    jumps = [(m, p) for m, (c, p) in zip(got[1:], items) if c == 177]
    assert jumps, "figure_eight has a DO_JUMP"
    # DO_JUMP's param1 is a target item: in a .plan the doJumpId; on ArduPilot's wire one on.
    d = json.loads(plan.read_text())["mission"]["items"]
    seq_of = {i["doJumpId"]: n for n, i in enumerate(d) if "doJumpId" in i}
    for m, p in jumps:
        assert m.param1 == seq_of[p[0]] + 1

    back = tmp_path / "ap.plan"
    code, err = run(quadsitl_bin, "download", back, "--connect", f"udpin:127.0.0.1:{port}")
    assert code == 0, err
    assert_same_plan(plan, back)
    # Item 0 came back as the vehicle's own home, not as a mission item.
    home_back = json.loads(back.read_text())["mission"]["plannedHomePosition"]
    assert abs(home_back[0] - ARDUPILOT_HOME[0] * 1e-7) < DEG_TOL
    assert abs(home_back[1] - ARDUPILOT_HOME[1] * 1e-7) < DEG_TOL


def test_two_vehicles_on_one_port_need_target_system(quadsitl_bin, standins):
    port = free_udp_port()
    a = standins(port, 3)
    b = standins(port, 4, ardupilot=True)
    url = f"udpin:127.0.0.1:{port}"
    code, err = run(quadsitl_bin, "clear", "--connect", url)
    assert code == 2, err
    assert "systems 3, 4" in err or "systems 4, 3" in err, err
    code, err = run(quadsitl_bin, "upload", EXAMPLES / "square.plan", "--connect", url,
                    "--target-system", "4")
    assert code == 0, err
    assert MISSION in b.received and len(b.received[MISSION]) == 6 + 1
    assert a.received == {}, "the other vehicle was not written to"
    code, err = run(quadsitl_bin, "clear", "--connect", url, "--target-system", "9",
                    "--timeout", "1")
    assert code == 3 and "system 9 not heard" in err, err


def test_upload_and_download_over_tcp(quadsitl_bin, standins, tmp_path):
    port = free_udp_port()
    ap = standins(port, 2, ardupilot=True, tcp=True)
    url = f"tcp:127.0.0.1:{port}"
    fenced = EXAMPLES / "fenced.plan"
    code, err = run(quadsitl_bin, "upload", fenced, "--connect", url)
    assert code == 0, err
    assert len(ap.received[MISSION]) == 7 + 1 and len(ap.received[FENCE]) == 5
    back = tmp_path / "tcp.plan"
    code, err = run(quadsitl_bin, "download", back, "--connect", url)
    assert code == 0, err
    assert_same_plan(fenced, back)
