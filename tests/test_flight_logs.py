"""`--log DIR` (issue 15 §1) read back by the field's own tools: the autopilot's ULog with
pyulog (`ulog_info`, `ulog2csv`, its Python API), the links' `.tlog` with pymavlink's
`mavlogdump.py`; and `quadsitl plot`'s CSVs against what pyulog reads from the same log.
Values are compared with what the flight itself sent: the estimate in LOCAL_POSITION_NED on
the API link, the truth in HIL_STATE_QUATERNION from the plant's port.
"""

import bisect
import csv
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pyulog import ULog

from gcs_client import Gcs, mavlink, result_name
from hil_client import MavPeer

VENV_BIN = Path(sys.executable).parent
NAME = re.compile(r"^\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d_i(\d+)(_gcs|_api)?\.(ulg|tlog)$")
# Topics the ULog must hold, in PX4's names (the issue's list and the truth).
TOPICS = [
    "vehicle_attitude", "vehicle_local_position", "vehicle_global_position",
    "vehicle_angular_velocity", "vehicle_rates_setpoint", "vehicle_attitude_setpoint",
    "trajectory_setpoint", "actuator_motors", "sensor_combined", "vehicle_gps_position",
    "battery_status", "vehicle_status", "estimator_status",
    "vehicle_local_position_groundtruth", "vehicle_attitude_groundtruth",
]


def run_tool(*args: str) -> str:
    out = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, f"{args[0]} failed ({out.returncode}):\n{out.stderr[-2000:]}"
    return out.stdout


def fly_logged(start_sitl, tmp_path):
    """A logged flight: take off, hold, a PARAM_SET, land, disarm; the SITL stopped as a
    user stops it. Returns (log dir, instance, LOCAL_POSITION_NED by time_boot_ms, truth
    HIL_STATE_QUATERNION by time_usec, wall-clock window of the flight)."""
    log_dir = tmp_path / "logs"
    wall_start = time.time()
    sitl = start_sitl("--log", str(log_dir))
    gcs = Gcs(sitl.api_port, sitl.system_id)
    truth_peer = MavPeer(sitl.hil_port, system_id=sitl.system_id, component_id=199)
    try:
        gcs.connect()
        gcs.quiet(keep=(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,))
        gcs.wait_heartbeat()
        gcs.take_off_and_hold()
        # Every frame's estimate for a simulated second (a rate asked for is kept whatever
        # the speed): the log's 50 Hz rows are among them.
        ack = gcs.set_message_interval(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 4_000)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, result_name(ack.result)
        estimates = {s.msg.time_boot_ms: s.msg for s in gcs.collect("LOCAL_POSITION_NED", 1.0)}
        gcs.set_message_interval(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, -1)
        # The truth of every frame for a moment of the hold, as any peer may ask for it.
        ack = truth_peer.request_ground_truth(4000)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, result_name(ack.result)
        got = {}
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            for m in truth_peer.receive(0.05):
                if m.get_type() == "HIL_STATE_QUATERNION":
                    got[m.time_usec] = m
        # Off again, unanswered: at --speed max the stream outruns this reader, so an ACK
        # would be found only after the flood.
        truth_peer.send(truth_peer.mav.command_long_encode(
            0, 0, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, -1, 0, 0, 0, 0, 0))
        echo = gcs.param_set("MPC_XY_VEL_MAX", 7.5, mavlink.MAV_PARAM_TYPE_REAL32)
        assert abs(echo.param_value - 7.5) < 1e-6
        ack = gcs.command_long(mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan,
                               math.nan, math.nan)
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED, result_name(ack.result)
        gcs.wait_text("disarmed", sim_s=40.0, wall_s=60.0)
    finally:
        gcs.close()
        truth_peer.close()
    # As a user stops it (Ctrl-C reaches the launcher; it stops both children, and the
    # autopilot closes its logs).
    assert sitl.proc.stop() == 0, sitl.proc.stderr()[-2000:]
    return log_dir, sitl.instance, estimates, got, (wall_start, time.time())


@pytest.fixture
def logged_flight(start_sitl, tmp_path):
    return fly_logged(start_sitl, tmp_path)


def test_sitl_log_is_a_ulog_pyulog_reads_with_px4_topics_the_flight_values_and_the_truth(
        logged_flight, tmp_path):
    log_dir, instance, estimates, truths, _ = logged_flight
    names = sorted(p.name for p in log_dir.iterdir())
    print("files:", names)
    assert len(names) == 3, names
    for n in names:
        m = NAME.match(n)
        assert m and int(m.group(1)) == instance, f"{n}: not date_time_iINSTANCE"
    ulg = next(log_dir.glob("*.ulg"))

    # PX4's own command-line tools read it unchanged.
    info = run_tool(VENV_BIN / "ulog_info", ulg)
    print(info[:1500])
    assert "No Dropouts" in info, info
    for key in ("sys_name: quadsitl", "ver_sw:", "sys_mcu:", "ver_hw: SITL"):
        assert key in info, f"{key!r} not in ulog_info's output"
    csv_dir = tmp_path / "csv"
    run_tool(VENV_BIN / "ulog2csv", ulg, "-o", csv_dir, "-m", "vehicle_local_position")
    lp_csv = next(csv_dir.glob("*_vehicle_local_position_0.csv"))
    with open(lp_csv) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) > 1000 and {"x", "y", "z", "eph", "ref_lat"} <= set(rows[0])

    log = ULog(str(ulg))
    topics = {d.name for d in log.data_list}
    missing = [t for t in TOPICS if t not in topics]
    assert not missing, f"topics missing: {missing}"
    assert not log.dropouts, log.dropouts

    # The estimate: each LOCAL_POSITION_NED the API link sent has the same values as the
    # log's vehicle_local_position row of that instant.
    lp = log.get_dataset("vehicle_local_position").data
    by_t = {int(t): i for i, t in enumerate(lp["timestamp"])}
    matched = 0
    for t_ms, m in estimates.items():
        i = by_t.get(t_ms * 1000)
        if i is None:
            continue
        matched += 1
        for f in ("x", "y", "z", "vx", "vy", "vz"):
            assert lp[f][i] == getattr(m, f), f"t {t_ms} ms: {f} {lp[f][i]} vs {getattr(m, f)}"
    print(f"estimate: {matched} of {len(estimates)} LOCAL_POSITION_NED matched a log row; "
          f"times {sorted(estimates)[:8]} ms")
    assert matched >= 10, f"only {matched} estimate samples matched a log row"

    # The truth: the plant's HIL_STATE_QUATERNION of the same instant.
    att = log.get_dataset("vehicle_attitude_groundtruth").data
    gp = log.get_dataset("vehicle_global_position_groundtruth").data
    att_t = {int(t): i for i, t in enumerate(att["timestamp"])}
    gp_t = {int(t): i for i, t in enumerate(gp["timestamp"])}
    q_matched = pos_matched = 0
    for t_us, m in truths.items():
        if (i := att_t.get(t_us)) is not None:
            q_matched += 1
            for k in range(4):
                assert att[f"q[{k}]"][i] == m.attitude_quaternion[k], f"t {t_us}: q[{k}]"
        if (i := gp_t.get(t_us)) is not None:
            pos_matched += 1
            assert abs(gp["lat"][i] - m.lat * 1e-7) < 1e-9, f"t {t_us}: lat"
            assert abs(gp["alt"][i] - m.alt * 1e-3) < 1e-3, f"t {t_us}: alt"
    print(f"truth: {q_matched} attitudes and {pos_matched} positions of {len(truths)} "
          "HIL_STATE_QUATERNION matched a log row")
    assert q_matched >= 5 and pos_matched >= 1, (q_matched, pos_matched)

    # Estimate and truth in one frame: the hold's estimate within a metre of the truth.
    # (The truth comes at the plant's instants, the estimate at the autopilot's: each
    # estimate is paired with the truth nearest in time, at most 10 ms away.)
    truth_lp = log.get_dataset("vehicle_local_position_groundtruth").data
    tt = [int(t) for t in truth_lp["timestamp"]]
    errors = []
    for t, z in zip(lp["timestamp"], lp["z"]):
        t = int(t)
        k = bisect.bisect_left(tt, t)
        near = min((j for j in (k - 1, k) if 0 <= j < len(tt)), key=lambda j: abs(tt[j] - t))
        if abs(tt[near] - t) <= 10_000:
            errors.append(abs(z - truth_lp["z"][near]))
    print(f"estimate against truth, vertically: {len(errors)} pairs, worst after the first "
          f"tenth {max(errors[len(errors) // 10:]):.3f} m")
    assert len(errors) > 1000 and max(errors[len(errors) // 10:]) < 1.0, max(errors)

    # Events beside the data: the notices and the launch line as logged strings, with their
    # simulated time; the PARAM_SET as a changed parameter.
    texts = [(m.timestamp, m.message) for m in log.logged_messages]
    print(texts[:12])
    for needle in ("Armed", "Takeoff", "Disarmed"):
        assert any(needle.lower() in t.lower() for _, t in texts), f"no {needle!r} logged"
    armed_at = next(t for t, s in texts if s.startswith("Armed"))
    assert 0 < armed_at < max(lp["timestamp"]), armed_at
    assert log.initial_parameters.get("MPC_XY_VEL_MAX") is not None
    changed = [(t, n, v) for t, n, v in log.changed_parameters if n == "MPC_XY_VEL_MAX"]
    assert changed and abs(changed[-1][2] - 7.5) < 1e-6, log.changed_parameters


def test_links_tlogs_hold_both_directions_as_mavlogdump_reads_them(logged_flight):
    log_dir, instance, _, _, (wall_start, wall_end) = logged_flight
    api = next(log_dir.glob("*_api.tlog"))
    dump = VENV_BIN / "mavlogdump.py"
    out = run_tool(VENV_BIN / "python", dump, "--types", "COMMAND_LONG,COMMAND_ACK", api)
    print("\n".join(out.splitlines()[:4]))
    # The test's own commands (received by the link) and the vehicle's answers (sent).
    sent_by_test = out.count("COMMAND_LONG {")
    answers = out.count("COMMAND_ACK {")
    assert sent_by_test >= 3 and answers >= 3, (sent_by_test, answers)
    # The records' times are the Unix wall clock of the flight.
    rows = run_tool(VENV_BIN / "python", dump, "--types", "LOCAL_POSITION_NED", "--format",
                    "csv", api).splitlines()[1:]
    times = [float(r.split(",")[0]) for r in rows if r.strip()]
    assert len(times) > 50, len(times)
    assert wall_start - 1 <= min(times) and max(times) <= wall_end + 1, \
        (min(times), max(times), wall_start, wall_end)
    gcs = next(log_dir.glob("*_gcs.tlog"))
    hb = run_tool(VENV_BIN / "python", VENV_BIN / "mavlogdump.py", "--types", "HEARTBEAT", gcs)
    assert hb.count("HEARTBEAT") >= 2, hb[:500]


def test_plot_csvs_hold_exactly_what_pyulog_reads(logged_flight, quadsitl_bin, tmp_path):
    log_dir, *_ = logged_flight
    ulg = next(log_dir.glob("*.ulg"))
    out_dir = tmp_path / "plots"
    done = subprocess.run([str(quadsitl_bin), "plot", str(ulg), "--out", str(out_dir)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    print(done.stdout)
    for name in ("states", "trajectory_3d", "loop_rate", "loop_attitude", "loop_velocity",
                 "loop_position", "motors", "estimator_error"):
        png = out_dir / f"{name}.png"
        assert png.stat().st_size > 20_000, f"{png} is too small to be a plot"
        assert (out_dir / f"{name}.csv").exists()
    log = ULog(str(ulg))
    start_us = log.start_timestamp
    compared = 0
    for name in ("states", "loop_rate", "motors"):
        series: dict[str, list[tuple[float, float]]] = {}
        with open(out_dir / f"{name}.csv") as f:
            for row in csv.DictReader(f):
                series.setdefault(row["series"], []).append((float(row["t_s"]),
                                                             float(row["value"])))
        for key, samples in series.items():
            if "." not in key:
                continue  # a derived series
            topic, field = key.split(".", 1)
            d = log.get_dataset(topic).data
            want = [((t - start_us) * 1e-6, float(v)) for t, v in zip(d["timestamp"], d[field])
                    if math.isfinite(v)]
            assert len(samples) == len(want), f"{name}: {key}: {len(samples)} vs {len(want)}"
            for (t, v), (wt, wv) in zip(samples, want):
                assert abs(t - wt) < 1e-9 and v == wv, f"{name}: {key} at {wt}: {v} vs {wv}"
            compared += 1
    print(f"{compared} raw series compared sample for sample")
    assert compared >= 10, compared


def test_fly_in_process_writes_a_ulog_with_truth(quadsitl_bin, repo_root, tmp_path):
    log_dir = tmp_path / "logs"
    plan = repo_root / "missions" / "examples" / "square.plan"
    done = subprocess.run([str(quadsitl_bin), "fly", str(plan), "--in-process",
                           "--log", str(log_dir)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    (ulg,) = list(log_dir.glob("*.ulg"))
    assert NAME.match(ulg.name), ulg.name
    log = ULog(str(ulg))
    assert not log.dropouts
    lp = log.get_dataset("vehicle_local_position").data
    truth = log.get_dataset("vehicle_local_position_groundtruth").data
    # The square's corners are 40 m out: the log saw the flight, estimate and truth alike.
    assert max(lp["x"]) > 35 and max(truth["x"]) > 35
    items = log.get_dataset("navigator_mission_item").data
    # Each item with a position (the closing return has none).
    assert len(items["latitude"]) >= 4


def test_readme_log_lines_run_as_written(quadsitl_bin, repo_root, tmp_path):
    """The README's flight-log example (a `fly --log` line and a `plot` line), run by the
    shell in a scratch directory where `target/release/quadsitl` and `missions/` are this
    checkout's."""
    readme = (repo_root / "README.md").read_text()
    section = readme.split("## Flight logs", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line for line in section.splitlines() if line.strip()]
    assert [line.split()[1] for line in lines] == ["fly", "plot"], lines
    (tmp_path / "target" / "release").mkdir(parents=True)
    (tmp_path / "target" / "release" / "quadsitl").symlink_to(quadsitl_bin)
    (tmp_path / "missions").symlink_to(repo_root / "missions")
    for line in lines:
        done = subprocess.run(["bash", "-c", line], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0, f"{line}: {done.stderr}"
    (ulg,) = list((tmp_path / "logs").glob("*_i0.ulg"))
    assert NAME.match(ulg.name)
    assert len(list((tmp_path / "plots").glob("*.png"))) == 8
