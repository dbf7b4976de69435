# Threat-gated residual on the drone's APF, SAC, learning from the compact goal-frame
# threat view (agents/residual/threat_view.py: the fast obstacles, the two nearest
# obstacles, the expert's action, all in the route's frame; the correction is read in that
# frame too). Gate, hold, scale and reward as in gated_residual_drone_sac.yaml.
algo: sac
mode: residual
learner: drone_0
suite: failure
steps: 400000
checkpoint_every: 10000
env: {action_repeat: 24, reward: team, reward_weights: {link: 0.0, time: 0.0}}
residual: {scale: 0.7, include_base_action: true, features: threat, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 2.0}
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
