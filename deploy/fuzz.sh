#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang in build/fuzz and runs each for SECONDS
# (default 60) on a working copy of its seed corpus. Usage: deploy/fuzz.sh [SECONDS] [TARGET...]
# (default: every target). Prints executions and findings per target; exits 1 when any target
# found something. Crash, leak, timeout and out-of-memory inputs go to build/fuzz/findings/<target>/,
# new corpus inputs to build/fuzz/corpus/<target>/ (the checked-in seeds stay as they are).
# Environment: FUZZ_PARALLEL targets at a time (default 1), FUZZ_JOBS build jobs (default nproc),
# FUZZ_BUILD_DIR (default build/fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
shift || true
all_targets=(obj_fuzzer pc2_fuzzer ply_fuzzer draco_frames_fuzzer gltf_fuzzer fbx_fuzzer
  upload_assembler_fuzzer motion_model_fuzzer blob_codec_fuzzer)
targets=("$@")
((${#targets[@]})) || targets=("${all_targets[@]}")
build_dir=${FUZZ_BUILD_DIR:-build/fuzz}
parallel=${FUZZ_PARALLEL:-1}

configure() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache
    -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  local generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  # Debug keeps the asserts (they state invariants a decoder must never break) at -O1 for speed.
  CC=clang CXX=clang++ cmake -S . -B "$build_dir" "${generator[@]}" "${launcher[@]}" \
    -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_FLAGS_DEBUG="-O1 -g" -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
    -DGALLOP_BUILD_FUZZERS=ON -DGALLOP_BUILD_BENCHMARKS=OFF -DGALLOP_BUILD_INTEGRATION_TESTS=OFF \
    >/dev/null
}

# Runs one target; its log is $build_dir/logs/<target>.log.
run_target() {
  local target=$1
  local corpus=$build_dir/corpus/$target findings=$build_dir/findings/$target
  mkdir -p "$corpus" "$findings" "$build_dir/logs"
  # One OpenMP thread: the Draco decode loop would otherwise take every core per target. A 16 MB
  # quarantine (ASan's default is 256 MB) still catches a use after free within one input, and
  # lets freed memory be reused: Draco allocates MBs per frame, and mapping fresh pages for each
  # made the Draco targets 2.5 times slower.
  # Leaks inside libassimp are suppressed (tests/lsan_suppressions.txt says why).
  OMP_NUM_THREADS=1 ASAN_OPTIONS=detect_leaks=1:quarantine_size_mb=16 \
    LSAN_OPTIONS=suppressions=tests/lsan_suppressions.txt:print_suppressions=0 \
    UBSAN_OPTIONS=print_stacktrace=1 \
    "$build_dir/tests/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" "tests/fuzz/corpus/$target" \
    >"$build_dir/logs/$target.log" 2>&1 || true
}

summary() {
  local target=$1 log=$build_dir/logs/$1.log
  local execs rate found
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  found=$(find "$build_dir/findings/$target" -type f | wc -l)
  printf '%-26s %12s %10s %9s %8s\n' "$target" "${execs:-?}" "${rate:-?}" "$found" \
    "$(find "$build_dir/corpus/$target" -type f | wc -l)"
  [[ $found -eq 0 && -n $execs ]]
}

[[ -f $build_dir/CMakeCache.txt ]] || configure
cmake --build "$build_dir" -j "${FUZZ_JOBS:-$(nproc)}" --target "${targets[@]}"

for target in "${targets[@]}"; do
  rm -rf "$build_dir/findings/$target"
  run_target "$target" &
  while (($(jobs -rp | wc -l) >= parallel)); do wait -n; done
done
wait

printf '%-26s %12s %10s %9s %8s\n' target executions "exec/s" findings corpus
failed=0
for target in "${targets[@]}"; do summary "$target" || failed=1; done
if ((failed)); then
  echo "fuzzing found problems (or a target did not run): see $build_dir/logs and $build_dir/findings" >&2
  exit 1
fi
