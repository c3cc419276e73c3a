#!/usr/bin/env bash
# The C++ kernels and their PyTorch peer (bench/torch_peer.py) back to back in
# one run, printing the ratios docs/BENCHMARKS.md records: the CEM iteration
# (ours, the GEMM-only kernel, PyTorch) and the world-model epoch (ours, PyTorch),
# all on one thread. Needs a build with the benchmarks (build/bench) and
# python3-torch (`apt-get install python3-torch`, optional, not part of setup.sh).
# Usage: bench/compare_torch.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
python="${PYTHON:-/usr/bin/python3}"  # Debian's python3, where python3-torch installs
if ! "$python" -c 'import torch' 2>/dev/null; then
  echo "error: PyTorch is not installed; install it with: apt-get install python3-torch" >&2
  exit 1
fi
for b in bench_planner bench_train; do
  if [[ ! -x "$build/bench/$b" ]]; then
    echo "error: $build/bench/$b is missing; build it with: cmake --build $build --target $b" >&2
    exit 1
  fi
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# Nine repetitions of each, interleaved at random, and the fastest of each:
# on a shared machine a slow repetition says something about the neighbours.
"$build/bench/bench_planner" --benchmark_filter='BM_CemIteration|BM_GemmOnlyIteration' \
  --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true --benchmark_min_time=0.3 \
  --benchmark_format=json >"$tmp/planner.json"
"$build/bench/bench_train" --benchmark_filter='BM_WorldModelEpoch1M/1/' --benchmark_format=json >"$tmp/train.json"
"$python" bench/torch_peer.py --threads 1 >"$tmp/torch.json"
"$python" - "$tmp" <<'EOF'
import json, sys, os
d = sys.argv[1]
def load(name): return json.load(open(os.path.join(d, name)))
planner, train, peer = load("planner.json"), load("train.json"), load("torch.json")
def fastest(name):
    times = [b["cpu_time"] for b in planner["benchmarks"]
             if b.get("run_name") == name and b.get("run_type") == "iteration"]
    if not times:
        raise SystemExit(f"no {name} in the benchmark output")
    return min(times)
cem, gemm = fastest("BM_CemIteration"), fastest("BM_GemmOnlyIteration")
epoch = next(b for b in train["benchmarks"] if b["name"].startswith("BM_WorldModelEpoch1M/1/"))
ours_epoch = epoch["s_per_1M_samples"]
print(f"machine: {planner['context'].get('host_name', '?')}, {planner['context'].get('num_cpus', '?')} CPUs; "
      f"PyTorch {peer['torch']}, {peer['threads']} thread")
print(f"CEM iteration (N 200, H 30; fastest of 9): ours {cem:.2f} ms, GEMM-only {gemm:.2f} ms "
      f"(ours / GEMM-only {cem / gemm:.2f}x, GEMM-only / ours {gemm / cem:.0%}), PyTorch {peer['cem_iteration_ms']:.2f} ms "
      f"(PyTorch / ours {peer['cem_iteration_ms'] / cem:.1f}x)")
print(f"world-model epoch per 1M samples: ours {ours_epoch:.2f} s, PyTorch {peer['wm_epoch_s_per_1M']:.2f} s "
      f"(PyTorch / ours {peer['wm_epoch_s_per_1M'] / ours_epoch:.1f}x)")
EOF
