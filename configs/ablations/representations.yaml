# The MotIF paper's motion-representation study on real data: MotIF-1K + LLaVA-1.5-7B.
#   motif sweep --config configs/ablations/representations.yaml [--out DIR] [--dry-run] [--set k=v ...]
# One run per representation (raw, storyboard-2/4/9, flow, traj), each trained on every human and
# robot training demo and evaluated on its own full val/test pairs. Placeholders as in cotrain.yaml.
kind: representations
out: out/sweeps/representations
data:
  root: MotIF
  manifests:
    - MotIF/annotations/human_motion_data_info.json
    - MotIF/annotations/stretch_motion_data_info.json
    # - {path: MotIF/annotations/val_motion_data_info.json, split: val}
    # - {path: MotIF/annotations/test_motion_data_info.json, split: test}
shards: {negatives: 10, image_size: 336, negative_pool: split, max_video_frames: 64}
representations: [raw, storyboard-2, storyboard-4, storyboard-9, flow, traj]
run:
  config: configs/motif-llava-1.5-7b.yaml
  overrides: {}
seeds: [0]
eval: {val_split: val, test_split: test, adapter: final, batch_size: 16}
