"""The README's 3-D view lines (section "The 3-D view") run as written, in a scratch
directory: `sitl --view` and `sitl --instance 1 --view-join=8600` put both vehicles on the
page at the URL the first line's comment names, `fly … --view=8602` draws its flight and
its planned path there while it flies, and `quadsitl view logs/FLIGHT.ulg … --port 8600`
replays real logs (made first by `fly --log`, under the line's own names). Each page is
read in headless Chromium through the page's test hook; every process is stopped by PID as
a user stops it (SIGINT), then by SIGTERM/SIGKILL.

These lines use the README's instances 0 and 1 and view ports 8600 and 8602, which the rest
of the suite leaves alone (its instances start at 20): marked `default_ports`, they run one
at a time, and a port already taken (a SITL run by hand) fails the test naming it.
"""

import re
import shlex
import shutil
import signal
import socket
import subprocess
import time

import pytest

from conftest import HIL_BASE_PORT, tcp_port_free
from test_view import browser, plan_of, wait_view  # noqa: F401

SECTION = "## The 3-D view"
# The ports the README's lines bind: each instance's HIL, API and GCS local ports (SPEC §2),
# and the view ports.
README_INSTANCES = (0, 1)
README_VIEW_PORTS = (8600, 8602)
# How long a launcher has to stop after Ctrl-C before it is sent SIGTERM.
STOP_GRACE_S = 10.0

pytestmark = pytest.mark.default_ports


def bindable(port: int) -> bool:
    """Whether 127.0.0.1:`port` can be bound now by UDP, and listened on by TCP as the
    view's listener does (a connection the page had, left in TIME_WAIT, does not hold it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return tcp_port_free(port)


def readme_view_lines(repo_root) -> list[str]:
    """The `quadsitl …` lines of the section's first shell block, as written."""
    section = (repo_root / "README.md").read_text().split(SECTION + "\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh\n", 1)[1].split("```", 1)[0]
    lines = [line.strip() for line in block.splitlines() if line.strip().startswith("quadsitl ")]
    assert len(lines) == 4, lines
    return lines


def line_with(lines: list[str], prefix: str) -> str:
    (line,) = [line for line in lines if line.startswith(prefix)]
    return line


def words_of(line: str) -> list[str]:
    """A line's command as words, its comment left off; an optional `[…]` is taken, and
    of alternatives `[A|B…]` the last (the test makes a file of that name)."""
    command = line.split("#", 1)[0]
    command = re.sub(r"\[([^\]]*)\]", lambda m: m.group(1).split("|")[-1].rstrip("…"),
                     command)
    return shlex.split(command)


def comment_url(line: str) -> str:
    (url,) = re.findall(r"http://127\.0\.0\.1:\d+/", line.split("#", 1)[1])
    return url


@pytest.fixture
def scratch(repo_root, tmp_path):
    """The directory the lines run in (their parameter files land here), with the plan
    the fly line names at the path it names."""
    ports = [p for i in README_INSTANCES
             for p in (HIL_BASE_PORT + i, 14580 + i, 18570 + i)] + list(README_VIEW_PORTS)
    taken = [p for p in ports if not bindable(p)]
    if taken:
        pytest.fail(f"the README's view lines need 127.0.0.1 ports {taken}, in use now (a "
                    "SITL run by hand?): run these tests alone", pytrace=False)
    cwd = tmp_path / "readme"
    (cwd / "missions/examples").mkdir(parents=True)
    shutil.copy(repo_root / "missions/examples/square.plan", cwd / "missions/examples")
    return cwd


def run_line(launch, quadsitl_bin, line: str, cwd, name: str):
    words = words_of(line)
    assert words[0] == "quadsitl", words
    return launch([quadsitl_bin, *words[1:]], name=name, cwd=cwd)


def interrupt(proc) -> int:
    """Ctrl-C, as a user stops it; SIGTERM then SIGKILL if it does not stop."""
    if proc.alive():
        proc.popen.send_signal(signal.SIGINT)
        try:
            proc.popen.wait(STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            pass
    return proc.stop()


def wait_ports_free(ports, timeout_s: float = 10.0):
    """Until every port can be bound again (the launcher's children gone with it)."""
    end = time.monotonic() + timeout_s
    while not all(bindable(p) for p in ports):
        assert time.monotonic() < end, [p for p in ports if not bindable(p)]
        time.sleep(0.05)


def drawn(browser, count: int, what: str, timeout_s: float = 20.0) -> dict:  # noqa: F811
    return browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        f" return p && p.vehicles.length === {count} && p.vehicles.every(v => v.t_s > 0)"
        " && p; })()", timeout_s, what)


def test_readme_sitl_view_lines_show_both_vehicles_on_the_page_they_name(
        quadsitl_bin, repo_root, launch, scratch, browser):  # noqa: F811
    lines = readme_view_lines(repo_root)
    host_line = line_with(lines, "quadsitl sitl --view")
    guest_line = line_with(lines, "quadsitl sitl --instance 1 --view-join")
    url = comment_url(host_line)
    port = int(url.rsplit(":", 1)[1].strip("/"))
    host = run_line(launch, quadsitl_bin, host_line, scratch, "host")
    assert wait_view(port, timeout_s=20)["kind"] == "live"
    browser.goto(url)
    alone = drawn(browser, 1, "the first line's vehicle drawn")
    assert [v["system_id"] for v in alone["vehicles"]] == [1], alone["vehicles"]
    assert f"view: {url}" in host.stderr(), host.stderr()

    guest = run_line(launch, quadsitl_bin, guest_line, scratch, "guest")
    both = drawn(browser, 2, "the second line's vehicle drawn beside the first")
    ids = sorted(v["system_id"] for v in both["vehicles"])
    print(f"{url}: vehicles {ids} drawn at {[v['ned_m'] for v in both['vehicles']]}")
    assert ids == [1, 2], ids
    labels = browser.evaluate("[...document.querySelectorAll('.label')].map(l => l.textContent)")
    assert any("sys 2 " in t for t in labels), labels
    assert not browser.console_errors(), browser.console_errors()

    assert interrupt(guest) == 0, guest.stderr()
    assert interrupt(host) == 0, host.stderr()
    wait_ports_free([port] + [HIL_BASE_PORT + i for i in README_INSTANCES])


def test_readme_fly_view_line_draws_the_flight_and_its_planned_path(
        quadsitl_bin, repo_root, launch, scratch, browser):  # noqa: F811
    line = line_with(readme_view_lines(repo_root), "quadsitl fly")
    port = int(re.search(r"--view=(\d+)", line).group(1))
    fly = run_line(launch, quadsitl_bin, line, scratch, "fly")
    wait_view(port, timeout_s=20)
    browser.goto(f"http://127.0.0.1:{port}/")
    try:
        seen = browser.wait_for(
            "(() => { const p = window.quadsitlView?.probe();"
            " return p && p.vehicles.length === 1 && p.vehicles[0].t_s > 0"
            " && p.plans[1]?.waypoints.length >= 4 && p; })()", 20,
            "the flight's vehicle and its planned path drawn")
    except AssertionError:
        assert fly.alive(), ("the flight ended before its page drew it (at --speed max "
                             f"the square takes about a second): {line}")
        raise
    path = [w["ned_m"] for w in plan_of(seen, 1)["waypoints"]]
    print(f"fly --view: path {[[round(v, 1) for v in w] for w in path]}")
    assert seen["vehicles"][0]["system_id"] == 1
    assert f"view: http://127.0.0.1:{port}/" in fly.stderr(), fly.stderr()
    # The square's corners, 10 m up.
    assert sum(1 for w in path if abs(w[2] + 10.0) < 0.5) >= 4, path
    # The flight under way, drawn as it climbs.
    up = browser.wait_for(
        "(() => { const p = window.quadsitlView.probe();"
        " return p.vehicles[0].ned_m[2] < -1.0 && p; })()", 30, "the vehicle drawn climbing")
    print(f"drawn {-up['vehicles'][0]['ned_m'][2]:.1f} m up at t {up['vehicles'][0]['t_s']:.1f} s")
    assert not browser.console_errors(), browser.console_errors()
    # Ctrl-C ends the flight: the launcher goes, and its children with it.
    interrupt(fly)
    wait_ports_free([port, HIL_BASE_PORT])


def test_readme_view_line_replays_real_logs_on_the_port_it_names(
        quadsitl_bin, repo_root, launch, scratch, alloc_instance, browser):  # noqa: F811
    line = line_with(readme_view_lines(repo_root), "quadsitl view")
    words = words_of(line)
    ulog_name, tlog_name = (w for w in words[2:] if w.endswith((".ulg", ".tlog")))
    port = int(words[words.index("--port") + 1])
    # The line's logs: one flight over MAVLink, its ULog and its API link's tlog under the
    # names the line gives them.
    made = scratch / "made"
    out = subprocess.run([quadsitl_bin, "fly", "missions/examples/square.plan", "--instance",
                          str(alloc_instance()), "--log", made],
                         capture_output=True, timeout=120, cwd=scratch)
    assert out.returncode == 0, out.stderr.decode()
    for pattern, name in (("*.ulg", ulog_name), ("*_api.tlog", tlog_name)):
        (log,) = made.glob(pattern)
        (scratch / name).parent.mkdir(parents=True, exist_ok=True)
        log.rename(scratch / name)

    view = run_line(launch, quadsitl_bin, line, scratch, "view")
    assert wait_view(port)["kind"] == "replay"
    browser.goto(f"http://127.0.0.1:{port}/")
    loaded = browser.wait_for(
        "(() => { const p = window.quadsitlView?.probe();"
        " return p?.replay?.count > 0 && p.vehicles.length === 2 && p; })()", 20,
        "both logs' replays loaded")
    replay = loaded["replay"]
    print(f"view {ulog_name} {tlog_name}: vehicles "
          f"{[v['system_id'] for v in loaded['vehicles']]}, {replay['count']} frames over "
          f"{replay['end_s'] - replay['start_s']:.1f} s")
    assert replay["end_s"] - replay["start_s"] > 100, replay  # the square takes ~120 s
    assert f"view: http://127.0.0.1:{port}/" in view.stderr(), view.stderr()
    assert not browser.console_errors(), browser.console_errors()
    assert interrupt(view) == 0, view.stderr()
    wait_ports_free([port])
