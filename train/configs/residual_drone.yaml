# Residual on the drone's APF (the expert rover follows). PPO; decisions at 6 Hz (action
# repeat 8: the expert still acts every 1/48 s, the correction is held), so exploration noise
# is correlated over 1/6 s and an episode is ~200 decisions.
algo: ppo
mode: residual
learner: drone_0
suite: failure
steps: 600000
checkpoint_every: 20000
env: {action_repeat: 8, reward: team, reward_weights: {time: -0.01, link: -0.05}}
residual: {scale: 0.5, include_base_action: true}
hyper:
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
eval: {every: 20000, episodes: 25, seed: 1000}
