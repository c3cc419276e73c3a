#!/usr/bin/env bash
# Bundles the models `slgp prepare` made for a map into assets/models/maps/NAME/
# (docs/MAPS.md): wm/, clf/, calib/ and lang/ without the training states, and
# the MANIFEST.json naming the map. Usage: tools/bundle_models.sh RUN/seed-S
set -euo pipefail
src="${1:?usage: tools/bundle_models.sh RUN/seed-S (a folder slgp prepare wrote)}"
[[ -f "$src/MANIFEST.json" && -f "$src/map.map" && -f "$src/calib/threshold.json" ]] ||
  { echo "error: $src is not a finished slgp prepare folder (MANIFEST.json, map.map, calib/threshold.json)" >&2; exit 1; }
name="$(sed -n 's/^name[[:space:]]\{1,\}\([^[:space:]#]*\).*/\1/p' "$src/map.map" | head -1)"
[[ -n "$name" ]] || { echo "error: no map name in $src/map.map" >&2; exit 1; }
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/assets/models/maps/$name"
tmp="$(mktemp -d "$root/assets/models/.bundle.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
for part in wm clf calib lang; do
  mkdir -p "$tmp/$part"
  find "$src/$part" -maxdepth 1 -type f ! -name '*_training.ckpt' -exec cp {} "$tmp/$part/" \;
done
cp "$src/MANIFEST.json" "$tmp/"
mkdir -p "$(dirname "$dest")"
rm -rf "$dest.old"
[[ -d "$dest" ]] && mv "$dest" "$dest.old"
mv "$tmp" "$dest"
rm -rf "$dest.old"
trap - EXIT
echo "bundled $src as $dest ($(du -sh "$dest" | cut -f1))"
