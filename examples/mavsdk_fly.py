#!/usr/bin/env python3
"""Take off, hold, land with MAVSDK — against `cargo run --release` as against PX4 SITL.

    python3 examples/mavsdk_fly.py                     # udpin://0.0.0.0:14540
    python3 examples/mavsdk_fly.py --port 15020 --grpc 50100
"""

import argparse
import asyncio

from mavsdk import System


async def run(port: int, grpc: int, hold_s: float):
    drone = System(port=grpc)
    await drone.connect(system_address=f"udpin://0.0.0.0:{port}")

    print("waiting for the vehicle...")
    async for state in drone.core.connection_state():
        if state.is_connected:
            print("connected")
            break

    print("waiting for a global position estimate and home...")
    async for health in drone.telemetry.health():
        if health.is_global_position_ok and health.is_home_position_ok:
            print("position estimate ok")
            break

    print("arming")
    await drone.action.arm()
    print("taking off")
    await drone.action.takeoff()
    async for in_air in drone.telemetry.in_air():
        if in_air:
            break
    async for pos in drone.telemetry.position():
        if pos.relative_altitude_m > 2.0:
            print(f"airborne at {pos.relative_altitude_m:.1f} m")
            break

    await asyncio.sleep(hold_s)
    await drone.action.hold()
    print("landing")
    await drone.action.land()
    async for armed in drone.telemetry.armed():
        if not armed:
            print("landed and disarmed")
            break


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, default=14540, help="the autopilot's API port")
    ap.add_argument("--grpc", type=int, default=50051, help="mavsdk_server's gRPC port")
    ap.add_argument("--hold", type=float, default=5.0, help="seconds to hold at altitude")
    args = ap.parse_args()
    asyncio.run(run(args.port, args.grpc, args.hold))


if __name__ == "__main__":
    main()
