#!/usr/bin/env python3
"""The table of docs/RESULTS.md "Models that plan on any map" from tools/general_sample.sh's OUT.

Usage: tools/general_sample_table.py OUT [OUT...]   (one row per map and model set)
"""
import json
import pathlib
import sys


def method(path):
    if not path.exists():
        return None
    text = path.read_text()
    report = json.loads(text[text.index("{"):])
    return report["methods"][0], report


def pct(x):
    return "—" if x is None else f"{100 * x:.1f}%"


def main(folders):
    print("| map | models | random goals: success | wall contact | route episodes: success | route accuracy "
          "| wall contact | instructions refused | ms per MPC step |")
    print("|---|---|---|---|---|---|---|---|---|")
    for folder in folders:
        for map_dir in sorted(pathlib.Path(folder).iterdir()):
            if not map_dir.is_dir() or map_dir.name == "cache":
                continue
            for models in ("own", "general"):
                goals = method(map_dir / f"{models}-goals.json")
                routes = method(map_dir / f"{models}-routes.json")
                if goals is None and routes is None:
                    continue
                g, _ = goals if goals else ({}, {})
                r, rr = routes if routes else ({}, {})
                refused = f"{len(rr.get('instructions_refused', []))} of {rr.get('episodes')}" if routes else "—"
                ms = [m["planning_ms_per_step"]["mean"] for m in (g, r) if m]
                cells = [
                    map_dir.name,
                    "its own" if models == "own" else "general",
                    pct(g.get("success_rate")),
                    pct(g["wall_contact"]["mean"]) if g else "—",
                    pct(r.get("success_rate")),
                    pct(r.get("route_accuracy")),
                    pct(r["wall_contact"]["mean"]) if r else "—",
                    refused,
                    f"{sum(ms) / len(ms):.1f}" if ms else "—",
                ]
                print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:] or sys.exit(__doc__))
