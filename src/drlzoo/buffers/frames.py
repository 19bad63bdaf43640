"""Replay for stacked Atari frames that stores each frame once.

A DQN observation is a stack of the last 4 frames (Mnih et al. 2015), so consecutive
observations share 3 of their 4 frames, and ``next_obs`` of one step is ``obs`` of the next.
Storing ``(obs, next_obs)`` per transition keeps 8 copies of every frame (56 KB per
transition for 84x84 frames, 56 GB for the paper's 1M transitions); storing ``obs`` alone
(Stable-Baselines3's ``optimize_memory_usage``) still keeps 4 (28 KB). Here each frame is
stored once, ~7.1 KB per transition, and stacks are rebuilt when a batch is sampled; this
is the design of the original DQN code and of Dopamine's ``OutOfGraphReplayBuffer``.

Frame store (all preallocated, one ring of ``capacity`` slots):

- Slot ``i`` holds one frame: the newest frame of one observation. The observations of an
  episode ``s_0 .. s_T`` occupy consecutive slots ``a .. a+T``; slot ``a`` has
  ``episode_start[a] = True``.
- The stack of the observation at slot ``j`` is rebuilt by looking back up to 3 slots
  (``frame_stack - 1``), never past an ``episode_start`` slot: at an episode start the first
  frame is repeated, exactly as gymnasium's ``FrameStackObservation`` pads with its default
  ``padding_type="reset"``: ``s_0 = [f0, f0, f0, f0]``, ``s_1 = [f0, f0, f0, f1]``, ...
  The buffer checks both (the first observation of an episode is one frame repeated, and
  ``next_obs`` is ``obs`` shifted by one frame) and raises otherwise.
- The transition that starts from ``s_t`` lives at ``s_t``'s slot: action, n-step reward
  sum, ``terminated``, ``discount = gamma^m`` and ``next_offset = m``, so that ``next_obs`` is
  the stack at slot ``j + m``. The n-step arithmetic is the shared ``NStepAccumulator``,
  which here carries slot numbers.
- The final observation ``s_T`` of an episode gets a slot of its own (the episode's one
  extra "padding" slot): a truncated transition bootstraps from the true final observation,
  and a terminated one still returns the real final frames as ``next_obs``. That slot starts
  no transition, unless the stream continues from it (after ``end_episode()`` without an env
  reset, the next ``obs`` equals the last ``next_obs`` and the episode's frames go on).
- A slot is *valid* (sampleable) once its n-step window is complete and until one of the
  frames of its two stacks is overwritten by the ring. Writing slot ``p`` invalidates the
  transition at ``p`` and those at ``p+1 .. p+3`` whose look-back reaches ``p`` (their
  ``next_obs`` stacks lie after ``p``, so nothing else depends on ``p``). Final-frame slots,
  slots still in the n-step window and slots never written are invalid.

The sampler sees every change: ``on_add(slot)`` when a slot becomes valid, ``on_remove(slot)``
when a valid slot stops being one, so a prioritized sampler keeps zero priority on invalid
slots. ``UniformSampler`` keeps no per-slot state: it draws slots from ``[0, filled)`` and the
buffer rejects invalid draws and redraws them, a whole batch at a time (about one draw in 40
is invalid on Breakout with episodic lives, far fewer on Pong).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import Tensor

from drlzoo.buffers.nstep import NStepAccumulator, NStepTransition
from drlzoo.buffers.replay import Batch, Sampler, UniformSampler

# Per-slot fields besides the frame; they live on the host (numpy, for the per-step
# bookkeeping) and, when ``device`` is not the CPU, also on the device (for sampling).
_META = ("action", "reward", "discount", "terminated", "next_offset", "episode_start", "valid")


class FrameStackReplayBuffer:
    """Ring buffer of (n-step) transitions between frame-stacked observations, each frame
    stored once as uint8 (see the module docstring). Same interface as ``ReplayBuffer``.

    ``add`` must be called once per env step, in time order, with the env's stacked
    observations. An n-step window ends at an ``add`` with ``terminated`` or ``truncated``,
    at ``end_episode()``, and at a jump in the stream: when ``obs`` is not the previous
    ``next_obs``, the pending window is flushed as by ``end_episode()`` (so a loop that
    forgets ``truncated`` still stores correct transitions). A new run of frames (an
    ``episode_start`` slot, where stacks are padded) begins at every such jump, which
    includes every env reset; after ``end_episode()`` without a reset the frames go on.
    """

    # Rounds of rejection before the uniform sampler falls back to drawing among valid slots.
    _MAX_REDRAWS = 32

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...] = (4, 84, 84),
        action_shape: tuple[int, ...] = (),
        device: torch.device | str = "cpu",
        seed: int = 0,
        obs_dtype: torch.dtype = torch.uint8,
        action_dtype: torch.dtype = torch.int64,
        sampler: Sampler | None = None,
        n_step: int = 1,
        gamma: float = 0.99,
    ) -> None:
        if obs_dtype != torch.uint8:
            raise ValueError(f"FrameStackReplayBuffer stores uint8 frames, got {obs_dtype}")
        if len(obs_shape) < 3:
            raise ValueError(f"obs_shape must be (frame_stack, H, W), got {obs_shape}")
        self.stack = int(obs_shape[0])
        self.obs_shape = tuple(int(s) for s in obs_shape)
        if not 1 <= n_step <= 255:
            raise ValueError(f"n_step must be in [1, 255], got {n_step}")
        # Pending n-step windows and look-backs must never reach slots the ring overwrites.
        min_capacity = 2 * (n_step + self.stack)
        if capacity < min_capacity:
            raise ValueError(
                f"buffer capacity must be at least {min_capacity} for n_step={n_step} and "
                f"{self.stack} stacked frames, got {capacity}"
            )
        self.capacity = capacity
        self.device = torch.device(device)
        self.n_step, self.gamma = n_step, gamma
        self.frames = torch.empty(
            (capacity, *self.obs_shape[1:]), dtype=torch.uint8, device=self.device
        )  # empty: pages are touched only as slots are written, and unwritten slots never read
        # On the CPU the sampling tensors are the host arrays themselves (shared memory);
        # on an accelerator they are copies, synced before each batch.
        self._shared = self.device.type == "cpu"
        self._frames_np = self.frames.numpy() if self._shared else None
        dtypes = {
            "action": action_dtype,
            "reward": torch.float32,
            "discount": torch.float32,
            "terminated": torch.bool,
            "next_offset": torch.uint8,  # m: next_obs is the stack at slot + m
            "episode_start": torch.bool,
            "valid": torch.bool,
        }
        shapes = {name: (capacity,) for name in _META} | {"action": (capacity, *action_shape)}
        host = {n: torch.zeros(shapes[n], dtype=dtypes[n]) for n in _META}
        self._host: dict[str, np.ndarray] = {n: t.numpy() for n, t in host.items()}
        self._dev: dict[str, Tensor] = (
            host if self._shared else {n: t.to(self.device) for n, t in host.items()}
        )
        self._dirty: list[int] = []  # slots whose host metadata the device copy lacks
        self.sampler: Sampler = sampler or UniformSampler(seed, self.device)
        self.nstep = NStepAccumulator(n_step, gamma)
        self.pos = 0  # next slot to write
        self.filled = 0  # slots written at least once: samplers draw from [0, filled)
        self.n_valid = 0  # sampleable transitions
        self._cursor = -1  # slot of the newest frame of the last next_obs
        self.last_start = -1  # slot of the last add's obs
        self._last_obs: np.ndarray | None = None  # the last next_obs, to detect continuity

    # -- storage -------------------------------------------------------------------------------
    @property
    def valid(self) -> Tensor:
        """``(capacity,)`` bool: which slots hold a sampleable transition."""
        self._sync()
        return self._dev["valid"]

    @property
    def episode_start_slots(self) -> Tensor:
        """``(capacity,)`` bool: which slots begin a run of frames (an episode start)."""
        self._sync()
        return self._dev["episode_start"]

    def nbytes_per_transition(self) -> float:
        """Bytes of all preallocated storage (frames, per-slot fields, and their device copies
        if any) divided by ``capacity``."""
        total = self.frames.nbytes + sum(a.nbytes for a in self._host.values())
        if not self._shared:
            total += sum(t.nbytes for t in self._dev.values())
        return total / self.capacity

    def __len__(self) -> int:
        """The number of transitions that can be sampled now (valid slots): fewer than the
        slots written, by one final-frame slot per episode, the pending n-step window, and up
        to ``frame_stack`` slots at the ring's edge whose look-back was overwritten."""
        return self.n_valid

    # -- writing -------------------------------------------------------------------------------
    def add(
        self,
        obs: np.ndarray | Tensor,
        action: np.ndarray | Tensor | int,
        reward: float,
        next_obs: np.ndarray | Tensor,
        terminated: bool,
        truncated: bool = False,
    ) -> None:
        """One env step, with the env's stacked observations; ``next_obs`` is the true next
        observation, also on truncation. Writes one frame (two at an episode start);
        ``last_start`` is then the slot of ``obs``, where this step's transition lives."""
        obs, next_obs = self._as_array(obs), self._as_array(next_obs)
        if not np.array_equal(next_obs[:-1], obs[1:]):
            raise ValueError(
                "next_obs is not obs shifted by one frame: FrameStackReplayBuffer needs the "
                "stacked observations of FrameStackObservation, in time order"
            )
        if self._last_obs is not None and np.array_equal(obs, self._last_obs):
            start = self._cursor  # the stream goes on from the last next_obs
        else:
            if len(self.nstep):  # the stream jumped without truncated=True: cut it here
                self._store(self.nstep.flush())
            if not (obs == obs[-1]).all():
                raise ValueError(
                    "the first observation of an episode must be one frame repeated "
                    "(FrameStackObservation's default padding_type='reset'); got a stack of "
                    "different frames that does not continue the previous next_obs"
                )
            start = self._write_frame(obs[-1], episode_start=True)
        self._host["action"][start] = np.asarray(action)
        self._mark(start)
        end = self._write_frame(next_obs[-1], episode_start=False)
        self._cursor = end
        self._last_obs = next_obs.copy()
        self.last_start = start
        self._store(self.nstep.push(start, reward, end, terminated, truncated))

    def end_episode(self) -> None:
        """The loop cut the episode without termination: store the pending n-step
        transitions, bootstrapping from the last ``next_obs``."""
        self._store(self.nstep.flush())

    def _as_array(self, x: np.ndarray | Tensor) -> np.ndarray:
        a = x.cpu().numpy() if isinstance(x, Tensor) else np.asarray(x)
        if a.shape != self.obs_shape:
            raise ValueError(f"observation shape {a.shape}, buffer expects {self.obs_shape}")
        return a

    def _mark(self, slot: int) -> None:
        if not self._shared:
            self._dirty.append(slot)

    def _invalidate(self, slot: int) -> None:
        valid = self._host["valid"]
        if valid[slot]:
            valid[slot] = False
            self._mark(slot)
            self.n_valid -= 1
            self.sampler.on_remove(slot)

    def _write_frame(self, frame: np.ndarray, episode_start: bool) -> int:
        p, cap = self.pos, self.capacity
        start = self._host["episode_start"]
        # Slot p's old frame goes: its own transition, and those just after it whose stacks
        # look back to it (up to frame_stack - 1 slots, stopping at an episode start).
        self._invalidate(p)
        for k in range(1, self.stack):
            q = (p + k) % cap
            if start[q]:
                break
            self._invalidate(q)
        if self._frames_np is not None:
            self._frames_np[p] = frame
        else:
            self.frames[p].copy_(torch.from_numpy(np.ascontiguousarray(frame)))
        start[p] = episode_start
        self._mark(p)
        self.pos = (p + 1) % cap
        self.filled = min(self.filled + 1, cap)
        return p

    def _store(self, transitions: list[NStepTransition]) -> None:
        h = self._host
        for t in transitions:
            i = t.start
            h["reward"][i] = t.reward
            h["discount"][i] = t.discount
            h["terminated"][i] = t.terminated
            h["next_offset"][i] = (t.end - i) % self.capacity
            h["valid"][i] = True
            self._mark(i)
            self.n_valid += 1
            self.sampler.on_add(i)

    def _sync(self) -> None:
        """Copy changed host metadata to the device (a no-op on the CPU, where they share
        memory): one transfer per field per batch instead of several per env step."""
        if not self._dirty:
            return
        idx = torch.as_tensor(np.unique(np.asarray(self._dirty, dtype=np.int64)))
        idx_dev = idx.to(self.device)
        for name in _META:
            self._dev[name][idx_dev] = torch.from_numpy(self._host[name][idx.numpy()]).to(
                self.device
            )
        self._dirty.clear()

    # -- sampling ------------------------------------------------------------------------------
    def sample(self, batch_size: int) -> Batch:
        if self.n_valid == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        self._sync()
        valid = self._dev["valid"]
        idx, weights = self.sampler.sample(self.filled, batch_size)
        bad = ~valid[idx]
        if bool(bad.any()):
            idx, weights = self._redraw(idx.clone(), weights.clone(), bad)
        return self.batch_at(idx, weights)

    def _redraw(self, idx: Tensor, weights: Tensor, bad: Tensor) -> tuple[Tensor, Tensor]:
        """Replace invalid draws by new ones from the sampler, all at once, until none is
        left. Exact for uniform sampling (rejection sampling); a sampler with per-slot state
        gives invalid slots zero probability and should never get here."""
        valid = self._dev["valid"]
        for _ in range(self._MAX_REDRAWS):
            new_idx, new_w = self.sampler.sample(self.filled, int(bad.sum()))
            idx[bad], weights[bad] = new_idx, new_w
            bad = ~valid[idx]
            if not bool(bad.any()):
                return idx, weights
        if isinstance(self.sampler, UniformSampler):
            # Almost nothing valid (a nearly empty buffer): draw among the valid slots.
            pool = valid[: self.filled].nonzero().squeeze(1)
            pick = torch.randint(
                len(pool), (int(bad.sum()),), generator=self.sampler.generator,
                device=self.device,
            )
            idx[bad] = pool[pick]
            return idx, weights
        raise RuntimeError(
            "the sampler keeps drawing slots without a transition; it must give slots "
            "zero probability after on_remove(slot) until on_add(slot)"
        )

    def _stack_slots(self, j: Tensor) -> Tensor:
        """``(B, frame_stack)`` slots of the stacks ending at slots ``j``, oldest first: step
        back one slot at a time, but stay on an episode's first slot (the "reset" padding)."""
        start = self._dev["episode_start"]
        cols, cur = [j], j
        for _ in range(self.stack - 1):
            cur = torch.where(start[cur], cur, (cur - 1) % self.capacity)
            cols.append(cur)
        return torch.stack(cols[::-1], dim=1)

    def _stacks(self, j: Tensor) -> Tensor:
        """``(B, frame_stack, H, W)`` uint8 stacks ending at slots ``j`` (``index_select``:
        about 15x faster than advanced indexing for this gather on the CPU)."""
        slots = self._stack_slots(j)
        return self.frames.index_select(0, slots.flatten()).view(*slots.shape, *self.obs_shape[1:])

    def batch_at(self, indices: Tensor, weights: Tensor | None = None) -> Batch:
        """The transitions at slots ``indices`` (which must be valid), with stacks rebuilt."""
        self._sync()
        d = self._dev
        j = indices.to(self.device, torch.int64)
        next_j = (j + d["next_offset"][j].long()) % self.capacity
        return Batch(
            obs=self._stacks(j),
            action=d["action"][j],
            reward=d["reward"][j],
            next_obs=self._stacks(next_j),
            terminated=d["terminated"][j].float(),
            discount=d["discount"][j],
            weights=weights if weights is not None else torch.ones(len(j), device=self.device),
            indices=j,
        )

    def update_priorities(self, indices: Tensor, td_errors: Tensor) -> None:
        self.sampler.update_priorities(indices, td_errors)

    def set_progress(self, fraction: float) -> None:
        self.sampler.set_progress(fraction)

    # -- checkpoints ---------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """The filled part of storage, as tensors (``torch.load(weights_only=True)`` loads it).

        The n-step window must be empty: the loop flushes it (``end_episode``) at every
        checkpoint. When the ring is full the frames are returned without a copy (a 1M
        buffer holds 7 GB): serialise the state before the next ``add``.
        """
        if len(self.nstep):
            raise RuntimeError("flush the n-step window (end_episode) before saving")
        n = self.filled
        frames = self.frames.cpu() if n == self.capacity else self.frames[:n].cpu().clone()
        last = self._last_obs
        state: dict[str, Any] = {
            "frames": frames,
            **{name: torch.from_numpy(self._host[name][:n].copy()) for name in _META},
            "pos": self.pos,
            "filled": n,
            "capacity": self.capacity,
            "n_step": self.n_step,
            "gamma": self.gamma,
            "cursor": self._cursor,
            "has_last_obs": last is not None,
            "last_obs": torch.from_numpy(last.copy()) if last is not None else torch.zeros(0),
            "sampler": self.sampler.state_dict(),
        }
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(
                f"buffer capacity mismatch: checkpoint {state['capacity']}, config {self.capacity}"
            )
        if tuple(state["frames"].shape[1:]) != self.obs_shape[1:]:
            raise ValueError(
                f"frame shape mismatch: checkpoint {tuple(state['frames'].shape[1:])}, "
                f"config {self.obs_shape[1:]}"
            )
        if state["n_step"] != self.n_step or state["gamma"] != self.gamma:
            raise ValueError(
                f"stored n-step returns use n_step={state['n_step']}, gamma={state['gamma']}; "
                f"config has n_step={self.n_step}, gamma={self.gamma}"
            )
        n = int(state["filled"])
        self.frames[:n] = state["frames"].to(self.device)
        for name in _META:
            self._host[name][:n] = state[name].numpy()
            self._host[name][n:] = 0
            if not self._shared:
                self._dev[name].copy_(torch.from_numpy(self._host[name]))
        self._dirty.clear()
        self.pos, self.filled = int(state["pos"]), n
        self.n_valid = int(self._host["valid"].sum())
        self._cursor = int(state["cursor"])
        self._last_obs = state["last_obs"].numpy().copy() if state["has_last_obs"] else None
        self.nstep = NStepAccumulator(self.n_step, self.gamma)
        self.sampler.load_state_dict(state["sampler"])
