"""Behaviour cloning of a recurrent policy (sb3-contrib's ``RecurrentActorCriticPolicy``, the
``MlpLstmPolicy`` of ``RecurrentPPO``) on sequences of decisions.

The pairs come as sequences: ``starts`` marks the first pair of each (one episode's decisions,
or one phase of them under an action repeat). Each sequence is cut into windows of
``seq_len`` decisions, and the loss of a window is back-propagated through it. A window does
not start from a zero state: at the start of every epoch one pass without gradients runs the
current network over every whole sequence and keeps the LSTM state it has reached at each
window's start ("stored state"), so what the LSTM carries across windows is trained on what
it will carry when deployed, where its state runs on over the whole episode. A minibatch holds
``max(1, batch_size // seq_len)`` windows, the short last window of a sequence padded and
masked out of the loss.

``sequence_actions`` runs the network over whole sequences from a zero state: the actions the
deployed policy (``agents.sb3.SB3Policy``, which carries the state from decision to decision)
takes on those observations.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import torch

log = logging.getLogger(__name__)


def sequence_bounds(starts: np.ndarray) -> list[tuple[int, int]]:
    """``(first, end)`` of each sequence that ``starts`` marks."""
    first = np.flatnonzero(starts)
    ends = np.append(first[1:], len(starts))
    return list(zip(first.tolist(), ends.tolist(), strict=True))


def windows(bounds: list[tuple[int, int]], seq_len: int) -> np.ndarray:
    """(W, 2) ``(first pair, length)`` of the windows of at most ``seq_len`` pairs that cut
    each sequence, in order."""
    cut = [(a + k, min(seq_len, b - a - k)) for a, b in bounds for k in range(0, b - a, seq_len)]
    return np.asarray(cut, np.int64).reshape(-1, 2)


def _features(policy: Any, obs: torch.Tensor) -> torch.Tensor:
    """What the policy's actor LSTM is fed (as ``get_distribution`` computes it)."""
    from stable_baselines3.common.policies import BaseModel

    return BaseModel.extract_features(policy, obs, policy.pi_features_extractor)


def _zero_state(policy: Any, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    lstm = policy.lstm_actor
    shape = (lstm.num_layers, n, lstm.hidden_size)
    return torch.zeros(shape), torch.zeros(shape)


def window_states(
    policy: Any, obs: torch.Tensor, bounds: list[tuple[int, int]], seq_len: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """The actor LSTM's (hidden, cell) state at the start of each window (``windows`` order),
    each (layers, W, hidden), from a zero state at each sequence's start."""
    lstm = policy.lstm_actor
    hs, cs = [], []
    with torch.no_grad():
        for a, b in bounds:
            feats = _features(policy, obs[a:b])
            h, c = _zero_state(policy, 1)
            for k in range(0, b - a, seq_len):
                hs.append(h[:, 0])
                cs.append(c[:, 0])
                _, (h, c) = lstm(feats[k : k + seq_len].unsqueeze(1), (h, c))
    return torch.stack(hs, 1), torch.stack(cs, 1)


def _window_loss(policy: Any, obs, actions, state, mask, loss: str) -> torch.Tensor:
    """Masked mean loss of a minibatch of windows laid out window-major (as
    ``_process_sequence`` reads them)."""
    no_reset = torch.zeros(len(obs))
    dist, _ = policy.get_distribution(obs, state, no_reset)
    if loss == "mse":
        per_pair = ((dist.mode() - actions) ** 2).mean(dim=-1)
    else:
        per_pair = -dist.log_prob(actions)
    return (per_pair * mask).sum() / mask.sum()


def clone_sequences(
    policy: Any, observations: np.ndarray, actions: np.ndarray, starts: np.ndarray, cfg: Any
) -> list[float]:
    """Fit a recurrent ``policy`` to the sequences of (normalised observation, action) pairs
    that ``starts`` marks (see the module docstring); the mean loss of each epoch.
    ``cfg``: a ``BCConfig``. Deterministic for a given ``cfg.seed`` and initial policy."""
    length = cfg.seq_len
    bounds = sequence_bounds(starts)
    cut = windows(bounds, length)
    offsets = np.arange(length)
    index = cut[:, :1] + np.minimum(offsets[None, :], cut[:, 1:] - 1)  # padded: last pair
    mask = (offsets[None, :] < cut[:, 1:]).astype(np.float32)
    per_batch = max(1, cfg.batch_size // length)
    obs_t, act_t = torch.as_tensor(observations), torch.as_tensor(actions)
    params = [p for p in policy.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(params, lr=cfg.learning_rate)
    rng = np.random.default_rng(cfg.seed)
    losses: list[float] = []
    for epoch in range(cfg.epochs):
        policy.set_training_mode(False)
        h0, c0 = window_states(policy, obs_t, bounds, length)
        policy.set_training_mode(True)
        order = rng.permutation(len(cut))
        total = 0.0
        for first in range(0, len(cut), per_batch):
            w = order[first : first + per_batch]
            rows = torch.as_tensor(index[w].reshape(-1))
            m = torch.as_tensor(mask[w].reshape(-1))
            state = (h0[:, torch.as_tensor(w)], c0[:, torch.as_tensor(w)])
            loss = _window_loss(policy, obs_t[rows], act_t[rows], state, m, cfg.loss)
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
            optimizer.step()
            total += float(loss.detach()) * float(m.sum())
        losses.append(total / len(observations))
        log.debug("bc (sequences) epoch %d: %s loss %.5f", epoch, cfg.loss, losses[-1])
    policy.set_training_mode(False)
    return losses


def sequence_actions(policy: Any, observations: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Deterministic actions of a recurrent ``policy`` on each sequence of normalised
    observations that ``starts`` marks, its state carried from a zero state at each start."""
    out = np.empty((len(observations), policy.action_space.shape[0]), np.float32)
    with torch.no_grad():
        for a, b in sequence_bounds(starts):
            obs = torch.as_tensor(observations[a:b])
            dist, _ = policy.get_distribution(obs, _zero_state(policy, 1), torch.zeros(b - a))
            out[a:b] = dist.mode().numpy()
    return out
