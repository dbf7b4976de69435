"""Replacement learners bootstrapped from the expert, on Stable-Baselines3's own policies.

- ``history``: the frame stack a learner of a stateful expert sees (wrapper, stacker, loader).
- ``data``: expert demonstrations as Minari datasets (written by ``python -m train.collect``).
- ``bc``: behaviour cloning (MSE or log-likelihood on the SB3 policy's action distribution).
- ``dagger``: learner rollouts relabelled by the expert running alongside, aggregated, retrained.
- ``warm_start``: an RL run started from a clone's weights and observation statistics.

The ``imitation`` library pins gymnasium 0.29 and SB3 2.2, so none of this uses it. Import the
modules themselves (``agents.sb3`` imports ``history``; ``bc`` imports ``agents.sb3``).
"""
