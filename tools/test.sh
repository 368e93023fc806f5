#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite. With --asan: the same under AddressSanitizer + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
preset=release
build=build
[ "${1:-}" = "--asan" ] && preset=asan && build=build-asan
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
# ctest passes a suite with skipped tests; the suite fails here unless a skip is allowed (only the
# golden image's own test, while PCVR_UPDATE_GOLDEN rewrites it).
log="$build/ctest.log"
ctest --preset "$preset" -j "$(nproc)" | tee "$log"
allowed=""
[ -n "${PCVR_UPDATE_GOLDEN:-}" ] && allowed='^Golden\.'
ALLOWED="$allowed" tools/check_skips.sh "$log"
