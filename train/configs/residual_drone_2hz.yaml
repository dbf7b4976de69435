# Residual on the drone's APF (the expert rover follows), decisions at 2 Hz (action repeat 24:
# the expert still acts every 1/48 s, the correction is held for 0.5 s). Held corrections with
# a larger exploration std (0.6) shift the drone's timing by tens of centimetres, enough to
# change whether the fast crossing obstacle meets it; white noise at 6-12 Hz barely does.
algo: ppo
mode: residual
learner: drone_0
suite: failure
steps: 400000
checkpoint_every: 10000
env: {action_repeat: 24, reward: team, reward_weights: {time: -0.01, link: -0.05}}
residual: {scale: 0.5, include_base_action: true}
hyper:
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.95
  policy_kwargs: {log_std_init: -0.5}
eval: {every: 10000, episodes: 25, seed: 1000}
