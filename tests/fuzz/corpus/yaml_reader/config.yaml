max_steps: 10
lr: 0.001
enabled: true
name: tiny
target_modules: [q_proj, v_proj]
train: {batch_size: 2}
