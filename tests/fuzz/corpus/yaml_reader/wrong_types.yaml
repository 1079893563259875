max_steps: ten
lr: [1]
train: {batch_size: x, extra: 1}
