#!/usr/bin/env bash
# Regenerates the shipped task models in models/zoo/ from seeds, bit for bit on the same build:
#   1. graspctl gen-data (procedural objects, virtual camera, teacher labels, ODE shake tests;
#      the request path with the default hysteresis table band, --plane-weak-quantile 0.001);
#   2. a second, larger gen-data set for the GP only (same seed, 5 objects per class, in
#      DATA_DIR-gp): the shake-test label does not depend on the task, so every task's GP is fitted
#      on all its labelled grasps (--gp-csv). The task filters stay on the 3-per-class set: on the
#      42 held-out objects the 5-per-class filters lost 5.7 pp of top-1 satisfaction, while the
#      5-per-class GP scores AUC 0.895 against 0.837 (bench/README "The GP on more objects, shipped");
#   3. a third set for the within-object success ranker only (same seed, 10 objects per class and
#      64 labelled grasps per view, in DATA_DIR-rank, --ranker-csv): a ranker learns from pairs
#      within one object and gains from more objects, while the GP caps its rows at 1,000
#      (bench/README "Next: a quadratic within-object ranker");
#   4. graspctl train for each task with data (fixed seed and created time), --group object_index:
#      the LMNN shrinkage, the GP inputs and (--ranker-form select) the ranker's form and L2
#      chosen by object-grouped cross-validation (models/task/trainer.h step 5); two tasks at a
#      time (each fit is single-threaded).
# Each model directory gets the manifests of the three sets: DATA_MANIFEST.json (filter, KDE),
# GP_DATA_MANIFEST.json (GP) and RANKER_DATA_MANIFEST.json (ranker); pass all three to
# `graspctl eval --train-manifest`.
# Usage: scripts/make-models.sh [DATA_DIR]   (default /tmp/graspd-zoo-data; gen-data ~1.5 + ~2.5
#        + ~8.5 min, training ~10 min on 2 cores)
# GRASPD_ZOO_BIN=DIR uses DIR/graspctl as it is (no build; default: build the release preset
# and use build/bin). The build compiles the working tree, uncommitted edits included: for
# models that match a commit, build that commit and pass its bin/ here.
set -euo pipefail
cd "$(dirname "$0")/.."
data="${1:-${TMPDIR:-/tmp}/graspd-zoo-data}"
seed=2026
created="2026-12-15T00:00:00Z"
bin="${GRASPD_ZOO_BIN:-}"
if [ -z "$bin" ]; then
  bash scripts/build.sh release graspctl
  bin=./build/bin
fi
G="$bin/graspctl"
gp_data="$data-gp"
rank_data="$data-rank"
rm -rf "$data" "$gp_data" "$rank_data"
$G gen-data --out "$data" --seed "$seed" --objects 3 --views 2 --grasps 16 --trials 5
$G gen-data --out "$gp_data" --seed "$seed" --objects 5 --views 2 --grasps 16 --trials 5
$G gen-data --out "$rank_data" --seed "$seed" --objects 10 --views 2 --grasps 64 --trials 5
train() {
  local task=$1
  rm -rf "models/zoo/$task"
  $G train --csv "$data/train/$task.csv" --label label --task "$task" --out models/zoo --version 1 \
    --seed "$seed" --splits 20 --created-time "$created" --group object_index --gp-csv "$gp_data/train/success.csv" \
    --ranker-csv "$rank_data/train/success.csv" --ranker-form select --quiet > "$data/train-$task.log"
  cp "$data/manifest.json" "models/zoo/$task/1/DATA_MANIFEST.json"
  cp "$gp_data/manifest.json" "models/zoo/$task/1/GP_DATA_MANIFEST.json"
  cp "$rank_data/manifest.json" "models/zoo/$task/1/RANKER_DATA_MANIFEST.json"
}
# The biggest two first; every train is independent of the others (same files either way).
train handover & p1=$!
train lift_up & p2=$!
wait $p1; train pouring & p1=$!
wait $p2; train tool_use & p2=$!
wait $p1; train cap & p1=$!
wait $p2; wait $p1
cat "$data"/train-*.log
echo "models in models/zoo/: $(ls models/zoo | tr '\n' ' ')"
