#!/usr/bin/env bash
# Data-parallel throughput on this machine (docs/distributed.md, "Measured"): the same bench config's
# training steps as 1 rank × all cores and as N ranks × 1 thread (motif launch, Gloo on loopback),
# one after the other, with the all-reduce's bytes, seconds and share of the step.
#   bash scripts/bench_data_parallel.sh [BENCH_CONFIG] [STEPS] [RANKS]
# Defaults: configs/bench/medium-336.yaml, 4 steps, 2 ranks. Output: a markdown table on stdout,
# the two bench reports in ${MOTIF_OUT:-out/bench-dp}/.
set -euo pipefail
cd "$(dirname "$0")/.."
M=${MOTIF_BIN:-build/cli/motif}
CONFIG=${1:-configs/bench/medium-336.yaml}
STEPS=${2:-4}
RANKS=${3:-2}
O=${MOTIF_OUT:-out/bench-dp}
CORES=$(nproc)
PORT=${MASTER_PORT:-29531}
mkdir -p "$O"
$M bench --config "$CONFIG" --mode train --steps "$STEPS" --no-bf16-deviation > "$O/one-rank.txt" 2> "$O/one-rank.log"
MOTIF_THREADS=1 $M launch --nproc-per-node "$RANKS" --master-port "$PORT" -- \
  bench --config "$CONFIG" --mode train --steps "$STEPS" --no-bf16-deviation 2> "$O/ranks.log" | sed 's/^\[rank 0\] //' > "$O/ranks.txt"
value() {  # value FILE 'metric name' → the number in its row
  grep -F "| $2 |" "$1" | head -1 | sed -E 's/^\| [^|]+ \| ([0-9.]+).*/\1/'
}
one=$(value "$O/one-rank.txt" 'samples/s (prompts)')
many=$(value "$O/ranks.txt" 'samples/s (prompts)')
step_one=$(grep -F '| step time |' "$O/one-rank.txt" | head -1 | sed -E 's/.*\| ([0-9.]+) s \|$/\1/')
step_many=$(grep -F '| step time |' "$O/ranks.txt" | head -1 | sed -E 's/.*\| ([0-9.]+) s \|$/\1/')
dp=$(grep -F '| data-parallel |' "$O/ranks.txt" | head -1 | sed -E 's/^.*\| data-parallel \| (.*) \|$/\1/')
echo "$(date -u +%Y-%m-%d), $(lscpu | sed -n 's/^Model name: *//p' | head -1), $CORES cores, $CONFIG, $STEPS steps"
echo
echo "| layout | samples/s | step time | ratio |"
echo "| :--- | ---: | ---: | ---: |"
echo "| 1 rank × $CORES threads | $one | $step_one s | 1.00x |"
echo "| $RANKS ranks × 1 thread | $many | $step_many s | $(awk -v a="$many" -v b="$one" 'BEGIN{printf "%.2fx", a/b}') |"
echo
echo "$RANKS ranks: $dp"
grep -F '| all-reduce probe |' "$O/ranks.txt" | head -1 | sed -E 's/^\| all-reduce probe \| (.*) \|$/all-reduce probe: \1/' 
