#!/usr/bin/env bash
# The whole test suite from a fresh Debian 12 machine: install packages, build, run ctest, then the
# sanitizers' fast part: the parsers of untrusted files (tests/fuzz) built with clang under
# ASan + UBSan, replaying every seed and regression input (scripts/fuzz.sh 0). The full suite under
# the sanitizers is scripts/sanitize.sh (too long to add to this command).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 900
scripts/fuzz.sh 0
