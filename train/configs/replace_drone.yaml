# The drone learned from scratch (the expert rover follows it). PPO, same budget and decision
# rate (action repeat 8) as the residual, exploration std 1.
algo: ppo
mode: replace
learner: drone_0
suite: failure
steps: 600000
checkpoint_every: 20000
env: {action_repeat: 8, reward: team, reward_weights: {time: -0.01, link: -0.05}}
hyper:
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  policy_kwargs: {log_std_init: 0.0}
eval: {every: 20000, episodes: 25, seed: 1000}
