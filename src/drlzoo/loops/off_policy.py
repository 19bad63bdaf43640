"""The off-policy loop: act, step, store, learn, evaluate, log, checkpoint.

It knows no algorithm's maths: it asks the agent for actions and hands it sampled batches.
Per env step the hot path is one actor forward, one env step, one buffer write and
``gradient_steps`` updates; metrics stay tensors and are reduced every ``log.every`` steps.

Every checkpoint is an episode boundary (docs/architecture.md, principle 7). The
simulator's mid-episode state cannot be saved in general, so a resumed run starts a fresh
episode; the run that wrote the checkpoint cuts its episode at the same point (the
transitions stored so far bootstrap as after a time limit). A run resumed from any
checkpoint therefore repeats the original run exactly.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import gymnasium as gym

from drlzoo.envs import make_env
from drlzoo.loops.common import LoopBase, LoopState, MetricMeans, check_finite
from drlzoo.loops.evaluation import obs_tensor
from drlzoo.ops.precision import update_autocast
from drlzoo.protocols import OffPolicyAgent, RecurrentActor, ReplayStorage

__all__ = ["LoopState", "MetricMeans", "OffPolicyLoop", "check_finite"]

log = logging.getLogger("drlzoo")


class OffPolicyLoop(LoopBase):
    """Runs one agent on one env for ``cfg.total_steps`` env steps (``cfg``: a TrainConfig),
    learning from a replay storage."""

    agent_protocol = OffPolicyAgent
    agent: OffPolicyAgent
    storage: ReplayStorage
    _episode_over = True

    @staticmethod
    def make_env(cfg: Any) -> gym.Env:
        return make_env(cfg.env, cfg.seed)

    @staticmethod
    def spaces(env: gym.Env) -> tuple[gym.Space, gym.Space]:
        return env.observation_space, env.action_space

    def storage_state(self) -> dict[str, Any] | None:
        return self.storage.state_dict() if self.cfg.checkpoint.buffer else None

    def load_storage_state(self, state: dict[str, Any] | None) -> None:
        if state is not None:
            self.storage.load_state_dict(state)
        else:
            log.warning("the checkpoint holds no replay buffer (checkpoint.buffer=false): the "
                        "buffer restarts empty and learning waits for %d new transitions",
                        self.cfg.algo.batch_size)

    def describe(self) -> str:
        return f"{len(self.storage)} transitions in the buffer, {self.state.updates} updates"

    def checkpoint(self) -> None:
        self.storage.end_episode()  # the n-step window ends with the cut below
        if self.checkpoint_fn is not None:
            self.checkpoint_fn()
        self.last_checkpoint_step = self.state.step
        self._episode_over = True  # the cut: see the module docstring

    # -- the loop ------------------------------------------------------------------------------
    def run(self) -> LoopState:
        """Train to ``total_steps`` (or to the evaluation that reaches ``eval.stop_return``),
        or until a stop signal; then (only if not stopped) run the final evaluation. Raises
        NonFiniteError on a NaN/inf loss."""
        cfg, algo, s = self.cfg, self.cfg.algo, self.state
        env, agent, buffer, metrics, control = (
            self.env, self.agent, self.storage, self.metrics, self.control
        )
        self.start_clock()
        self._episode_over = True
        obs: Any = None
        ep_return, ep_length = 0.0, 0
        t_log, step_log = time.perf_counter(), s.step
        # An agent with memory hands the state each step acts from to the storage with that
        # step (R2D2's stored state); during the random warm-up it stays at its reset value.
        recurrent = isinstance(agent, RecurrentActor)
        if s.step == 0 and cfg.total_steps <= algo.learning_starts:
            log.warning("total_steps=%d <= algo.learning_starts=%d: the whole run is random "
                        "warm-up and no gradient step will be taken", cfg.total_steps,
                        algo.learning_starts)
        self.run_pending_evaluation()

        while s.step < cfg.total_steps:
            progress = s.step / cfg.total_steps
            agent.set_progress(progress)
            buffer.set_progress(progress)
            if self._episode_over:
                # Only the very first reset is seeded; later ones (also after a resume)
                # continue the env's RNG, which checkpoints carry.
                obs, _ = env.reset(seed=cfg.seed if s.step == 0 else None)
                agent.reset(evaluation=False)
                ep_return, ep_length, self._episode_over = 0.0, 0, False

            # 1. act: uniform random warm-up, then the agent's exploration policy.
            if recurrent:
                buffer.note_state(agent.acting_state())  # type: ignore[attr-defined]
            if s.step < algo.learning_starts:
                action = env.action_space.sample()
            else:
                action = agent.act(obs_tensor(obs, self.device))[0].cpu().numpy()
            next_obs, reward, terminated, truncated, info = env.step(action)

            # 2. store: next_obs is the true next observation even when the episode was
            # truncated, so a time-limit cut still bootstraps from it.
            buffer.add(obs, action, float(reward), next_obs, bool(terminated), bool(truncated))
            ep_return += float(reward)
            ep_length += 1
            obs = next_obs
            s.step += 1
            if terminated or truncated:
                s.episodes += 1
                s.last_episode_return = ep_return
                self.logger.scalars(
                    {"train/episode_return": ep_return, "train/episode_length": ep_length}, s.step
                )
                self.logger.postfix(ret=ep_return)
                self._episode_over = True
            if "game" in info:  # Atari: a whole game's raw score (episodes are lives there)
                self.logger.scalars({"train/game_score": float(info["game"]["r"])}, s.step)

            # 3. learn (after a resume without a saved buffer, once a batch is collected).
            if (
                s.step >= algo.learning_starts and s.step % algo.train_freq == 0
                and len(buffer) >= algo.batch_size
            ):
                for _ in range(algo.gradient_steps):
                    batch = buffer.sample(algo.batch_size)
                    with update_autocast(cfg.precision, self.device):
                        update_metrics = agent.update(batch)
                    s.updates += 1
                    # Before the priorities: a NaN TD error must never reach the sum tree.
                    check_finite(update_metrics, s.step, s.updates)
                    if batch.td_errors is not None:  # prioritized replay learns from them
                        buffer.update_priorities(batch.indices, batch.td_errors)
                    metrics.add(update_metrics)

            # 4. log, obey a stop signal (before any evaluation), evaluate, checkpoint.
            if s.step % cfg.log.every == 0:
                t_log, step_log = self.log_scalars(t_log, step_log)
            eval_due = (bool(cfg.eval.every) and s.step % cfg.eval.every == 0
                        and s.step < cfg.total_steps)
            if self.stop_requested(eval_due):
                return s
            if eval_due:
                self.evaluate()
                if s.target_reached:  # eval.stop_return: this evaluation is the final one
                    break
            due = cfg.checkpoint.every and s.step % cfg.checkpoint.every == 0
            if (due and s.step < cfg.total_steps) or control.checkpoint_requested:
                self.checkpoint()
                self.after_checkpoint_request()

        self.finish()
        return s
