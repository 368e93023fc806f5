#!/usr/bin/env bash
# Sets up, builds and runs the demo: a headless replay of the bundled demo scene.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"
build/pcvr demo "$@"
