#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang (AddressSanitizer and
# UndefinedBehaviorSanitizer) in build-fuzz/, and runs each for SECONDS
# (default 60) from its seed corpus: fuzz/corpus/<target>/ plus the shipped
# worlds, sweeps and URDFs. Installs clang and its fuzzer runtime if missing.
#   scripts/fuzz.sh [SECONDS] [TARGET...]      # targets: world sweep urdf run_log
# Exits non-zero on the first crash, leak or time-out; the input that caused
# it is left in build-fuzz/crashes/. Environment: FUZZ_JOBS (parallel
# fuzzing processes per target, default 1), FUZZ_RUNS (a number of
# executions instead of a time), FUZZ_ARGS (more libFuzzer flags).
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_EACH="${1:-60}"
shift || true
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then TARGETS=(world sweep urdf run_log); fi

# clang and its runtime (libFuzzer, the sanitizers), only for this step.
missing=()
for p in clang libclang-rt-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
scripts/setup.sh

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFORMATION_FUZZ=ON -DBUILD_SHARED_LIBS=OFF \
  -DFORMATION_BUILD_TESTS=OFF -DFORMATION_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"${JOBS:-2}" --target $(printf 'fuzz_%s ' "${TARGETS[@]}")

# Working corpora: the committed seeds, the shipped files, and what earlier runs found.
for t in "${TARGETS[@]}"; do mkdir -p "build-fuzz/corpus/$t"; cp -n fuzz/corpus/"$t"/* "build-fuzz/corpus/$t/" 2>/dev/null || true; done
for f in $(find worlds -name '*.yaml' -not -path '*/sweeps/*'); do cp -n "$f" "build-fuzz/corpus/world/$(echo "$f" | tr / _)" 2>/dev/null || true; done
cp -n robots/turtlebot3/urdf/*.urdf build-fuzz/corpus/urdf/ 2>/dev/null || true
mkdir -p build-fuzz/crashes

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in "${TARGETS[@]}"; do
  limit=(-max_total_time="$SECONDS_EACH")
  [ -n "${FUZZ_RUNS:-}" ] && limit=(-runs="$FUZZ_RUNS")
  parallel=()
  [ "${FUZZ_JOBS:-1}" -gt 1 ] && parallel=(-fork="$FUZZ_JOBS")
  echo "fuzz: $t for ${FUZZ_RUNS:-$SECONDS_EACH s} ${FUZZ_RUNS:+executions}"
  if ! "build-fuzz/fuzz/fuzz_$t" "${limit[@]}" -timeout=30 -rss_limit_mb=2048 -max_len=16384 \
      "${parallel[@]}" -print_final_stats=1 \
      -artifact_prefix="build-fuzz/crashes/${t}-" ${FUZZ_ARGS:-} "build-fuzz/corpus/$t" \
      > "build-fuzz/fuzz_$t.log" 2>&1; then
    echo "fuzz: $t FAILED (input in build-fuzz/crashes/, log build-fuzz/fuzz_$t.log):"
    grep -E "ERROR|SUMMARY|Test unit written|==[0-9]+==" "build-fuzz/fuzz_$t.log" | head -20
    status=1
  else
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^Done" "build-fuzz/fuzz_$t.log" | tr '\n' ' '
    echo
  fi
done
exit $status
