# The MotIF paper's co-training study on real data: MotIF-1K + LLaVA-1.5-7B (configs/motif-llava-1.5-7b.yaml).
#   motif sweep --config configs/ablations/cotrain.yaml [--out DIR] [--dry-run] [--set k=v ...]
# Placeholders to fill (paths are relative to the working directory):
#   data.root       the unzipped MotIF-1K folder (holds annotations/ and {human,stretch}_motion/)
#   data.manifests  its annotation files; an entry's own "split" wins, else the file's `split:`
#                   (default train). The sweep needs train, val and test demos: give the val/test
#                   lists as their own files with `split: val` / `split: test` if the entries carry none.
#   run.config      weights at checkpoints/llava-v1.5-7b (docs/convert-llava-1.5-7b.md) and the
#                   tokenizer at checkpoints/llama-tokenizer/tokenizer.model
# Cells: human only, robot only with 20/50/100 robot demos, human + robot with 20/50/100. The robot
# subsets are nested prefixes of one seeded order of the robot training demos (subset_seed), the
# same for every training seed; val and test are never subsetted.
kind: cotrain
out: out/sweeps/cotrain
data:
  root: MotIF
  manifests:
    - MotIF/annotations/human_motion_data_info.json
    - MotIF/annotations/stretch_motion_data_info.json
    # - {path: MotIF/annotations/val_motion_data_info.json, split: val}
    # - {path: MotIF/annotations/test_motion_data_info.json, split: test}
shards: {representation: traj, negatives: 10, image_size: 336, negative_pool: split}
run:
  config: configs/motif-llava-1.5-7b.yaml
  overrides: {}
cells:
  - {human: true, robot: 0}
  - {human: false, robot: 20}
  - {human: false, robot: 50}
  - {human: false, robot: 100}
  - {human: true, robot: 20}
  - {human: true, robot: 50}
  - {human: true, robot: 100}
seeds: [0, 1, 2]
subset_seed: 0
eval: {val_split: val, test_split: test, adapter: final, batch_size: 16}
