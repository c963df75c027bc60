#!/usr/bin/env bash
# README command (1): install what is missing, build, start graspd on the shipped models at
# 127.0.0.1:50051 and print a sample answer for a bundled cloud. graspd keeps running in the
# background afterwards (its PID and log are printed); pass --stop to stop it after the answer.
set -euo pipefail
cd "$(dirname "$0")/.."
addr="${GRASPD_ADDR:-127.0.0.1:50051}"
bash scripts/install-deps.sh
bash scripts/build.sh release graspd graspctl
log="${TMPDIR:-/tmp}/graspd-demo.log"
if pgrep -f "build/bin/graspd --listen $addr" >/dev/null 2>&1; then
  echo "stopping the previous demo graspd on $addr"
  pkill -TERM -f "build/bin/graspd --listen $addr" || true
  sleep 1
fi
./build/bin/graspd --listen "$addr" --models models/zoo >"$log" 2>&1 &
pid=$!
for _ in $(seq 1 100); do
  if ./build/bin/graspctl --target "$addr" health >/dev/null 2>&1; then break; fi
  if ! kill -0 "$pid" 2>/dev/null; then echo "graspd exited; log:"; cat "$log"; exit 1; fi
  sleep 0.1
done
echo "== graspd (pid $pid) serving on $addr; log: $log"
echo "== graspctl tasks"
./build/bin/graspctl --target "$addr" tasks
# A task-aware answer when the shipped models are loaded: handover on the bundled mug-on-a-table
# cloud (else the first serving task; else task-agnostic). Not pouring: since the zoo was
# retrained on the hysteresis table band (2026-12-22) its filter accepts grasps on this real mug
# again, but only 4 of 500 at seed 1, each at the threshold vote 0.60.
names="$(./build/bin/graspctl --target "$addr" tasks --names 2>/dev/null || true)"
task=""
if echo "$names" | grep -qx handover; then task=handover; else task="$(echo "$names" | head -n1)"; fi
echo "== graspctl score --cloud tests/data/table_mug.pcd --remove-plane --top 5 --seed 1 ${task:+--task $task}"
./build/bin/graspctl --target "$addr" score ${task:+--task "$task"} --cloud tests/data/table_mug.pcd --remove-plane \
  --top 5 --seed 1
if [ "${1:-}" = "--stop" ]; then
  kill -TERM "$pid"; wait "$pid"; echo "== graspd stopped (exit $?)"
else
  echo "== graspd still running: stop it with 'kill $pid'"
fi
