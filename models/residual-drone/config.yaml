algo: ppo
mode: residual
learner: drone_0
suite: failure
steps: 400000
seed: 0
out: runs/rd3-2hz
checkpoint_every: 10000
torch_threads: 1
progress_bar: false
max_minutes: 55.0
hyper:
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  policy_kwargs:
    log_std_init: -0.5
env:
  action_repeat: 24
  reward: team
  time_limit_s: null
residual:
  scale: 0.5
  include_base_action: true
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
eval:
  every: 10000
  episodes: 25
  seed: 1000
  time_limit_s: null
expert_digest: 332e4d4bcc0a
versions:
  python: 3.11.7
  torch: 2.13.0+cpu
  stable_baselines3: 2.9.2
