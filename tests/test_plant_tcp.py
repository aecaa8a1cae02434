"""`quadsitl plant --tcp`: the plant as a TCP server on 4560+I (what PX4 SITL connects to),
driven in lockstep by pymavlink's own TCP client."""

import os

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

FRAME_US = 4000


def test_tcp_server_runs_lockstep_with_a_pymavlink_client(start_plant):
    plant = start_plant("--tcp")
    conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{plant.port}", source_system=1,
                                      source_component=1, dialect="common")
    try:
        conn.mav.heartbeat_send(2, 12, 0, 0, 0)
        times = []
        while len(times) < 500:
            msg = conn.recv_match(type="HIL_SENSOR", blocking=True, timeout=5)
            assert msg is not None, "the TCP plant stopped sending frames"
            if times and msg.time_usec == times[-1]:
                continue  # a resend of a frame already answered
            times.append(msg.time_usec)
            conn.mav.hil_actuator_controls_send(msg.time_usec, [0.0] * 16, 0, 1)
        steps = {b - a for a, b in zip(times, times[1:])}
        print(f"tcp: {len(times)} frames, steps {steps}, last t {times[-1] / 1e6:.3f} s")
        assert steps == {FRAME_US}
        assert plant.proc.alive()
    finally:
        conn.close()
