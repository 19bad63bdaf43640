"""The replay storages an off-policy config asks for (the storage factories the registry
names): ``make_replay_buffer`` for transitions, ``make_sequence_buffer`` for the windows of
a recurrent agent."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np
import torch

from drlzoo.buffers.frames import FrameStackReplayBuffer
from drlzoo.buffers.prioritized import PrioritizedSampler
from drlzoo.buffers.replay import ReplayBuffer, Sampler
from drlzoo.buffers.sequence import FrameSequenceReplayBuffer, SequenceReplayBuffer

if TYPE_CHECKING:
    from drlzoo.protocols import ReplayStorage


def make_replay_buffer(
    algo: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device, seed: int
) -> ReplayStorage:
    """Storage by observation and action type, the sampler by ``algo.prioritized``, n-step
    returns by ``algo.n_step``. Stacked uint8 frames (Atari) go to the frame store, which
    keeps each frame once (7 KB per transition, not 56 KB)."""
    assert obs_space.shape is not None
    sampler: Sampler | None = None
    if algo.prioritized:
        sampler = PrioritizedSampler(algo.buffer_size, algo.per_alpha, algo.per_beta0,
                                     algo.per_eps, seed=seed, device=device)
    if obs_space.dtype == np.uint8 and len(obs_space.shape) == 3:
        return FrameStackReplayBuffer(
            algo.buffer_size, obs_space.shape, device=device, seed=seed, sampler=sampler,
            n_step=algo.n_step, gamma=algo.gamma,
        )
    discrete = isinstance(action_space, gym.spaces.Discrete)
    assert discrete or action_space.shape is not None
    return ReplayBuffer(
        algo.buffer_size, obs_space.shape, () if discrete else tuple(action_space.shape or ()),
        device=device, seed=seed, action_dtype=torch.int64 if discrete else torch.float32,
        sampler=sampler, n_step=algo.n_step, gamma=algo.gamma,
    )


def make_sequence_buffer(
    algo: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device, seed: int
) -> ReplayStorage:
    """Windows of ``algo.seq_len`` steps (DRQN). uint8 frames go to the frame store (each
    frame once); with ``algo.stored_state`` every step also keeps the acting state, of
    ``2 * recurrent_hidden`` floats for an LSTM's ``(h, c)``, ``recurrent_hidden`` for a GRU."""
    assert obs_space.shape is not None and isinstance(action_space, gym.spaces.Discrete)
    hidden = algo.recurrent_hidden * (2 if algo.cell == "lstm" else 1)
    state_size = hidden if algo.stored_state else 0
    storage: FrameSequenceReplayBuffer | SequenceReplayBuffer
    if obs_space.dtype == np.uint8 and len(obs_space.shape) == 3:
        storage = FrameSequenceReplayBuffer(
            algo.buffer_size, obs_space.shape, algo.seq_len, device=device, seed=seed,
            gamma=algo.gamma, state_size=state_size)
    else:
        storage = SequenceReplayBuffer(
            algo.buffer_size, obs_space.shape, (), algo.seq_len, device=device, seed=seed,
            action_dtype=torch.int64, gamma=algo.gamma, state_size=state_size)
    # The loop hands whatever ``sample`` returns to the agent's ``update``; here that is a
    # SequenceBatch (windows), which the recurrent agent's update reads.
    return cast("ReplayStorage", storage)
