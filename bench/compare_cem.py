#!/usr/bin/env python3
"""The CEM iteration against the GEMM-only kernel, robustly on a shared machine.

Each round runs every given bench_planner binary once; one process measures
BM_CemIteration and BM_GemmOnlyIteration with their repetitions interleaved at
random, and its ratio is GEMM-only / CEM from the fastest repetition of each.
The figure is the median of the per-process ratios over the rounds (and their
range): a slow period on the host slows both benchmarks of one process alike,
so the ratio survives the noise that single timings do not. Give two builds
(e.g. the commit before a change, built in a worktree, and this one) to
compare them in the same rounds.

Usage: bench/compare_cem.py [--rounds N] BENCH_PLANNER [BENCH_PLANNER ...]
"""
import argparse
import json
import statistics
import subprocess


def one_process(binary):
    out = subprocess.run(
        [binary, "--benchmark_filter=BM_CemIteration|BM_GemmOnlyIteration", "--benchmark_repetitions=5",
         "--benchmark_min_time=0.3", "--benchmark_enable_random_interleaving=true", "--benchmark_format=json"],
        capture_output=True, text=True, check=True).stdout
    fastest = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "iteration":
            fastest[b["run_name"]] = min(fastest.get(b["run_name"], float("inf")), b["cpu_time"])
    return fastest["BM_GemmOnlyIteration"] / fastest["BM_CemIteration"], fastest["BM_CemIteration"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("binaries", nargs="+")
    args = parser.parse_args()
    ratios = {b: [] for b in args.binaries}
    cem_ms = {b: [] for b in args.binaries}
    for _ in range(args.rounds):
        for b in args.binaries:
            ratio, cem = one_process(b)
            ratios[b].append(ratio)
            cem_ms[b].append(cem)
    for b in args.binaries:
        r = ratios[b]
        print(f"{b}: GEMM-only / CEM iteration = {statistics.median(r):.3f} median of {len(r)} processes "
              f"(range {min(r):.3f}-{max(r):.3f}); CEM iteration {statistics.median(cem_ms[b]):.2f} ms median")


if __name__ == "__main__":
    main()
