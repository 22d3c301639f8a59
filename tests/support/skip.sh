# shellcheck shell=bash
# How a test script that cannot run says so (sourced by the script tests: fuzz, vm, container).
#   kart_skip NAME REASON...
# prints "SKIP: REASON" and exits 77, ctest's skip code for these tests (SKIP_RETURN_CODE 77), so the run shows the
# test as not run rather than passed. Under CI (CI=true) a skip is a failure (exit 1) unless NAME is listed in
# tests/allowed-skips.txt with its reason.
kart_skip() {
  local name=$1
  shift
  echo "SKIP: $*"
  if [ "${CI:-}" = "true" ]; then
    local list
    list="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/allowed-skips.txt"
    if [ -r "$list" ] && grep -Eq "^${name}:" "$list"; then
      echo "      (allowed under CI by $list: $(grep -E "^${name}:" "$list" | head -n 1 | cut -d: -f2- | sed 's/^ *//'))"
    else
      echo "FAIL: under CI a skip is a failure unless '$name' is listed in $list with its reason"
      exit 1
    fi
  fi
  exit 77
}
