#!/usr/bin/env bash
# README command (2): install what is missing, build, run every test.
#   scripts/test.sh            release build in build/
#   scripts/test.sh asan       ASan+UBSan build in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
bash scripts/install-deps.sh
bash scripts/build.sh "$preset"
case "$preset" in
  release) dir=build ;;
  *) dir="build-$preset" ;;
esac
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
ctest --test-dir "$dir" --output-on-failure -j "${GRASPD_TEST_JOBS:-2}"
