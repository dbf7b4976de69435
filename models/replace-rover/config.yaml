algo: ppo
mode: replace
learner: rover_0
suite: paper-dynamic
steps: 100000
seed: 0
out: runs/imitate-rover2r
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
  action_repeat: 2
  reward: team
  time_limit_s: null
  reward_weights: {}
  history: 8
  history_stride: 6
  leader_trail: false
residual:
  scale: 0.5
  include_base_action: true
  features: full
  zero_init: false
  gate: false
  gate_min_speed: 0.35
  gate_max_distance: 2.0
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
eval:
  every: 50000
  episodes: 25
  seed: 1000
  time_limit_s: null
expert_digest: e915b7e17a95
versions:
  python: 3.11.7
  torch: 2.13.0+cpu
  stable_baselines3: 2.9.2
