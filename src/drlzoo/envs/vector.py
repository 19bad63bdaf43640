"""``SameStepSyncVectorEnv``: Gymnasium's ``SyncVectorEnv`` (SAME_STEP autoreset) without
the per-step bookkeeping the on-policy loop never reads.

Gymnasium's ``SyncVectorEnv.step`` batches every key of every sub-env's ``info`` into
arrays with ``_key`` masks at every step, and deep-copies the batched observation. On a
one-env MuJoCo rollout (TRPO and PPO on HalfCheetah) that bookkeeping cost half as much as
the physics: 178-192 µs per step against 97 for the raw env, and 130-139 with this class
(issue 18; the README's lever table).

This subclass steps the same envs in the same order and returns the same observations,
rewards, ``terminated`` and ``truncated`` arrays, bit for bit. Its ``infos`` hold only what
an episode end produces, in Gymnasium's own layout: ``final_obs`` and ``final_info`` (with
their ``_final_obs`` / ``_final_info`` masks). The per-step keys (HalfCheetah's reward
terms, a reset's info) are left out: the loop reads only the episode-end ones. Every step
returns a freshly allocated observation array, so no copy is needed for the caller to keep
it. Non-``Box`` observation spaces (dicts, tuples) take Gymnasium's own path unchanged.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import iterate


class SameStepSyncVectorEnv(gym.vector.SyncVectorEnv):
    """Sequential vector env with SAME_STEP autoreset and episode-end-only ``infos``."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]]) -> None:
        super().__init__(env_fns, autoreset_mode=AutoresetMode.SAME_STEP)
        space = self.single_observation_space
        self._box = isinstance(space, gym.spaces.Box)

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        if not self._box:
            return super().step(actions)
        n, space = self.num_envs, self.single_observation_space
        assert isinstance(space, gym.spaces.Box)
        obs = np.empty((n, *space.shape), dtype=space.dtype)
        rewards = np.zeros((n,), dtype=np.float64)
        terminated = np.zeros((n,), dtype=np.bool_)
        truncated = np.zeros((n,), dtype=np.bool_)
        infos: dict[str, Any] = {}
        for i, (action, env) in enumerate(
            zip(iterate(self.action_space, actions), self.envs, strict=True)
        ):
            o, rewards[i], terminated[i], truncated[i], info = env.step(action)
            if terminated[i] or truncated[i]:
                # Gymnasium's own batching, so the layout is exactly SyncVectorEnv's.
                infos = self._add_info(infos, {"final_obs": o, "final_info": info}, i)
                o, _ = env.reset()
            obs[i] = o
            self._env_obs[i] = o
        # The parent's state that outlives a step (the arrays returned are fresh each step).
        self._observations = obs
        self._autoreset_envs = terminated | truncated
        return obs, rewards, terminated, truncated, infos
