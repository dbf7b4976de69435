# Tiny budget for tests: short episodes, few steps.
suite: smoke
steps: 64
checkpoint_every: 32
progress_bar: false
env: {action_repeat: 2, time_limit_s: 1.0}
hyper: {n_steps: 32, batch_size: 16, n_epochs: 1}
eval: {every: 64, episodes: 1, seed: 1000, time_limit_s: 1.0}
