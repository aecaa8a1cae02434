"""The 3-D view in a real browser (headless Chromium, tests/browser.py): the page is loaded
against a running SITL (`sitl --view`) or a replay (`quadsitl view LOG`), and what is checked
is read from the page's test hook — the screen pixels of the objects three.js rendered,
projected through the camera — not the state the page was sent. Also the view's refusals
(exit 2, one line) and its WebSocket's tolerance of junk."""

import base64
import hashlib
import json
import math
import os
import shutil
import socket
import struct
import subprocess
import time
import urllib.error
import urllib.request
import zlib

import pytest

from browser import Browser
from gcs_client import mavlink, offset_e7
from test_gcs_pymavlink import ACCEPTED, connect, expect, gcs_for  # noqa: F401

VIEW_BASE_PORT = 8600
# Instances of the flights added here, apart from those the fixtures hand out (and so the
# view ports 8660..8669 apart from the rest).
PLAN_INSTANCE = 60
# The SITL's default home, where a plan's points are measured from.
HOME_E7 = (473977420, 85455940)
# The README's screenshot is written here when asked (docs/make-view.sh sets it).
SCREENSHOT_ENV = "QUADSITL_VIEW_SCREENSHOT"


@pytest.fixture
def browser():
    b = Browser()
    yield b
    b.close()


def get_json(url: str):
    with urllib.request.urlopen(url, timeout=5) as r:
        return json.load(r)


def wait_view(port: int, timeout_s: float = 10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            return get_json(f"http://127.0.0.1:{port}/config.json")
        except OSError:
            time.sleep(0.05)
    raise AssertionError(f"no view on port {port} within {timeout_s} s")


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def vehicle_of(probe: dict) -> dict:
    assert probe and probe["vehicles"], probe
    return probe["vehicles"][0]


def height_on_screen(probe: dict) -> float:
    """Pixels the vehicle's body is drawn above home's marker (screen y grows downward)."""
    return probe["home_screen"][1] - vehicle_of(probe)["screen"][1]


def right_arm_drop(probe: dict) -> float:
    """Pixels the right rotors are drawn below the left ones, on average."""
    rotors = vehicle_of(probe)["rotors"]
    right = [r["screen"][1] for r in rotors if r["right"]]
    left = [r["screen"][1] for r in rotors if not r["right"]]
    return sum(right) / len(right) - sum(left) / len(left)


def png_colours(data: bytes) -> int:
    """Distinct colours of an 8-bit RGB(A) PNG (what Chromium's screenshots are)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    at, idat, header = 8, b"", None
    while at < len(data):
        n, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + n]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    width, height, depth, colour_type = header[:4]
    assert depth == 8 and colour_type in (2, 6), header
    bpp = 3 if colour_type == 2 else 4
    raw, stride = zlib.decompress(idat), width * bpp
    prev, colours = bytearray(stride), set()
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):  # PNG's five row filters
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        if y % 8 == 0:
            colours.update(bytes(line[x:x + 3]) for x in range(0, stride, bpp * 8))
        prev = line
    return len(colours)


def save_screenshot(browser, tmp_path, name: str, for_readme: bool = False):
    """The page as rendered, checked to be a real picture of the page's size with many
    colours (the 3-D scene drawn, not a blank); the README's one is also copied to
    $QUADSITL_VIEW_SCREENSHOT when that is set."""
    path = tmp_path / name
    browser.screenshot(path)
    data = path.read_bytes()
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == tuple(browser.evaluate("[innerWidth, innerHeight]")), (width, height)
    colours = png_colours(data)
    print(f"screenshot {name}: {width}x{height}, {colours} colours, {len(data)} bytes")
    assert colours > 50, f"the screenshot has only {colours} colours: nothing drawn"
    if for_readme and os.environ.get(SCREENSHOT_ENV):
        shutil.copyfile(path, os.environ[SCREENSHOT_ENV])
    return path


def test_live_view_climbs_on_takeoff_and_a_right_roll_lowers_the_right_arm(
        start_sitl, gcs_for, browser, tmp_path):  # noqa: F811
    sitl = start_sitl("--view")
    port = VIEW_BASE_PORT + sitl.instance
    assert wait_view(port)["kind"] == "live"
    assert f"view: http://127.0.0.1:{port}/" in sitl.proc.stderr()
    browser.goto(f"http://127.0.0.1:{port}/")
    # The plant's truth reaches the page: a vehicle with a sample, drawn.
    browser.wait_for("(() => { const p = window.quadsitlView?.probe();"
                     " return p && p.vehicles.length && p.vehicles[0].t_s > 0 && p; })()",
                     20, "a drawn vehicle with the plant's truth")
    on_ground = browser.probe()
    assert vehicle_of(on_ground)["system_id"] == sitl.system_id
    print(f"on the ground: {height_on_screen(on_ground):.1f} px above home, right arm drop "
          f"{right_arm_drop(on_ground):.1f} px")
    assert abs(right_arm_drop(on_ground)) < 3.0

    gcs = gcs_for(sitl)
    gcs.connect()
    gcs.quiet(keep=(mavlink.MAVLINK_MSG_ID_ATTITUDE,))
    gcs.wait_heartbeat()
    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    expect(gcs.takeoff(), ACCEPTED, "takeoff", gcs)
    gcs.wait_altitude(2.0, 3.0, sim_s=20.0)
    gcs.wait_mode("LOITER")
    # The page shows the climb: the drawn vehicle is 2 m up (read back from the rendered
    # object), and on screen it is drawn well above home's marker.
    climbed = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        " return p.vehicles[0].ned_m[2] < -2.0 && p; })()", 20, "the drawn vehicle 2 m up")
    rise = height_on_screen(climbed) - height_on_screen(on_ground)
    print(f"after takeoff: drawn at {-vehicle_of(climbed)['ned_m'][2]:.2f} m, {rise:.0f} px "
          f"higher on screen than on the ground; mode {gcs.m.flightmode}")
    assert rise > 40, rise
    assert "AUTO.LOITER" in browser.evaluate("document.getElementById('status').textContent")

    # ALTCTL holds the altitude and the roll stick commands the roll: right stick, held
    # (MANUAL_CONTROL y > 0 is a right roll, as QGC's joystick sends it).
    gcs.set_mode("ALTCTL")
    gcs.wait_mode("ALTCTL")
    # The roll is held as long as the stick is: once the estimate shows it, the second
    # frame the page renders after that must show it too, however slowly a starved browser
    # renders (the simulation runs at full speed meanwhile).
    t0, wall0 = gcs.sim_s, time.monotonic()
    drop, roll, frame_rolled, probe = 0.0, 0.0, None, None
    while gcs.sim_s - t0 < 120.0 and time.monotonic() - wall0 < 60.0:
        gcs.m.mav.manual_control_send(sitl.system_id, 0, 600, 500, 0, 0)
        gcs.pump(0.02)
        att = gcs.last.get("ATTITUDE")
        roll = att.msg.roll if att else 0.0
        probe = browser.probe()
        if roll > 0.15 and frame_rolled is None:
            frame_rolled = probe["frames_rendered"]
        if frame_rolled is not None and probe["frames_rendered"] >= frame_rolled + 2:
            break
    drop = right_arm_drop(probe)
    print(f"right stick for {gcs.sim_s - t0:.1f} s sim: estimated roll {roll:.2f} rad, right "
          f"rotors drawn {drop:.1f} px below the left ones (frame {probe['frames_rendered']}, "
          f"drawn t {vehicle_of(probe)['t_s']:.1f} s)")
    assert roll > 0.15, roll
    assert drop > 6.0, drop
    save_screenshot(browser, tmp_path, "live.png")
    assert not browser.console_errors(), browser.console_errors()


def project(view_projection: list[float], viewport: list[float], ned_m) -> tuple:
    """Where the page's camera puts a NED point on screen, computed here from the camera's
    matrix (the page's world is x east, y up, z south): pixel x, y and the clip w (> 0: in
    front of the camera)."""
    n, e, d = ned_m
    world = (e, -d, -n, 1.0)
    m = view_projection  # column-major, as three.js stores it
    clip = [sum(m[col * 4 + row] * world[col] for col in range(4)) for row in range(4)]
    x, y, w = clip[0] / clip[3], clip[1] / clip[3], clip[3]
    width, height = viewport
    return (x + 1) / 2 * width, (1 - y) / 2 * height, w


def plan_item(seq, command, north_m=0.0, east_m=0.0, z=0.0, param1=0.0,
              frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, home_e7=HOME_E7):
    x, y = offset_e7(*home_e7, north_m, east_m) if (north_m, east_m) != (0.0, 0.0) else (0, 0)
    return dict(seq=seq, frame=frame, command=command, param1=param1, x=x, y=y, z=z)


def upload_accepted(gcs, items, mission_type):
    ack = gcs.upload(items, mission_type)[0]
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, (ack, gcs.recent_texts())


def plan_of(probe: dict, system_id: int) -> dict:
    """The markers drawn for vehicle `system_id`'s plan (none when it has none drawn)."""
    return probe["plans"].get(str(system_id), {"waypoints": [], "rally": [], "fence": []})


def assert_drawn_at(probe: dict, drawn: list[dict], expected_ned: list, what: str):
    """Each drawn marker is where the plan puts it (read back from the rendered object),
    and on screen where the page's camera projects that place, inside the view."""
    assert len(drawn) == len(expected_ned), (what, len(drawn), len(expected_ned))
    width, height = probe["viewport"]
    for k, (marker, ned) in enumerate(zip(drawn, expected_ned)):
        error_m = max(abs(a - b) for a, b in zip(marker["ned_m"], ned))
        x, y, w = project(probe["view_projection"], probe["viewport"], ned)
        off_px = max(abs(x - marker["screen"][0]), abs(y - marker["screen"][1]))
        print(f"{what} {k}: drawn at {[round(v, 2) for v in marker['ned_m']]} m "
              f"(planned {ned}, off {error_m:.3f} m), on screen "
              f"{[round(v) for v in marker['screen']]} px ({off_px:.2f} px from the projection)")
        assert error_m < 0.1, (what, k, marker, ned)
        assert w > 0 and 0 <= x <= width and 0 <= y <= height, (what, k, x, y, w)
        assert off_px < 1.0, (what, k, marker["screen"], (x, y))


def test_live_view_draws_the_plan_the_vehicle_holds_and_redraws_it_when_it_changes(
        start_sitl, gcs_for, browser):  # noqa: F811
    # Nothing is flown: real time, so the SITL leaves the browser its share of the CPU.
    sitl = start_sitl("--view", speed="1", instance=PLAN_INSTANCE)
    port = VIEW_BASE_PORT + PLAN_INSTANCE
    assert wait_view(port)["kind"] == "live"
    browser.goto(f"http://127.0.0.1:{port}/")
    browser.wait_for("(() => { const p = window.quadsitlView?.probe();"
                     " return p && p.vehicles.length && p.vehicles[0].t_s > 0; })()",
                     20, "a drawn vehicle")
    assert plan_of(browser.probe(), sitl.system_id)["waypoints"] == [], "no plan on board yet"
    plan_js = f"window.quadsitlView.probe().plans[{sitl.system_id}]"

    gcs = connect(sitl, gcs_for)
    # Ahead of the vehicle (it faces north on the ground) and low, so the chase camera, a
    # few metres behind it, sees every point.
    fence_radius_m = 80.0
    upload_accepted(gcs, [plan_item(0, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                    param1=fence_radius_m, frame=mavlink.MAV_FRAME_GLOBAL_INT,
                                    north_m=1e-3)],
                    mavlink.MAV_MISSION_TYPE_FENCE)
    upload_accepted(gcs, [plan_item(0, mavlink.MAV_CMD_NAV_RALLY_POINT, 25.0, -8.0, 1.0)],
                    mavlink.MAV_MISSION_TYPE_RALLY)
    points = [(30.0, -6.0, 2.0), (45.0, 0.0, 2.5), (35.0, 8.0, 1.5)]
    mission = [plan_item(k, mavlink.MAV_CMD_NAV_WAYPOINT, n, e, up)
               for k, (n, e, up) in enumerate(points)]
    upload_accepted(gcs, mission, mavlink.MAV_MISSION_TYPE_MISSION)
    expected = [[n, e, -up] for n, e, up in points]

    drawn = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        f" const m = p.plans[{sitl.system_id}];"
        f" return m?.waypoints.length === {len(expected)} && m.rally.length === 1"
        " && m.fence.length === 1 && p; })()", 10, "the uploaded plan drawn")
    plan = plan_of(drawn, sitl.system_id)
    assert_drawn_at(drawn, plan["waypoints"], expected, "waypoint")
    assert_drawn_at(drawn, plan["rally"], [[25.0, -8.0, -1.0]], "rally point")
    radii = [math.hypot(n, e) for n, e, _ in plan["fence"][0]["ned_m"]]
    print(f"fence: {len(radii)} vertices, {min(radii):.2f}..{max(radii):.2f} m from home")
    assert len(radii) >= 24 and all(abs(r - fence_radius_m) < 0.2 for r in radii), radii

    # A new mission replaces the drawn one, with the same number of items moved.
    moved = [(28.0, 4.0, 1.0), (40.0, -5.0, 2.0), (50.0, 3.0, 2.5)]
    upload_accepted(gcs, [plan_item(k, mavlink.MAV_CMD_NAV_WAYPOINT, n, e, up)
                          for k, (n, e, up) in enumerate(moved)],
                    mavlink.MAV_MISSION_TYPE_MISSION)
    redrawn = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        f" const w = p.plans[{sitl.system_id}].waypoints;"
        " return w.length === 3 && Math.abs(w[0].ned_m[0] - 28) < 0.5 && p; })()", 10,
        "the new mission drawn")
    assert_drawn_at(redrawn, plan_of(redrawn, sitl.system_id)["waypoints"],
                    [[n, e, -up] for n, e, up in moved], "moved waypoint")
    # Cleared on board, cleared on the page.
    ack = gcs.clear_missions(mavlink.MAV_MISSION_TYPE_MISSION)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    browser.wait_for(f"{plan_js}.waypoints.length === 0", 10, "the cleared mission gone")
    assert not browser.console_errors(), browser.console_errors()
    assert sitl.proc.alive()


FAILURE_INSTANCE = 61


def test_live_view_shows_a_lost_motor_failed_the_failsafe_banner_and_growing_plots(
        start_sitl, gcs_for, browser, repo_root):  # noqa: F811
    import tomllib
    hexa = tomllib.loads((repo_root / "airframe/airframes/hexa-x.toml").read_text())
    stopped = next(r["name"] for r in hexa["rotors"] if r["channel"] == 0)
    sitl = start_sitl("--view", "--airframe", "hexa-x", instance=FAILURE_INSTANCE)
    port = VIEW_BASE_PORT + FAILURE_INSTANCE
    wait_view(port)
    browser.goto(f"http://127.0.0.1:{port}/")
    browser.wait_for("(() => { const p = window.quadsitlView?.probe();"
                     " return p && p.vehicles.length && p.vehicles[0].t_s > 0; })()",
                     20, "a drawn vehicle")
    gcs = connect(sitl, gcs_for)
    # A hexa flies on five rotors; COM_ACT_FAIL_ACT 1 holds it there, failsafe on, for as
    # long as the test looks.
    int32 = mavlink.MAV_PARAM_TYPE_INT32
    gcs.param_set("COM_ACT_FAIL_ACT", 1, int32)
    gcs.param_set("SYS_FAILURE_EN", 1, int32)
    gcs.wait_armable()
    expect(gcs.arm(), ACCEPTED, "arm", gcs)
    expect(gcs.takeoff(), ACCEPTED, "takeoff", gcs)
    gcs.wait_altitude(2.0, 3.0, sim_s=20.0)
    before = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        " return p.vehicles[0].ned_m[2] < -2.0 && p; })()", 20, "the drawn vehicle up")
    assert before["banner"] is None, before["banner"]
    assert not any(r["failed"] for r in vehicle_of(before)["rotors"])

    # PX4's motor 1 (HIL channel 0) stopped, as MAVSDK's failure plugin asks.
    since = len(gcs.texts)
    expect(gcs.command_long(mavlink.MAV_CMD_INJECT_FAILURE, mavlink.FAILURE_UNIT_SYSTEM_MOTOR,
                            mavlink.FAILURE_TYPE_OFF, 1), ACCEPTED, "INJECT_FAILURE motor 1", gcs)
    gcs.wait_text(f"Motor 1 ({stopped})", since=since, sim_s=10.0)
    failed = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        " return p.banner && p.vehicles[0].rotors.some(r => r.failed) && p; })()", 20,
        "the banner and a failed rotor drawn")
    rotors = vehicle_of(failed)["rotors"]
    drawn_failed = [r["name"] for r in rotors if r["failed"]]
    texts = browser.evaluate("document.getElementById('texts').textContent")
    print(f"banner {failed['banner']!r}; rotors drawn failed {drawn_failed} (stopped: "
          f"{stopped}); texts: {texts[-200:]!r}")
    assert failed["banner"].startswith("FAILSAFE") and f"sys {sitl.system_id} " \
        in failed["banner"], failed["banner"]
    assert drawn_failed == [stopped], drawn_failed
    assert len(rotors) == 6
    assert f"Motor 1 ({stopped})" in texts, texts
    # Held on five rotors, still up.
    assert -vehicle_of(failed)["ned_m"][2] > 1.0, vehicle_of(failed)

    # The plots strip: each strip's lines went on with the flight (their newest point is
    # the newest sample's), the altitude's newest where the vehicle is drawn, a line per
    # rotor. At --speed max the page gets a sample per 33 ms of wall clock, so the 20 s
    # window holds a handful of points: a line, not a curve.
    altitude, attitude, motors = failed["plots"]
    print("plots: " + "; ".join(
        f"{p['title']}: {b['points']} points to {b['t_s'][1]:.1f} s, then {p['points']} to "
        f"{p['t_s'][1]:.1f} s, {p['series']} series"
        for b, p in zip(before["plots"], failed["plots"])))
    for b, p in zip(before["plots"], failed["plots"]):
        assert p["points"] >= 2 and p["t_s"][1] > b["t_s"][1] + 1.0, (b, p)
        assert abs(p["t_s"][1] - vehicle_of(failed)["t_s"]) < 0.5, (p, vehicle_of(failed))
    for probe in (before, failed):
        drawn_up_m = -vehicle_of(probe)["ned_m"][2]
        assert abs(probe["plots"][0]["last"][0] - drawn_up_m) < 0.5, (probe["plots"][0],
                                                                       drawn_up_m)
    assert (altitude["series"], attitude["series"], motors["series"]) == (1, 2, 6)
    assert not browser.console_errors(), browser.console_errors()


@pytest.fixture
def flown_log(quadsitl_bin, repo_root, tmp_path):
    """A ULog of the square example flown in process (what `fly --log` writes)."""
    out = subprocess.run(
        [quadsitl_bin, "fly", repo_root / "missions/examples/square.plan", "--in-process",
         "--log", tmp_path], capture_output=True, timeout=120)
    assert out.returncode == 0, out.stderr.decode()
    (log,) = tmp_path.glob("*.ulg")
    return log


def last_truth_from_home(log):
    """The last logged truth position, from home, NED, read with pyulog."""
    from pyulog import ULog
    u = ULog(str(log), ["vehicle_local_position_groundtruth", "home_position"])
    truth = u.get_dataset("vehicle_local_position_groundtruth").data
    home = u.get_dataset("home_position").data
    return [float(truth[k][-1] - home[k][0]) for k in ("x", "y", "z")]


def plan_points_from_home(plan_path):
    """Each item's horizontal place in a .plan, north and east of its first item, m (flat
    Earth: centimetres over the square's 40 m)."""
    items = json.loads(plan_path.read_text())["mission"]["items"]
    lat0, lon0 = items[0]["params"][4:6]
    r = 6_371_000.0
    return [(math.radians(it["params"][4] - lat0) * r,
             math.radians(it["params"][5] - lon0) * r * math.cos(math.radians(lat0)))
            for it in items]


def jump_to_each_item_reached(browser, flown_log, plan):
    """Each mission item the log says was reached (PX4's `mission_result`, read with
    pyulog) is listed as an event; a jump to one draws the vehicle where the log's truth
    has it then, at that item."""
    from pyulog import ULog
    u = ULog(str(flown_log), ["mission_result", "vehicle_local_position_groundtruth",
                              "home_position"])
    result = u.get_dataset("mission_result").data
    logged = [(int(seq), (t - u.start_timestamp) * 1e-6)
              for seq, t in zip(result["seq_reached"], result["timestamp"])]
    truth = u.get_dataset("vehicle_local_position_groundtruth").data
    home = u.get_dataset("home_position").data

    def truth_before(t_s: float, within_s: float) -> list:
        """The log's truth positions from home in the `within_s` up to `t_s`."""
        times = (truth["timestamp"] - u.start_timestamp) * 1e-6
        return [[float(truth[k][i] - home[k][0]) for k in "xyz"]
                for i in range(len(times)) if t_s - within_s <= times[i] <= t_s]
    corners = plan_points_from_home(plan)
    print(f"mission_result (pyulog): {[(seq, round(t, 2)) for seq, t in logged]}")
    assert [seq for seq, _ in logged[:5]] == [0, 1, 2, 3, 4], logged
    listed = browser.evaluate(
        "[...document.getElementById('events').options]"
        ".filter(o => o.textContent.includes('item_reached'))"
        ".map(o => [o.value, o.textContent])")
    assert len(listed) == len(logged), (listed, logged)
    for (value, text), (seq, t_s) in zip(listed, logged):
        assert f"mission item {seq} reached" in text and \
            abs(float(text.split(" s")[0]) - t_s) < 0.05, (text, seq, t_s)
        if not 1 <= seq <= 4:
            continue
        # Jumped to as a user picks it: the vehicle is drawn where the log's truth has it
        # then (the replay's 25 Hz sample at or before the event), at that corner of the
        # square (nearer it than any other item), 10 m up.
        browser.evaluate(
            f"(() => {{ const s = document.getElementById('events'); s.value = '{value}';"
            " s.dispatchEvent(new Event('change')); })()")
        at = browser.wait_for(
            f"(() => {{ const p = window.quadsitlView.probe();"
            f" return Math.abs(p.replay.t_s - {t_s}) < 0.05 && p; }})()", 10,
            f"the jump to item {seq}")
        n, e, d = vehicle_of(at)["ned_m"]
        from_truth_m = min(max(abs(a - b) for a, b in zip((n, e, d), p))
                           for p in truth_before(t_s, 0.05))
        offs = [math.hypot(n - cn, e - ce) for cn, ce in corners[1:5]]
        off_m = offs[seq - 1]
        print(f"item {seq} reached at {t_s:.2f} s: drawn at ({n:.2f}, {e:.2f}, {d:.2f}) m, "
              f"{off_m:.2f} m from the item, {from_truth_m:.4f} m from the log's truth")
        assert from_truth_m < 0.01, (seq, (n, e, d), from_truth_m)
        assert off_m == min(offs) and -d > 8.0, (seq, (n, e, d), offs)


def test_replay_plays_to_the_last_frame_and_jumps_to_events(
        quadsitl_bin, repo_root, launch, flown_log, browser, tmp_path):
    port = free_tcp_port()
    view = launch([quadsitl_bin, "view", flown_log, "--port", port], name="view")
    assert wait_view(port)["kind"] == "replay"
    browser.goto(f"http://127.0.0.1:{port}/")
    browser.wait_for("window.quadsitlView?.probe()?.replay?.count > 0", 20, "the replay loaded")
    start = browser.probe()
    replay = start["replay"]
    print(f"replay: {replay['count']} frames over {replay['end_s']:.1f} s, "
          f"{replay['events']} events")
    assert replay["index"] == 0 and not replay["playing"]
    assert replay["end_s"] > 100, replay  # the square takes ~120 s

    # Jump to an event, as a user picks it from the list: the AUTO.RTL mode change.
    picked = browser.evaluate(
        "(() => { const s = document.getElementById('events');"
        " const o = [...s.options].find(o => o.textContent.includes('AUTO.RTL'));"
        " s.value = o.value; s.dispatchEvent(new Event('change')); return o.textContent; })()")
    at_event = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        " return p.replay.t_s > 1 && p; })()", 10, "the jump")
    event_t = float(picked.split(" s")[0])
    assert abs(at_event["replay"]["t_s"] - event_t) < 0.05, (picked, at_event["replay"])
    assert vehicle_of(at_event)["t_s"] <= event_t + 1e-6
    assert -vehicle_of(at_event)["ned_m"][2] > 5.0, "the mission flies at 10 m"
    save_screenshot(browser, tmp_path, "replay-rtl.png", for_readme=True)
    jump_to_each_item_reached(browser, flown_log, repo_root / "missions/examples/square.plan")

    # Play from the start at 64x through the controls; it stops on the last frame.
    browser.evaluate(
        "(() => { const s = document.getElementById('speed'); s.value = '64';"
        " s.dispatchEvent(new Event('change'));"
        " const r = document.getElementById('scrub'); r.value = r.min;"
        " r.dispatchEvent(new Event('input'));"
        " document.getElementById('play').click(); })()")
    browser.wait_for("window.quadsitlView.probe().replay.playing", 10, "playing")
    end = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe(); const r = p.replay;"
        " return !r.playing && r.index === r.count - 1 && p; })()", 60, "the last frame")
    drawn = vehicle_of(end)["ned_m"]
    truth = last_truth_from_home(flown_log)
    error = max(abs(a - b) for a, b in zip(drawn, truth))
    print(f"last frame drawn at {[round(v, 3) for v in drawn]} m, the log's last truth "
          f"{[round(v, 3) for v in truth]} m")
    assert error < 0.01, (drawn, truth)
    assert end["frames_rendered"] > start["frames_rendered"]
    save_screenshot(browser, tmp_path, "replay.png")
    assert not browser.console_errors(), browser.console_errors()
    assert view.alive()


TLOG_INSTANCE = 62


def read_tlog(tlog, system_id: int):
    """As pymavlink reads the file: the vehicle's last LOCAL_POSITION_NED from its first
    HOME_POSITION, and the seq of each MISSION_ITEM_REACHED."""
    from pymavlink import mavutil
    log = mavutil.mavlink_connection(str(tlog), dialect="common")
    home, last, reached = None, None, []
    kinds = ["HOME_POSITION", "LOCAL_POSITION_NED", "MISSION_ITEM_REACHED"]
    while (m := log.recv_match(type=kinds)) is not None:
        if m.get_srcSystem() != system_id or m.get_srcComponent() != 1:
            continue
        if m.get_type() == "HOME_POSITION" and home is None:
            home = (m.x, m.y, m.z)
        elif m.get_type() == "LOCAL_POSITION_NED":
            last = (m.x, m.y, m.z)
        elif m.get_type() == "MISSION_ITEM_REACHED":
            reached.append(m.seq)
    log.close()
    assert home and last, (home, last)
    return [b - a for a, b in zip(home, last)], reached


def test_a_tlog_replays_its_vehicle_mission_and_modes_to_its_last_position(
        quadsitl_bin, repo_root, launch, browser, tmp_path):
    # The square flown over MAVLink; the API link's tlog has fly's upload of it.
    logs = tmp_path / "logs"
    out = subprocess.run(
        [quadsitl_bin, "fly", repo_root / "missions/examples/square.plan", "--instance",
         str(TLOG_INSTANCE), "--log", logs], capture_output=True, timeout=120)
    assert out.returncode == 0, out.stderr.decode()
    (tlog,) = logs.glob("*_api.tlog")
    port = free_tcp_port()
    launch([quadsitl_bin, "view", tlog, "--port", port], name="view")
    assert wait_view(port)["kind"] == "replay"
    browser.goto(f"http://127.0.0.1:{port}/")
    system_id = TLOG_INSTANCE + 1
    start = browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        f" return p?.replay?.count > 0 && p.plans[{system_id}]?.waypoints.length > 0 && p;"
        " })()", 20, "the tlog's replay loaded")
    assert [v["system_id"] for v in start["vehicles"]] == [system_id], start["vehicles"]
    events = browser.evaluate(
        "[...document.getElementById('events').options].map(o => o.textContent)")
    waypoints = [w["ned_m"] for w in plan_of(start, system_id)["waypoints"]]
    print(f"tlog replay: {start['replay']['count']} frames over "
          f"{start['replay']['end_s'] - start['replay']['start_s']:.1f} s, "
          f"{len(waypoints)} waypoints, events {events[1:8]}…")
    # The whole flight, to its landing (the square takes about 120 s).
    assert start["replay"]["end_s"] - start["replay"]["start_s"] > 100, start["replay"]
    # The square's corners, 10 m up, as the tlog's upload carried them.
    assert len(waypoints) >= 4 and all(abs(w[2] + 10.0) < 0.5 for w in waypoints[1:]), \
        waypoints
    assert any("mode AUTO.MISSION" in e for e in events), events
    # Modes and arming come from HEARTBEATs, sent once a second of wall clock: at --speed
    # max only the first few of the flight's changes are recorded.
    assert any("arming: armed" in e for e in events), events
    logged, reached = read_tlog(tlog, system_id)
    listed = [e.split("item_reached: ")[1] for e in events if "item_reached: " in e]
    assert reached and listed == [f"mission item {seq} reached" for seq in reached], \
        (listed, reached)

    # Scrubbed to the end, as a user drags the slider: the last frame is the tlog's last
    # position.
    browser.evaluate("(() => { const r = document.getElementById('scrub'); r.value = r.max;"
                     " r.dispatchEvent(new Event('input')); })()")
    end = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe(); const r = p.replay;"
        " return r.index === r.count - 1 && p; })()", 10, "the last frame")
    drawn = vehicle_of(end)["ned_m"]
    print(f"last frame drawn at {[round(v, 3) for v in drawn]} m, the tlog's last local "
          f"position from home {[round(v, 3) for v in logged]} m")
    assert max(abs(a - b) for a, b in zip(drawn, logged)) < 0.01, (drawn, logged)
    assert not browser.console_errors(), browser.console_errors()


def ws_connect(port: int) -> socket.socket:
    """A bare WebSocket handshake (RFC 6455) to the view's /ws."""
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
              f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
              "Sec-WebSocket-Version: 13\r\n\r\n".encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    accept = base64.b64encode(hashlib.sha1(
        (key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11").encode()).digest()).decode()
    assert head.startswith(b"HTTP/1.1 101") and accept.encode() in head, head
    return s


def ws_send(s: socket.socket, payload: bytes, opcode: int = 1):
    mask = os.urandom(4)
    masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
    assert len(payload) < 126
    s.sendall(bytes([0x80 | opcode, 0x80 | len(payload)]) + mask + masked)


def ws_recv(s: socket.socket) -> tuple[int, bytes]:
    """One frame from the server (unmasked): its opcode and payload."""
    def exactly(n: int) -> bytes:
        out = b""
        while len(out) < n:
            chunk = s.recv(n - len(out))
            assert chunk, "the view closed the WebSocket"
            out += chunk
        return out
    first, second = exactly(2)
    n = second & 0x7F
    if n == 126:
        n = struct.unpack(">H", exactly(2))[0]
    elif n == 127:
        n = struct.unpack(">Q", exactly(8))[0]
    return first & 0x0F, exactly(n)


def test_fly_view_streams_the_flight_and_its_planned_path(
        quadsitl_bin, repo_root, launch, alloc_instance):
    instance = alloc_instance()
    port = free_tcp_port()
    fly = launch([quadsitl_bin, "fly", repo_root / "missions/examples/square.plan",
                  "--instance", instance, f"--view={port}"], name="fly")
    wait_view(port, timeout_s=20)
    s = ws_connect(port)
    s.settimeout(10)
    vehicles, waypoints, highest_m, updates, modes = None, None, 0.0, 0, set()
    while fly.alive() or updates == 0:
        try:
            opcode, payload = ws_recv(s)
        except (AssertionError, OSError):
            break
        if opcode != 1:
            continue
        u = json.loads(payload)
        updates += 1
        vehicles = u.get("vehicles", vehicles)
        for m in u.get("missions", []):
            if m["system_id"] == instance + 1:
                waypoints = m["mission"]["waypoints_ned_m"]
        for sample in u["samples"]:
            highest_m = max(highest_m, -sample["position_ned_m"][2])
            modes.add(sample["mode"])
    s.close()
    print(f"fly --view: {updates} updates, highest {highest_m:.1f} m, modes {sorted(modes)}, "
          f"{len(waypoints or [])} planned points")
    assert fly.popen.wait(120) == 0, fly.stderr()
    assert vehicles and vehicles[0]["system_id"] == instance + 1
    assert len(vehicles[0]["rotors"]) == 4
    assert waypoints and len(waypoints) >= 4, waypoints
    # The square is flown at 10 m: the plant's truth reached the page in flight.
    assert highest_m > 8.0, highest_m
    assert "AUTO.MISSION" in modes, modes


def test_two_instances_share_one_page_through_view_join(start_sitl, browser):
    # Nothing is flown here: real time, so four processes do not crowd out the browser.
    host = start_sitl("--view", speed="1")
    port = VIEW_BASE_PORT + host.instance
    guest = start_sitl(f"--view-join={port}", speed="1")
    assert wait_view(port)["kind"] == "live"
    browser.goto(f"http://127.0.0.1:{port}/")
    both = browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        " return p && p.vehicles.length === 2 && p.vehicles.every(v => v.t_s > 0) && p; })()",
        20, "both vehicles drawn with their plant's truth")
    ids = sorted(v["system_id"] for v in both["vehicles"])
    assert ids == sorted([host.system_id, guest.system_id]), ids
    labels = browser.evaluate("[...document.querySelectorAll('.label')].map(l => l.textContent)")
    assert any(f"sys {guest.system_id} " in t for t in labels), labels
    # A post that is not a vehicle's state is refused and counted; the page goes on.
    request = urllib.request.Request(f"http://127.0.0.1:{port}/publish", data=b"{junk",
                                     method="POST")
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(request, timeout=5)
    assert refused.value.code == 400
    assert get_json(f"http://127.0.0.1:{port}/stats.json")["junk"] == 1
    assert guest.proc.alive() and host.proc.alive()


# The host and the guest of the plans test (view port 8664 is the host's).
JOIN_HOST_INSTANCE, JOIN_GUEST_INSTANCE = 64, 65
# The guest's home, 10 m north of the default one: the page's frame is the host's home, so
# the guest's vehicle is drawn 10 m north of the host's, and its plan 10 m north of where it
# would be from the host's home.
GUEST_NORTH_M = 10.0


def test_a_guests_plan_is_drawn_on_the_hosts_page_beside_the_hosts_own(
        start_sitl, gcs_for, browser):  # noqa: F811
    # Nothing is flown: real time, so four processes leave the browser its share.
    host = start_sitl("--view", speed="1", instance=JOIN_HOST_INSTANCE)
    port = VIEW_BASE_PORT + JOIN_HOST_INSTANCE
    guest_home_e7 = offset_e7(*HOME_E7, GUEST_NORTH_M, 0.0)
    guest = start_sitl(f"--view-join={port}",
                       f"--home={guest_home_e7[0] * 1e-7:.7f},{guest_home_e7[1] * 1e-7:.7f},488",
                       speed="1", instance=JOIN_GUEST_INSTANCE)
    assert wait_view(port)["kind"] == "live"
    browser.goto(f"http://127.0.0.1:{port}/")
    browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        " return p && p.vehicles.length === 2 && p.vehicles.every(v => v.t_s > 0) && p; })()",
        20, "both vehicles drawn with their plant's truth")

    # The guest's vehicle drawn where it is: 10 m north of the host's, both on the ground
    # (the chase camera, behind the host's, sees it ahead), on screen where the camera puts
    # that place.
    first = browser.probe()
    at = {v["system_id"]: v for v in first["vehicles"]}
    host_at, guest_at = at[host.system_id]["ned_m"], at[guest.system_id]["ned_m"]
    apart = [g - h for g, h in zip(guest_at, host_at)]
    x, y, w = project(first["view_projection"], first["viewport"], guest_at)
    screen = at[guest.system_id]["screen"]
    off_px = max(abs(x - screen[0]), abs(y - screen[1]))
    print(f"host drawn at {[round(v, 3) for v in host_at]} m, guest at "
          f"{[round(v, 3) for v in guest_at]} m: {[round(v, 3) for v in apart]} m from the host "
          f"(its home {GUEST_NORTH_M} m north); on screen {[round(v) for v in screen]} px, "
          f"{off_px:.2f} px from the projection, the host at "
          f"{[round(v) for v in at[host.system_id]['screen']]} px")
    assert math.hypot(apart[0] - GUEST_NORTH_M, apart[1]) < 0.5, (host_at, guest_at)
    assert abs(apart[2]) < 0.5, (host_at, guest_at)
    width, height = first["viewport"]
    assert w > 0 and 0 <= x <= width and 0 <= y <= height, (x, y, w)
    assert off_px < 1.0, (screen, (x, y))

    # Each plan ahead of the vehicles (they face north on the ground) and low, so the chase
    # camera behind the host's sees every point; the guest's uploaded from its own home and
    # drawn from the host's, GUEST_NORTH_M further north.
    host_points = [(30.0, -6.0, 2.0), (45.0, 0.0, 2.5), (35.0, 8.0, 1.5)]
    guest_points = [(15.0, 4.0, 1.0), (30.0, 6.0, 3.0)]
    guest_rally = (10.0, -4.0, 1.0)
    for sitl, points, home_e7 in ((host, host_points, HOME_E7),
                                  (guest, guest_points, guest_home_e7)):
        gcs = connect(sitl, gcs_for)
        upload_accepted(gcs, [plan_item(k, mavlink.MAV_CMD_NAV_WAYPOINT, n, e, up,
                                        home_e7=home_e7)
                              for k, (n, e, up) in enumerate(points)],
                        mavlink.MAV_MISSION_TYPE_MISSION)
        if sitl is guest:
            guest_gcs = gcs
            upload_accepted(gcs, [plan_item(0, mavlink.MAV_CMD_NAV_RALLY_POINT, *guest_rally,
                                            home_e7=home_e7)],
                            mavlink.MAV_MISSION_TYPE_RALLY)
    drawn = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        f" const h = p.plans[{host.system_id}], g = p.plans[{guest.system_id}];"
        f" return h?.waypoints.length === {len(host_points)}"
        f" && g?.waypoints.length === {len(guest_points)} && g.rally.length === 1 && p; }})()",
        15, "both plans drawn")
    assert_drawn_at(drawn, plan_of(drawn, host.system_id)["waypoints"],
                    [[n, e, -up] for n, e, up in host_points], "host waypoint")
    assert_drawn_at(drawn, plan_of(drawn, guest.system_id)["waypoints"],
                    [[GUEST_NORTH_M + n, e, -up] for n, e, up in guest_points], "guest waypoint")
    n, e, up = guest_rally
    assert_drawn_at(drawn, plan_of(drawn, guest.system_id)["rally"],
                    [[GUEST_NORTH_M + n, e, -up]], "guest rally point")
    # And relative to the guest's vehicle as drawn: where it was uploaded from its home.
    guest_now = next(v["ned_m"] for v in drawn["vehicles"] if v["system_id"] == guest.system_id)
    plan = plan_of(drawn, guest.system_id)
    for marker, (n, e, up) in zip(plan["waypoints"] + plan["rally"], guest_points + [guest_rally]):
        rel = [m - g for m, g in zip(marker["ned_m"], guest_now)]
        print(f"guest marker {[round(v, 2) for v in rel]} m from its vehicle "
              f"(uploaded {n}, {e} m from its home, {up} m up)")
        assert math.hypot(rel[0] - n, rel[1] - e) < 0.5, (rel, (n, e))

    # The guest's mission cleared: gone from the page; the host's stays, and so does the
    # guest's rally point.
    ack = guest_gcs.clear_missions(mavlink.MAV_MISSION_TYPE_MISSION)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED, ack
    cleared = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        f" return p.plans[{guest.system_id}].waypoints.length === 0 && p; }})()", 10,
        "the guest's cleared mission gone")
    assert_drawn_at(cleared, plan_of(cleared, host.system_id)["waypoints"],
                    [[n, e, -up] for n, e, up in host_points], "host waypoint, still")
    assert len(plan_of(cleared, guest.system_id)["rally"]) == 1, plan_of(cleared, guest.system_id)
    assert not browser.console_errors(), browser.console_errors()
    assert guest.proc.alive() and host.proc.alive()


# A swarm's own block of instances (tests/test_swarm.py's, which also runs alone).
SWARM_INSTANCES = range(170, 173)


@pytest.mark.gcs_port
def test_a_swarm_shows_every_vehicle_on_one_page(quadsitl_bin, launch, browser, tmp_path):
    # Real time and on the ground: three vehicles' six processes and the browser share the
    # machine. Every vehicle streams to 14550 (the swarm's one GCS port), so it runs alone.
    port = free_tcp_port()
    first, last = SWARM_INSTANCES[0], SWARM_INSTANCES[-1]
    swarm = launch([quadsitl_bin, "swarm", f"--instances={first}..={last}", "--speed", "1",
                    "--layout", "grid:10m", f"--view={port}"], name="swarm", cwd=tmp_path)
    end = time.monotonic() + 30.0
    while "3-D view of them all" not in swarm.stdout_path.read_text():
        assert swarm.alive(), f"the swarm exited: {swarm.stderr()[-3000:]}"
        assert time.monotonic() < end, f"no table within 30 s: {swarm.stderr()[-3000:]}"
        time.sleep(0.1)
    assert f"http://127.0.0.1:{port}/" in swarm.stdout_path.read_text()
    assert wait_view(port)["kind"] == "live"
    browser.goto(f"http://127.0.0.1:{port}/")
    drawn = browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        f" return p && p.vehicles.length === {len(SWARM_INSTANCES)}"
        " && p.vehicles.every(v => v.t_s > 0) && p; })()",
        20, "every vehicle drawn with its plant's truth")
    ids = sorted(v["system_id"] for v in drawn["vehicles"])
    assert ids == [i + 1 for i in SWARM_INSTANCES], ids
    # Drawn where the grid put their homes, in one frame: 10 m apart (the third a
    # diagonal's 14.1 m from the second), not one on top of another at its own home.
    at = {v["system_id"]: v["ned_m"] for v in drawn["vehicles"]}
    gaps = sorted(math.dist(at[a][:2], at[b][:2]) for a in at for b in at if a < b)
    assert [round(g, 1) for g in gaps] == [10.0, 10.0, 14.1], (gaps, at)
    assert swarm.alive(), swarm.stderr()[-3000:]
    assert swarm.stop() == 0, swarm.stderr()[-3000:]


def test_view_join_without_a_view_there_is_refused(quadsitl_bin, alloc_instance, tmp_path):
    instance = alloc_instance()
    out = run_view(quadsitl_bin, "sitl", "--instance", instance, "--params",
                   tmp_path / "p.toml", f"--view-join={free_tcp_port()}")
    line = one_line(out)
    assert "--view-join" in line and "no view answers" in line, line


def test_fly_in_process_has_no_view(quadsitl_bin, repo_root):
    out = run_view(quadsitl_bin, "fly", repo_root / "missions/examples/square.plan",
                   "--in-process", "--view")
    line = one_line(out)
    assert "--view" in line and "--in-process" in line, line


def test_junk_on_the_websocket_is_ignored_and_counted(quadsitl_bin, launch, flown_log):
    port = free_tcp_port()
    launch([quadsitl_bin, "view", flown_log, "--port", port], name="view")
    wait_view(port)
    s = ws_connect(port)
    ws_send(s, b"not json")
    ws_send(s, b'{"type":"launch"}')
    ws_send(s, zlib.compress(b"x" * 50), opcode=2)
    ws_send(s, b'{"type":"ping"}')
    s.settimeout(5)
    frame = s.recv(64)
    assert frame[:1] == b"\x81" and b'"pong"' in frame, frame
    assert get_json(f"http://127.0.0.1:{port}/stats.json")["junk"] == 3
    # Text that is not UTF-8 is junk too; RFC 6455 has that connection failed, and the
    # server goes on serving.
    ws_send(s, b"\xff\xfe")
    assert s.recv(64) == b"", "the connection is closed"
    s.close()
    assert get_json(f"http://127.0.0.1:{port}/stats.json")["junk"] == 4
    assert get_json(f"http://127.0.0.1:{port}/config.json")["kind"] == "replay"
    s = ws_connect(port)
    ws_send(s, b'{"type":"ping"}')
    assert b'"pong"' in s.recv(64)
    s.close()
    # A connection that just goes away is no junk.
    s = ws_connect(port)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    s.close()  # a reset, not a close
    time.sleep(0.2)
    assert get_json(f"http://127.0.0.1:{port}/stats.json")["junk"] == 4


def run_view(quadsitl_bin, *args, timeout_s=20):
    return subprocess.run([quadsitl_bin, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout_s)


def one_line(out) -> str:
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, (out.returncode, out.stderr)
    return lines[0]


def test_view_refuses_what_is_not_a_log_an_empty_log_and_a_port_in_use(
        quadsitl_bin, flown_log, tmp_path):
    text = tmp_path / "notes.ulg"
    text.write_text("this is not a flight log\n")
    line = one_line(run_view(quadsitl_bin, "view", text, "--port", free_tcp_port()))
    assert str(text) in line and "tlog" in line, line

    empty = tmp_path / "empty.ulg"
    # A ULog header (magic, version 1, start time) and nothing after it.
    empty.write_bytes(b"ULog\x01\x12\x35\x01" + (0).to_bytes(8, "little"))
    line = one_line(run_view(quadsitl_bin, "view", empty, "--port", free_tcp_port()))
    assert str(empty) in line and "nothing to replay" in line, line

    zero = tmp_path / "zero.tlog"
    zero.write_bytes(b"")
    line = one_line(run_view(quadsitl_bin, "view", zero, "--port", free_tcp_port()))
    assert str(zero) in line, line

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        line = one_line(run_view(quadsitl_bin, "view", flown_log, "--port", port))
        assert f"127.0.0.1:{port}" in line and "in use" in line, line


def test_sitl_view_on_a_port_in_use_is_refused_before_anything_starts(
        quadsitl_bin, alloc_instance, tmp_path):
    instance = alloc_instance()
    with socket.socket() as taken:
        # SO_REUSEADDR as the view's own listener has: a port left in TIME_WAIT by an
        # earlier test binds, a listening one does not.
        taken.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        taken.bind(("127.0.0.1", VIEW_BASE_PORT + instance))
        taken.listen()
        out = run_view(quadsitl_bin, "sitl", "--instance", instance, "--speed", "max",
                       "--params", tmp_path / "p.toml", "--view")
    line = one_line(out)
    assert f"127.0.0.1:{VIEW_BASE_PORT + instance}" in line and "in use" in line, line
    # `--view PORT` without the `=` is not a port: the value is refused as an argument.
    out = run_view(quadsitl_bin, "sitl", "--instance", instance, "--view", "8123")
    assert out.returncode == 2, out


BIND_INSTANCE = 63


def listening(port: int) -> set[str]:
    """The IPv4 addresses a TCP socket listens on at `port` (from /proc/net/tcp)."""
    out = set()
    with open("/proc/net/tcp") as f:
        for line in f.readlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, at = local.split(":")
            if state == "0A" and int(at, 16) == port:
                out.add(socket.inet_ntoa(struct.pack("<I", int(address, 16))))
    return out


def test_bind_names_the_address_the_view_listens_on(
        quadsitl_bin, launch, flown_log, start_sitl):
    port = free_tcp_port()
    view = launch([quadsitl_bin, "view", flown_log, "--bind", "127.0.0.1", "--port", port],
                  name="view")
    assert wait_view(port)["kind"] == "replay"
    assert listening(port) == {"127.0.0.1"}, listening(port)
    assert f"view: http://127.0.0.1:{port}/" in view.stderr()

    sitl = start_sitl("--view", "--bind", "127.0.0.1", speed="1", instance=BIND_INSTANCE)
    live = VIEW_BASE_PORT + BIND_INSTANCE
    assert wait_view(live)["kind"] == "live"
    assert listening(live) == {"127.0.0.1"}, listening(live)
    assert f"view: http://127.0.0.1:{live}/" in sitl.proc.stderr()

    for command in (["view", flown_log], ["sitl"]):
        line = one_line(run_view(quadsitl_bin, *command, "--bind", "nowhere"))
        assert "--bind" in line and "nowhere" in line, line

