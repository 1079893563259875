# The motion-representation study on the embedded demo model (configs/demo.yaml, random init) and
# `motif synth` data: offline, minutes on 2 cores (measured figure in README "Ablations: motif sweep").
#   motif sweep --config configs/ablations/representations-synth.yaml
kind: representations
out: out/sweeps/representations-synth
data:
  synth: {human: 80, robot: 80, seed: 1, frame_size: 128, frames: 24}
shards: {negatives: 10, image_size: 56, negative_pool: split, max_video_frames: 24}
representations: [raw, storyboard-2, storyboard-4, storyboard-9, flow, traj]
run:
  config: configs/demo.yaml
  overrides:
    train: {max_steps: 100, threads: 1, log_every: 50}
    eval: {every_steps: 100, max_items: 64}   # only at the end
    checkpoint: {every_steps: 50, keep_last: 1}
seeds: [0]
eval: {val_split: val, test_split: test, adapter: final, batch_size: 64}
