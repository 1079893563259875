# The embedded default (scripts/demo.sh): the `demo` architecture (configs/models/demo.yaml),
# randomly initialised — there are no pretrained weights offline — trained on `motif synth` traj
# shards. Because nothing is pretrained, the whole tiny model trains (vision tower, LLM and
# projector, plus LoRA on q,k,v,o,gate,up,down); the MotIF recipe for real weights is
# configs/motif-llava-1.5-7b.yaml (frozen tower and LLM, LoRA + projector only).
# Positives are weighted 10x so the 1:10 positive:negative pairs do not collapse a random model
# onto "always 0" (MotIF's pretrained LLaVA does not need this).
model: {preset: demo, init_seed: 1}
tokenizer: tests/fixtures/hf-tiny/tokenizer/tokenizer.model
lora: {r: 8, alpha: 16, dropout: 0.05}
trainable: {projector: true, vision_tower: true, language_model: true}
optim: {lr: 1.0e-3, projector_lr: 1.0e-3, weight_decay: 0.0, max_grad_norm: 1.0}
schedule: {name: cosine, warmup_ratio: 0.03}
data: {shards: out/demo/shards, train_split: train, val_split: val}
train: {batch_size: 16, grad_accum: 1, epochs: 1, max_steps: 1200, seed: 0, threads: 1, loss: answer,
        positive_weight: 10, log_every: 50}
eval: {every_steps: 400, split: val, metric: f1, batch_size: 64}
checkpoint: {every_steps: 400, keep_last: 1}
output: {dir: out/demo/run}
