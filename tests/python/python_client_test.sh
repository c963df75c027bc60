#!/usr/bin/env bash
# The README's Python client against a real graspd process on 127.0.0.1 (port 0).
# usage: python_client_test.sh GRASPD_BINARY SOURCE_DIR
set -euo pipefail
graspd="$1"; src="$2"
work="$(mktemp -d)"; trap 'kill "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/zoo"
"$graspd" --listen 127.0.0.1:0 --models "$work/zoo" >"$work/log" 2>&1 &
pid=$!
port=""
for _ in $(seq 1 100); do
  port="$(grep -oE 'listening on 127\.0\.0\.1:[0-9]+' "$work/log" | head -n1 | sed 's/.*://')" || true
  [ -n "$port" ] && break
  sleep 0.1
done
[ -n "$port" ] || { echo "graspd did not report a port"; cat "$work/log"; exit 1; }
out="$(GRASPD_PY_GEN="$work/gen" /usr/bin/python3 "$src/client/python/score_cloud.py" \
        --target "127.0.0.1:$port" --cloud "$src/tests/data/krylon.pcd" --top 3)"
echo "$out"
echo "$out" | grep -q "^frame camera, gripper parallel_jaw_85, 3 grasps$"
[ "$(echo "$out" | grep -c '^id ')" -eq 3 ]
# a bad request gets a clear status, not a crash: a cloud file with no points
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n' > "$work/empty.pcd"
if GRASPD_PY_GEN="$work/gen" /usr/bin/python3 "$src/client/python/score_cloud.py" --target "127.0.0.1:$port" \
     --cloud "$work/empty.pcd" 2>"$work/err"; then echo "empty cloud accepted"; exit 1; fi
grep -q "INVALID_ARGUMENT" "$work/err"
kill -TERM "$pid"; wait "$pid"; rc=$?
[ "$rc" -eq 0 ] || { echo "graspd exited $rc on SIGTERM"; exit 1; }
echo "python client test passed"
