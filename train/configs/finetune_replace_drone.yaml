# RL fine-tuning of the cloned drone (python -m train.imitate, BC + DAgger, Gaussian
# likelihood loss so the clone's own action std starts the exploration): PPO with a small
# learning rate and clip range so the first updates, made while the value function is still
# untrained, cannot undo the clone. Decisions at 48 Hz (action repeat 1) as the clone.
# python -m train --config train/configs/finetune_replace_drone.yaml --init-from runs/imitate-drone4 --out runs/ft-drone
algo: ppo
mode: replace
learner: drone_0
suite: paper-dynamic
steps: 600000
checkpoint_every: 30000
env: {action_repeat: 1, reward: team, reward_weights: {time: -0.002, link: 0.0}}
normalize: {obs: true, reward: false}
hyper:
  learning_rate: 5.0e-5
  n_steps: 2048
  batch_size: 256
  n_epochs: 5
  gamma: 0.995
  clip_range: 0.1
  policy_kwargs: {net_arch: [256, 256]}
eval: {every: 30000, episodes: 20, seed: 1000}
