#!/usr/bin/env bash
# Issue 5's evaluation of the shipped models (graspctl eval, client/eval_command.h), by hand:
#   1. a held-out data set: graspctl gen-data with seed 7 (the zoo's training data used 2026, so
#      every object instance is new; eval checks the instance seeds against DATA_MANIFEST.json and GP_DATA_MANIFEST.json),
#      each object turned by a seeded yaw (--random-yaw, since 2026-12-24: a robot's objects do not
#      all point one way; bench/README "True densities, turned objects, ...");
#   2. graspd on models/zoo at $GRASPD_EVAL_ADDR (default 127.0.0.1:50061);
#   3. graspctl eval -> bench/results/eval/{report.md, report.json, *.png}.
# Usage: scripts/run-eval.sh [--small | --reduced] [DATA_DIR] [OUT_DIR]
#   full  (default): 42 objects x 2 views (gen-data --objects 6, the set of
#                    bench/results/eval-heldout42), 100 k-NN splits, 10 GP splits, top 5, 10
#                    trials, orders kde, combined, combined-rank (the server default) and
#                    combined-rank+validated
#                    (ScoreGraspsRequest.validation of the top 5, 10 trials each), and the
#                    ceiling of any order (--pool-trials 5: every collision-free candidate
#                    shake-tested) (~85 min on 2 cores: the 100 k-NN splits take 48 of them)
#   --reduced:       21 objects x 2 views (--objects 3), 20 k-NN splits, 5 GP splits, 5 trials
#                    (~11 min; bench/results/eval/)
#   --small:         the CI configuration of tests/integration/eval_test.cc (~1 min)
# GRASPD_EVAL_OBJECTS=N generates N objects per class instead (a new DATA_DIR only). Reports made
# before 2026-12-22 (bench/results/eval-full) ran the full configuration on 3 objects per class:
# GRASPD_EVAL_OBJECTS=3 scripts/run-eval.sh /tmp/heldout7d OUT reproduces them.
# GRASPD_EVAL_BIN=DIR uses DIR/graspd and DIR/graspctl as they are (no build; default: build the
# release preset and use build/bin).
set -euo pipefail
cd "$(dirname "$0")/.."
small=0
reduced=0
if [ "${1:-}" = "--small" ]; then small=1; shift; fi
if [ "${1:-}" = "--reduced" ]; then reduced=1; shift; fi
objects=6
suffix=42
if [ $small = 1 ]; then suffix=-small; elif [ $reduced = 1 ]; then objects=3; suffix=21; fi
objects="${GRASPD_EVAL_OBJECTS:-$objects}"
data="${1:-${TMPDIR:-/tmp}/graspd-eval-data$suffix$([ $small = 1 ] || echo -yaw)}"
out="${2:-bench/results/eval$([ $small = 1 ] && echo -small)}"
addr="${GRASPD_EVAL_ADDR:-127.0.0.1:50061}"
bin="${GRASPD_EVAL_BIN:-}"
if [ -z "$bin" ]; then
  bash scripts/build.sh release graspd graspctl
  bin=./build/bin
fi
G="$bin/graspctl"
if [ ! -f "$data/manifest.json" ]; then
  if [ $small = 1 ]; then
    $G gen-data --out "$data" --seed 99 --classes mug,glass,knife,bottle --objects 1 --views 1 --grasps 8 --trials 2 \
      --candidates 200 --quiet
  else
    $G gen-data --out "$data" --seed 7 --objects $objects --views 2 --grasps 16 --trials 5 --random-yaw --quiet
  fi
fi
log="$(mktemp "${TMPDIR:-/tmp}/graspd-eval.XXXXXX.log")"
"$bin/graspd" --listen "$addr" --models models/zoo >"$log" 2>&1 &
pid=$!
trap 'kill -TERM $pid 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  if $G --target "$addr" health >/dev/null 2>&1; then break; fi
  if ! kill -0 "$pid" 2>/dev/null; then echo "graspd exited; log:"; cat "$log"; exit 1; fi
  sleep 0.1
done
if [ $small = 1 ]; then
  args=(--tasks handover,lift_up --top 2 --trials 2 --knn-splits 3 --gp-splits 2 --max-clouds 2 --seed 5
        --pool-trials 2)
elif [ $reduced = 1 ]; then
  args=(--top 5 --trials 5 --knn-splits 20 --gp-splits 5 --seed 1 --real-cloud tests/data/krylon.pcd
        --orders kde,combined,combined-rank,combined-rank+validated)
else
  args=(--top 5 --trials 10 --knn-splits 100 --gp-splits 10 --seed 1 --real-cloud tests/data/krylon.pcd
        --orders kde,combined,combined-rank,combined-rank+validated --pool-trials 5)
fi
$G --target "$addr" --timeout-ms 600000 eval --data "$data" --out "$out" \
  --train-manifest models/zoo/pouring/1/DATA_MANIFEST.json --train-manifest models/zoo/pouring/1/GP_DATA_MANIFEST.json \
  --models models/zoo --real-cloud tests/data/table_mug.pcd "${args[@]}"
echo "report: $out/report.md"
