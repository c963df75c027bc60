#!/usr/bin/env bash
# Configure (once) and build a preset: scripts/build.sh [release|asan|tsan|bench] [targets...]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"; shift || true
case "$preset" in
  release) dir=build ;;
  *) dir="build-$preset" ;;
esac
jobs="${GRASPD_JOBS:-$(nproc)}"
if [ ! -f "$dir/CMakeCache.txt" ]; then
  cmake --preset "$preset" -G Ninja
fi
if [ $# -gt 0 ]; then
  cmake --build "$dir" -j "$jobs" --target "$@"
else
  cmake --build "$dir" -j "$jobs"
fi
