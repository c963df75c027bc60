#!/usr/bin/env bash
# Regenerates the shipped task models in models/zoo/ from seeds, bit for bit on the same build:
#   1. graspctl gen-data (procedural objects, virtual camera, teacher labels, ODE shake tests;
#      the request path with the default hysteresis table band, --plane-weak-quantile 0.001);
#   2. a second, larger gen-data set for the GP only (same seed, 5 objects per class, in
#      DATA_DIR-gp): the shake-test label does not depend on the task, so every task's GP is fitted
#      on all its labelled grasps (--gp-csv). The task filters stay on the 3-per-class set: on the
#      42 held-out objects the 5-per-class filters lost 5.7 pp of top-1 satisfaction, while the
#      5-per-class GP scores AUC 0.895 against 0.837 (bench/README "The GP on more objects, shipped");
#   3. graspctl train for each task with data (fixed seed and created time), --group object_index:
#      the LMNN shrinkage and the GP inputs chosen by object-grouped cross-validation
#      (models/task/trainer.h step 5); two tasks at a time (each fit is single-threaded).
#      The ranker of step 5d stays linear on the GP's rows: a quadratic ranker on a third set of
#      70 objects x 64 grasps (--ranker-csv, --ranker-form select; this script at bc59d01) gave
#      worse answers on both held-out sets (bench/README "The quadratic ranker on 70 objects, served").
#      The KDE's kernels are at least 0.25 input units wide (--kde-input-floor 0.25,
#      models/metric/kde_ranker.h): without it 50-63 of each model's bandwidths sat at the global
#      floor and an unseen colour sank every grasp it touched (bench/README "The KDE's bandwidth floor").
# Each model directory gets the manifests of both sets: DATA_MANIFEST.json (filter, KDE) and
# GP_DATA_MANIFEST.json (GP); pass both to `graspctl eval --train-manifest`.
# Usage: scripts/make-models.sh [DATA_DIR]   (default /tmp/graspd-zoo-data; gen-data ~4.5 + ~7.5
#        min, training ~5 min on 2 cores)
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
rm -rf "$data" "$gp_data"
$G gen-data --out "$data" --seed "$seed" --objects 3 --views 2 --grasps 16 --trials 5
$G gen-data --out "$gp_data" --seed "$seed" --objects 5 --views 2 --grasps 16 --trials 5
train() {
  local task=$1
  rm -rf "models/zoo/$task"
  $G train --csv "$data/train/$task.csv" --label label --task "$task" --out models/zoo --version 1 \
    --seed "$seed" --splits 20 --created-time "$created" --group object_index --gp-csv "$gp_data/train/success.csv" \
    --kde-input-floor 0.25 --quiet > "$data/train-$task.log"
  cp "$data/manifest.json" "models/zoo/$task/1/DATA_MANIFEST.json"
  cp "$gp_data/manifest.json" "models/zoo/$task/1/GP_DATA_MANIFEST.json"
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
