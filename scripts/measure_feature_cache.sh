#!/usr/bin/env bash
# Feature-cache measurement (docs/training.md, "Feature cache"): cache build throughput and motif eval time with
# and without the cache, on the demo model (configs/models/demo.yaml) and `motif synth` data.
set -euo pipefail
cd "$(dirname "$0")/.."
M=build/cli/motif
O=${MOTIF_OUT:-out/feature-cache}
rm -rf $O; mkdir -p $O
$M synth --out $O/data --human 100 --robot 100 --seed 1 > $O/synth.log 2>&1
$M build-shards --manifest $O/data/manifest.json --root $O/data --out $O/shards --representation traj --negatives 10 --image-size 56 > $O/shards.log 2>&1
# A demo-model run folder (1 step) so motif eval --run works.
$M train --config configs/demo.yaml --set data.shards=$O/shards --set train.max_steps=1 --set eval.max_items=16 --out $O/run > $O/train.log 2>&1
$M cache-features --shards $O/shards --run $O/run --threads 1 2>&1 | tee $O/cache.log | tail -3
$M eval --run $O/run --shards $O/shards --split val --feature-cache off --out $O/eval-off 2>&1 | tee $O/eval-off.log | grep -E "scored|summary"
$M eval --run $O/run --shards $O/shards --split val --feature-cache require --out $O/eval-on 2>&1 | tee $O/eval-on.log | grep -E "scored|summary|cached"
