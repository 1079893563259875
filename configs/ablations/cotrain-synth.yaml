# The co-training study on the embedded demo model (configs/demo.yaml, random init) and `motif synth`
# data, 150 steps per cell: 21 min wall for the 7 cells on the 2-core machine under load ~8.5
# (README "Ablations: motif sweep"); raise train.max_steps and seeds for a real study.
#   motif sweep --config configs/ablations/cotrain-synth.yaml
# 140 + 140 synthetic demos give 105 human and 105 robot training demos (val 28, test 42 demos).
kind: cotrain
out: out/sweeps/cotrain-synth
data:
  synth: {human: 140, robot: 140, seed: 1, frame_size: 128, frames: 24}
shards: {representation: traj, negatives: 10, image_size: 56, negative_pool: split}
run:
  config: configs/demo.yaml
  overrides:
    train: {max_steps: 150, threads: 1, log_every: 50}
    eval: {every_steps: 150, max_items: 64}   # only at the end
    checkpoint: {every_steps: 50, keep_last: 1}
cells:
  - {human: true, robot: 0}
  - {human: false, robot: 20}
  - {human: false, robot: 50}
  - {human: false, robot: 100}
  - {human: true, robot: 20}
  - {human: true, robot: 50}
  - {human: true, robot: 100}
seeds: [0]
subset_seed: 0
eval: {val_split: val, test_split: test, adapter: final, batch_size: 64}
