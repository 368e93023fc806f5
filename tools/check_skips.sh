#!/usr/bin/env bash
# Fails when a ctest log (ctest's stdout) lists tests that did not run: a skipped GoogleTest case
# is "not run" to ctest, which does not fail on it. ALLOWED (an extended regex of test names) may
# let some skip: tools/test.sh allows Golden.* while PCVR_UPDATE_GOLDEN rewrites the golden image.
# Usage: tools/check_skips.sh CTEST_LOG
set -euo pipefail
log="$1"
allowed="${ALLOWED:-}"
[ -f "$log" ] || { echo "check_skips: no log $log" >&2; exit 2; }
notRun=$(sed -n '/The following tests did not run:/,/^[[:space:]]*$/p' "$log" |
  sed -n 's/^[[:space:]]*[0-9]* - \(.*\) (\([A-Za-z ]*\))[[:space:]]*$/\1 (\2)/p')
if [ -n "$allowed" ]; then
  notRun=$(printf '%s\n' "$notRun" | grep -Ev "$allowed" || true)
fi
if [ -n "$notRun" ]; then
  echo "check_skips: $(printf '%s\n' "$notRun" | wc -l) tests did not run (a skip fails the suite):" >&2
  printf '  %s\n' "$notRun" >&2
  exit 1
fi
echo "check_skips: every test ran"
