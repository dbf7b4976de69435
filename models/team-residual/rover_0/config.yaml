algo: sac
mode: residual
learner: rover_0
suite: failure
steps: 30000
seed: 0
out: runs/team-rover
checkpoint_every: 6000
torch_threads: 1
progress_bar: false
max_minutes: null
hyper:
  learning_rate: 0.0003
  buffer_size: 200000
  learning_starts: 256
  batch_size: 256
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch:
    - 256
    - 256
partners:
  drone_0: models/team-residual/drone_0
init_from: null
env:
  action_repeat: 12
  reward: team
  time_limit_s: null
  reward_weights:
    link: 0.0
    time: 0.0
  history: 1
  history_stride: 1
residual:
  scale: 0.3
  include_base_action: true
  features: threat
  zero_init: true
  gate: true
  gate_min_speed: 0.35
  gate_max_distance: 2.0
normalize:
  obs: true
  reward: false
  clip_obs: 10.0
eval:
  every: 6000
  episodes: 40
  seed: 1000
  time_limit_s: null
expert_digest: e915b7e17a95
versions:
  python: 3.11.7
  torch: 2.13.0+cpu
  stable_baselines3: 2.9.2
