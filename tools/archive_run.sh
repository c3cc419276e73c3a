#!/usr/bin/env bash
# Keeps what a reproduction run folder's report is made of, without its data or models.
#   tools/archive_run.sh RUN DEST [SEED...]
# copies every JSON file, each seed's map.map and the run's report.md from RUN
# (runs/NAME, layout in SPEC §8) into DEST, for the given seeds (default: every
# seed-S folder). `slgp report DEST` then rebuilds the report and its figures
# from the copy: run folders are git-ignored and do not outlive the machine,
# the copy can be committed under docs/results/. Datasets, checkpoints and
# training state are left out, and so are the executed paths in
# eval/routes.json of every method but slgp_lang (the only ones a figure
# draws): a seed is ~1.5 MB of JSON against ~50 MB in all.
set -euo pipefail

if (($# < 2)); then
  echo "usage: tools/archive_run.sh RUN DEST [SEED...]" >&2
  exit 2
fi
run="$1"
dest="$2"
shift 2
if [[ ! -d "$run" ]]; then
  echo "archive_run: $run is not a folder; give a run folder such as runs/repro" >&2
  exit 1
fi

seeds=()
if (($#)); then
  for s in "$@"; do seeds+=("seed-$s"); done
else
  for d in "$run"/seed-*/; do [[ -d "$d" ]] && seeds+=("$(basename "$d")"); done
fi
if ((${#seeds[@]} == 0)); then
  echo "archive_run: $run holds no seed-S folder" >&2
  exit 1
fi

for s in "${seeds[@]}"; do
  if [[ ! -f "$run/$s/profile.json" ]]; then
    echo "archive_run: $run/$s has no profile.json; is it a seed folder of slgp reproduce?" >&2
    exit 1
  fi
  # Only result files: every JSON and the seed's map. Training state
  # (*_training.ckpt), datasets and checkpoints stay behind.
  (cd "$run/$s" && find . -type f \( -name '*.json' -o -name 'map.map' \) -print0) |
    while IFS= read -r -d '' f; do
      mkdir -p "$dest/$s/$(dirname "$f")"
      cp "$run/$s/$f" "$dest/$s/$f"
    done
  routes="$dest/$s/eval/routes.json"
  if [[ -f "$routes" ]]; then
    python3 - "$routes" <<'PY'
import json, sys
path = sys.argv[1]
with open(path) as f:
    routes = json.load(f)
for method in routes.get("methods", []):
    if method.get("method") != "slgp_lang":
        for result in method.get("results", []):
            result.pop("path", None)
with open(path + ".tmp", "w") as f:
    json.dump(routes, f, indent=2)
PY
    mv "$routes.tmp" "$routes"
  fi
  echo "archive_run: $run/$s -> $dest/$s ($(du -sh "$dest/$s" | cut -f1))"
done
if [[ -f "$run/report.md" ]]; then cp "$run/report.md" "$dest/report.md"; fi
