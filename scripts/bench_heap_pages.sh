#!/usr/bin/env bash
# What the heap's transparent huge pages and its copies of the weights buy (cli/huge_page_heap.h,
# train::frozen_weights_to_heap; a benchmark, not part of CI): runs `motif bench` once per variant,
# alternating ROUNDS times per config and mode (the settings are per process, so variants cannot
# share one run; alternating keeps the machine's drift out of the ratios), and prints one Markdown
# table: mean step seconds, % of the GEMM peak, peak RSS, minor page faults, and each variant's
# step time against the first variant's.
#   bash scripts/bench_heap_pages.sh [ROUNDS=2] [CONFIGS="medium medium-336 7b-4layers"] [MODES="train score"]
#   MOTIF_BENCH_ARGS="--set model.weights=D/ckpt ..." adds arguments to every run.
#   MOTIF_BENCH_VARIANTS (default "huge small"), from:
#     huge       the defaults: the heap on huge pages, the frozen decoder weights copied into it
#     small      the heap on 4 KiB pages (MOTIF_HUGE_PAGES=0)
#     mapped     the frozen weights left as loaded, mapped from the checkpoint (MOTIF_HEAP_WEIGHTS=0)
#     bf16-lora  the LoRA branch on the bf16 GEMM (--lora-dtype bf16; training: train.bf16_lora)
set -euo pipefail
cd "$(dirname "$0")/.."
ROUNDS=${1:-2}
CONFIGS=${2:-"medium medium-336 7b-4layers"}
MODES=${3:-"train score"}
VARIANTS=${MOTIF_BENCH_VARIANTS:-"huge small"}
BIN=${MOTIF_BIN:-build/cli/motif}
command -v /usr/bin/time >/dev/null 2>&1 || {
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends time >/dev/null
}
# settings VARIANT: "ENV ARGS" for one variant (either may be "-": none).
settings() {
  case $1 in
    huge) echo "- -" ;;
    small) echo "MOTIF_HUGE_PAGES=0 -" ;;
    mapped) echo "MOTIF_HEAP_WEIGHTS=0 -" ;;
    bf16-lora) echo "- --lora-dtype=bf16" ;;
    *) echo "bench_heap_pages: unknown variant $1 (huge small mapped bf16-lora)" >&2; return 1 ;;
  esac
}
for variant in $VARIANTS; do settings "$variant" >/dev/null; done
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
echo "kernel transparent huge pages: $(cat /sys/kernel/mm/transparent_hugepage/enabled 2>/dev/null || echo absent)"
echo
# mean FILE [FORMAT]: the mean of the numbers in FILE, one per line.
mean() { awk -v f="${2:-%.3f}" '{s+=$1} END {printf f, s/NR}' "$1"; }
first=${VARIANTS%% *}
echo "| config | mode | variant | step s | % of peak | peak RSS MB | minor faults | step vs $first |"
echo "|---|---|---|---:|---:|---:|---:|---:|"
for config in $CONFIGS; do
  for mode in $MODES; do
    for round in $(seq "$ROUNDS"); do
      for variant in $VARIANTS; do
        read -r env args <<<"$(settings "$variant")"
        [ "$env" != - ] || env=""
        [ "$args" != - ] || args=""
        # shellcheck disable=SC2086
        env $env /usr/bin/time -f "faults %R" -o "$work/time" "$BIN" bench --config "configs/bench/$config.yaml" \
          --mode "$mode" --no-bf16-deviation $args ${MOTIF_BENCH_ARGS:-} >"$work/out" 2>"$work/err" || {
          cat "$work/err" >&2; exit 1; }
        grep -oP '^\| step time \| \K[0-9.]+' "$work/out" >>"$work/$config.$mode.$variant.step"
        grep -oP '= \K[0-9.]+(?=% of the)' "$work/out" >>"$work/$config.$mode.$variant.share"
        grep -oP '^\| peak RSS \| \K[0-9]+' "$work/out" >>"$work/$config.$mode.$variant.rss"
        grep -oP '^faults \K[0-9]+' "$work/time" >>"$work/$config.$mode.$variant.faults"
      done
    done
    base=$(mean "$work/$config.$mode.$first.step")
    for variant in $VARIANTS; do
      step=$(mean "$work/$config.$mode.$variant.step")
      ratio=""; [ "$variant" = "$first" ] || ratio=$(awk -v a="$step" -v b="$base" 'BEGIN {printf "%.2f×", a/b}')
      echo "| $config | $mode | $variant | $step | $(mean "$work/$config.$mode.$variant.share" %.1f)" \
           "| $(mean "$work/$config.$mode.$variant.rss" %.0f) | $(mean "$work/$config.$mode.$variant.faults" %.0f) | $ratio |"
    done
  done
done
