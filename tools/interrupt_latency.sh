#!/usr/bin/env bash
# How long each long command takes to stop after SIGINT, at planner sizes far
# above the defaults: starts it, waits until it is planning, sends SIGINT and
# prints the seconds from the signal to the exit and the exit code (130 means
# it stopped on the signal). docs/BENCHMARKS.md records the figures.
# Usage: tools/interrupt_latency.sh [SLGP] [SECONDS_BEFORE_SIGINT]
set -euo pipefail
cd "$(dirname "$0")/.."
slgp="${1:-build/app/slgp}"
wait_s="${2:-4}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
big=(--set samples=100000 --set horizon=50)
measure() {
  local name="$1"
  shift
  "$slgp" "$@" >"$tmp/out.txt" 2>&1 &
  local pid=$!
  sleep "$wait_s"
  if ! kill -0 "$pid" 2>/dev/null; then
    wait "$pid" || true
    echo "$name: finished within ${wait_s} s; nothing to interrupt"
    return
  fi
  local sent
  sent=$(date +%s.%N)
  kill -INT "$pid"
  local rc=0
  wait "$pid" || rc=$?
  local ended
  ended=$(date +%s.%N)
  printf '%-10s stopped %.3f s after SIGINT, exit %d: %s\n' "$name" "$(echo "$ended - $sent" | bc -l)" "$rc" \
    "$(grep -m1 -i 'interrupt' "$tmp/out.txt" || tail -n1 "$tmp/out.txt")"
}
"$slgp" collect --transitions 20000 --out "$tmp/data.bin" >/dev/null
measure plan plan "${big[@]}" --set iterations=20
measure evaluate evaluate --methods slgp --episodes 2 "${big[@]}"
measure calibrate calibrate --run assets/models --data "$tmp/data.bin" --out "$tmp/calib" --samples 200 "${big[@]}"
measure reproduce reproduce --quick --seeds 1 --out "$tmp/repro"
