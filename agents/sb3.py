"""Trained Stable-Baselines3 models as ``Policy`` objects, normalisation included.

``load_policy(path, env, agent)`` accepts a run directory written by ``python -m train``, a
shipped model directory under ``models/`` (``config.yaml``, ``model.zip``, ``vecnormalize.npz``)
or one model ``.zip`` inside such a directory (a checkpoint). The recorded config says the
algorithm, the learner agent, the mode (``replace`` or ``residual``: the expert is then composed
internally, on raw observations), the action repeat and, for a replace model, the observation
history (``env.history`` frames ``env.history_stride`` decisions apart, stacked as
``agents.imitation.history`` says; defaults 1 and 1). Mismatches with ``env``/``agent`` and
unreadable files are ``ValueError`` at load time. A model folder is untrusted input: every
field of ``config.yaml`` and ``vecnormalize.npz`` that loading reads is checked for its kind
and range, and the layer sizes the weights claim are checked on the tensors' shapes (layer to
layer and against the env's spaces, within ``MAX_WIDTH``, ``MAX_LAYERS`` and
``MAX_PARAMETERS``) before a network is built; a bad one is a ``ValueError`` naming the file
and the field.

Which model a directory means: ``best/`` (best on the validation seeds during training) if
present, else the top-level ``model.zip`` (end of training), else the latest checkpoint.

Nothing is unpickled by default, so a model folder from someone else cannot run code:

- the network weights are the zip's ``policy.pth``, read with ``torch.load(weights_only=True)``
  (SB3's own ``load`` would also cloudpickle-load the zip's ``data`` entry; it is never read);
- the architecture: the layer widths are read from the weights' shapes and checked against the
  ``net_arch`` that ``config.yaml`` records, the spaces come from ``env`` and the config (mode,
  residual features); the activation is SB3's default (Tanh for PPO, ReLU for SAC/TD3), the only
  one a training config can choose;
- the observation statistics are ``vecnormalize.npz`` (``ckpt_vecnormalize_<n>_steps.npz`` for a
  checkpoint), written by ``save_stats`` at every save. A config with ``normalize.obs: true``
  and no statistics file is refused.

``allow_pickle=True`` (or ``HETSWARM_ALLOW_PICKLE=1`` in the environment) restores SB3's own
``load`` and the pickled ``vecnormalize.pkl``, with a warning: only for folders you trust
(older runs without ``.npz`` files; ``tools/convert_models.py`` converts those once).
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
import pickle
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from agents.base import Policy
from agents.imitation.history import FrameHistory, check_history, stacked_space
from agents.imitation.trail import LeaderTrail
from agents.model_stats import (
    ObsStats,
    check_zip_directory,
    read_stats,
)
from agents.residual.compose import (
    HeldPolicy,
    ResidualPolicy,
    check_scale,
    residual_observation_space,
)
from agents.residual.gate import GateParams, ThreatGate, check_distance, check_speed
from agents.residual.threat_view import ThreatView
from hetswarm_marl.config import read_data_file

log = logging.getLogger(__name__)

ALGOS = ("ppo", "sac", "td3", "recurrent_ppo")
RECURRENT = "recurrent_ppo"
"""sb3-contrib's ``RecurrentPPO`` (``MlpLstmPolicy``): an LSTM before the actor's and the
critic's MLPs, whose state the deployed ``SB3Policy`` carries from decision to decision."""
MODES = ("replace", "residual")
CONFIG_NAME = "config.yaml"
MODEL_NAME = "model.zip"
STATS_NAME = "vecnormalize.npz"
"""Observation statistics in a non-executable format (``save_stats`` / ``read_stats``)."""
PICKLE_STATS_NAME = "vecnormalize.pkl"
"""SB3's pickled ``VecNormalize``: read by ``--resume`` and the ``allow_pickle`` path only."""
WEIGHTS_ENTRY = "policy.pth"
ALLOW_PICKLE_ENV = "HETSWARM_ALLOW_PICKLE"
MAX_WEIGHTS_BYTES = 1 << 30
MAX_PARAMETERS = 1 << 26
"""The most weights (tensor elements: 256 MB of float32) a ``policy.pth`` may hold, counted
from the tensors' shapes before any is read. A shape can claim far more elements than the file
stores (a stride-0 view of one number) and the rebuilt network would allocate them all; the
largest shipped model has 1.1 M."""
MAX_WIDTH = 4096
"""The widest layer (or LSTM hidden size) a loaded network may have (the shipped models' widest
is 512): checked on the weights' shapes before a network is built."""
MAX_LAYERS = 16
"""The most hidden layers of one MLP, LSTM layers or critics a loaded network may have."""
CKPT_RE = re.compile(r"ckpt_(\d+)_steps\.zip$")
MAX_SB3_SEED = 2**32 - 1
"""The largest seed an SB3 model takes: ``set_random_seed`` seeds NumPy's global generator,
which refuses larger ones (a raw "Seed must be between 0 and 2**32 - 1" naming no field)."""

RESIDUAL_FEATURES = ("full", "threat")
RESIDUAL_DEFAULTS: dict[str, Any] = {
    "scale": 0.5,
    "include_base_action": True,
    "features": "full",
    "gate": False,
    "gate_min_speed": GateParams.min_speed,
    "gate_max_distance": GateParams.max_distance,
}
"""What a run config's ``residual`` section means for a key it leaves out: the defaults of
training's ``train.config.ResidualSection`` (a test holds them equal), so a config written by
hand or before a key existed deploys the composition it trained with."""
ENV_DEFAULTS: dict[str, int] = {"action_repeat": 4, "history": 1, "history_stride": 1}
MAX_REPEAT = 4096
"""The longest action repeat a run config may record (85 s at 48 Hz: longer than any episode,
so a larger one would only hold the first decision for ever)."""
"""The same for the ``env`` keys a deployed policy reads (``train.config.EnvSection``)."""

STRUCTURAL_KWARGS = (
    "use_sde",
    "full_std",
    "use_expln",
    "squash_output",
    "clip_mean",
    "share_features_extractor",
    "shared_lstm",
)
"""``policy_kwargs`` (plain values) passed on to the rebuilt policy."""
CHECKED_KWARGS = (
    "net_arch",
    "n_critics",
    "lstm_hidden_size",
    "n_lstm_layers",
    "enable_critic_lstm",
)
"""``policy_kwargs`` read from the weights and checked against the config."""
IGNORED_KWARGS = ("log_std_init", "ortho_init", "optimizer_kwargs", "normalize_images")
"""``policy_kwargs`` that only shape the initial weights or training (overwritten by the
loaded weights)."""


def check_sb3_seed(seed: Any, name: str) -> None:
    """ValueError naming ``name`` unless ``seed`` is an integer in [0, ``MAX_SB3_SEED``]."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SB3_SEED:
        raise ValueError(
            f"{name} must be an integer in [0, 2**32 - 1] (SB3 seeds NumPy's global generator "
            f"with it), got {seed!r:.40}"
        )


def algo_class(name: str) -> type:
    """The SB3 class of ``name`` (ppo, sac, td3; recurrent_ppo from sb3-contrib)."""
    from stable_baselines3 import PPO, SAC, TD3

    if name == RECURRENT:
        return _contrib().RecurrentPPO
    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r}; valid: {list(ALGOS)}")
    return classes[name]


def policy_class(name: str) -> type:
    """The SB3 policy class that ``name``'s ``MlpPolicy`` (``MlpLstmPolicy``) means."""
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy
    from stable_baselines3.td3.policies import TD3Policy

    if name == RECURRENT:
        return _contrib().common.recurrent.policies.RecurrentActorCriticPolicy
    classes = {"ppo": ActorCriticPolicy, "sac": SACPolicy, "td3": TD3Policy}
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r}; valid: {list(ALGOS)}")
    return classes[name]


OFF_POLICY = ("sac", "td3")
"""Algorithms with a replay buffer (saved beside their checkpoints)."""
ON_POLICY = ("ppo", RECURRENT)


def policy_alias(name: str) -> str:
    """The name of ``name``'s MLP policy in SB3's constructors."""
    return "MlpLstmPolicy" if name == RECURRENT else "MlpPolicy"


def _contrib() -> Any:
    try:
        import sb3_contrib
        import sb3_contrib.common.recurrent.policies  # noqa: F401
    except ImportError as exc:
        raise ValueError(
            f"algorithm {RECURRENT!r} needs sb3-contrib (pip install -e '.[train]')"
        ) from exc
    return sb3_contrib


def expert_digest() -> str:
    """sha256 (12 hex) of the expert's source files, recorded so a residual knows its base."""
    import agents.expert as expert_pkg

    h = hashlib.sha256()
    for f in sorted(Path(expert_pkg.__file__).parent.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


class SB3Policy(HeldPolicy):
    """An SB3 model or policy network behind the ``Policy`` protocol; ``stats`` normalises
    its observations (``ObsStats``, a ``VecNormalize`` while training, or None). With
    ``history`` > 1 it decides on ``history`` of its decision observations, ``history_stride``
    decisions apart, stacked as ``agents.imitation.history`` describes (a model trained with
    ``env.history`` and ``env.history_stride``). A recurrent network (``recurrent_ppo``)
    carries its LSTM state from one decision to the next; ``reset`` (an episode start) zeroes
    it. ``trail`` (a model trained with ``env.leader_trail``): the rover's record of its
    leader's path, pushed every env step and appended to each observation before stacking."""

    def __init__(
        self,
        model: Any,
        stats: Any = None,
        repeat: int = 1,
        history: int = 1,
        history_stride: int = 1,
        trail: LeaderTrail | None = None,
    ):
        super().__init__(repeat)
        self.model = model
        self.stats = stats
        self.history = FrameHistory(history, history_stride)
        self.trail = trail
        self.recurrent = is_recurrent(model)
        self.lstm_state: tuple[np.ndarray, np.ndarray] | None = None
        """The LSTM's (hidden, cell) state after the last decision (None: zeros)."""

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.stats is None or not getattr(self.stats, "norm_obs", False):
            return obs
        return self.stats.normalize_obs(obs).astype(np.float32)

    def decide(self, observation: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """One decision on one observation (no hold; a recurrent network's state moves on)."""
        obs = self.normalize(np.asarray(observation, dtype=np.float32))
        if self.recurrent:
            act, self.lstm_state = self.model.predict(
                obs, state=self.lstm_state, deterministic=deterministic
            )
        else:
            act, _ = self.model.predict(obs, deterministic=deterministic)
        return np.clip(np.asarray(act, dtype=np.float32), -1.0, 1.0)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = self._begin(observation, episode_start)
        if self.trail is not None:
            obs = self.trail.push(obs)
        if self._due():
            self._held = self.decide(self.history.push(obs), deterministic)
        self._tick()
        return self._held.copy(), state

    def reset(self) -> None:
        self._forget()
        self.history.reset()
        if self.trail is not None:
            self.trail.reset()
        self.lstm_state = None


def is_recurrent(model: Any) -> bool:
    """Whether ``model`` (an SB3 model or policy) is a recurrent (LSTM) one."""
    policy = getattr(model, "policy", model)
    return getattr(policy, "lstm_actor", None) is not None


def read_config(path: Path) -> dict[str, Any]:
    """The run config (YAML mapping) at ``path``; ValueError if absent or unreadable. A model
    folder is untrusted input: the file is read within ``read_data_file``'s size, nesting and
    alias-expansion limits (a 1 GB file or an alias bomb fails fast, naming the file)."""
    if not path.is_file():
        raise ValueError(f"no {CONFIG_NAME} at {path.parent}: not a training run or model dir")
    cfg = read_data_file(path, "model config")
    if not isinstance(cfg, dict):
        raise ValueError(f"{path}: expected a mapping")
    return cfg


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The checkpoint with the most steps in ``run_dir/checkpoints``, or None."""
    found = [
        (int(m.group(1)), p)
        for p in (run_dir / "checkpoints").glob("ckpt_*_steps.zip")
        if (m := CKPT_RE.search(p.name))
    ]
    return max(found)[1] if found else None


def stats_path(model_path: Path, suffix: str = ".npz") -> Path:
    """Where the statistics saved with ``model_path`` (checkpoint or model dir) belong."""
    m = CKPT_RE.search(model_path.name)
    if m:
        return model_path.with_name(f"ckpt_vecnormalize_{m.group(1)}_steps{suffix}")
    return model_path.with_name(Path(STATS_NAME).stem + suffix)


def stats_for(model_path: Path, suffix: str = ".npz") -> Path | None:
    """The statistics file saved with ``model_path`` (``.npz``; ``.pkl`` for SB3's pickle),
    or None."""
    cand = stats_path(model_path, suffix)
    return cand if cand.is_file() else None


def resolve(path: str | Path) -> tuple[Path, Path]:
    """(model zip, config file) that ``path`` means (see the module docstring)."""
    path = Path(path)
    if path.is_file():
        for d in (path.parent, path.parent.parent):
            if (d / CONFIG_NAME).is_file():
                return path, d / CONFIG_NAME
        raise ValueError(f"{path}: no {CONFIG_NAME} beside it or in its parent directory")
    if not path.is_dir():
        raise ValueError(f"policy path {path} does not exist")
    for cand in (path / "best" / MODEL_NAME, path / MODEL_NAME, latest_checkpoint(path)):
        if cand is not None and cand.is_file():
            return cand, path / CONFIG_NAME
    raise ValueError(f"{path}: no model.zip, best/model.zip or checkpoint in this directory")


# --- pickle-free loading --------------------------------------------------------------------


def read_weights(algo: str, model_path: Path) -> dict[str, Any]:
    """The policy's state dict from the zip's ``policy.pth`` (tensors only, never code);
    ValueError if it claims more than ``MAX_PARAMETERS`` weights or holds non-finite ones."""
    import torch

    try:
        check_zip_directory(model_path)
        with zipfile.ZipFile(model_path) as z:
            info = z.getinfo(WEIGHTS_ENTRY)
            if info.file_size > MAX_WEIGHTS_BYTES:
                raise ValueError(f"{WEIGHTS_ENTRY} is {info.file_size} bytes, over the limit")
            raw = z.read(info)
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except Exception as exc:  # zipfile, KeyError, torch's refusal of non-tensor content
        raise ValueError(f"cannot load {algo} model from {model_path}: {exc}") from exc
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise ValueError(f"cannot load {algo} model from {model_path}: not a state dict")
    total = sum(v.numel() for v in state.values())
    if total > MAX_PARAMETERS:  # before any pass over the values: a shape can claim terabytes
        raise ValueError(
            f"{model_path}: {WEIGHTS_ENTRY} claims {total} weights, over the limit of "
            f"{MAX_PARAMETERS}"
        )
    bad = [k for k, v in state.items() if v.is_floating_point() and not torch.isfinite(v).all()]
    if bad:
        raise ValueError(f"{model_path}: non-finite weights in {bad[:3]}")
    return state


class Layer(NamedTuple):
    """A Linear layer's weight in a state dict: its key, outputs and inputs."""

    key: str
    out: int
    inp: int


def _layer(state: dict[str, Any], key: str) -> Layer:
    shape = tuple(state[key].shape)
    if len(shape) != 2:
        raise ValueError(f"{key:.80} has shape {shape}, not (outputs, inputs)")
    return Layer(key, int(shape[0]), int(shape[1]))


def _linears(state: dict[str, Any], prefix: str) -> list[Layer]:
    """The Linear layers ``<prefix>.<i>.weight`` of a Sequential, in order."""
    pat = re.compile(rf"^{re.escape(prefix)}\.(\d+)\.weight$")
    found = sorted((int(m.group(1)), k) for k in state if (m := pat.match(k)))
    return [_layer(state, k) for _, k in found]


def _linear(state: dict[str, Any], key: str) -> list[Layer]:
    return [_layer(state, key)] if key in state else []


def _check_chain(layers: list[Layer], inputs: int, outputs: int | None = None) -> None:
    """ValueError unless the MLP ``layers`` (its head last) takes ``inputs``, each layer takes
    what the one before gives, every width is in [1, ``MAX_WIDTH``], there are at most
    ``MAX_LAYERS`` hidden layers and the head gives ``outputs`` (if given). Only shapes are
    read: a hostile file is refused before a network of its sizes is allocated."""
    if len(layers) > MAX_LAYERS + 1:
        raise ValueError(
            f"{layers[0].key:.80}: {len(layers) - 1} hidden layers, over the limit of {MAX_LAYERS}"
        )
    if inputs < 1:
        raise ValueError(f"{layers[0].key:.80} takes {inputs} inputs")
    for layer in layers:
        if layer.inp != inputs:
            raise ValueError(
                f"{layer.key:.80} has shape ({layer.out}, {layer.inp}): it takes {layer.inp} "
                f"inputs where the layer before gives {inputs}"
            )
        if not 1 <= layer.out <= MAX_WIDTH:
            raise ValueError(f"{layer.key:.80} has {layer.out} outputs, outside [1, {MAX_WIDTH}]")
        inputs = layer.out
    if outputs is not None and inputs != outputs:
        raise ValueError(f"{layers[-1].key:.80} gives {inputs} outputs, expected {outputs}")


def network_shape(algo: str, state: dict[str, Any]) -> dict[str, Any]:
    """Observation size, action size, hidden widths (actor, critic) and critic count that the
    weights of an SB3 ``MlpPolicy`` of ``algo`` imply; ValueError if they are not one, or
    one too large to rebuild (``_check_chain``, ``_check_lstm``), naming the tensor."""
    lstm = _lstm_shape(state) if algo == RECURRENT else None
    if algo in ON_POLICY:
        actor = _linears(state, "mlp_extractor.policy_net") + _linear(state, "action_net.weight")
        critic = _linears(state, "mlp_extractor.value_net") + _linear(state, "value_net.weight")
    else:
        head = _linear(state, "actor.mu.weight") if algo == "sac" else []
        actor = _linears(state, "actor.latent_pi" if algo == "sac" else "actor.mu") + head
        critic = _linears(state, "critic.qf0")
    what = f"the weights are not those of an SB3 {algo} {policy_alias(algo)}"
    if not actor or (algo == RECURRENT and lstm is None):
        raise ValueError(what)
    obs_dim = actor[0].inp if lstm is None else _check_lstm(state, lstm)
    features = actor[0].inp if lstm is None else lstm["lstm_hidden_size"]
    _check_chain(actor, features)
    act_dim = actor[-1].out
    if not critic:
        head = "value_net.weight" if algo in ON_POLICY else "critic.qf0"
        raise ValueError(f"{what}: there is no {head}")
    _check_chain(critic, features if algo in ON_POLICY else obs_dim + act_dim, 1)
    return {
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "pi": [layer.out for layer in actor[:-1]],
        "critic": [layer.out for layer in critic[:-1]],
        "n_critics": None if algo in ON_POLICY else _critic_count(state, critic),
        "lstm": lstm,
    }


def _critic_count(state: dict[str, Any], first: list[Layer]) -> int:
    """How many Q-networks ``critic.qf<k>`` the weights hold; ValueError unless they are
    ``qf0`` .. ``qf<n-1>``, at most ``MAX_LAYERS``, each of ``first``'s (``qf0``'s) shapes."""
    found = {int(m.group(1)) for k in state if (m := re.match(r"critic\.qf(\d+)\.", k))}
    if len(found) > MAX_LAYERS or found != set(range(len(found))):
        raise ValueError(
            f"critic.qf<k>: {len(found)} critics numbered up to {max(found)}; expected "
            f"qf0 to qf<n-1>, at most {MAX_LAYERS}"
        )
    shapes = [(layer.out, layer.inp) for layer in first]
    for k in sorted(found):
        got = [(layer.out, layer.inp) for layer in _linears(state, f"critic.qf{k}")]
        if got != shapes:
            raise ValueError(f"critic.qf{k} has layers {got}, critic.qf0 {shapes}")
    return len(found)


def _lstm_shape(state: dict[str, Any]) -> dict[str, Any] | None:
    """The LSTM ``policy_kwargs`` (hidden size, layers, critic LSTM) that a
    ``RecurrentActorCriticPolicy``'s weights imply (``lstm_actor.weight_ih_l<k>``: (4 * hidden,
    input)); None if there is no actor LSTM."""
    first = state.get("lstm_actor.weight_ih_l0")
    if first is None or first.ndim != 2 or first.shape[0] % 4:
        return None
    layers = sum(1 for k in state if re.fullmatch(r"lstm_actor\.weight_ih_l\d+", k))
    return {
        "lstm_hidden_size": int(first.shape[0] // 4),
        "n_lstm_layers": layers,
        "enable_critic_lstm": "lstm_critic.weight_ih_l0" in state,
    }


def _check_lstm(state: dict[str, Any], lstm: dict[str, Any]) -> int:
    """The observation size of the actor LSTM ``lstm`` (``_lstm_shape``); ValueError unless
    its hidden size is in [1, ``MAX_WIDTH``], it has at most ``MAX_LAYERS`` layers and every
    layer's weights (the critic LSTM's too) have the shapes an ``nn.LSTM`` of them has."""
    hidden, layers = lstm["lstm_hidden_size"], lstm["n_lstm_layers"]
    if not 1 <= hidden <= MAX_WIDTH or layers > MAX_LAYERS:
        raise ValueError(
            f"lstm_actor: hidden size {hidden} and {layers} layers; at most {MAX_WIDTH} "
            f"and {MAX_LAYERS}"
        )
    obs_dim = int(state["lstm_actor.weight_ih_l0"].shape[1])
    prefixes = ["lstm_actor"] + (["lstm_critic"] if lstm["enable_critic_lstm"] else [])
    for prefix, k, kind in (
        (p, k, kind) for p in prefixes for k in range(layers) for kind in ("ih", "hh")
    ):
        key = f"{prefix}.weight_{kind}_l{k}"
        want = (4 * hidden, obs_dim if kind == "ih" and k == 0 else hidden)
        if key not in state:
            raise ValueError(f"{key} is missing ({prefix} of {layers} layers)")
        got = tuple(state[key].shape)
        if got != want:
            raise ValueError(f"{key} has shape {got}, expected {want} (hidden size {hidden})")
    if obs_dim < 1:
        raise ValueError(f"lstm_actor.weight_ih_l0 takes {obs_dim} inputs")
    return obs_dim


def _arch_dict(algo: str, net_arch: Any) -> dict[str, list] | None:
    """``net_arch`` (list or dict) in dict form: ``{pi, vf}`` (PPO) or ``{pi, qf}``; None if
    it is neither."""
    other = "vf" if algo in ON_POLICY else "qf"
    if isinstance(net_arch, dict):
        parts = {"pi": net_arch.get("pi", []), other: net_arch.get(other, [])}
        return parts if all(isinstance(v, list) for v in parts.values()) else None
    return {"pi": net_arch, other: net_arch} if isinstance(net_arch, list) else None


def _checked(given: dict, algo: str, shape: dict[str, Any], where: Path) -> dict[str, Any]:
    """``net_arch`` and ``n_critics`` as the weights have them; ValueError if the config
    records others."""
    other = "vf" if algo in ON_POLICY else "qf"
    arch = {"pi": shape["pi"], other: shape["critic"]}
    if "net_arch" in given and _arch_dict(algo, given["net_arch"]) != arch:
        raise ValueError(
            f"{where}: hyper.policy_kwargs.net_arch {given['net_arch']!r:.80} does not match "
            f"the weights in {MODEL_NAME} ({arch})"
        )
    if "n_critics" in given and given["n_critics"] != shape["n_critics"]:
        raise ValueError(
            f"{where}: hyper.policy_kwargs.n_critics does not match the weights "
            f"({shape['n_critics']} critics)"
        )
    out: dict[str, Any] = {"net_arch": arch["pi"] if arch["pi"] == arch[other] else arch}
    if shape["n_critics"] is not None:
        out["n_critics"] = shape["n_critics"]
    for key, value in (shape["lstm"] or {}).items():
        if key in given and given[key] != value:
            raise ValueError(
                f"{where}: hyper.policy_kwargs.{key} {given[key]!r:.40} does not match the "
                f"weights in {MODEL_NAME} ({value!r})"
            )
        out[key] = value
    return out


def policy_kwargs(cfg: dict, algo: str, shape: dict[str, Any], where: Path) -> dict[str, Any]:
    """Constructor arguments of the rebuilt policy: widths from the weights, checked against
    the config's ``hyper.policy_kwargs``; keys that need code to rebuild are refused."""
    try:
        hyper = config_section(cfg, "hyper")
        given = config_section(hyper, "policy_kwargs", "hyper.policy_kwargs")
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from exc
    out = _checked(given, algo, shape, where)
    flags = {k: v for k, v in given.items() if k in STRUCTURAL_KWARGS}
    if "use_sde" in hyper:
        flags["use_sde"] = hyper["use_sde"]
    for key, value in flags.items():
        ok = isinstance(value, int | float) if key == "clip_mean" else isinstance(value, bool)
        if not ok:
            raise ValueError(f"{where}: hyper.policy_kwargs.{key} has a wrong type: {value!r:.40}")
    unknown = sorted(set(given) - set(STRUCTURAL_KWARGS + CHECKED_KWARGS + IGNORED_KWARGS))
    if unknown:
        raise ValueError(
            f"{where}: hyper.policy_kwargs {unknown} cannot be rebuilt without unpickling; "
            f"load with allow_pickle=True ({ALLOW_PICKLE_ENV}=1) if you trust the folder"
        )
    if algo in ON_POLICY:
        flags["ortho_init"] = False  # the weights are overwritten anyway
    return out | flags


def build_network(
    algo: str, state: dict[str, Any], obs_space: Any, act_space: Any, kwargs: dict, where: Path
) -> Any:
    """An SB3 policy of ``algo`` on these spaces with ``state`` loaded (strictly), eval mode."""
    cls = policy_class(algo)
    try:
        policy = cls(obs_space, act_space, lambda _progress: 0.0, **kwargs)
        policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, ValueError) as exc:
        raise ValueError(f"{where}: the weights do not fit an SB3 {algo} policy: {exc}") from exc
    policy.set_training_mode(False)
    return policy


def load_network(
    model_path: Path, cfg: dict, obs_space: Any, act_space: Any, agent: str, cfg_path: Path
) -> Any:
    """The policy network saved in ``model_path``, rebuilt without unpickling anything."""
    algo = cfg["algo"]
    state = read_weights(algo, model_path)
    try:
        shape = network_shape(algo, state)
    except ValueError as exc:
        raise ValueError(f"cannot load {algo} model from {model_path}: {exc}") from exc
    check_shapes((shape["obs_dim"],), (shape["act_dim"],), obs_space, act_space, agent, model_path)
    kwargs = policy_kwargs(cfg, algo, shape, cfg_path)
    return build_network(algo, state, obs_space, act_space, kwargs, model_path)


class SpacesOnlyEnv(gym.Env):
    """A stand-in env with a learner's spaces only, for SB3 calls that want an env but never
    step it (building a model to save, ``VecNormalize.load``'s space check)."""

    def __init__(self, observation_space: Any, action_space: Any):
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


# --- the opt-in pickle path -----------------------------------------------------------------


def pickle_allowed(allow_pickle: bool) -> bool:
    """True if asked in the call or with ``HETSWARM_ALLOW_PICKLE=1``."""
    return bool(allow_pickle) or os.environ.get(ALLOW_PICKLE_ENV, "").strip() == "1"


def load_model(algo: str, model_path: Path) -> Any:
    """SB3's own ``load`` (unpickles the zip's ``data``); a corrupt file is a ValueError."""
    cls = algo_class(algo)
    try:
        return cls.load(str(model_path), device="cpu")
    except Exception as exc:  # zipfile, pickle, torch and KeyError alike
        raise ValueError(f"cannot load {algo} model from {model_path}: {exc}") from exc


def load_pickled_stats(path: Path | None) -> Any:
    """Unpickle VecNormalize statistics (without a venv), or None. Runs the file's code."""
    if path is None:
        return None
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with path.open("rb") as f:
            stats = pickle.load(f)
    except Exception as exc:
        raise ValueError(f"cannot read normalisation statistics {path}: {exc}") from exc
    if not isinstance(stats, VecNormalize) or not hasattr(stats, "obs_rms"):
        raise ValueError(
            f"{path}: not the pickle of an SB3 VecNormalize (it holds a {type(stats).__name__})"
        )
    stats.training = False
    return stats


def obs_stats_of(vecnormalize: Any) -> ObsStats:
    """The observation part of a ``VecNormalize`` (live or unpickled)."""
    rms = vecnormalize.obs_rms
    return ObsStats(
        np.asarray(rms.mean, np.float64),
        np.asarray(rms.var, np.float64),
        float(vecnormalize.clip_obs),
        float(vecnormalize.epsilon),
        bool(vecnormalize.norm_obs),
        float(rms.count),
    )


# --- checks ---------------------------------------------------------------------------------


def learner_spaces(env: Any, agent: str, cfg: dict) -> tuple[Any, Any]:
    """(observation, action) spaces of the network acting for ``agent`` as ``cfg`` trained it."""
    history = config_history(cfg)
    if cfg["mode"] != "residual":
        space = env.observation_space(agent)
        if config_trail(cfg):
            space = LeaderTrail(env.obs_layout(agent)).space(space)
        return stacked_space(space, history), env.action_space(agent)
    if history != 1:
        raise ValueError(f"env.history {history}: a history is supported for replace models only")
    if config_trail(cfg):
        raise ValueError("env.leader_trail is supported for replace models only")
    res = residual_settings(cfg)
    view = threat_view(env.obs_layout(agent), res)
    if view is not None:
        return view.observation_space, env.action_space(agent)
    obs_space = residual_observation_space(
        env.observation_space(agent), env.action_space(agent), res["include_base_action"]
    )
    return obs_space, env.action_space(agent)


def config_history(cfg: Mapping[str, Any]) -> int:
    """The observation history (frames) a run config records: ``env.history``, default 1."""
    return check_history(_env_section(cfg).get("history", ENV_DEFAULTS["history"]), "env.history")


def config_history_stride(cfg: Mapping[str, Any]) -> int:
    """Decisions between the history's frames a run config records: ``env.history_stride``,
    default 1 (consecutive decisions: every folder written before the key existed)."""
    stride = _env_section(cfg).get("history_stride", ENV_DEFAULTS["history_stride"])
    return check_history(stride, "env.history_stride")


def config_trail(cfg: Mapping[str, Any]) -> bool:
    """Whether a run config's learner sees its leader's path: ``env.leader_trail``, default
    false (every folder written before the key existed)."""
    trail = _env_section(cfg).get("leader_trail", False)
    if not isinstance(trail, bool):
        raise ValueError(f"env.leader_trail must be true or false, got {trail!r:.40}")
    return trail


def config_repeat(cfg: Mapping[str, Any]) -> int:
    """Env steps per decision a run config records: ``env.action_repeat`` (training's default
    when left out)."""
    repeat = _env_section(cfg).get("action_repeat", ENV_DEFAULTS["action_repeat"])
    if isinstance(repeat, bool) or not isinstance(repeat, int) or not 1 <= repeat <= MAX_REPEAT:
        raise ValueError(
            f"env.action_repeat must be an integer in [1, {MAX_REPEAT}], got {repeat!r:.40}"
        )
    return repeat


def _env_section(cfg: Mapping[str, Any]) -> Mapping[str, Any]:
    return config_section(cfg, "env")


def config_section(cfg: Mapping[str, Any], key: str, name: str | None = None) -> Mapping:
    """``cfg[key]``, a mapping ({} if left out or null); ValueError naming it (``name``: its
    dotted name, default ``key``) if it is anything else."""
    value = cfg.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{name or key} must be a mapping, got {type(value).__name__}")
    return value


def residual_settings(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """A run config's ``residual`` section with every key the composition reads, those left
    out at ``RESIDUAL_DEFAULTS``; ValueError naming the key for a value of the wrong kind."""
    res = config_section(cfg, "residual")
    out = {**RESIDUAL_DEFAULTS, **{k: v for k, v in res.items() if k in RESIDUAL_DEFAULTS}}
    for key in ("include_base_action", "gate"):
        if not isinstance(out[key], bool):
            raise ValueError(f"residual.{key} must be true or false, got {out[key]!r:.40}")
    if out["features"] not in RESIDUAL_FEATURES:
        raise ValueError(
            f"residual.features {out['features']!r:.40} is not one of {list(RESIDUAL_FEATURES)}"
        )
    for key in ("scale", "gate_min_speed", "gate_max_distance"):
        value = out[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise ValueError(f"residual.{key} must be a finite number, got {value!r:.40}")
        out[key] = float(value)
    check_scale(out["scale"], "residual.scale")
    check_speed(out["gate_min_speed"], "residual.gate_min_speed")
    check_distance(out["gate_max_distance"], "residual.gate_max_distance")
    return out


def check_shapes(
    got_obs: tuple, got_act: tuple, obs_space: Any, act_space: Any, agent: str, where: Path
) -> None:
    """Raise ValueError if a network of these shapes cannot act for ``agent`` in this env."""
    if tuple(got_obs) != obs_space.shape or tuple(got_act) != act_space.shape:
        raise ValueError(
            f"{where}: model spaces (obs {tuple(got_obs)}, action {tuple(got_act)}) do not match "
            f"{agent!r} in this env (obs {obs_space.shape}, action {act_space.shape})"
        )


def obs_normalised(cfg: Mapping[str, Any]) -> bool:
    """Whether the run normalised observations (``normalize.obs``, default true); ValueError
    if the config records anything but a mapping with true or false there."""
    value = config_section(cfg, "normalize").get("obs", True)
    if not isinstance(value, bool):
        raise ValueError(f"normalize.obs must be true or false, got {value!r:.40}")
    return value


def check_stats(stats: Any, cfg: dict, obs_space: Any, where: Path) -> None:
    """Refuse missing, disagreeing or misshapen statistics (``where``: the expected file)."""
    if stats is None:
        if obs_normalised(cfg):
            raise ValueError(
                f"{where.parent}: {CONFIG_NAME} says observations are normalised "
                f"(normalize.obs: true) but there is no {where.name}; the model would act on "
                f"raw observations. {_missing_stats_hint(where)}"
            )
        return
    if bool(stats.norm_obs) != obs_normalised(cfg):
        raise ValueError(
            f"{where}: norm_obs {bool(stats.norm_obs)} disagrees with {CONFIG_NAME} "
            f"(normalize.obs: {obs_normalised(cfg)})"
        )
    if np.shape(stats.mean) != obs_space.shape:
        raise ValueError(
            f"{where}: normalisation statistics have shape {np.shape(stats.mean)}, "
            f"expected {obs_space.shape}"
        )


def _missing_stats_hint(where: Path) -> str:
    """What to do about the missing statistics file ``where``: a folder with only the
    pickle-free ``.npz`` (imitation runs write no ``.pkl``) loads without the pickle opt-in;
    a folder with only the pickle is converted."""
    if where.suffix == ".pkl" and where.with_suffix(".npz").is_file():
        return (
            f"The folder has {where.with_suffix('.npz').name} and no pickled statistics: load "
            f"it without allow_pickle / {ALLOW_PICKLE_ENV}=1"
        )
    return "Convert an older folder with tools/convert_models.py"


def check_config(cfg: dict, agent: str, where: Path) -> None:
    """ValueError naming ``where`` and the key unless ``cfg`` is a run config of a known
    algorithm and mode for ``agent`` whose keys a deployed policy reads (``env``,
    ``normalize``, ``hyper``, ``residual``) hold values of the right kind."""
    for key, valid in (("algo", ALGOS), ("mode", MODES)):
        if cfg.get(key) not in valid:
            raise ValueError(f"{where}: {key} {cfg.get(key)!r:.40} is not one of {list(valid)}")
    if cfg.get("learner") != agent:
        raise ValueError(
            f"{where}: the model was trained for {cfg.get('learner')!r:.40}, not {agent!r}"
        )
    try:
        check_fields(cfg)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from exc


def check_fields(cfg: Mapping[str, Any]) -> None:
    """ValueError naming the first of the keys a deployed policy reads beyond algo, mode and
    learner whose value is of the wrong kind, so that none fails later with a raw error."""
    config_repeat(cfg)
    config_history(cfg)
    config_history_stride(cfg)
    config_trail(cfg)
    obs_normalised(cfg)
    config_section(config_section(cfg, "hyper"), "policy_kwargs", "hyper.policy_kwargs")
    if cfg["mode"] == "residual":
        residual_settings(cfg)


# --- loading --------------------------------------------------------------------------------


def load_without_pickle(
    model_path: Path, cfg_path: Path, cfg: dict, spaces: tuple, agent: str
) -> tuple[Any, ObsStats | None, Path]:
    """(policy network, statistics or None, statistics path) from plain tensors and arrays."""
    model = load_network(model_path, cfg, *spaces, agent, cfg_path)
    where = stats_path(model_path)
    return model, read_stats(where) if where.is_file() else None, where


def load_with_pickle(
    model_path: Path, cfg: dict, spaces: tuple, agent: str
) -> tuple[Any, ObsStats | None, Path]:
    """(SB3 model, statistics or None, statistics path) with SB3's ``load`` and the pickle."""
    log.warning(
        "loading %s with pickle (allow_pickle / %s=1): this runs any code the model folder "
        "contains; do this only for files you trust",
        model_path,
        ALLOW_PICKLE_ENV,
    )
    model = load_model(cfg["algo"], model_path)
    got_obs, got_act = model.observation_space.shape, model.action_space.shape
    check_shapes(got_obs, got_act, *spaces, agent, model_path)
    pickled = load_pickled_stats(stats_for(model_path, ".pkl"))
    stats = None if pickled is None else obs_stats_of(pickled)
    return model, stats, stats_path(model_path, ".pkl")


def load_policy(path: str | Path, env: Any, agent: str, allow_pickle: bool = False) -> Any:
    """A ``Policy`` for ``agent`` in ``env`` from a run/model directory or a model zip.

    Nothing is unpickled unless ``allow_pickle`` (or ``HETSWARM_ALLOW_PICKLE=1``) is set; see
    the module docstring. A folder holding ``ensemble.yaml`` is an ensemble of model folders
    (``agents.ensemble``), each loaded here."""
    from agents.ensemble import is_ensemble, load_ensemble

    if is_ensemble(path):
        return load_ensemble(path, agent, lambda m: load_policy(m, env, agent, allow_pickle))
    model_path, cfg_path = resolve(path)
    cfg = read_config(cfg_path)
    check_config(cfg, agent, cfg_path)
    try:
        spaces = learner_spaces(env, agent, cfg)
    except ValueError as exc:
        raise ValueError(f"{cfg_path}: {exc}") from exc
    if pickle_allowed(allow_pickle):
        model, stats, where = load_with_pickle(model_path, cfg, spaces, agent)
    else:
        model, stats, where = load_without_pickle(model_path, cfg_path, cfg, spaces, agent)
    check_stats(stats, cfg, spaces[0], where)
    log.info("loaded %s %s policy for %s from %s", cfg["algo"], cfg["mode"], agent, model_path)
    if cfg["mode"] == "residual":
        warn_if_expert_changed(cfg)
    return policy_from_config(model, stats, env, agent, cfg)


def policy_from_config(
    model: Any, stats: Any, env: Any, agent: str, cfg: Mapping[str, Any]
) -> Policy:
    """The deployed policy of a network trained as the run config ``cfg`` records
    (``config.yaml``, or ``TrainConfig.to_dict()`` while training): ``load_policy`` and
    training-time validation both build their policy here. Replace: the network, deciding
    every ``env.action_repeat`` steps on ``env.history`` decision observations
    ``env.history_stride`` decisions apart (with the leader's path appended for
    ``env.leader_trail``); residual:
    ``compose_residual`` over the expert of ``agent``. ``stats``: the observation statistics
    (``ObsStats``, a live ``VecNormalize``, or None)."""
    if cfg["mode"] == "replace":
        trail = LeaderTrail(env.obs_layout(agent)) if config_trail(cfg) else None
        return SB3Policy(
            model, stats, config_repeat(cfg), config_history(cfg), config_history_stride(cfg), trail
        )
    from agents.expert import make_expert_team

    base = make_expert_team(env)[agent]
    return compose_residual(base, SB3Policy(model, stats), env.obs_layout(agent), cfg)


SAME_ACTIONS_DIGESTS: dict[str, frozenset[str]] = {
    "4f18c764b37f": frozenset({"e915b7e17a95"}),
}
"""Per expert source digest, the digests of earlier sources whose actions on every valid
observation are the same (the change between them only refuses invalid input): a model
trained against one of those is current, and loading it does not warn. ``4f18c764b37f``
refuses NaN, inf and non-numeric observations (which corrupted the rover expert's state);
the failure and paper-dynamic suites' expert episodes are bit-identical to ``e915b7e17a95``'s.
"""


def expert_is_current(recorded: str) -> bool:
    """Whether a model trained against the expert source ``recorded`` (a digest) acts on
    today's expert as it did in training."""
    now = expert_digest()
    return recorded == now or recorded in SAME_ACTIONS_DIGESTS.get(now, frozenset())


def warn_if_expert_changed(cfg: Mapping[str, Any]) -> None:
    """Log a warning when the expert's source differs from the one a residual trained on
    (beyond changes that keep its actions: ``SAME_ACTIONS_DIGESTS``)."""
    recorded = cfg.get("expert_digest")
    if recorded and not expert_is_current(str(recorded)):
        log.warning(
            "the expert's source changed since this residual was trained (digest %s, now %s)",
            recorded,
            expert_digest(),
        )


def compose_residual(
    base: Policy, residual: Policy, layout: Any, cfg: Mapping[str, Any]
) -> ResidualPolicy:
    """``base`` + ``residual`` as the run config ``cfg`` records them: its ``residual`` section
    (scale, expert action in the observation, threat gate, threat view; ``residual_settings``)
    and ``env.action_repeat``. The one composition factory: training-time validation and
    ``load_policy`` both come here with the same config, so keys a file leaves out mean what
    they meant in training."""
    res = residual_settings(cfg)
    gate = None
    if res["gate"]:
        gate = ThreatGate(layout, GateParams(res["gate_min_speed"], res["gate_max_distance"]))
    return ResidualPolicy(
        base,
        residual,
        res["scale"],
        res["include_base_action"],
        config_repeat(cfg),
        gate,
        threat_view(layout, res),
    )


def threat_view(layout: Any, res: Mapping[str, Any]) -> ThreatView | None:
    """The residual's ``ThreatView`` when it was trained with ``features: threat`` (``res``: a
    residual section; keys left out at ``RESIDUAL_DEFAULTS``)."""
    if res.get("features", RESIDUAL_DEFAULTS["features"]) != "threat":
        return None
    speed = float(res.get("gate_min_speed", RESIDUAL_DEFAULTS["gate_min_speed"]))
    return ThreatView(layout, min_speed=speed)
