"""SB3 training runs (replace | residual) for HetSwarm agents; run as ``python -m train``.

A program of the repository (not installed). Modules: ``config`` (TrainConfig), ``envs`` (the
wrapper stack), ``rundir`` (new / resume / refuse), ``callbacks`` (held-out evaluation),
``runner`` (one run), ``evaluate`` (rollouts, Wilson CI), ``bench`` (fps benchmark),
``compare`` (expert vs learned on held-out failure seeds), ``curve`` (learning-curve figures).
"""
