# Team residual, drone part (the rover runs the expert): the threat-gated SAC residual of
# threat_residual_drone_sac.yaml, on the issue-12 expert (default profile), with a fixed budget
# of 36,000 decisions and a validation point every 6,000. The rover part,
# team_residual_rover_sac.yaml, is then trained with this run's best model as its partner.
algo: sac
mode: residual
learner: drone_0
suite: failure
steps: 36000
checkpoint_every: 6000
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
eval: {every: 6000, episodes: 40, seed: 1000}
