#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: builds every target of
# ours with MOTIF_SANITIZE (default address,undefined; tcmalloc off, the SentencePiece shim
# instrumented as well) into build-sanitize/ and runs ctest there. Any sanitizer report fails its test:
# recovery is off and sanitizer exits use code 86, never one of motif's own (0, 1, 2).
# Usage: scripts/sanitize.sh [CTEST_ARGS...]        e.g. scripts/sanitize.sh -R 'Cli|HostileInput'
#        MOTIF_SANITIZE=address scripts/sanitize.sh  (another sanitizer list)
set -euo pipefail
cd "$(dirname "$0")/.."
SANITIZERS=${MOTIF_SANITIZE:-address,undefined}
BUILD=${MOTIF_SANITIZE_BUILD:-build-sanitize}

MOTIF_SKIP_BUILD=1 scripts/setup.sh >/dev/null
# Suppressions name third-party libraries only (scripts/sanitize.supp). allocator_may_return_null:
# a failed huge allocation throws std::bad_alloc, as without ASan (motif reports it as an error).
export ASAN_OPTIONS="exitcode=86:detect_leaks=1:allocator_may_return_null=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="exitcode=86:suppressions=$PWD/scripts/sanitize.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="exitcode=86:print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"

cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g1 \
  -DMOTIF_SANITIZE="$SANITIZERS" >/dev/null
cmake --build "$BUILD" -j "$(nproc)"
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)" --timeout 1800 "$@"
