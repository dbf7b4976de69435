# Threat-gated residual on the drone's APF, PPO, learning from the compact goal-frame
# threat view (agents/residual/threat_view.py: the fast obstacles, the two nearest
# obstacles, the expert's action, all in the route's frame; the correction is read in that
# frame too). Gate, hold, scale and reward as in gated_residual_drone_ppo.yaml.
algo: ppo
mode: residual
learner: drone_0
suite: failure
steps: 400000
checkpoint_every: 10000
env: {action_repeat: 24, reward: team, reward_weights: {link: 0.0, time: 0.0}}
residual: {scale: 0.7, include_base_action: true, features: threat, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 2.0}
hyper:
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  policy_kwargs: {log_std_init: -0.5}
eval: {every: 10000, episodes: 40, seed: 1000}
