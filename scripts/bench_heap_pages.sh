#!/usr/bin/env bash
# What the heap's transparent huge pages buy (cli/huge_page_heap.h; a benchmark, not part of CI):
# runs `motif bench` with the heap on huge pages (the default) and on 4 KiB pages
# (MOTIF_HUGE_PAGES=0), alternating ROUNDS times per config and mode (the setting is per process,
# so the two cannot share one run; alternating keeps the machine's drift out of the ratio), and
# prints one Markdown table: mean step seconds, % of the GEMM peak, peak RSS, minor page faults.
#   bash scripts/bench_heap_pages.sh [ROUNDS=2] [CONFIGS="medium medium-336 7b-4layers"] [MODES="train score"]
#   MOTIF_BENCH_ARGS="--set model.weights=D/ckpt ..." adds arguments to every run.
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-2}
CONFIGS=${2:-"medium medium-336 7b-4layers"}
MODES=${3:-"train score"}
BIN=${MOTIF_BIN:-build/cli/motif}
command -v /usr/bin/time >/dev/null 2>&1 || {
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends time >/dev/null
}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
echo "kernel transparent huge pages: $(cat /sys/kernel/mm/transparent_hugepage/enabled 2>/dev/null || echo absent)"
echo
# mean FILE [FORMAT]: the mean of the numbers in FILE, one per line.
mean() { awk -v f="${2:-%.3f}" '{s+=$1} END {printf f, s/NR}' "$1"; }
echo "| config | mode | heap | step s | % of peak | peak RSS MB | minor faults | huge vs 4 KiB |"
echo "|---|---|---|---:|---:|---:|---:|---:|"
for config in $CONFIGS; do
  for mode in $MODES; do
    for round in $(seq "$ROUNDS"); do
      for pages in huge small; do
        env=""; [ "$pages" = small ] && env="MOTIF_HUGE_PAGES=0"
        # shellcheck disable=SC2086
        env $env /usr/bin/time -f "faults %R" -o "$work/time" "$BIN" bench --config "configs/bench/$config.yaml" \
          --mode "$mode" --no-bf16-deviation ${MOTIF_BENCH_ARGS:-} >"$work/out" 2>"$work/err" || {
          cat "$work/err" >&2; exit 1; }
        grep -oP '^\| step time \| \K[0-9.]+' "$work/out" >>"$work/$config.$mode.$pages.step"
        grep -oP '= \K[0-9.]+(?=% of the)' "$work/out" >>"$work/$config.$mode.$pages.share"
        grep -oP '^\| peak RSS \| \K[0-9]+' "$work/out" >>"$work/$config.$mode.$pages.rss"
        grep -oP '^faults \K[0-9]+' "$work/time" >>"$work/$config.$mode.$pages.faults"
      done
    done
    huge=$(mean "$work/$config.$mode.huge.step") small=$(mean "$work/$config.$mode.small.step")
    for pages in huge small; do
      label="huge pages"; ratio=$(awk -v a="$small" -v b="$huge" 'BEGIN {printf "%.2f×", a/b}')
      [ "$pages" = small ] && label="4 KiB pages" && ratio=""
      echo "| $config | $mode | $label | $(mean "$work/$config.$mode.$pages.step") | $(mean "$work/$config.$mode.$pages.share" %.1f)" \
           "| $(mean "$work/$config.$mode.$pages.rss" %.0f) | $(mean "$work/$config.$mode.$pages.faults" %.0f) | $ratio |"
    done
  done
done
