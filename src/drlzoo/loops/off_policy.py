"""The off-policy loop: act, step, store, learn, evaluate, log, checkpoint.

It knows no algorithm's maths: it asks the agent for actions and hands it sampled batches.
Per env step the hot path is one actor forward, one env step, one buffer write and
``gradient_steps`` updates; metrics stay tensors and are reduced every ``log.every`` steps.

Every checkpoint is an episode boundary. The simulator's mid-episode state cannot be saved
in general, so a resumed run starts a fresh episode; the run that wrote the checkpoint cuts
its episode at the same point (the transitions stored so far bootstrap as after a time
limit). A run resumed from any checkpoint therefore repeats the original run exactly.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import torch

from drlzoo.agents import Agent
from drlzoo.buffers import ReplayBuffer
from drlzoo.control import RunControl
from drlzoo.errors import NonFiniteError
from drlzoo.logger import RunLogger
from drlzoo.loops.evaluation import obs_tensor, run_episodes

log = logging.getLogger("drlzoo")


@dataclass
class LoopState:
    """Counters a checkpoint must carry so that a resumed run continues where it stopped."""

    step: int = 0
    episodes: int = 0
    updates: int = 0
    eval_rounds: int = 0
    last_eval_mean: float = math.nan
    last_eval_std: float = math.nan
    best_eval_mean: float = -math.inf
    last_episode_return: float = math.nan
    wall_time: float = 0.0  # seconds of training over every segment of a resumed run


class MetricMeans:
    """Running sums of tensor metrics; one ``.item()`` per metric per log interval."""

    def __init__(self) -> None:
        self.sums: dict[str, torch.Tensor] = {}
        self.counts: dict[str, int] = {}

    def add(self, metrics: dict[str, torch.Tensor]) -> None:
        for k, v in metrics.items():
            if k in self.sums:
                self.sums[k] += v
                self.counts[k] += 1
            else:
                self.sums[k] = v.clone()
                self.counts[k] = 1

    def state_dict(self) -> dict[str, Any]:
        return {"sums": dict(self.sums), "counts": dict(self.counts)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.sums, self.counts = dict(state["sums"]), dict(state["counts"])

    def pop(self) -> dict[str, float]:
        means = {k: float(v) / self.counts[k] for k, v in self.sums.items()}
        self.sums.clear()
        self.counts.clear()
        return means


def check_finite(metrics: dict[str, torch.Tensor], step: int, update: int) -> None:
    """Stop on the first NaN/inf metric of an update, naming it: one fused check per update
    (about 10 us against milliseconds for the update itself)."""
    if bool(torch.isfinite(torch.stack(list(metrics.values()))).all()):
        return
    name, value = next((k, float(v)) for k, v in metrics.items() if not math.isfinite(float(v)))
    raise NonFiniteError(
        f"non-finite loss: loss/{name} = {value} at step {step} (gradient step {update})"
    )


class OffPolicyLoop:
    """Runs one agent on one env for ``cfg.total_steps`` env steps (``cfg``: a TrainConfig)."""

    def __init__(
        self,
        cfg: Any,
        agent: Agent,
        env: gym.Env,
        eval_env: gym.Env,
        buffer: ReplayBuffer,
        logger: RunLogger,
        device: torch.device,
        checkpoint_fn: Callable[[], None] | None = None,
        control: RunControl | None = None,
    ) -> None:
        self.cfg, self.agent, self.env, self.eval_env = cfg, agent, env, eval_env
        self.buffer, self.logger, self.device = buffer, logger, device
        self.checkpoint_fn = checkpoint_fn
        self.control = control or RunControl()
        self.state = LoopState()
        self.metrics = MetricMeans()
        self.last_checkpoint_step = -1
        self.stopped = False  # set when a stop signal ended run() before total_steps
        self._episode_over = True
        self._wall_base, self._t_start = 0.0, time.perf_counter()

    # -- checkpointed state ------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        self.sync_wall_time()
        return {"counters": asdict(self.state), "metrics": self.metrics.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.state = LoopState(**state["counters"])
        self.metrics.load_state_dict(state["metrics"])
        self.last_checkpoint_step = self.state.step
        self._wall_base = self.state.wall_time

    def sync_wall_time(self) -> None:
        self.state.wall_time = self._wall_base + time.perf_counter() - self._t_start

    def checkpoint(self) -> None:
        self.buffer.end_episode()  # the n-step window ends with the cut below
        if self.checkpoint_fn is not None:
            self.checkpoint_fn()
        self.last_checkpoint_step = self.state.step
        self._episode_over = True  # the cut: see the module docstring

    # -- the loop ------------------------------------------------------------------------------
    def evaluate(self) -> None:
        s, cfg = self.state, self.cfg
        # Seed the eval env once; later rounds continue its RNG (reproducible, not identical).
        seed = cfg.seed + 10_000 if s.eval_rounds == 0 else None
        returns = run_episodes(self.agent, self.eval_env, cfg.eval.episodes, self.device, seed)
        s.eval_rounds += 1
        s.last_eval_mean, s.last_eval_std = float(returns.mean()), float(returns.std())
        s.best_eval_mean = max(s.best_eval_mean, s.last_eval_mean)
        self.logger.scalars(
            {"eval/return_mean": s.last_eval_mean, "eval/return_std": s.last_eval_std}, s.step
        )
        self.logger.postfix(eval=s.last_eval_mean)
        log.info("step %d  eval return %.1f ± %.1f", s.step, s.last_eval_mean, s.last_eval_std)

    def run(self) -> LoopState:
        """Train to ``total_steps``, or until a stop signal; then (only if not stopped) run the
        final evaluation. Raises NonFiniteError on a NaN/inf loss."""
        cfg, algo, s = self.cfg, self.cfg.algo, self.state
        env, agent, buffer, metrics, control = (
            self.env, self.agent, self.buffer, self.metrics, self.control
        )
        self._t_start, self._wall_base = time.perf_counter(), s.wall_time
        self._episode_over = True
        obs: Any = None
        ep_return, ep_length = 0.0, 0
        t_log, step_log = time.perf_counter(), s.step

        while s.step < cfg.total_steps:
            progress = s.step / cfg.total_steps
            agent.set_progress(progress)
            buffer.set_progress(progress)
            if self._episode_over:
                # Only the very first reset is seeded; later ones (also after a resume)
                # continue the env's RNG, which checkpoints carry.
                obs, _ = env.reset(seed=cfg.seed if s.step == 0 else None)
                agent.reset()
                ep_return, ep_length, self._episode_over = 0.0, 0, False

            # 1. act: uniform random warm-up, then the agent's exploration policy.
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
                    update_metrics = agent.update(batch)
                    if batch.td_errors is not None:  # prioritized replay learns from them
                        buffer.update_priorities(batch.indices, batch.td_errors)
                    s.updates += 1
                    check_finite(update_metrics, s.step, s.updates)
                    metrics.add(update_metrics)

            # 4. log, evaluate, checkpoint, obey signals.
            if s.step % cfg.log.every == 0:
                now = time.perf_counter()
                sps = (s.step - step_log) / max(now - t_log, 1e-9)
                t_log, step_log = now, s.step
                scalars = {f"loss/{k}": v for k, v in metrics.pop().items()}
                self.logger.scalars({"perf/sps": sps, **scalars}, s.step)
                self.logger.advance_to(s.step)
            if cfg.eval.every and s.step % cfg.eval.every == 0 and s.step < cfg.total_steps:
                self.evaluate()
            due = cfg.checkpoint.every and s.step % cfg.checkpoint.every == 0
            if (due and s.step < cfg.total_steps) or control.checkpoint_requested:
                self.checkpoint()
                if control.checkpoint_requested:
                    control.checkpoint_requested = False
                    log.info("step %d: checkpoint written on request (SIGUSR1)", s.step)
            # A stop on the very last step still gets its final evaluation below.
            if control.stop_signal is not None and s.step < cfg.total_steps:
                self.stopped = True
                self.sync_wall_time()
                return s

        self.logger.advance_to(s.step)
        self.evaluate()  # always once more at the end: this is final_eval_return_*
        self.sync_wall_time()
        return s
