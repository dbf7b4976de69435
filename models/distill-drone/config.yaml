algo: sac
mode: residual
learner: drone_0
suite: failure
steps: 1
seed: 0
out: runs/distill-drone2
checkpoint_every: 50000
torch_threads: 1
progress_bar: true
max_minutes: null
hyper:
  policy_kwargs:
    net_arch:
    - 256
    - 256
partners: {}
init_from: null
critic_warmup: 0
num_envs: 1
num_workers: 1
env:
  action_repeat: 1
  reward: team
  time_limit_s: null
  reward_weights: {}
  history: 1
  history_stride: 1
  leader_trail: false
residual:
  scale: 1.0
  include_base_action: true
  features: threat
  zero_init: true
  gate: true
  gate_min_speed: 0.35
  gate_max_distance: 4.0
normalize:
  obs: false
  reward: false
  clip_obs: 10.0
eval:
  every: 0
  episodes: 40
  seed: 1000
  time_limit_s: null
expert_digest: e915b7e17a95
versions:
  python: 3.11.7
  torch: 2.13.0+cpu
  stable_baselines3: 2.9.2
