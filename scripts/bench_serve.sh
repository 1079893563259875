#!/usr/bin/env bash
# Load test of `motif serve` on loopback (a benchmark, not part of CI): starts the server on a
# model (default: the hf-tiny fixture with its PEFT adapter), then runs scripts/serve_load.js at
# each concurrency with each request alone (the default, --batch-rows 1), batched (--batch-rows 64)
# and batched with batch-invariant products (--batch-rows 64 --batch-invariant: exact), and prints
# one Markdown table: requests/s, p50/p90/p99 latency, mean jobs per batch.
#   bash scripts/bench_serve.sh [REQUESTS_PER_CLIENT=20] [CLIENTS="1 4 16"] [MOTIONS=1]
#   MOTIF_SERVE_ARGS="--run runs/x" bash scripts/bench_serve.sh      # another detector
set -euo pipefail
cd "$(dirname "$0")/.."
REQUESTS=${1:-20}
CLIENTS=${2:-"1 4 16"}
MOTIONS=${3:-1}
BIN=${MOTIF_BIN:-build/cli/motif}
F=tests/fixtures/hf-tiny
work=$(mktemp -d); trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/peft"
cp "$F/adapter_config.json" "$work/peft/adapter_config.json"
cp "$F/lora_adapter.safetensors" "$work/peft/adapter_model.safetensors"
DETECTOR=${MOTIF_SERVE_ARGS:-"--model $F/model.safetensors --config $F/config.json --adapter $work/peft --tokenizer $F/tokenizer/tokenizer.model"}
"$BIN" synth --out "$work/synth" --human 1 --robot 0 --seed 1 --frames 8 --frame-size 64 >/dev/null 2>&1
IMAGE=$(ls -d "$work"/synth/demos/*/ | head -1)last.png

echo "| batching | clients | requests | req/s | p50 ms | p90 ms | p99 ms | jobs/batch |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
for mode in alone batched invariant; do
  rows=64 extra=""
  [ "$mode" = alone ] && rows=1
  [ "$mode" = invariant ] && extra="--batch-invariant"
  label="batched ($rows rows)"
  [ "$mode" = alone ] && label="alone (exact)"
  [ "$mode" = invariant ] && label="batched ($rows rows), --batch-invariant (exact)"
  rm -f "$work/port"
  # shellcheck disable=SC2086
  "$BIN" serve $DETECTOR --port 0 --port-file "$work/port" --batch-rows "$rows" --batch-wait-ms 2 $extra \
    --handler-threads 32 --queue 256 2>"$work/serve.err" &
  pid=$!
  for _ in $(seq 600); do [ -s "$work/port" ] || ! kill -0 "$pid" 2>/dev/null && break; sleep 0.1; done
  [ -s "$work/port" ] || { cat "$work/serve.err" >&2; exit 1; }
  port=$(cat "$work/port")
  for c in $CLIENTS; do
    node scripts/serve_load.js --port "$port" --image "$IMAGE" --clients "$c" --requests "$REQUESTS" --motions "$MOTIONS" |
      node -e 'const r = JSON.parse(require("fs").readFileSync(0, "utf8")); const f = (x) => x.toFixed(1);
        console.log(`| ${process.argv[1]} | ${r.clients} | ${r.requests} | ${f(r.requests_per_second)} | ${f(r.p50_ms)} | ${f(r.p90_ms)} | ${f(r.p99_ms)} | ${r.mean_batch_jobs.toFixed(2)} |`)' \
        "$label"
  done
  kill -TERM "$pid"; wait "$pid"
done
