#!/usr/bin/env bash
# Rebuilds the README's picture of the 3-D view (docs/view.png): the browser test that
# replays the square example's ULog in headless Chromium saves its screenshot at the jump to
# the AUTO.RTL event here (tests/test_view.py).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release -q
QUADSITL_VIEW_SCREENSHOT="$PWD/docs/view.png" .venv/bin/python -m pytest tests/test_view.py -q \
    -k test_replay_plays_to_the_last_frame_and_jumps_to_events
