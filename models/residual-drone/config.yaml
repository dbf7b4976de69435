algo: ppo
mode: residual
learner: drone_0
suite: failure
steps: 600000
seed: 0
out: runs/rd-r8
checkpoint_every: 20000
torch_threads: 1
progress_bar: false
hyper:
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
env:
  action_repeat: 8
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
  every: 20000
  episodes: 25
  seed: 1000
  time_limit_s: null
expert_digest: 66e8ebfd9104
versions:
  python: 3.11.7
  torch: 2.13.0+cpu
  stable_baselines3: 2.9.2
