"""Replay buffer: preallocated tensor storage plus a pluggable sampler.

Every sampled batch carries ``weights`` (ones for uniform sampling) and ``indices`` so that a
prioritized sampler plugs in without changing any loss (docs/architecture.md, principle 4); an agent
that computes per-sample TD errors puts them in ``batch.td_errors`` and the loop hands them
to the sampler. ``terminated`` is stored; truncation is not, because a truncated transition
bootstraps like a non-terminal one: the loop passes the true final observation as
``next_obs``. Transitions go through an n-step accumulator (``buffers/nstep.py``; one step by
default), so each stored transition carries its own bootstrap factor ``discount = gamma^m``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch
from torch import Tensor

from drlzoo.buffers.nstep import NStepAccumulator, NStepTransition


@dataclass
class Batch:
    obs: Tensor
    action: Tensor
    reward: Tensor  # R_t: the (n-step) discounted reward sum
    next_obs: Tensor  # s_{t+m}
    terminated: Tensor  # float 0/1: 1 means no bootstrap from next_obs
    discount: Tensor  # gamma^m: the factor of the bootstrapped value
    weights: Tensor  # importance weights, ones for uniform sampling
    indices: Tensor  # storage indices, for priority updates
    td_errors: Tensor | None = None  # set by the agent's update: |TD error| per sample


class Sampler(Protocol):
    """Chooses which stored transitions a batch holds, and how they are weighted."""

    def sample(self, size: int, batch_size: int) -> tuple[Tensor, Tensor]:
        """``(indices, importance weights)`` of a batch drawn from slots ``[0, size)``."""
        ...

    def on_add(self, index: int) -> None:
        """Slot ``index`` now holds a new transition."""
        ...

    def on_remove(self, index: int) -> None:
        """Slot ``index`` holds no sampleable transition until its next ``on_add`` (the
        Atari frame store uses this for slots whose frames were overwritten). A sampler
        without per-slot state may still draw it: the buffer then rejects and redraws."""
        ...

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None: ...

    def set_progress(self, fraction: float) -> None:
        """Training progress in [0, 1] (prioritized replay anneals its beta with it)."""
        ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class UniformSampler:
    """Uniform sampling with replacement from a seeded ``torch.Generator``."""

    def __init__(self, seed: int, device: torch.device) -> None:
        self.device = device
        self.generator = torch.Generator(device=device)
        self.generator.manual_seed(seed)
        self._ones: Tensor | None = None

    def sample(self, size: int, batch_size: int) -> tuple[Tensor, Tensor]:
        idx = torch.randint(size, (batch_size,), generator=self.generator, device=self.device)
        if self._ones is None or self._ones.shape[0] != batch_size:
            self._ones = torch.ones(batch_size, device=self.device)
        return idx, self._ones

    def on_add(self, index: int) -> None:
        """Uniform sampling keeps no per-slot state."""

    def on_remove(self, index: int) -> None:
        """Uniform sampling keeps no per-slot state."""

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        """Uniform sampling has no priorities."""

    def set_progress(self, fraction: float) -> None:
        """Nothing to anneal."""

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])


_FIELDS = ("obs", "action", "reward", "next_obs", "terminated", "discount")


class ReplayBuffer:
    """Ring buffer of (n-step) transitions in preallocated tensors on ``device``."""

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        action_shape: tuple[int, ...],
        device: torch.device | str = "cpu",
        seed: int = 0,
        obs_dtype: torch.dtype = torch.float32,
        action_dtype: torch.dtype = torch.float32,
        sampler: Sampler | None = None,
        n_step: int = 1,
        gamma: float = 0.99,
    ) -> None:
        if capacity <= 0:
            raise ValueError(f"buffer capacity must be positive, got {capacity}")
        self.capacity = capacity
        self.device = torch.device(device)
        self.obs = torch.empty((capacity, *obs_shape), dtype=obs_dtype, device=self.device)
        self.next_obs = torch.empty_like(self.obs)
        self.action = torch.empty((capacity, *action_shape), dtype=action_dtype, device=self.device)
        self.reward = torch.empty(capacity, dtype=torch.float32, device=self.device)
        self.terminated = torch.empty(capacity, dtype=torch.float32, device=self.device)
        self.discount = torch.empty(capacity, dtype=torch.float32, device=self.device)
        self.sampler: Sampler = sampler or UniformSampler(seed, self.device)
        self.nstep = NStepAccumulator(n_step, gamma)
        self.pos = 0  # next slot to write
        self.size = 0
        # On the CPU an env step is written through NumPy views of the same memory: six
        # one-row NumPy writes cost a few microseconds, where torch indexing pays dispatch
        # and an ``as_tensor`` per field, tens of microseconds; a whole run of SB3's small
        # DQN took 0.92x the time (benchmarks/results/levers_replay_numpy_writes.md). The
        # casts (float64 observations to float32, Python floats to float32) round the same
        # way, so the stored bits are the same (tested).
        self._rows: tuple[np.ndarray, ...] | None = (
            tuple(getattr(self, f).numpy() for f in _FIELDS) if self.device.type == "cpu"
            else None
        )

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray | Tensor,
        action: np.ndarray | Tensor,
        reward: float,
        next_obs: np.ndarray | Tensor,
        terminated: bool,
        truncated: bool = False,
    ) -> None:
        """One env step; ``next_obs`` is the true next observation, also on truncation.
        With n-step returns the transition is stored once its window is complete."""
        if self.nstep.n > 1:  # held for up to n steps: do not alias the env's arrays
            obs, next_obs = np.array(obs, copy=True), np.array(next_obs, copy=True)
        for t in self.nstep.push((obs, action), reward, next_obs, terminated, truncated):
            self._write(t)

    def end_episode(self) -> None:
        """The loop cut the episode without termination: store the pending n-step
        transitions, bootstrapping from the last observation."""
        for t in self.nstep.flush():
            self._write(t)

    def _write(self, t: NStepTransition) -> None:
        i = self.pos
        obs, action = t.start
        values = (obs, action, t.reward, t.end, float(t.terminated), t.discount)  # _FIELDS
        if self._rows is not None:
            for row, value in zip(self._rows, values, strict=True):
                row[i] = value
        else:
            for f, value in zip(_FIELDS, values, strict=True):
                getattr(self, f)[i] = torch.as_tensor(value)
        self.sampler.on_add(i)
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int) -> Batch:
        if self.size == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        idx, weights = self.sampler.sample(self.size, batch_size)
        return Batch(
            obs=self.obs[idx],
            action=self.action[idx],
            reward=self.reward[idx],
            next_obs=self.next_obs[idx],
            terminated=self.terminated[idx],
            discount=self.discount[idx],
            weights=weights,
            indices=idx,
        )

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        self.sampler.update_priorities(indices, td_errors)

    def set_progress(self, fraction: float) -> None:
        self.sampler.set_progress(fraction)

    def state_dict(self) -> dict[str, Any]:
        """Only the filled part of storage is saved, so checkpoints grow with the buffer.
        The n-step window is empty here: the loop flushes it at every checkpoint."""
        if len(self.nstep):
            raise RuntimeError("flush the n-step window (end_episode) before saving")
        n = self.size
        state: dict[str, Any] = {f: getattr(self, f)[:n].cpu().clone() for f in _FIELDS}
        state.update(
            pos=self.pos, size=n, capacity=self.capacity, sampler=self.sampler.state_dict()
        )
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(
                f"buffer capacity mismatch: checkpoint {state['capacity']}, config {self.capacity}"
            )
        n = int(state["size"])
        for f in _FIELDS:
            getattr(self, f)[:n] = state[f].to(self.device)
        self.pos, self.size = int(state["pos"]), n
        self.sampler.load_state_dict(state["sampler"])
