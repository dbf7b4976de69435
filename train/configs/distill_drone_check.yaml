# The drone threat residual learned from expert+check (python -m train.distill): the teacher's
# correction of the expert's planar command is the residual's delta, decided every env step
# (action repeat 1) while a fast obstacle is within 4 m (the teacher looks 2.5 s ahead, and the
# failure suite's crossers move at up to 1.2 m/s); scale 1 so that delta reaches every
# correction the teacher makes. No observation normalisation: the view is in metres and m/s.
algo: sac
mode: residual
learner: drone_0
suite: failure
steps: 1
env: {action_repeat: 1}
residual: {scale: 1.0, include_base_action: true, features: threat, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 4.0}
normalize: {obs: false, reward: false}
hyper:
  policy_kwargs: {net_arch: [256, 256]}
eval: {every: 0, episodes: 40, seed: 1000}
