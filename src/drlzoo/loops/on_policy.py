"""The on-policy loop: collect a rollout from a vector env, let the agent learn from it,
throw it away; evaluate, log and checkpoint at rollout boundaries.

Like the off-policy loop it knows no algorithm's maths: the agent acts (``step``), values
(``values``) and learns from a ``RolloutBatch`` (``update``). Vector envs run with
Gymnasium's SAME_STEP autoreset, so every step is a real transition; where an env is
truncated, the true final observation (``infos["final_obs"]``) is valued here and handed to
the rollout, which bootstraps from it (termination does not bootstrap).

A checkpoint is written at a rollout boundary and, as in the off-policy loop, is an episode
boundary: every env is reset after it, in this run and in a run resumed from it.

Rollouts are always whole (``n_steps`` steps of every env), as in SB3: the run ends at the
first rollout boundary at or past ``total_steps``, so ``steps_done`` may exceed it by up to
one rollout less one vector step. (A shortened last rollout could hold a single sample,
whose advantage has no standard deviation.)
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
from drlzoo.envs.make import make_vector_env
from drlzoo.errors import ConfigError
from drlzoo.loops.common import LoopBase, LoopState, check_finite
from drlzoo.nets.normalize import RewardScaler
from drlzoo.ops.precision import update_autocast
from drlzoo.protocols import OnPolicyAgent
from drlzoo.runs.control import RunControl
from drlzoo.runs.logger import RunLogger

log = logging.getLogger("drlzoo")


def batch_tensor(obs: np.ndarray, device: torch.device) -> torch.Tensor:
    t = torch.as_tensor(obs, device=device)
    return t if t.dtype == torch.uint8 else t.float()


def crossed(before: int, after: int, every: int) -> bool:
    """Did the step counter pass a multiple of ``every`` (rollouts advance it by many)?"""
    return every > 0 and before // every != after // every


class OnPolicyLoop(LoopBase):
    """Runs one on-policy agent on a vector env for ``cfg.total_steps`` env steps (summed
    over the ``num_envs`` envs, as SB3 counts them; rounded up to whole rollouts)."""

    agent_protocol = OnPolicyAgent
    agent: OnPolicyAgent
    env: gym.vector.VectorEnv
    storage: RolloutBuffer  # the rollout store

    @staticmethod
    def make_env(cfg: Any) -> gym.vector.VectorEnv:
        envs: gym.vector.VectorEnv = make_vector_env(cfg.env, cfg.algo.num_envs, cfg.seed,
                                                     cfg.algo.vector)
        return envs

    @staticmethod
    def spaces(env: gym.vector.VectorEnv) -> tuple[gym.Space, gym.Space]:
        return env.single_observation_space, env.single_action_space

    def __init__(
        self,
        cfg: Any,
        agent: OnPolicyAgent,
        envs: gym.vector.VectorEnv,
        eval_env: gym.Env,
        rollout: RolloutBuffer,
        logger: RunLogger,
        device: torch.device,
        checkpoint_fn: Callable[[], None] | None = None,
        control: RunControl | None = None,
    ) -> None:
        super().__init__(cfg, agent, envs, eval_env, rollout, logger, device, checkpoint_fn,
                         control)
        # Every step must be a real transition (see the module docstring): another
        # autoreset mode, e.g. of a user's own gym.make_vec entry point, would store the
        # reset steps of NEXT_STEP as fake transitions.
        mode = envs.metadata.get("autoreset_mode")
        if mode != gym.vector.AutoresetMode.SAME_STEP:
            raise ConfigError(
                f"the on-policy loop needs a vector env with autoreset_mode=SAME_STEP, got "
                f"{getattr(mode, 'name', mode)}; build it with "
                "gymnasium.vector.SyncVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)"
            )
        if rollout.autoreset_mode != mode:
            raise ConfigError(f"the rollout store expects autoreset_mode="
                              f"{rollout.autoreset_mode.name}, the vector env has {mode.name}")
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
        """One whole rollout of ``n_steps`` steps of every env into the rollout store, values
        included. Returns the observation after the rollout and its value."""
        s, agent, envs, device = self.state, self.agent, self.env, self.device
        n = envs.num_envs
        for _ in range(self.cfg.algo.n_steps):
            obs_t = batch_tensor(obs, device)
            action, log_prob, obs_t = agent.step(obs_t)  # obs_t: as the policy saw it
            # (One clamp op on the tensor costs less than np.clip's Python dispatch.)
            env_action = (action.clamp(-1.0, 1.0) if self._clip else action).cpu().numpy()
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
            self.storage.add(obs_t, action, log_prob, train_reward, None, terminated, truncated,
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
            final_info = infos.get("final_info")
            if final_info is not None and "game" in final_info:
                # Atari: a whole game's raw score (training episodes are lives there)
                for i in np.flatnonzero(final_info["_game"]):
                    self.logger.scalars({"train/game_score": float(final_info["game"]["r"][i])},
                                        s.step)
            obs = next_obs
        # V(s_t) of the whole rollout and V of the observation after it in one batch (the
        # policy did not change meanwhile); the stored observations are normalised already.
        values = agent.values(torch.cat([self.storage.stored_obs(),
                                         agent.normalize(batch_tensor(obs, device))]),
                              normalized=True)
        self.storage.set_values(values[:-n])
        return obs, values[-n:]

    def run(self) -> LoopState:
        cfg, algo, s, control = self.cfg, self.cfg.algo, self.state, self.control
        self.start_clock()
        self._need_reset = True
        n = self.env.num_envs
        obs: Any = None
        ep_return, ep_length = np.zeros(n), np.zeros(n, dtype=np.int64)
        t_log, step_log = time.perf_counter(), s.step
        self.run_pending_evaluation()

        while s.step < cfg.total_steps:
            if self._need_reset:
                obs, _ = self.env.reset(seed=cfg.seed if s.step == 0 else None)
                ep_return[:], ep_length[:] = 0.0, 0
                self._need_reset = False
            self.storage.reset(fresh_episodes=True)
            before = s.step
            obs, last_values = self.collect(obs, ep_return, ep_length)
            self.storage.compute_returns_and_advantages(last_values, algo.gamma, algo.gae_lambda)
            # Schedules (PPO's lr and clip range) are functions of the restored step counter,
            # so a resumed run repeats them exactly; the fraction after this rollout, as SB3.
            # (Every on-policy agent has it through RolloutActor; OnPolicyAgent lacks it.)
            self.agent.set_progress(s.step / cfg.total_steps)
            with update_autocast(cfg.precision, self.device):
                update_metrics = self.agent.update(self.storage.get())
            s.updates += 1
            check_finite(update_metrics, s.step, s.updates)
            self.metrics.add(update_metrics)

            if crossed(before, s.step, cfg.log.every):
                t_log, step_log = self.log_scalars(t_log, step_log)
            eval_due = crossed(before, s.step, cfg.eval.every) and s.step < cfg.total_steps
            if self.stop_requested(eval_due):  # before the evaluation: see LoopBase
                return s
            if eval_due:
                self.evaluate()
                if s.target_reached:  # eval.stop_return: this evaluation is the final one
                    break
            due = crossed(before, s.step, cfg.checkpoint.every) and s.step < cfg.total_steps
            if due or control.checkpoint_requested:
                self.checkpoint()
                self.after_checkpoint_request()

        self.finish()
        return s
