#!/usr/bin/env bash
# The main job on the embedded default, from a fresh Debian 12 machine.
# For now: generate a tiny LLaVA-1.5 checkpoint and run `motif forward` on it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
OUT=${MOTIF_OUT:-out/demo}
mkdir -p "$OUT"
build/cli/motif inspect tests/fixtures/hf-tiny/model.safetensors
