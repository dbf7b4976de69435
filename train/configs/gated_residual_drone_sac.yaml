# Threat-gated residual on the drone's APF, SAC (the expert rover follows). The learner decides
# only while an obstacle moving at >= 0.35 m/s is within 2 m of the drone (about 24 decisions
# per failure episode instead of ~70); elsewhere the expert's action runs unchanged, so
# exploration and credit assignment are spent on the crossing. Each decision is held 0.5 s
# (action repeat 24; the expert still acts every 1/48 s). Scale 0.7: the correction can stop
# the drone and back it off. Reward: the team's, without the per-step time and link terms (with
# them a 30 s success can score below an early collision): progress, -10 per collision, +10 goal.
algo: sac
mode: residual
learner: drone_0
suite: failure
steps: 400000
checkpoint_every: 10000
env: {action_repeat: 24, reward: team, reward_weights: {link: 0.0, time: 0.0}}
residual: {scale: 0.7, include_base_action: true, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 2.0}
normalize: {obs: true, reward: false}
hyper:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 256
  batch_size: 256
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: {net_arch: [256, 256]}
eval: {every: 10000, episodes: 40, seed: 1000}
