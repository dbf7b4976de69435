# Team residual, rover part: a threat-gated SAC residual on the rover's expert follower
# (impedance link + obstacle links + avoidance), learning from the goal-frame threat view
# (agents/residual/threat_view.py; a rover's (speed, yaw rate) correction is in its body frame).
# The residual acts only while an obstacle at >= 0.35 m/s is within 2 m of the rover; each
# correction is held 0.25 s (action repeat 12) while the expert acts every 1/48 s.
# Trained with the expert drone (the rover residual alone); add
#   partners: {drone_0: models/team-residual/drone_0}
# to train it on top of the team's drone residual instead.
algo: sac
mode: residual
learner: rover_0
suite: failure
steps: 30000
checkpoint_every: 6000
env: {action_repeat: 12, reward: team, reward_weights: {link: 0.0, time: 0.0}}
residual: {scale: 0.3, include_base_action: true, features: threat, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 2.0}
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
eval: {every: 6000, episodes: 40, seed: 1000}
