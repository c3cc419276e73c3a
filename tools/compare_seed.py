#!/usr/bin/env python3
"""Compare one reproduced seed folder with reference seed folders.

    tools/compare_seed.py NEW_SEED_DIR REF_SEED_DIR [REF_SEED_DIR...]
    tools/compare_seed.py --exact SEED_DIR_A SEED_DIR_B

Reads the result files a seed folder keeps (wm/, clf/, lang/, calib/,
eval/table2.json, eval/routes.json; also an archive made by
tools/archive_run.sh) and prints a Markdown table: each headline number of
the new seed, the reference seed of the same number (the first REF), the
references' mean and standard deviation, and whether the new value is within
seed noise: inside the 95% prediction interval of one more seed drawn like
the references (mean ± t(0.975, n−1) · sd · sqrt(1 + 1/n), Student's t, n
references; ± 4.97 sd for three). A number every reference agrees on exactly
(sd 0) must be met exactly. Exit status 0 when every compared number is
within noise, 1 when one is not, 2 on a missing or unreadable file.

--exact compares two seed folders of the same seed leaf by leaf: every JSON
file of A (but the phase timings) against B's, ignoring wall and CPU times,
throughput and file paths, and lists each number or string that differs. It
is the check that two builds on one code path give the same numbers. Exit
status 0 when nothing differs, 1 otherwise.
"""
import json
import os
import statistics
import sys


def load(seed_dir, rel):
    path = os.path.join(seed_dir, rel)
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"compare_seed: cannot read {path}: {e}")


def method_rows(doc, kind, fields):
    rows = {}
    for m in doc["methods"]:
        for label, key in fields:
            rows[f"{kind} {m['method']}: {label}"] = m[key]["mean"] if isinstance(m[key], dict) else m[key]
    return rows


def headline(seed_dir):
    """The numbers of one seed folder, by name."""
    out = {}
    wm = load(seed_dir, "wm/metrics.json")
    out["world model: best validation loss"] = wm["world_model"]["history"]["best_validation_loss"]
    out["action decoder: best validation loss"] = wm["action_decoder"]["history"]["best_validation_loss"]
    clf = load(seed_dir, "clf/metrics.json")
    out["classifier: best validation loss"] = clf["classifier"]["history"]["best_validation_loss"]
    lang = {s["set"]: s["accuracy"] for s in load(seed_dir, "lang/metrics.json")["metrics"]}
    out["aligner: held-out accuracy"] = lang["heldout"]
    out["aligner: held-out with typos"] = lang["heldout_typos"]
    for name, rel in (("slgp", "calib/report.json"), ("slgp_paper", "calib/paper/report.json")):
        c = load(seed_dir, rel)
        hold = c["table_1"]["planner_holdout"]
        out[f"calibration {name}: tau*"] = c["threshold"]
        out[f"calibration {name}: held-out FSR"] = hold["false_safe_rate"]
        out[f"calibration {name}: held-out FSR 95% upper"] = hold["false_safe_upper"]
        out[f"calibration {name}: held-out acceptance"] = hold["acceptance_rate"]
        out[f"calibration {name}: random-policy FSR at tau 0.407"] = \
            c["at_paper_threshold"]["random_policy"]["false_safe_rate"]
    table2 = load(seed_dir, "eval/table2.json")
    out.update(method_rows(table2, "Table 2", [("success", "success_rate"), ("wall contact", "wall_contact"),
                                               ("goal distance", "goal_distance"),
                                               ("smoothness", "action_smoothness")]))
    routes = load(seed_dir, "eval/routes.json")
    out.update(method_rows(routes, "routes", [("success", "success_rate"), ("route accuracy", "route_accuracy"),
                                              ("wall contact", "wall_contact"),
                                              ("smoothness", "action_smoothness")]))
    return out


# Student's t, 0.975 quantile, by degrees of freedom (1..10).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228]


def prediction_halfwidth(refs):
    """Half the width of the 95% prediction interval for one more seed."""
    n = len(refs)
    t = T975[n - 2] if n - 2 < len(T975) else 2.0
    return t * statistics.stdev(refs) * (1 + 1 / n) ** 0.5


def within(value, refs):
    if len(refs) < 2 or statistics.stdev(refs) == 0:
        return value == refs[0]
    return abs(value - statistics.mean(refs)) <= prediction_halfwidth(refs)


# Keys of timings and paths, which differ between any two runs.
VOLATILE = ("seconds", "seconds_per_epoch", "training_seconds", "episode_seconds", "planning_ms_per_step",
            "samples_per_second", "cpu_share", "command", "file", "folder", "aligner_file", "threshold_source",
            "paper_threshold_source")


def leaf_differences(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in VOLATILE or k.endswith("_seconds"):
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'B' if k in b else 'A'}")
            else:
                leaf_differences(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} entries against {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            leaf_differences(x, y, f"{path}[{i}]", out)
    elif isinstance(a, str) and isinstance(b, str) and "/" in a and "/" in b:
        return  # a file path: where each run wrote, not what it found
    elif a != b:
        out.append(f"{path}: {str(a)[:60]} against {str(b)[:60]}")


def exact(dir_a, dir_b):
    differing = 0
    for root, _, files in sorted(os.walk(dir_a)):
        for name in sorted(files):
            rel = os.path.relpath(os.path.join(root, name), dir_a)
            if not name.endswith(".json") or rel.startswith("phases" + os.sep):
                continue
            if not os.path.exists(os.path.join(dir_b, rel)):
                print(f"{rel}: only in A")
                differing += 1
                continue
            out = []
            leaf_differences(load(dir_a, rel), load(dir_b, rel), "", out)
            differing += bool(out)
            print(f"{rel}: {'same' if not out else f'{len(out)} differences'}")
            for line in out[:10]:
                print(f"    {line}")
            if len(out) > 10:
                print(f"    ... and {len(out) - 10} more")
    return 1 if differing else 0


def main(argv):
    if len(argv) == 4 and argv[1] == "--exact":
        return exact(argv[2], argv[3])
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    new = headline(argv[1])
    refs = [headline(d) for d in argv[2:]]
    print(f"| number | new ({argv[1]}) | same seed ({argv[2]}) | references mean ± std | within seed noise |")
    print("|---|---|---|---|---|")
    bad = 0
    for name, value in new.items():
        ref_values = [r[name] for r in refs if name in r]
        if not ref_values:
            print(f"| {name} | {value:.4g} | — | — | no reference |")
            continue
        ok = within(value, ref_values)
        bad += not ok
        sd = statistics.stdev(ref_values) if len(ref_values) > 1 else 0.0
        same = f"{refs[0][name]:.4g}" if name in refs[0] else "—"
        print(f"| {name} | {value:.4g} | {same} | {statistics.mean(ref_values):.4g} ± {sd:.2g} | "
              f"{'yes' if ok else '**no**'} |")
    print(f"\n{len(new) - bad} of {len(new)} numbers within seed noise")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
