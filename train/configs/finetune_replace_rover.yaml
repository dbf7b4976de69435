# RL fine-tuning of the cloned rover (python -m train.imitate --leader-trail --loss nll: BC + 4
# DAgger rounds on 8 frames 1/4 s apart with the leader's flown path; models/replace-rover).
# PPO on one env (a leader trail is not batched), small learning rate and clip range; for the
# first critic_warmup decisions only the value function learns (the clone's actor is frozen).
# Decisions at 24 Hz (action repeat 2) as the clone; history and trail must match the clone's.
# python -m train --config train/configs/finetune_replace_rover.yaml --init-from runs/imitate-rover-trail4 --out runs/ft-rover
# (runs/ft-rover1: 25 min, 436k decisions, validation success 0-5% throughout; models/replace-rover/README.md)
algo: ppo
mode: replace
learner: rover_0
suite: paper-dynamic
steps: 600000
checkpoint_every: 40000
num_envs: 1
critic_warmup: 16384
env:
  action_repeat: 2
  history: 8
  history_stride: 6
  leader_trail: true
  reward: team
  reward_weights: {time: -0.002, link: 0.0}
normalize: {obs: true, reward: false}
hyper:
  learning_rate: 3.0e-5
  n_steps: 2048
  batch_size: 512
  n_epochs: 5
  gamma: 0.995
  clip_range: 0.1
  policy_kwargs: {net_arch: [256, 256]}
eval: {every: 40000, episodes: 20, seed: 1000}
