"""tests/missions/fly_plan.py, pymavlink alone on the client side, flies each example plan in
missions/examples/ against a real `quadsitl sitl --speed max`: fence and rally points and
mission uploaded, every NAV item reached in order, landed and disarmed. The README's
"Script a mission with pymavlink" runs it as written, with the test instance's port."""

import sys
import time
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ["square", "survey", "figure_eight", "delivery", "fenced"]


@pytest.mark.parametrize("name", EXAMPLES)
def test_each_example_plan_flies_through_pymavlink_alone(start_sitl, launch, name):
    sitl = start_sitl()
    proc = launch([sys.executable, REPO_ROOT / "tests" / "missions" / "fly_plan.py",
                   REPO_ROOT / "missions" / "examples" / f"{name}.plan",
                   "--port", str(sitl.api_port), "--timeout", "60"], name=f"fly_plan-{name}")
    end = time.monotonic() + 90
    while proc.alive() and time.monotonic() < end:
        time.sleep(0.1)
    assert not proc.alive(), f"fly_plan.py {name} did not finish"
    out = proc.stdout_path.read_text()
    print(out)
    assert proc.popen.returncode == 0, out + proc.stderr()
    assert "items reached in order: True" in out and "landed and disarmed: True" in out, out
    assert out.rstrip().endswith("VERDICT PASS"), out
    if name == "fenced":
        assert "uploaded the fence" in out and "uploaded the rally points" in out, out
