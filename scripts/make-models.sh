#!/usr/bin/env bash
# Regenerates the shipped task models in models/zoo/ from seeds, bit for bit on the same build:
#   1. graspctl gen-data (procedural objects, virtual camera, teacher labels, ODE shake tests);
#   2. graspctl train for each task with data (fixed seed and created time).
# Usage: scripts/make-models.sh [DATA_DIR]   (default /tmp/graspd-zoo-data; ~5-10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
data="${1:-${TMPDIR:-/tmp}/graspd-zoo-data}"
seed=2026
created="2026-12-15T00:00:00Z"
bash scripts/build.sh release graspctl
G=./build/bin/graspctl
rm -rf "$data"
$G gen-data --out "$data" --seed "$seed" --objects 3 --views 2 --grasps 16 --trials 5
for task in pouring handover tool_use lift_up cap; do
  rm -rf "models/zoo/$task"
  $G train --csv "$data/train/$task.csv" --label label --task "$task" --out models/zoo --version 1 \
    --seed "$seed" --splits 20 --created-time "$created" --quiet
  cp "$data/manifest.json" "models/zoo/$task/1/DATA_MANIFEST.json"
done
echo "models in models/zoo/: $(ls models/zoo | tr '\n' ' ')"
