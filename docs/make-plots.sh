#!/usr/bin/env bash
# Rebuilds the README's plots (docs/plots/*.png) from a real flight: the square example flown
# in process with default sensors and a 3 m/s wind with light gusts, its ULog plotted.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release -q
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
target/release/quadsitl fly missions/examples/square.plan --in-process --wind 3,0,0 --gusts light --log "$logs" > /dev/null
target/release/quadsitl plot "$logs"/*.ulg --out "$logs/plots"
mkdir -p docs/plots
for p in states trajectory_3d loop_attitude loop_velocity motors estimator_error; do
    cp "$logs/plots/$p.png" docs/plots/
done
# The roll rate loop's Bode plot, as `analyze margins --out` draws it.
target/release/quadsitl analyze margins --out "$logs/bode" > /dev/null
cp "$logs/bode/bode-rate-roll.png" docs/plots/
