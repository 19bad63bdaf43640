"""On-policy rollout storage with GAE(λ) advantages, shared by A2C, TRPO and A3C.

A rollout is ``n_steps`` steps of ``num_envs`` parallel environments, kept in preallocated
``(n_steps, num_envs, ...)`` tensors on ``device``. Once it is full (or cut short, as an A3C
worker may do), ``compute_returns_and_advantages`` fills in generalized advantage estimates
(Schulman et al. 2016, "High-Dimensional Continuous Control Using Generalized Advantage
Estimation", eq. 16)

    δ_t = r_t + γ (1 - terminated_t) V'_t - V(s_t),
    A_t = Σ_{l≥0} (γλ)^l δ_{t+l},   the sum cut after the step that ends the episode,
    R_t = A_t + V(s_t)              (the λ-return: the critic's regression target),

where ``V'_t`` is ``V(s_{t+1})``, or ``V(true final observation)`` when the episode was
truncated (a time limit) at ``t``: truncation bootstraps, termination does not
(docs/architecture.md, principle 1). λ = 1 gives the n-step returns of A2C/A3C (Mnih et
al. 2016, "Asynchronous Methods for Deep Reinforcement Learning", Algorithm S3),
bootstrapped from the value of the observation after the rollout; λ = 0 gives the one-step
TD error.

What the loop passes to ``add`` at step ``t`` (``obs`` is what the policy acted on):
``add(obs_t, a_t, log π_old(a_t|obs_t), r_t, V(obs_t), terminated_t, truncated_t,
final_values)`` with ``r_t, terminated_t, truncated_t`` exactly as ``envs.step`` returned them
(``V(obs_t)`` may be ``None`` and given for the whole rollout by ``set_values``, as the
on-policy loop does), then ``compute_returns_and_advantages(V(obs after the last step),
gamma, gae_lambda)``.
How the end of an episode looks depends on the vector env's autoreset mode
(``envs.metadata["autoreset_mode"]``; pass it to the constructor):

- ``NEXT_STEP`` (Gymnasium 1.x's default): the step that ends an episode returns the true
  final observation as the next observation, and the *following* step ignores its action,
  resets that env and returns the reset observation with reward 0 and both flags false. That
  step is no transition. The loop stores it like any other step (so every env keeps one slot
  per step) and the buffer marks it invalid by itself, from the previous step's flags (carried
  over from one rollout to the next): it gets no advantage and ``get``/``minibatches`` leave
  it out. ``final_values`` may be omitted: the obs stored at the autoreset slot (or the one
  ``last_values`` is computed from, at the rollout's end) *is* the final observation, so the
  value already computed for it is ``V(final obs)``. If passed, it is used instead.
- ``SAME_STEP`` (and ``DISABLED`` with the loop resetting ended envs itself, or a single
  ``gym.Env`` reset by an A3C worker): every step is a real transition, but the next
  observation of an ended env is already the reset one, so on truncation the loop must pass
  ``final_values[i] = V(infos["final_obs"][i])`` (entries of other envs are ignored).

A3C reuses the class with ``num_envs=1``: per-env inputs may then be unbatched (scalars, or
observations of shape ``obs_shape``), and a worker that stops its rollout early (at an
episode end, as in Algorithm S3) calls ``compute_returns_and_advantages`` on the steps it has.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from torch import Tensor

ArrayLike = Tensor | np.ndarray | float | bool


@dataclass
class RolloutBatch:
    """Valid steps of a rollout, flattened time-major (index ``t * num_envs + env``)."""

    obs: Tensor  # (B, *obs_shape)
    actions: Tensor  # (B, *action_shape)
    old_log_probs: Tensor  # (B,) log π_old(a_t | s_t) of the policy that collected the data
    advantages: Tensor  # (B,) GAE(λ); unnormalised (normalising is the algorithm's choice)
    returns: Tensor  # (B,) advantages + values: the critic's target
    values: Tensor  # (B,) V_old(s_t) as stored, e.g. for value clipping

    def __len__(self) -> int:
        return self.obs.shape[0]


def gae(
    rewards: Tensor,
    values: Tensor,
    next_values: Tensor,
    terminated: Tensor,
    episode_end: Tensor,
    gamma: float,
    lam: float,
) -> Tensor:
    """Generalized advantage estimates (Schulman et al. 2016, eq. 16), time along dim 0.

    ``A_t = δ_t + γλ (1 - episode_end_t) A_{t+1}`` with
    ``δ_t = r_t + γ (1 - terminated_t) next_values_t - values_t`` and ``A_T = 0``, i.e.
    ``A_t = Σ_l (γλ)^l δ_{t+l}`` up to and including the step that ends the episode.
    ``next_values[t]`` is ``V(s_{t+1})``, or ``V(true final obs)`` where the episode was
    truncated at ``t``; it is ignored (may be anything, even NaN) where ``terminated[t]``.
    ``episode_end = terminated | truncated``. All inputs share one shape ``(T, ...)``,
    typically ``(T, num_envs)``; the flags may be bool or 0/1 floats.
    """
    shape = rewards.shape
    for name, x in (
        ("values", values),
        ("next_values", next_values),
        ("terminated", terminated),
        ("episode_end", episode_end),
    ):
        if x.shape != shape:
            raise ValueError(f"gae: {name} has shape {tuple(x.shape)}, rewards {tuple(shape)}")
    term, end = terminated.bool(), episode_end.bool()
    # torch.where rather than multiplying by (1 - flag): a garbage next value after a
    # termination (NaN, inf) must not leak into the estimate through 0 * NaN.
    bootstrap = torch.where(term, torch.zeros_like(next_values), next_values)
    deltas = rewards + gamma * bootstrap - values
    # The next stored step belongs to a new episode after termination *and* truncation, so
    # its advantage must not flow back across the boundary: a factor 0 there. (A product is
    # safe here: the running sum is finite, the NaN-prone bootstrap was masked above.)
    carry = (~end).to(deltas.dtype) * (gamma * lam)
    if deltas.device.type == "cpu":
        return _backward_recursion_numpy(deltas.detach(), carry)
    return _backward_recursion_torch(deltas, carry)


def _backward_recursion_torch(deltas: Tensor, carry: Tensor) -> Tensor:
    """``A_t = δ_t + c_t A_{t+1}``, ``A_T = 0``, one multiply and one add per step.
    Views made once (``unbind``) and one stack at the end: on a rollout of a few steps the
    per-op overhead, not the arithmetic, is the cost. (Not addcmul: its rounding differs.)"""
    running = torch.zeros_like(deltas[0])
    out = []
    for delta_t, carry_t in zip(reversed(deltas.unbind(0)), reversed(carry.unbind(0)),
                                strict=True):
        running = delta_t + carry_t * running
        out.append(running)
    return torch.stack(out[::-1])


def _backward_recursion_numpy(deltas: Tensor, carry: Tensor) -> Tensor:
    """The same recursion over NumPy views of CPU tensors: the same two correctly rounded
    operations per step in the same order, so the same bits, at about a microsecond per
    operation where a torch op costs several (a 2,048-step rollout: ~4 ms, not ~35)."""
    d, c = deltas.numpy(), carry.numpy()
    out = np.empty_like(d)
    running = np.zeros_like(d[0])
    for t in range(d.shape[0] - 1, -1, -1):
        running = d[t] + c[t] * running
        out[t] = running
    return torch.from_numpy(out)


class RolloutBuffer:
    """``n_steps`` × ``num_envs`` on-policy steps in preallocated tensors (see module doc)."""

    def __init__(
        self,
        n_steps: int,
        num_envs: int,
        obs_shape: tuple[int, ...],
        action_shape: tuple[int, ...] = (),
        device: torch.device | str = "cpu",
        obs_dtype: torch.dtype = torch.float32,
        action_dtype: torch.dtype = torch.float32,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
    ) -> None:
        if n_steps <= 0 or num_envs <= 0:
            raise ValueError(f"n_steps and num_envs must be positive, got {n_steps}, {num_envs}")
        self.n_steps, self.num_envs = n_steps, num_envs
        self.obs_shape, self.action_shape = tuple(obs_shape), tuple(action_shape)
        self.device = torch.device(device)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        dev, shape = self.device, (n_steps, num_envs)

        def zeros(dtype: torch.dtype, *extra: int) -> Tensor:
            return torch.zeros((*shape, *extra), dtype=dtype, device=dev)

        self.obs = zeros(obs_dtype, *self.obs_shape)
        self.actions = zeros(action_dtype, *self.action_shape)
        self.log_probs = zeros(torch.float32)
        self.values = zeros(torch.float32)
        self.final_values = zeros(torch.float32)  # V(true final obs), where has_final
        self.advantages = zeros(torch.float32)
        self.returns = zeros(torch.float32)
        # What the envs return (rewards, flags) and the flags derived from them are written
        # into numpy arrays -- a slice assignment per step, where a tensor copy costs more
        # than the env step -- and reach ``device`` once per rollout. On the CPU the tensors
        # below share memory with those arrays, so nothing is copied at all.
        host = {
            "rewards": torch.zeros(shape, dtype=torch.float32),
            "terminated": torch.zeros(shape, dtype=torch.bool),
            "truncated": torch.zeros(shape, dtype=torch.bool),
            "has_final": torch.zeros(shape, dtype=torch.bool),
            # False at NEXT_STEP autoreset steps: no transition.
            "valid": torch.zeros(shape, dtype=torch.bool),
        }
        self._np = {k: v.numpy() for k, v in host.items()}
        self._host = host
        on_cpu = self.device.type == "cpu"
        # On the CPU the agent-side fields are written through NumPy views of their tensors
        # too: a ``Tensor.copy_`` per field and step cost more than the rest of ``add``
        # (issue 18). The casts round as ``copy_`` does, so the stored bits are the same.
        self._views = ((self.obs.numpy(), self.actions.numpy(), self.log_probs.numpy())
                       if on_cpu else None)
        dev_t = {k: v if on_cpu else v.to(dev) for k, v in host.items()}
        self.rewards, self.terminated, self.truncated = (
            dev_t["rewards"], dev_t["terminated"], dev_t["truncated"])
        self.has_final, self.valid = dev_t["has_final"], dev_t["valid"]
        # Envs whose last step ended an episode: under NEXT_STEP their next step is an
        # autoreset step. Survives reset(), because episodes straddle rollouts.
        self._ended = np.zeros(num_envs, dtype=bool)
        self.pos = 0  # next step to write
        self._computed = False
        self._values_missing = False  # some step was added with values=None

    def __len__(self) -> int:
        """Steps stored so far (each holds ``num_envs`` slots)."""
        return self.pos

    @property
    def full(self) -> bool:
        return self.pos == self.n_steps

    def reset(self, fresh_episodes: bool = False) -> None:
        """Start a new rollout. ``fresh_episodes=True`` when the loop has just called
        ``envs.reset()`` (e.g. after restoring a checkpoint): no env is then owed an
        autoreset step."""
        self.pos = 0
        self._computed = False
        self._values_missing = False
        if fresh_episodes:
            self._ended[:] = False

    def _per_env(self, x: ArrayLike, name: str) -> Tensor:
        """One value per env, as a ``(num_envs,)`` tensor (``copy_`` moves it to ``device``)."""
        t = x.detach() if isinstance(x, Tensor) else torch.as_tensor(x)
        # (N,), (N, 1) from a critic head, or a scalar when num_envs == 1 (A3C's single env).
        if t.numel() != self.num_envs:
            raise ValueError(f"{name}: expected {self.num_envs} values, got shape {tuple(t.shape)}")
        return t.reshape(self.num_envs)

    def _per_env_np(self, x: ArrayLike, name: str) -> np.ndarray:
        """One value per env, as a ``(num_envs,)`` numpy array (env-side fields)."""
        a = x.detach().cpu().numpy() if isinstance(x, Tensor) else np.asarray(x)
        if a.size != self.num_envs:
            raise ValueError(f"{name}: expected {self.num_envs} values, got shape {a.shape}")
        return a.reshape(self.num_envs)

    def _is_unbatched(self, shape: tuple[int, ...], name: str, item_shape: tuple[int, ...]
                      ) -> bool:
        """``shape`` is ``(num_envs, *item_shape)`` (False) or, for one env, ``item_shape``
        (True); anything else is an error. Strict: an (N, H, W, C) vs (N, C, H, W) mix-up
        has the right size but is a bug."""
        want = (self.num_envs, *item_shape)
        if shape == want:
            return False
        if self.num_envs == 1 and shape == item_shape:
            return True
        raise ValueError(f"{name}: expected shape {want}, got {shape}")

    def _batched(self, x: ArrayLike, name: str, item_shape: tuple[int, ...]) -> Tensor:
        t = x.detach() if isinstance(x, Tensor) else torch.as_tensor(x)
        return t.unsqueeze(0) if self._is_unbatched(tuple(t.shape), name, item_shape) else t

    def _batched_np(self, x: ArrayLike, name: str, item_shape: tuple[int, ...]) -> np.ndarray:
        """``_batched`` for the CPU's NumPy writes (an unbatched single env broadcasts into
        its ``(1, ...)`` slot)."""
        a = x.detach().cpu().numpy() if isinstance(x, Tensor) else np.asarray(x)
        self._is_unbatched(a.shape, name, item_shape)
        return a

    def add(
        self,
        obs: ArrayLike,
        actions: ArrayLike,
        log_probs: ArrayLike,
        rewards: ArrayLike,
        values: ArrayLike | None,
        terminated: ArrayLike,
        truncated: ArrayLike,
        final_values: ArrayLike | None = None,
    ) -> None:
        """Store one step of every env: ``obs`` the policy acted on, its ``actions``,
        ``log_probs`` and ``values = V(obs)``; ``rewards``, ``terminated`` and ``truncated``
        as ``envs.step(actions)`` returned them. ``final_values[i] = V(true final obs)``
        where ``truncated[i]`` (required unless the autoreset mode is NEXT_STEP).

        ``values=None`` defers them: ``set_values`` then gives those of every stored step in
        one batch (one forward pass per rollout instead of one per step; the parameters do
        not change while a rollout is collected, so the numbers are the same)."""
        if self.pos == self.n_steps:
            raise RuntimeError(f"rollout is full ({self.n_steps} steps): call reset() first")
        t, np_ = self.pos, self._np
        term = self._per_env_np(terminated, "terminated").astype(bool, copy=False)
        trunc = self._per_env_np(truncated, "truncated").astype(bool, copy=False)
        if self._views is not None:
            obs_np, actions_np, log_probs_np = self._views
            obs_np[t] = self._batched_np(obs, "obs", self.obs_shape)
            actions_np[t] = self._batched_np(actions, "actions", self.action_shape)
            log_probs_np[t] = self._per_env_np(log_probs, "log_probs")
        else:
            self.obs[t].copy_(self._batched(obs, "obs", self.obs_shape))
            self.actions[t].copy_(self._batched(actions, "actions", self.action_shape))
            self.log_probs[t].copy_(self._per_env(log_probs, "log_probs"))
        if values is None:
            self._values_missing = True
        else:
            self.values[t].copy_(self._per_env(values, "values"))
        np_["rewards"][t] = self._per_env_np(rewards, "rewards")
        np_["terminated"][t] = term
        np_["truncated"][t] = trunc
        if final_values is not None:
            self.final_values[t].copy_(self._per_env(final_values, "final_values"))
            np_["has_final"][t] = trunc
        else:
            # Under NEXT_STEP the next stored value is V(final obs) (module doc); otherwise
            # it is the value of a reset observation, which would bootstrap the wrong episode.
            if self.autoreset_mode != AutoresetMode.NEXT_STEP and trunc.any():
                raise ValueError(
                    "truncated envs need final_values = V(infos['final_obs']) "
                    f"with autoreset mode {self.autoreset_mode.value}"
                )
            np_["has_final"][t] = False
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            # The step after an episode end only reset the env: not a transition.
            np_["valid"][t] = ~self._ended
            self._ended[:] = term | trunc
        else:
            np_["valid"][t] = True
        self.pos += 1
        self._computed = False

    def stored_obs(self) -> Tensor:
        """The observations of the stored steps, flattened time-major: ``(pos * num_envs,
        *obs_shape)`` (a view)."""
        return self.obs[: self.pos].reshape(self.pos * self.num_envs, *self.obs_shape)

    def set_values(self, values: Tensor) -> None:
        """``V(obs)`` of every stored step, in ``stored_obs`` order (see ``add``)."""
        n = self.pos * self.num_envs
        if values.numel() != n:
            raise ValueError(f"set_values: expected {n} values, got shape {tuple(values.shape)}")
        self.values[: self.pos].copy_(values.detach().reshape(self.pos, self.num_envs))
        self._values_missing = False

    def compute_returns_and_advantages(
        self, last_values: ArrayLike, gamma: float, gae_lambda: float
    ) -> None:
        """Fill ``advantages`` and ``returns`` for the steps stored so far. ``last_values``
        is ``V`` of the observation after the last stored step (under NEXT_STEP, of an env
        that just ended: its final observation; ignored where it terminated)."""
        if self.pos == 0:
            raise RuntimeError("no steps stored: nothing to compute")
        if self._values_missing:
            raise RuntimeError("steps were added with values=None: call set_values() first")
        n = self.pos
        if self.device.type != "cpu":  # the env-side fields' one transfer per rollout
            for name, host in self._host.items():
                getattr(self, name)[:n].copy_(host[:n], non_blocking=True)
        values = self.values[:n]
        last = self._per_env(last_values, "last_values").to(values.dtype)
        next_values = torch.cat([values[1:], last.unsqueeze(0)])
        next_values = torch.where(self.has_final[:n], self.final_values[:n], next_values)
        adv = gae(
            self.rewards[:n],
            values,
            next_values,
            self.terminated[:n],
            self.terminated[:n] | self.truncated[:n],
            gamma,
            gae_lambda,
        )
        # Autoreset slots get a zero advantage and a target equal to their own value, so
        # even code that reads the raw tensors learns nothing from them.
        valid = self.valid[:n]
        self.advantages[:n] = torch.where(valid, adv, torch.zeros_like(adv))
        self.returns[:n] = self.advantages[:n] + values
        self._computed = True

    @property
    def num_valid(self) -> int:
        """Real transitions among the stored steps (autoreset slots excluded)."""
        return int(self._np["valid"][: self.pos].sum())

    def _valid_indices(self) -> Tensor:
        if not self._computed:
            raise RuntimeError("call compute_returns_and_advantages() before reading batches")
        return self.valid[: self.pos].reshape(-1).nonzero().squeeze(1)

    def _gather(self, idx: Tensor) -> RolloutBatch:
        n = self.pos * self.num_envs

        def flat(x: Tensor) -> Tensor:
            return x[: self.pos].reshape(n, *x.shape[2:])[idx]

        return RolloutBatch(
            obs=flat(self.obs),
            actions=flat(self.actions),
            old_log_probs=flat(self.log_probs),
            advantages=flat(self.advantages),
            returns=flat(self.returns),
            values=flat(self.values),
        )

    def get(self) -> RolloutBatch:
        """Every valid step, in time-major order (copies: safe to keep past ``reset``)."""
        return self._gather(self._valid_indices())

    def minibatches(self, batch_size: int, generator: torch.Generator) -> Iterator[RolloutBatch]:
        """One epoch over the valid steps in random order: each appears exactly once, the last
        minibatch holds the remainder. The order depends only on ``generator``'s state."""
        if batch_size <= 0:
            raise ValueError(f"batch_size must be positive, got {batch_size}")
        idx = self._valid_indices()
        # randperm must run on the generator's device; the indices then move to the data.
        perm = torch.randperm(idx.numel(), generator=generator, device=generator.device)
        idx = idx[perm.to(idx.device)]
        for start in range(0, idx.numel(), batch_size):
            yield self._gather(idx[start : start + batch_size])


def make_rollout(
    algo: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device, seed: int
) -> RolloutBuffer:
    """The rollout store of an on-policy config (the storage factory the registry names for
    A2C, TRPO and A3C's workers): ``algo.n_steps`` x ``algo.num_envs`` steps, for the
    SAME_STEP autoreset that ``envs.make_vector_env`` sets up (the on-policy loop checks it;
    an A3C worker resets its one env itself). ``seed`` is unused:
    a rollout is consumed in order. uint8 observations (Atari frames) are stored as uint8:
    a float32 copy would be 4x the bytes, and the CNN scales them itself."""
    assert obs_space.shape is not None
    discrete = isinstance(action_space, gym.spaces.Discrete)
    frames = obs_space.dtype == np.uint8
    return RolloutBuffer(
        algo.n_steps, algo.num_envs, obs_space.shape,
        () if discrete else tuple(action_space.shape or ()), device=device,
        obs_dtype=torch.uint8 if frames else torch.float32,
        action_dtype=torch.int64 if discrete else torch.float32,
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
