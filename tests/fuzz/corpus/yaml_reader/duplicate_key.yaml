max_steps: 10
max_steps: 20
