#!/usr/bin/env bash
# The whole test suite: the Rust workspace's own tests, then the process-level tests in
# tests/ (real processes on loopback UDP, real pymavlink/MAVSDK clients). CI runs this
# through .ci/run. Needs only the Rust toolchain and python3 (>= 3.11); works from any cwd.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

venv=.venv
requirements=tests/requirements.txt
stamp=$venv/.requirements.stamp

python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
    || { echo "tests/run.sh: python3 >= 3.11 is needed (tomllib)" >&2; exit 2; }

# (Re)install the pinned Python packages when the venv is missing or the pins are newer than
# the last install. Wheels only: nothing here may need a compiler.
if [[ ! -x $venv/bin/python || ! -f $stamp || $requirements -nt $stamp ]]; then
    if [[ ! -x $venv/bin/python ]]; then
        rm -rf "$venv"
        python3 -m venv "$venv"
    fi
    "$venv/bin/python" -m pip install --disable-pip-version-check --no-input --quiet \
        --only-binary=:all: -r "$requirements"
    touch "$stamp"
fi

# A Debian package the tests run, installed with apt-get when its command is missing (CI runs
# as root); elsewhere one line naming what to install.
need() {
    local command=$1 package=$2 why=$3
    command -v "$command" > /dev/null && return
    if command -v apt-get > /dev/null; then
        export DEBIAN_FRONTEND=noninteractive
        apt-get install -y -qq "$package" > /dev/null \
            || { apt-get update -qq && apt-get install -y -qq "$package" > /dev/null; }
    else
        echo "tests/run.sh: install $package (\`$command\` on the PATH): $why" >&2
        exit 2
    fi
}
need parallel parallel "the Monte Carlo shard test (tests/montecarlo_cli.rs) runs GNU parallel"
need chromium chromium "the 3-D view's tests (tests/test_view.py) run it headless"

cargo build --release
cargo test --workspace --release
# pytest's exit code stands: 5 (no test collected) fails the run like any other failure.
"$venv/bin/python" -m pytest tests -q
