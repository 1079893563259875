#!/usr/bin/env bash
# Fuzzes the parsers of untrusted files with libFuzzer under ASan + UBSan (tests/fuzz/): builds the
# targets with Debian's clang into build-fuzz/ (installing clang and libFuzzer when missing, then
# the packages of scripts/setup.sh), runs each for SECONDS (default 60) on a copy of its seed
# corpus, and prints one line per target: executions, coverage, corpus size, findings. A finding
# (crash, leak, sanitizer report) leaves its input in build-fuzz/findings/<target>/ and makes the
# script exit 1; add the input to tests/fuzz/corpus/<target>/ once fixed, as a regression case.
# SECONDS=0 replays the seed and regression corpora once under the sanitizers, without fuzzing
# (deterministic: what the test command runs).
# Usage: scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
shift || true
CLANG_VERSION=${MOTIF_CLANG_VERSION:-14}

MOTIF_SKIP_BUILD=1 scripts/setup.sh >/dev/null
missing=()
for p in "clang-$CLANG_VERSION" "libfuzzer-$CLANG_VERSION-dev"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  echo "fuzz: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S tests/fuzz -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="clang-$CLANG_VERSION" -DCMAKE_CXX_COMPILER="clang++-$CLANG_VERSION" >/dev/null
cmake --build build-fuzz -j "$(nproc)" >/dev/null

TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(safetensors_header shard_index yaml_reader manifest llava_files adapter_config shard_metadata serve_request)
failed=0
if [ "$SECONDS_PER_TARGET" = 0 ]; then
  printf '%-20s %8s  %s\n' target inputs result
  for t in "${TARGETS[@]}"; do
    log=build-fuzz/$t.replay.log
    if ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$PWD/scripts/sanitize.supp \
       UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 build-fuzz/fuzz_"$t" tests/fuzz/corpus/"$t"/* >"$log" 2>&1; then
      result=clean
    else
      result="FAILED, see $log"; failed=1
    fi
    printf '%-20s %8s  %s\n' "$t" "$(ls tests/fuzz/corpus/"$t" | wc -l)" "$result"
  done
  exit $failed
fi
printf '%-20s %10s %8s %8s %8s  %s\n' target execs exec/s cov corpus findings
for t in "${TARGETS[@]}"; do
  work=build-fuzz/corpus/$t findings=build-fuzz/findings/$t
  rm -rf "$work" "$findings"; mkdir -p "$work" "$findings"
  cp tests/fuzz/corpus/"$t"/* "$work"/
  log=build-fuzz/$t.log
  set +e
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$PWD/scripts/sanitize.supp \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    build-fuzz/fuzz_"$t" -max_total_time="$SECONDS_PER_TARGET" -rss_limit_mb=4096 -timeout=20 -max_len=65536 \
    -artifact_prefix="$findings/" -print_final_stats=1 "$work" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  corpus=$(ls "$work" | wc -l)
  found=$(ls "$findings" | wc -l)
  printf '%-20s %10s %8s %8s %8s  %s\n' "$t" "$execs" "$rate" "$cov" "$corpus" "$found"
  if [ "$rc" != 0 ] || [ "$found" != 0 ]; then
    failed=1
    echo "fuzz: $t: finding (exit $rc), see $log and $findings/" >&2
  fi
done
exit $failed
