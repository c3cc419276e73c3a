#!/usr/bin/env python3
"""The table of issue 30's generated sample (docs/RESULTS.md) from tools/map_sample.sh's folders.

Usage: tools/map_sample_table.py OUT [--markdown]
Per map: walls, routes, routes with a fully safe corridor, tau* and its held-out bound,
held-out instruction accuracy (and wrong routes accepted), then for slgp / reference on
random goals and slgp_lang / reference_lang on route episodes: success, route accuracy,
wall contact (mean over episodes of the share of steps in a wall-adjacent cell), and the
wall contact of the route episodes whose route has a fully safe corridor.
"""
import glob
import json
import os
import subprocess
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def check_map(map_path, slgp):
    out = subprocess.run([slgp, "env", "check-map", map_path, "--json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def method(results, name):
    for m in results["methods"]:
        if m["method"] == name:
            return m
    return None


def contact(m, episodes=None):
    values = [r["wall_contact"] for r in m["results"] if episodes is None or r.get("instructed_route") in episodes]
    return 100.0 * sum(values) / len(values) if values else float("nan")


def main():
    out = sys.argv[1]
    slgp = os.environ.get("SLGP", "build/app/slgp")
    rows = []
    for seed_dir in sorted(glob.glob(os.path.join(out, "*", "seed-0"))):
        name = os.path.basename(os.path.dirname(seed_dir))
        goals_path, routes_path = os.path.join(seed_dir, "eval", "goals.json"), os.path.join(seed_dir, "eval", "routes.json")
        if not (os.path.exists(goals_path) and os.path.exists(routes_path)):
            continue
        goals, routes = load(goals_path), load(routes_path)
        info = check_map(os.path.join(seed_dir, "map.map"), slgp)
        safe = info["safe_corridors"]
        safe_routes = {r for r, cells in enumerate(safe["unsafe_cells_per_route"]) if cells == 0}
        threshold = load(os.path.join(seed_dir, "calib", "threshold.json"))
        lang = load(os.path.join(seed_dir, "lang", "metrics.json"))
        heldout = next(s for s in lang["metrics"] if s["set"] == "heldout")
        markers = {os.path.basename(f)[:-5]: load(f) for f in glob.glob(os.path.join(seed_dir, "phases", "*.json"))}
        prepare_seconds = sum(m["seconds"] for m in markers.values())
        lang_seconds = markers["lang"]["seconds"] if "lang" in markers else float("nan")
        row = {"prepare": prepare_seconds / 60.0, "lang_s": lang_seconds, "map": name, "walls": len(info["walls"]), "routes": info["routes"], "safe": len(safe_routes),
               "size": f'{info["width"]}x{info["height"]}', "tau": threshold["threshold"],
               "bound": 100.0 * threshold["false_safe_upper"], "lang": 100.0 * heldout["accuracy"],
               "wrong": heldout["wrong"]}
        for label, results, names in (("goals", goals, ("slgp", "reference")), ("routes", routes, ("slgp_lang", "reference_lang"))):
            for n in names:
                m = method(results, n)
                row[n] = {"success": 100.0 * m["success_rate"],
                          "route": None if m["route_accuracy"] is None else 100.0 * m["route_accuracy"],
                          "wall": contact(m), "wall_safe": contact(m, safe_routes) if label == "routes" else None,
                          "episodes": m["episodes"]}
        rows.append(row)
    print("| map | walls | size | prepare (lang) | routes (safe corridor) | τ* (held-out bound) | held-out instr. (wrong) | slgp goals: success / wall | reference goals | slgp_lang routes: success / route acc. / wall (safe routes) | reference_lang routes |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        s, ref, sl, rl = r["slgp"], r["reference"], r["slgp_lang"], r["reference_lang"]
        print(f'| {r["map"]} | {r["walls"]} | {r["size"]} | {r["prepare"]:.1f} min ({r["lang_s"]:.0f} s) | {r["routes"]} ({r["safe"]}) | {r["tau"]:.3f} ({r["bound"]:.3f}%) | '
              f'{r["lang"]:.1f}% ({r["wrong"]}) | {s["success"]:.0f}% / {s["wall"]:.2f}% | {ref["success"]:.0f}% / {ref["wall"]:.2f}% | '
              f'{sl["success"]:.0f}% / {sl["route"]:.0f}% / {sl["wall"]:.2f}% ({sl["wall_safe"]:.2f}%) | '
              f'{rl["success"]:.0f}% / {rl["route"]:.0f}% / {rl["wall"]:.2f}% ({rl["wall_safe"]:.2f}%) |')
    if rows:
        def mean(key, sub):
            return sum(r[key][sub] for r in rows) / len(rows)
        print(f'| **mean of {len(rows)}** | | | | | | {sum(r["lang"] for r in rows) / len(rows):.1f}% ({sum(r["wrong"] for r in rows)}) | '
              f'{mean("slgp", "success"):.1f}% / {mean("slgp", "wall"):.2f}% | {mean("reference", "success"):.1f}% / {mean("reference", "wall"):.2f}% | '
              f'{mean("slgp_lang", "success"):.1f}% / {mean("slgp_lang", "route"):.1f}% / {mean("slgp_lang", "wall"):.2f}% ({mean("slgp_lang", "wall_safe"):.2f}%) | '
              f'{mean("reference_lang", "success"):.1f}% / {mean("reference_lang", "route"):.1f}% / {mean("reference_lang", "wall"):.2f}% ({mean("reference_lang", "wall_safe"):.2f}%) |')


if __name__ == "__main__":
    main()
