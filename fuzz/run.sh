#!/usr/bin/env bash
# Builds (if needed) and runs the libFuzzer targets for a fixed time against
# the committed seed corpus (docs/FUZZING.md).
#   fuzz/run.sh TARGET SECONDS     one target: dataset, checkpoint, instruction, threshold, map, gif, session
#   fuzz/run.sh all SECONDS        each target in turn, SECONDS each
#   fuzz/run.sh corpus             rewrite the seed corpus fuzz/corpus/ with the product's writers
#   fuzz/run.sh build              build the targets only
#   fuzz/run.sh triage TARGET      replay the saved findings of TARGET, one line per distinct cause
# Environment: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_JOBS (build parallelism,
# default 2), FUZZ_KEEP_GOING=1 (keep fuzzing after a finding: libFuzzer's fork
# mode, which explores less per second; every finding is saved), FUZZ_NO_SUPPRESSIONS=1
# (report the known findings of fuzz/known_findings.supp and fuzz/known_exceptions.txt
# too), FUZZ_ARGS (more libFuzzer flags).
# Inputs the fuzzer finds go to build-fuzz/corpus/TARGET/ (the committed seeds
# stay as they are); a finding is saved as build-fuzz/findings/TARGET/crash-* and
# the script exits non-zero. Exit codes: 0 no finding, 1 a finding, 2 usage or set-up.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build_dir="${FUZZ_BUILD_DIR:-$root/build-fuzz}"
jobs="${FUZZ_JOBS:-2}"
targets=(dataset checkpoint instruction threshold map gif session)

usage() {
  echo "usage: fuzz/run.sh (dataset|checkpoint|instruction|threshold|map|gif|session|all) SECONDS | corpus | build | triage TARGET" >&2
  exit 2
}

# Per-target largest input (the dictionaries are fuzz/dict/TARGET.dict).
max_len() {
  case "$1" in
    dataset) echo 4096 ;;
    checkpoint) echo 32768 ;;
    instruction) echo 2048 ;;
    threshold) echo 4096 ;;
    gif) echo 16384 ;;
    session) echo 16384 ;;
    map) echo 4096 ;;  # a map file: the bundled ones are about 1 kB
  esac
}

check_toolchain() {
  if ! command -v clang++ >/dev/null 2>&1; then
    echo "fuzz/run.sh: clang++ not found; install the Debian package clang (apt-get install clang)" >&2
    exit 2
  fi
  local probe
  probe="$(mktemp -d)"
  printf '%s\n' '#include <cstddef>' '#include <cstdint>' \
    'extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }' >"$probe/probe.cpp"
  if ! clang++ -fsanitize=fuzzer,address,undefined "$probe/probe.cpp" -o "$probe/probe" >"$probe/log" 2>&1; then
    echo "fuzz/run.sh: clang++ cannot link a libFuzzer program (libclang_rt.fuzzer missing?);" >&2
    echo "  install the Debian package clang (it brings libclang-rt-14-dev). The linker said:" >&2
    sed 's/^/  /' "$probe/log" >&2
    rm -rf "$probe"
    exit 2
  fi
  rm -rf "$probe"
  for tool in cmake ninja; do
    command -v "$tool" >/dev/null 2>&1 || { echo "fuzz/run.sh: $tool not found; run ./setup.sh build first" >&2; exit 2; }
  done
}

build() {
  check_toolchain
  if [[ ! -f "$build_dir/build.ninja" ]]; then
    nice -n 19 cmake -S "$root/fuzz" -B "$build_dir" -G Ninja -DCMAKE_CXX_COMPILER=clang++ >/dev/null
  fi
  nice -n 19 cmake --build "$build_dir" -j "$jobs" --target fuzz_all
}

ubsan_options() {
  local options="print_stacktrace=1:halt_on_error=1"
  if [[ "${FUZZ_NO_SUPPRESSIONS:-0}" != 1 ]]; then options+=":suppressions=$root/fuzz/known_findings.supp"; fi
  echo "${UBSAN_OPTIONS:-$options}"
}

known_exceptions() {
  if [[ "${FUZZ_NO_SUPPRESSIONS:-0}" != 1 ]]; then echo "$root/fuzz/known_exceptions.txt"; fi
}

# Replays each saved finding of a target and prints its cause, most frequent first.
triage() {
  local target="$1" findings="$build_dir/findings/$1"
  [[ -x "$build_dir/fuzz_$target" ]] || { echo "fuzz/run.sh: build first" >&2; exit 2; }
  local file output cause
  for file in "$findings"/*; do
    [[ -f "$file" ]] || continue
    # The target exits non-zero on a finding: keep its output, not its status.
    output="$(UBSAN_OPTIONS="$(ubsan_options)" SLGP_FUZZ_KNOWN_EXCEPTIONS="$(known_exceptions)" \
      "$build_dir/fuzz_$target" "$file" 2>&1 || true)"
    cause="$(grep -m1 -E '==FINDING==|runtime error:|ERROR: AddressSanitizer|ERROR: libFuzzer: (out-of-memory|timeout|fuzz target exited)|ERROR: LeakSanitizer' <<<"$output" |
      sed -E 's/^==[0-9]+==/==/; s/0x[0-9a-f]+/0x…/g' || true)"
    echo "${cause:-(no longer reproduces)}"
  done | sort | uniq -c | sort -rn
}

run_target() {
  local target="$1" seconds="$2"
  local binary="$build_dir/fuzz_$target"
  local seeds="$root/fuzz/corpus/$target"
  local work="$build_dir/corpus/$target"
  local findings="$build_dir/findings/$target"
  mkdir -p "$work" "$findings"
  local stamp
  stamp="$(mktemp)"  # findings are the files newer than this
  local flags=(
    -max_total_time="$seconds" -max_len="$(max_len "$target")" -timeout=10 -rss_limit_mb=2048
    -print_final_stats=1 -artifact_prefix="$findings/"
  )
  if [[ -f "$root/fuzz/dict/$target.dict" ]]; then flags+=(-dict="$root/fuzz/dict/$target.dict"); fi
  if [[ "${FUZZ_KEEP_GOING:-0}" == 1 ]]; then
    flags+=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
  fi
  # shellcheck disable=SC2206
  flags+=(${FUZZ_ARGS:-})
  echo "== fuzz $target for ${seconds}s: $binary ${flags[*]} $work $seeds"
  local status=0
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" UBSAN_OPTIONS="$(ubsan_options)" \
    SLGP_FUZZ_KNOWN_EXCEPTIONS="$(known_exceptions)" \
    nice -n 19 "$binary" "${flags[@]}" "$work" "$seeds" || status=$?
  local found
  found="$(find "$findings" -type f -newer "$stamp" | wc -l)"
  if ((status != 0)) || ((found > 0)); then
    echo "== fuzz $target: FINDING (exit $status); inputs in $findings/:" >&2
    find "$findings" -type f -newer "$stamp" >&2 || true
    rm -f "$stamp"
    return 1
  fi
  rm -f "$stamp"
  echo "== fuzz $target: no finding in ${seconds}s"
}

# The whole script is read before it runs (main is called on the last line), so
# editing it during a long run cannot change what that run does next.
main() {
  [[ $# -ge 1 ]] || usage
  case "$1" in
    build)
      build
      ;;
    triage)
      [[ $# -eq 2 ]] || usage
      triage "$2"
      ;;
    corpus)
      build
      # The map seeds (fuzz/corpus/map/) are written by hand and kept.
      for written in dataset checkpoint instruction threshold gif session; do rm -rf "$root/fuzz/corpus/$written"; done
      "$build_dir/fuzz_make_corpus" "$root/fuzz/corpus"
      ;;
    all | dataset | checkpoint | instruction | threshold | map | gif | session)
      [[ $# -eq 2 && "$2" =~ ^[0-9]+$ && "$2" -gt 0 ]] || usage
      build
      selected=("$1")
      [[ "$1" == all ]] && selected=("${targets[@]}")
      failed=()
      for target in "${selected[@]}"; do
        run_target "$target" "$2" || failed+=("$target")
      done
      if ((${#failed[@]})); then
        echo "fuzz/run.sh: findings in: ${failed[*]}" >&2
        exit 1
      fi
      ;;
    *)
      usage
      ;;
  esac
}

main "$@"
exit
