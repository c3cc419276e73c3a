#!/usr/bin/env bash
# Every command on many generated maps at the quick sizes (issue 30: no
# internal error, exit 2, on any valid map): for each map of
# `slgp maps generate --seed SEED --count N`, check-map, env, a quick prepare,
# plan, random goals, route episodes, match and the explorer. Prints one line a
# map and exits 1 when any command ended in exit 2.
# Usage: tools/map_sweep.sh SEED N OUT (SLGP: the program, default build/app/slgp)
set -uo pipefail
seed="${1:?usage: tools/map_sweep.sh SEED N OUT}" count="${2:?}" out="${3:?}"
slgp="${SLGP:-build/app/slgp}"
"$slgp" maps generate --seed "$seed" --count "$count" --out "$out/maps" >/dev/null || exit 1
internal=0
for map in "$out"/maps/*.map; do
  name="$(basename "$map" .map)"
  run="$out/runs/$name/seed-0"
  codes=()
  for args in "env check-map $map" "env --map $map" "prepare --quick --threads 2 --map $map --out $out/runs/$name" \
              "plan --run $run --uncalibrated --set iterations=1" \
              "evaluate --run $run --uncalibrated --methods slgp,reference --episodes 1 --max-steps 30" \
              "evaluate --run $run --uncalibrated --methods slgp_lang --per-route 1 --max-steps 5" \
              "match --run $run --map $map red" "explore --run $run --uncalibrated --script /dev/null"; do
    # shellcheck disable=SC2086
    "$slgp" $args >"$out/last.log" 2>&1
    code=$?
    codes+=("$code")
    if [[ $code == 2 ]]; then internal=1; echo "INTERNAL ERROR: slgp $args"; tail -3 "$out/last.log"; fi
  done
  echo "$name: exit codes ${codes[*]}"
done
exit "$internal"
