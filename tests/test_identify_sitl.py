"""Parameter identification over MAVLink: the README's `quadsitl sitl --excite` line (section
"Parameter identification"), flown from the hover a pymavlink ground station commands. The
SITL runs in a scratch directory on the dispersed plant (`examples/identify/
quad-x-dispersed.toml`: kT +15 %, Izz −20 %, τ_m +40 %, both drag terms +30 %) with the
autopilot on the nominal quad-x; the ground station arms, takes off and holds through the
whole manoeuvre, the SITL is stopped as a user stops it (the autopilot closes its ULog), and
`quadsitl identify --json` on the log directory must put every fitted value within 5 % of the
plant's truth, compared as `tests/identify.rs` compares them.
"""

import json
import math
import shlex
import subprocess
import tomllib

from pymavlink import mavutil

from gcs_client import Gcs, mavlink

# Instance 75: ports no other test asks for (API 15075, HIL 4635).
INSTANCE = 75
SECTION = "## The control engineer's workbench: parameter identification"
DISPERSED = "examples/identify/quad-x-dispersed.toml"
# The manoeuvre's timing where the line leaves it (the defaults of `--excite-after` and
# `--excite-for`, and the quiet between axes: src/excite_args.rs), simulated seconds counted
# from lift-off.
EXCITE_AFTER_S = 15.0
DEFAULT_EXCITE_FOR_S = 15.0
GAP_S = 2.0
# Hover held on after the last axis ends: the lift-off instant is known only to the stream's
# period, and the last axis's response dies out.
AFTER_END_S = 2.0
# `identify` fits only the frames above this height (src/identify_cmd.rs, AIRBORNE_HEIGHT_M).
AIRBORNE_HEIGHT_M = 1.5
# Standard gravity, m/s² (the airframe crate's).
G = 9.80665
TOLERANCE = 0.05
ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND


def readme_sitl_line(repo_root) -> list[str]:
    """The README's `quadsitl sitl … --excite …` line of the identification section, as
    words."""
    section = (repo_root / "README.md").read_text().split(SECTION, 1)[1].split("\n## ", 1)[0]
    lines = [line.strip() for line in section.splitlines()
             if line.strip().startswith("quadsitl sitl") and "--excite" in line]
    assert len(lines) == 1, lines
    return shlex.split(lines[0])


def flag(words: list[str], name: str) -> str:
    return words[words.index(name) + 1]


def airframe_toml(path) -> dict:
    with open(path, "rb") as f:
        return tomllib.load(f)


def truths(plant: dict, density_ratio: float) -> dict[str, float]:
    """What `identify` fits, on the plant's airframe file (`tests/identify.rs`'s list). The
    horizontal drag is the linear drag plus the rotor drag at the hover speeds at the
    flight's density (`Airframe::hover_horizontal_drag_n_per_mps`)."""
    body, rotor = plant["body"], plant["rotor"]
    n = len(plant["rotors"])
    hover_omega = (body["mass_kg"] * G / (n * rotor["kt_n_per_radps2"] * density_ratio)) ** 0.5
    rotor_drag = rotor["rotor_drag_ns_per_m_rad"] * n * hover_omega \
        if plant.get("effects", {}).get("rotor_drag", True) else 0.0
    return {
        "kt_n_per_radps2": rotor["kt_n_per_radps2"],
        "kq_nm_per_radps2": rotor["kq_nm_per_radps2"],
        "ixx_kgm2": body["ixx_kgm2"],
        "iyy_kgm2": body["iyy_kgm2"],
        "izz_kgm2": body["izz_kgm2"],
        "horizontal_drag_n_per_mps": body["linear_drag_n_per_mps"] + rotor_drag,
        "tau_motor_s": rotor["tau_motor_s"],
    }


def test_readme_sitl_excite_line_flown_over_mavlink_fits_within_5_percent(
        start_sitl, quadsitl_bin, repo_root, tmp_path):
    words = readme_sitl_line(repo_root)
    assert flag(words, "--plant-airframe") == DISPERSED, words
    assert "--sensors" not in words, f"{words}: default sensors"
    for own in ("--excite-after", "--instance", "--params"):
        assert own not in words, f"{words}: {own} is this test's"
    axes = flag(words, "--axis").split(",")
    log_dir = tmp_path / flag(words, "--log")
    # The line as written from a scratch directory holding the example airframe; start_sitl
    # gives the instance, the speed (taken out of the line) and a parameter file in tmp.
    speed = flag(words, "--speed")
    i = words.index("--speed")
    flags = words[2:i] + words[i + 2:]
    (tmp_path / "examples").symlink_to(repo_root / "examples")
    sitl = start_sitl(*flags, speed=speed, instance=INSTANCE, cwd=tmp_path)
    excite_for_s = float(flag(words, "--excite-for")) if "--excite-for" in words \
        else DEFAULT_EXCITE_FOR_S
    excite_end_s = EXCITE_AFTER_S + len(axes) * excite_for_s + (len(axes) - 1) * GAP_S

    gcs = Gcs(sitl.api_port, sitl.system_id)
    try:
        gcs.connect()
        gcs.quiet()
        gcs.wait_heartbeat()
        gcs.take_off_and_hold()
        # Lift-off (the excitation's clock starts when the land detector lets go): between
        # the last landed state on the ground and the first off it, each timed by the newest
        # time_boot_ms received before it.
        states = [s for s in gcs.log if s.msg.get_type() == "EXTENDED_SYS_STATE"]
        k = next((k for k, s in enumerate(states) if s.msg.landed_state != ON_GROUND), None)
        assert k, f"no EXTENDED_SYS_STATE from the ground into the air; {gcs.recent_texts()}"
        grounded, lifted = states[k - 1], states[k]
        assert grounded.msg.landed_state == ON_GROUND and lifted.sim_ms is not None, \
            (grounded.msg, lifted.msg)
        begin_ms = lifted.sim_ms + EXCITE_AFTER_S * 1e3
        until_ms = lifted.sim_ms + (excite_end_s + AFTER_END_S) * 1e3
        print(f"lift-off between {(grounded.sim_ms or 0) / 1e3:.2f} and "
              f"{lifted.sim_ms / 1e3:.2f} s simulated; the manoeuvre {begin_ms / 1e3:.2f} to "
              f"{until_ms / 1e3 - AFTER_END_S:.2f} s")
        # At --speed max the manoeuvre may be over before the hold is confirmed (heartbeats
        # come at 1 Hz wall): wait on simulated time, then judge what was received.
        gcs.wait(lambda m: gcs.sim_ms >= until_ms,
                 f"simulated time {until_ms / 1e3:.1f} s", wall_s=50.0)
    finally:
        gcs.close()
    window = [s for s in gcs.log if s.n > lifted.n and begin_ms <= s.sim_ms <= until_ms]
    # Held through the manoeuvre: in the air above the height identify fits from, armed, in
    # AUTO.LOITER.
    heights = [s.msg.relative_alt * 1e-3 for s in window
               if s.msg.get_type() == "GLOBAL_POSITION_INT"]
    landed = {s.msg.landed_state for s in window if s.msg.get_type() == "EXTENDED_SYS_STATE"}
    modes = {(mavutil.mode_string_v10(s.msg),
              bool(s.msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED))
             for s in window if s.msg.get_type() == "HEARTBEAT"}
    print(f"in the manoeuvre: {len(heights)} positions, {min(heights, default=0):.2f} to "
          f"{max(heights, default=0):.2f} m above home; landed states {landed}; heartbeats "
          f"{modes}; STATUSTEXT {gcs.recent_texts(6)}")
    # GLOBAL_POSITION_INT at the 10 Hz (simulated) Gcs.quiet asks for: one a second at least.
    assert len(heights) >= excite_end_s - EXCITE_AFTER_S, f"{len(heights)} positions"
    assert min(heights) > AIRBORNE_HEIGHT_M, f"down to {min(heights):.2f} m in the hold"
    assert landed == {mavlink.MAV_LANDED_STATE_IN_AIR}, landed
    assert modes <= {("LOITER", True)}, modes
    # As a user stops it: SIGTERM to the launcher, which stops both children; the autopilot
    # closes its ULog.
    assert sitl.proc.stop() == 0, sitl.proc.stderr()[-2000:]
    (ulg,) = list(log_dir.glob("*.ulg"))

    done = subprocess.run([str(quadsitl_bin), "identify", str(log_dir), "--json"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, f"identify {ulg.name}: {done.stderr}"
    identified = json.loads(done.stdout)["identified"]

    plant = airframe_toml(tmp_path / DISPERSED)
    nominal = airframe_toml(repo_root / "airframe" / "airframes" / "quad-x.toml")
    # The file is the dispersion the README says it is.
    for section, key, ratio in (("rotor", "kt_n_per_radps2", 1.15), ("body", "izz_kgm2", 0.8),
                                ("rotor", "tau_motor_s", 1.4),
                                ("body", "linear_drag_n_per_mps", 1.3),
                                ("rotor", "rotor_drag_ns_per_m_rad", 1.3)):
        assert abs(plant[section][key] / nominal[section][key] - ratio) < 1e-9, key
    errors = {}
    for name, truth in truths(plant, identified["density_ratio"]).items():
        # A value JSON could not carry (NaN, infinity) comes as null: NaN here, which fails.
        value, ci = (math.nan if identified[name][k] is None else identified[name][k]
                     for k in ("value", "ci95"))
        errors[name] = value / truth - 1.0
        print(f"{name:<26} fitted {value:.5e} ± {ci:.1e}, truth {truth:.5e}: "
              f"{100 * errors[name]:+.2f} %")
        assert math.isfinite(ci) and ci > 0, f"{name}: interval {ci}"
    worst = max(errors, key=lambda name: abs(errors[name]))
    print(f"worst {worst} {100 * errors[worst]:+.2f} %")
    off = {name: f"{100 * e:+.2f} %" for name, e in errors.items() if not abs(e) < TOLERANCE}
    assert not off, f"not within {100 * TOLERANCE:.0f} % of the plant's truth: {off}"
