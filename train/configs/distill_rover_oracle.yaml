# The rover threat residual learned from the privileged oracle-rover teacher (python -m
# train.distill): the expert rover whose moving-obstacle check knows every mover's true future.
# The teacher's correction of the expert rover's (speed, yaw rate) is the residual's delta,
# decided every env step (action repeat 1) while a fast obstacle is within 4 m (the rover's
# check looks 2 s ahead; crossers move at up to 1.2 m/s). Scale 1.5: the check's alternative
# arcs differ from the nominal command by up to 1.5 in the normalised action. The drone is
# models/distill-drone, the drone residual the rover is to team with. No observation
# normalisation: the view is in metres and m/s.
algo: sac
mode: residual
learner: rover_0
suite: failure
steps: 1
partners: {drone_0: models/distill-drone}
env: {action_repeat: 1}
residual: {scale: 1.5, include_base_action: true, features: threat, zero_init: true, gate: true, gate_min_speed: 0.35, gate_max_distance: 4.0}
normalize: {obs: false, reward: false}
hyper:
  policy_kwargs: {net_arch: [256, 256]}
eval: {every: 0, episodes: 40, seed: 1000}
