#!/usr/bin/env bash
# Issue 31's measured table: the bundled general models (assets/models/general)
# beside per-map models, on the same episodes.
#   tools/general_sample.sh OUT bundled            the three bundled maps, their own models and the general ones
#   tools/general_sample.sh OUT sample RUNS MAP... maps with `slgp prepare` runs in RUNS/NAME/seed-0 (issue 30's
#                                                  sample): the general models with the run's own aligner
#   tools/general_sample.sh OUT new MAP...         maps with no models at all: the general models and an aligner
#                                                  trained on the map's first use
# Random goals (slgp, EPISODES, seed 7) and route episodes with held-out
# instructions (slgp_lang, PER_ROUTE a route, seed 7); JSON in OUT/NAME/.
# Resumable: a finished file is skipped. tools/general_sample_table.py makes the table.
set -euo pipefail
out="${1:?usage: tools/general_sample.sh OUT bundled|sample|new ...}"
mode="${2:?bundled, sample or new}"
shift 2
slgp="${SLGP:-build/app/slgp}"
episodes="${EPISODES:-20}"
per_route="${PER_ROUTE:-2}"
export SLGP_CACHE="${SLGP_CACHE:-$out/cache}"

run() {  # run FILE ARGS...: slgp evaluate ARGS --json into FILE unless it exists
  local file="$1"
  shift
  [[ -f "$file" ]] && return 0
  echo "== $file"
  "$slgp" evaluate "$@" --seed 7 --threads 2 --json > "$file.tmp" && mv "$file.tmp" "$file"
}

both() {  # both NAME MAP LANG_ARGS...: goals and routes for the general models (and the map's own where given)
  local name="$1" map="$2"
  shift 2
  mkdir -p "$out/$name"
  run "$out/$name/general-goals.json" --map "$map" --models general --methods slgp --episodes "$episodes"
  run "$out/$name/general-routes.json" --map "$map" --models general --methods slgp_lang --per-route "$per_route" "$@"
}

case "$mode" in
  bundled)
    for name in colordoor three-walls four-doors; do
      map="assets/maps/$name.map"
      mkdir -p "$out/$name"
      run "$out/$name/own-goals.json" --map "$map" --models map --methods slgp --episodes "$episodes"
      run "$out/$name/own-routes.json" --map "$map" --models map --methods slgp_lang --per-route "$per_route"
      both "$name" "$map"  # the map's bundled aligner either way
    done
    ;;
  sample)
    runs="${1:?sample RUNS MAP...}"
    shift
    for map in "$@"; do
      name="$(basename "$map" .map)"
      seed_dir="$runs/$name/seed-0"
      mkdir -p "$out/$name"
      run "$out/$name/own-goals.json" --run "$seed_dir" --methods slgp --episodes "$episodes"
      run "$out/$name/own-routes.json" --run "$seed_dir" --methods slgp_lang --per-route "$per_route"
      both "$name" "$map" --lang "$seed_dir/lang"
    done
    ;;
  new)
    for map in "$@"; do
      both "$(basename "$map" .map)" "$map"
    done
    ;;
  *) echo "unknown mode $mode" >&2; exit 1 ;;
esac
