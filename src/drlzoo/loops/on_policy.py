"""The on-policy loop: collect a rollout from a vector env, let the agent learn from it,
throw it away; evaluate, log and checkpoint at rollout boundaries.

Like the off-policy loop it knows no algorithm's maths: the agent acts (``step``), values
(``values``) and learns from a ``RolloutBatch`` (``update``). Vector envs run with
Gymnasium's SAME_STEP autoreset, so every step is a real transition; where an env is
truncated, the true final observation (``infos["final_obs"]``) is valued here and handed to
the rollout, which bootstraps from it (termination does not bootstrap).

A checkpoint is written at a rollout boundary and, as in the off-policy loop, is an episode
boundary: every env is reset after it, in this run and in a run resumed from it.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from drlzoo.buffers.rollout import RolloutBuffer
from drlzoo.control import RunControl
from drlzoo.logger import RunLogger
from drlzoo.loops.common import LoopBase, LoopState, check_finite
from drlzoo.nets.normalize import RewardScaler

log = logging.getLogger("drlzoo")


def batch_tensor(obs: np.ndarray, device: torch.device) -> torch.Tensor:
    t = torch.as_tensor(obs, device=device)
    return t if t.dtype == torch.uint8 else t.float()


def crossed(before: int, after: int, every: int) -> bool:
    """Did the step counter pass a multiple of ``every`` (rollouts advance it by many)?"""
    return every > 0 and before // every != after // every


class OnPolicyLoop(LoopBase):
    """Runs one on-policy agent on a vector env for ``cfg.total_steps`` env steps (summed
    over the ``num_envs`` envs, as SB3 counts them)."""

    def __init__(
        self,
        cfg: Any,
        agent: Any,
        envs: gym.vector.VectorEnv,
        eval_env: gym.Env,
        rollout: RolloutBuffer,
        logger: RunLogger,
        device: torch.device,
        checkpoint_fn: Callable[[], None] | None = None,
        control: RunControl | None = None,
    ) -> None:
        super().__init__(cfg, agent, eval_env, logger, device, checkpoint_fn, control)
        self.envs, self.rollout = envs, rollout
        self._need_reset = True
        # Reward scaling is the loop's (the agent never sees raw rewards); the agent owns
        # the observation statistics (agents/onpolicy_common.py).
        self.reward_scaler = (
            RewardScaler(envs.num_envs, cfg.algo.gamma) if cfg.algo.normalize_reward else None
        )
        # Box actions are sampled from an unbounded Gaussian: clip to the env's [-1, 1].
        self._clip = isinstance(envs.single_action_space, gym.spaces.Box)

    def state_dict(self) -> dict[str, Any]:
        state = super().state_dict()
        if self.reward_scaler is not None:
            state["reward_scaler"] = self.reward_scaler.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        if self.reward_scaler is not None:
            self.reward_scaler.load_state_dict(state["reward_scaler"])

    def checkpoint(self) -> None:
        if self.checkpoint_fn is not None:
            self.checkpoint_fn()
        self.last_checkpoint_step = self.state.step
        self._need_reset = True  # every env starts a fresh episode after a checkpoint

    # -- the loop ------------------------------------------------------------------------------
    def collect(self, obs: np.ndarray, ep_return: np.ndarray, ep_length: np.ndarray
                ) -> tuple[np.ndarray, torch.Tensor]:
        """One rollout of ``n_steps`` steps of every env into ``self.rollout``, values
        included; the last one is shortened so the run stops at ``total_steps`` (rounded up
        to whole vector steps). Returns the observation after the rollout and its value."""
        s, agent, envs, device = self.state, self.agent, self.envs, self.device
        n = envs.num_envs
        left = -(-(self.cfg.total_steps - s.step) // n)  # ceil division
        for _ in range(min(self.cfg.algo.n_steps, left)):
            obs_t = batch_tensor(obs, device)
            action, log_prob, obs_t = agent.step(obs_t)  # obs_t: as the policy saw it
            env_action = action.cpu().numpy()
            if self._clip:
                env_action = np.clip(env_action, -1.0, 1.0)
            next_obs, reward, terminated, truncated, infos = envs.step(env_action)
            final_values = None
            if truncated.any():  # value the true final observations of time-limited envs
                final_values = torch.zeros(n, device=device)
                idx = np.flatnonzero(truncated)
                final_obs = np.stack([infos["final_obs"][i] for i in idx])
                final_values[idx] = agent.values(batch_tensor(final_obs, device))
            train_reward = reward if self.reward_scaler is None else self.reward_scaler(
                torch.as_tensor(reward), torch.as_tensor(terminated | truncated)
            )
            self.rollout.add(obs_t, action, log_prob, train_reward, None, terminated, truncated,
                             final_values)
            s.step += n
            ep_return += reward
            ep_length += 1
            for i in np.flatnonzero(terminated | truncated):
                s.episodes += 1
                s.last_episode_return = float(ep_return[i])
                self.logger.scalars({"train/episode_return": float(ep_return[i]),
                                     "train/episode_length": float(ep_length[i])}, s.step)
                self.logger.postfix(ret=float(ep_return[i]))
                ep_return[i], ep_length[i] = 0.0, 0
            obs = next_obs
        # V(s_t) of the whole rollout and V of the observation after it in one batch (the
        # policy did not change meanwhile); the stored observations are normalised already.
        values = agent.values(torch.cat([self.rollout.stored_obs(),
                                         agent.normalize(batch_tensor(obs, device))]),
                              normalized=True)
        self.rollout.set_values(values[:-n])
        return obs, values[-n:]

    def run(self) -> LoopState:
        cfg, algo, s, control = self.cfg, self.cfg.algo, self.state, self.control
        self.start_clock()
        self._need_reset = True
        n = self.envs.num_envs
        obs: Any = None
        ep_return, ep_length = np.zeros(n), np.zeros(n, dtype=np.int64)
        t_log, step_log = time.perf_counter(), s.step

        while s.step < cfg.total_steps:
            if self._need_reset:
                obs, _ = self.envs.reset(seed=cfg.seed if s.step == 0 else None)
                ep_return[:], ep_length[:] = 0.0, 0
                self._need_reset = False
            self.rollout.reset(fresh_episodes=True)
            before = s.step
            obs, last_values = self.collect(obs, ep_return, ep_length)
            self.rollout.compute_returns_and_advantages(last_values, algo.gamma, algo.gae_lambda)
            update_metrics = self.agent.update(self.rollout.get())
            s.updates += 1
            check_finite(update_metrics, s.step, s.updates)
            self.metrics.add(update_metrics)

            if crossed(before, s.step, cfg.log.every):
                t_log, step_log = self.log_scalars(t_log, step_log)
            if crossed(before, s.step, cfg.eval.every) and s.step < cfg.total_steps:
                self.evaluate()
                if s.target_reached:  # eval.stop_return: this evaluation is the final one
                    break
            due = crossed(before, s.step, cfg.checkpoint.every) and s.step < cfg.total_steps
            if due or control.checkpoint_requested:
                self.checkpoint()
                self.after_checkpoint_request()
            if control.stop_signal is not None and s.step < cfg.total_steps:
                self.stopped = True
                self.sync_wall_time()
                return s

        self.finish()
        return s
