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
# The quick profile of the bundled reference scenes (docs/profile.md): every technique and effect
# measured end to end, about two minutes; Release only (ASan would only slow it down).
if [ "$preset" = release ]; then
  XDG_CACHE_HOME="${XDG_CACHE_HOME:-$PWD/$build/cache}" "$build/pcvr" profile --quick \
    --out "$build/profile-quick"
  test -s "$build/profile-quick/report.md"
fi
