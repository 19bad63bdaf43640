"""Sequence replay for recurrent Q-learning (DRQN, Hausknecht & Stone 2015, Sec. 4).

Transitions are stored once, in the order they happened, with the slots where episodes
start. A sampled window is ``seq_len`` consecutive steps from a uniformly drawn start slot.
It never crosses an episode start: the steps from the next episode start on, and those past
the newest stored step, are *masked* (``mask = 0``), not clipped, so every window has the
same length and a loss weights its steps by ``mask``. The mask is always a prefix (ones,
then zeros): the start step is real, and once a window has left its episode it stays out.

Two update schemes read these windows (``agents/drqn.py``):

- the paper's "bootstrapped random updates": windows start anywhere in an episode and the
  recurrent state starts at zero for each of them;
- R2D2's stored state (Kapturowski et al. 2019, Sec. 3): with ``state_size > 0`` the buffer
  also keeps, per step, the recurrent state the actor acted from (``note_state`` before each
  ``add``), and a window comes with the state stored at its first step (``batch.state``).

``next_obs[:, k]`` is the true next observation of step ``k``, also where a time limit cut
the episode, so the observations a target network unrolls over are
``[obs[:, 0], next_obs[:, 0], ..., next_obs[:, L-1]]`` (one longer than the window).

Vector observations live in a ``ReplayBuffer`` (n = 1). Atari frames live in the frame
store (``FrameSequenceReplayBuffer`` over ``buffers/frames.py``), which keeps each frame
once; a window's steps are consecutive slots there too, and the one extra slot that holds
an episode's final frame is not a valid step, so windows stop in front of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from drlzoo.buffers.frames import FrameStackReplayBuffer
from drlzoo.buffers.replay import ReplayBuffer


@dataclass
class SequenceBatch:
    """``B`` windows of ``L`` steps; every field but ``weights``/``indices`` is ``(B, L, ...)``."""

    obs: Tensor
    action: Tensor
    reward: Tensor
    next_obs: Tensor
    terminated: Tensor  # float 0/1
    discount: Tensor  # gamma per step
    mask: Tensor  # float 0/1: 1 for the steps of the window's own episode
    weights: Tensor  # (B,) importance weights, ones for uniform sampling
    indices: Tensor  # (B,) start slots
    state: Tensor | None = None  # (B, state_size): the stored state at each window's start
    td_errors: Tensor | None = None  # uniform windows: none go back to the sampler


class _StoredStates:
    """What both window buffers share: per-slot recurrent states (R2D2's stored state;
    nothing when ``state_size == 0``), uniform window weights, and no priorities."""

    def __init__(self, capacity: int, state_size: int, device: torch.device) -> None:
        self.state_size = state_size
        self.states = torch.zeros(capacity if state_size else 0, state_size, device=device)
        self._pending: Tensor | None = None
        self._ones: Tensor | None = None  # uniform importance weights, made once per size

    def _uniform_weights(self, batch_size: int, device: torch.device) -> Tensor:
        if self._ones is None or self._ones.shape[0] != batch_size:
            self._ones = torch.ones(batch_size, device=device)
        return self._ones

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        """Uniform windows: no priorities."""

    def set_progress(self, fraction: float) -> None:
        """Nothing to anneal."""

    def note_state(self, state: Tensor) -> None:
        """The state the next ``add``'s step was acted from."""
        if self.state_size:
            self._pending = state

    def _store_state(self, slot: int) -> None:
        if self.state_size:
            if self._pending is None:
                raise RuntimeError("this buffer stores recurrent states: call note_state "
                                   "before every add")
            self.states[slot] = self._pending
            self._pending = None

    def _state_at(self, start: Tensor) -> Tensor | None:
        return self.states[start] if self.state_size else None


class SequenceReplayBuffer(_StoredStates):
    """Ring buffer of one-step transitions with episode starts, sampled as windows."""

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        action_shape: tuple[int, ...],
        seq_len: int,
        device: torch.device | str = "cpu",
        seed: int = 0,
        obs_dtype: torch.dtype = torch.float32,
        action_dtype: torch.dtype = torch.float32,
        gamma: float = 0.99,
        state_size: int = 0,
    ) -> None:
        if seq_len < 1:
            raise ValueError(f"seq_len must be >= 1, got {seq_len}")
        self.steps = ReplayBuffer(capacity, obs_shape, action_shape, device, seed, obs_dtype,
                                  action_dtype, n_step=1, gamma=gamma)
        # Zeros, not torch.empty: masked steps past the newest one are read too, and stale
        # NaN bits there would reach the loss's gradient through the recurrence (0 * NaN).
        for name in ("obs", "next_obs", "action", "reward", "terminated", "discount"):
            getattr(self.steps, name).zero_()
        super().__init__(capacity, state_size, self.steps.device)
        self.seq_len, self.capacity, self.device = seq_len, capacity, self.steps.device
        self.episode_start = torch.zeros(capacity, dtype=torch.bool, device=self.device)
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(seed)
        self._offsets = torch.arange(seq_len, device=self.device)
        self._new_episode = True  # the next add starts an episode

    def __len__(self) -> int:
        return len(self.steps)

    def add(
        self, obs: np.ndarray | Tensor, action: np.ndarray | Tensor, reward: float,
        next_obs: np.ndarray | Tensor, terminated: bool, truncated: bool = False,
    ) -> None:
        """One env step, in time order; ``next_obs`` is the true next observation."""
        self.episode_start[self.steps.pos] = self._new_episode
        self._store_state(self.steps.pos)
        self.steps.add(obs, action, reward, next_obs, terminated, truncated)
        self._new_episode = terminated or truncated

    def end_episode(self) -> None:
        """The loop cut the episode (a checkpoint): the next step starts a new one."""
        self._new_episode = True

    def window_slots(self, start: Tensor) -> tuple[Tensor, Tensor]:
        """``(slots, mask)`` of the windows starting at ``start``, each ``(B, L)``."""
        size, pos, cap = len(self.steps), self.steps.pos, self.capacity
        slots = (start.unsqueeze(1) + self._offsets) % cap
        # Stored steps newer than the start: a window must not run past the newest one
        # (into the oldest data of a full ring, or into unwritten slots).
        newer = (pos - 1 - start) % cap if size == cap else size - 1 - start
        inside = self._offsets <= newer.unsqueeze(1)
        # ... nor into the next episode: everything from its first step on is masked.
        crossed = self.episode_start[slots] & (self._offsets > 0)
        mask = inside & (torch.cumsum(crossed.int(), dim=1) == 0)
        return slots, mask

    def sample(self, batch_size: int) -> SequenceBatch:
        if len(self.steps) == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        start = torch.randint(len(self.steps), (batch_size,), generator=self.generator,
                              device=self.device)
        slots, mask = self.window_slots(start)
        s = self.steps
        return SequenceBatch(
            obs=s.obs[slots], action=s.action[slots], reward=s.reward[slots],
            next_obs=s.next_obs[slots], terminated=s.terminated[slots],
            discount=s.discount[slots], mask=mask.float(),
            weights=self._uniform_weights(batch_size, self.device), indices=start,
            state=self._state_at(start),
        )

    def state_dict(self) -> dict[str, Any]:
        n = len(self.steps)
        return {"steps": self.steps.state_dict(), "episode_start": self.episode_start[:n].cpu(),
                "generator": self.generator.get_state(), "new_episode": self._new_episode,
                "states": self.states[:n].cpu().clone()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.steps.load_state_dict(state["steps"])
        n = len(self.steps)
        self.episode_start[:n] = state["episode_start"].to(self.device)
        self.generator.set_state(state["generator"])
        self._new_episode = bool(state["new_episode"])
        self.states[:n] = state["states"].to(self.device)


class FrameSequenceReplayBuffer(_StoredStates):
    """Windows of Atari steps over the frame store, each frame stored once (see the module
    docstring). ``obs_shape`` is ``(frame_stack, H, W)``; DRQN's own setting is one frame."""

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        seq_len: int,
        device: torch.device | str = "cpu",
        seed: int = 0,
        gamma: float = 0.99,
        state_size: int = 0,
    ) -> None:
        if seq_len < 1:
            raise ValueError(f"seq_len must be >= 1, got {seq_len}")
        self.steps = FrameStackReplayBuffer(capacity, obs_shape, device=device, seed=seed,
                                            n_step=1, gamma=gamma)
        self.seq_len, self.capacity, self.device = seq_len, capacity, self.steps.device
        self._offsets = torch.arange(seq_len, device=self.device)
        super().__init__(capacity, state_size, self.device)

    def __len__(self) -> int:
        return len(self.steps)

    def add(
        self, obs: np.ndarray | Tensor, action: np.ndarray | Tensor, reward: float,
        next_obs: np.ndarray | Tensor, terminated: bool, truncated: bool = False,
    ) -> None:
        self.steps.add(obs, action, reward, next_obs, terminated, truncated)
        self._store_state(self.steps.last_start)

    def end_episode(self) -> None:
        self.steps.end_episode()

    def window_slots(self, start: Tensor) -> tuple[Tensor, Tensor]:
        """``(slots, mask)``: a step is in while every slot up to it holds a valid transition
        (the frame store marks final-frame slots, overwritten slots and the newest slot
        invalid) and no episode start is crossed."""
        slots = (start.unsqueeze(1) + self._offsets) % self.capacity
        crossed = self.steps.episode_start_slots[slots] & (self._offsets > 0)
        ok = self.steps.valid[slots] & ~crossed
        return slots, torch.cumprod(ok.int(), dim=1).bool()

    def sample(self, batch_size: int) -> SequenceBatch:
        start = self.steps.sample(batch_size).indices  # uniform over valid start slots
        slots, mask = self.window_slots(start)
        b = self.steps.batch_at(slots.flatten())
        shape = slots.shape

        def win(x: Tensor) -> Tensor:
            return x.view(*shape, *x.shape[1:])

        return SequenceBatch(
            obs=win(b.obs), action=win(b.action), reward=win(b.reward),
            next_obs=win(b.next_obs), terminated=win(b.terminated), discount=win(b.discount),
            mask=mask.float(), weights=self._uniform_weights(batch_size, self.device),
            indices=start, state=self._state_at(start),
        )

    def state_dict(self) -> dict[str, Any]:
        n = self.steps.filled
        return {"steps": self.steps.state_dict(), "states": self.states[:n].cpu().clone()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.steps.load_state_dict(state["steps"])
        n = self.steps.filled
        self.states[:n] = state["states"].to(self.device)
