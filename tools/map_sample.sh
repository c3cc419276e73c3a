#!/usr/bin/env bash
# Issue 30's measured sample: for each map file given, `slgp prepare` (its own
# models), then random-goal episodes (slgp and the privileged reference) and
# route episodes with held-out instructions (slgp_lang and reference_lang, one
# per route), each as JSON in OUT/NAME/eval/. Resumable: a finished step is
# skipped. tools/map_sample_table.py makes the table of docs/RESULTS.md.
# Usage: tools/map_sample.sh OUT MAP... (SLGP: the program, default build/app/slgp)
set -euo pipefail
out="${1:?usage: tools/map_sample.sh OUT MAP...}"
shift
slgp="${SLGP:-build/app/slgp}"
episodes="${EPISODES:-10}"
for map in "$@"; do
  name="$(basename "$map" .map)"
  run="$out/$name"
  seed_dir="$run/seed-0"
  echo "== $name: prepare"
  "$slgp" prepare --map "$map" --out "$run" --threads 2
  mkdir -p "$seed_dir/eval"
  if [[ ! -f "$seed_dir/eval/goals.json" ]]; then
    echo "== $name: random goals"
    "$slgp" evaluate --run "$seed_dir" --methods slgp,reference --episodes "$episodes" --seed 7 --threads 2 --json \
      > "$seed_dir/eval/goals.json.tmp" && mv "$seed_dir/eval/goals.json.tmp" "$seed_dir/eval/goals.json"
  fi
  if [[ ! -f "$seed_dir/eval/routes.json" ]]; then
    echo "== $name: route episodes"
    "$slgp" evaluate --run "$seed_dir" --methods slgp_lang,reference_lang --per-route 1 --seed 7 --threads 2 --json \
      > "$seed_dir/eval/routes.json.tmp" && mv "$seed_dir/eval/routes.json.tmp" "$seed_dir/eval/routes.json"
  fi
done
