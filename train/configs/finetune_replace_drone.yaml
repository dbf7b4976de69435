# RL fine-tuning of the cloned drone (python -m train.imitate: BC + 14 DAgger rounds, Gaussian
# likelihood loss, so the clone's own action std starts the exploration; models/replace-drone).
# PPO over 16 batched worlds with a small learning rate and clip range; for the first
# critic_warmup decisions only the value function learns (the clone's actor is frozen), so the
# first policy updates use a value function fitted to the clone, not a random one.
# Decisions at 48 Hz (action repeat 1) as the clone.
# python -m train --config train/configs/finetune_replace_drone.yaml --init-from models/replace-drone/member-1 --out runs/ft-drone
# (runs/ft-drone9, from runs/imitate-drone9/dagger-14: 22 min, no gain; models/replace-drone/README.md)
algo: ppo
mode: replace
learner: drone_0
suite: paper-dynamic
steps: 600000
checkpoint_every: 40000
num_envs: 16
critic_warmup: 65536
env: {action_repeat: 1, reward: team, reward_weights: {time: -0.002, link: 0.0}}
normalize: {obs: true, reward: false}
hyper:
  learning_rate: 3.0e-5
  n_steps: 256
  batch_size: 512
  n_epochs: 5
  gamma: 0.995
  clip_range: 0.1
  policy_kwargs: {net_arch: [512, 512, 512]}
eval: {every: 40000, episodes: 20, seed: 1000}
