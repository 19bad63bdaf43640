"""``python -m drlzoo.train algo=<name> env=<Name> seed=<int> total_steps=<int> ...``

Hydra composes ``configs/config.yaml`` (algo, env, optional ``tuned/<algo>_<env>``) over the
structured schemas, then ``train`` builds env -> agent -> buffer and runs the agent's loop.
The task function returns the final evaluation return, so an Optuna sweep can maximise it.
"""

from __future__ import annotations

import json
import logging
import math
import shutil
import signal
import sys
import tempfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import hydra
import numpy as np
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from tqdm.contrib.logging import logging_redirect_tqdm

from drlzoo.agents import Agent, build_agent
from drlzoo.agents.onpolicy_common import OnPolicyConfig
from drlzoo.buffers import ReplayBuffer
from drlzoo.buffers.frames import FrameStackReplayBuffer
from drlzoo.buffers.rollout import RolloutBuffer
from drlzoo.checkpoint import (
    checkpoint_path,
    first_nonfinite,
    load_checkpoint,
    remove_stale_tmp,
    save_checkpoint,
)
from drlzoo.config import TrainConfig, load_train_config, register_configs, validate
from drlzoo.control import RunControl
from drlzoo.envs import env_state, load_env_state, make_env
from drlzoo.envs.make import make_vector_env
from drlzoo.errors import ConfigError, DrlzooError, NonFiniteError, RunFailedError
from drlzoo.logger import RunLogger, write_json_atomic
from drlzoo.loops.off_policy import LoopState, OffPolicyLoop
from drlzoo.loops.on_policy import OnPolicyLoop
from drlzoo.resume import override_keys, resumed_config
from drlzoo.rng import global_rng_state, seed_everything, set_global_rng_state

log = logging.getLogger("drlzoo")

register_configs()


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    device = torch.device(name)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device={name} requested but CUDA is not available; use device=cpu")
    return device


def to_train_config(cfg: DictConfig) -> TrainConfig:
    """Typed config (dataclass instances); a missing mandatory value fails here, named."""
    try:
        tc = OmegaConf.to_object(cfg)
    except OmegaConfBaseException as e:
        raise ConfigError(str(e).splitlines()[0]) from None
    assert isinstance(tc, TrainConfig)
    validate(tc)
    return tc


def build(tc: TrainConfig, device: torch.device) -> tuple[Any, gym.Env, Any, Any]:
    """Training env, evaluation env (its own seed), agent and replay buffer for a config.
    Seeds every RNG first, so the same config builds the same networks."""
    seed_everything(tc.seed)
    eval_env = make_env(tc.env, tc.seed + 10_000, training=False)
    if isinstance(tc.algo, OnPolicyConfig):
        envs = make_vector_env(tc.env, tc.algo.num_envs, tc.seed, tc.algo.vector)
        obs_space, action_space = envs.single_observation_space, envs.single_action_space
        agent = build_agent(tc.algo, obs_space, action_space, device, tc.seed, tc.env.id)
        return envs, eval_env, agent, make_rollout(tc.algo, obs_space, action_space, device)
    env = make_env(tc.env, tc.seed)
    agent = build_agent(
        tc.algo, env.observation_space, env.action_space, device, tc.seed, tc.env.id
    )
    buffer = make_buffer(tc.algo, env.observation_space, env.action_space, device, tc.seed)
    return env, eval_env, agent, buffer


def make_rollout(
    algo: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device
) -> Any:
    """The rollout storage of an on-policy config (SAME_STEP autoreset, see make_vector_env)."""
    assert obs_space.shape is not None
    discrete = isinstance(action_space, gym.spaces.Discrete)
    return RolloutBuffer(
        algo.n_steps, algo.num_envs, obs_space.shape,
        () if discrete else tuple(action_space.shape or ()), device=device,
        action_dtype=torch.int64 if discrete else torch.float32,
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


def make_buffer(
    algo: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device, seed: int
) -> ReplayBuffer:
    """The replay buffer an off-policy config asks for: storage by observation and action
    type, the sampler by ``algo.prioritized``, n-step returns by ``algo.n_step``."""
    assert obs_space.shape is not None
    sampler = None
    if algo.prioritized:
        from drlzoo.buffers.prioritized import PrioritizedSampler

        sampler = PrioritizedSampler(algo.buffer_size, algo.per_alpha, algo.per_beta0,
                                     algo.per_eps, seed=seed, device=device)
    discrete = isinstance(action_space, gym.spaces.Discrete)
    assert discrete or action_space.shape is not None
    if obs_space.dtype == np.uint8 and len(obs_space.shape) == 3:
        # Stacked Atari frames: each frame stored once (7 KB per transition, not 56 KB).
        return FrameStackReplayBuffer(  # type: ignore[return-value]
            algo.buffer_size, obs_space.shape, device=device, seed=seed, sampler=sampler,
            n_step=algo.n_step, gamma=algo.gamma,
        )
    return ReplayBuffer(
        algo.buffer_size, obs_space.shape, () if discrete else tuple(action_space.shape or ()),
        device=device, seed=seed, action_dtype=torch.int64 if discrete else torch.float32,
        sampler=sampler, n_step=algo.n_step, gamma=algo.gamma,
    )


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def check_writable(run_dir: Path) -> None:
    """Fail before training, not at the first checkpoint, if the run dir cannot be written."""
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=run_dir, prefix=".drlzoo-write-test-"):
            pass
    except OSError as e:
        raise DrlzooError(f"run dir {run_dir} is not writable: {e}") from None


def _has_events(run_dir: Path) -> bool:
    return any(run_dir.glob("events.out.tfevents.*"))


def _load_for_resume(
    cfg: DictConfig, run_dir: Path, explicit: set[str] | None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The checkpoint of ``run_dir`` and the config to continue it with (see drlzoo.resume)."""
    ckpt_path = checkpoint_path(run_dir)
    if not run_dir.is_dir():
        raise ConfigError(f"resume={run_dir}: no such run dir")
    if not ckpt_path.is_file():
        raise DrlzooError(f"resume={run_dir}: no checkpoint at {ckpt_path}")
    state = load_checkpoint(ckpt_path)
    command = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(command, dict)
    container = resumed_config(state["config"], command, run_dir, explicit)  # type: ignore[arg-type]
    return state, container


def train(cfg: DictConfig, run_dir: Path, explicit: set[str] | None = None) -> dict[str, Any]:
    """Train one run into ``run_dir``, or resume the run it holds; returns the summary (also
    written to summary.json). ``explicit``: the keys set on the command line with
    ``resume=<run dir>`` (only those are compared with the checkpoint's config)."""
    tc = to_train_config(cfg)  # the command itself must be valid, resume or not
    ckpt_path = checkpoint_path(run_dir)
    state: dict[str, Any] | None = None
    if tc.resume is not None or ckpt_path.exists():
        state, container = _load_for_resume(cfg, run_dir, explicit)
        tc = load_train_config(container)
        validate(tc)
        done = int(state["loop"]["counters"]["step"])
        if tc.total_steps < done:
            raise ConfigError(
                f"total_steps={tc.total_steps} is below the {done} steps the run in {run_dir} "
                "has done; on resume total_steps may only grow"
            )
        if tc.total_steps == done:
            log.info("%s already holds %d of %d steps: nothing to do (raise total_steps to "
                     "extend it)", run_dir, done, tc.total_steps)
            return _read_summary(run_dir, state)
        if state["loop"]["counters"].get("target_reached", False):
            log.info("%s reached eval.stop_return=%s at step %d: nothing to do", run_dir,
                     tc.eval.stop_return, done)
            return _read_summary(run_dir, state)
    else:
        container = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    check_writable(run_dir)
    if tc.threads != "auto":
        torch.set_num_threads(int(tc.threads))
    device = resolve_device(tc.device)

    env, eval_env, agent, buffer = build(tc, device)
    on_policy = isinstance(tc.algo, OnPolicyConfig)
    start_step = 0
    if state is None:
        save_hydra_files(cfg, run_dir)  # only now: every check above has passed
        # A run killed before its first checkpoint restarts from scratch; hide its points.
        purge_step = 0 if _has_events(run_dir) else None
    else:
        start_step = int(state["loop"]["counters"]["step"])
        purge_step = start_step + 1  # points up to the checkpoint's step are kept
    logger = RunLogger(run_dir, tc.total_steps, initial_step=start_step,
                       progress=tc.log.progress, purge_step=purge_step)
    control = RunControl()

    def checkpoint() -> None:
        payload = checkpoint_payload(tc, container, agent, buffer, loop.state_dict(), env,
                                     eval_env)
        bad = first_nonfinite(payload["agent"], "agent")
        if bad is not None:
            raise NonFiniteError(f"non-finite parameter {bad} at step {loop.state.step}")
        save_checkpoint(ckpt_path, payload)

    loop: OffPolicyLoop | OnPolicyLoop = (OnPolicyLoop if on_policy else OffPolicyLoop)(
        tc, agent, env, eval_env, buffer, logger, device, checkpoint, control
    )
    if state is not None:
        remove_stale_tmp(ckpt_path)
        _restore(state, agent, buffer, loop, env, eval_env, device)
        log.info("resuming %s on %s from step %d (%d transitions in the buffer, %d updates) "
                 "to %d -> %s", tc.algo.name, tc.env.id, start_step, len(buffer),
                 loop.state.updates, tc.total_steps, run_dir)
    else:
        if not on_policy and tc.total_steps <= tc.algo.learning_starts:
            log.warning("total_steps=%d <= algo.learning_starts=%d: the whole run is random "
                        "warm-up and no gradient step will be taken", tc.total_steps,
                        tc.algo.learning_starts)
        log.info("training %s on %s for %d steps -> %s", tc.algo.name, tc.env.id,
                 tc.total_steps, run_dir)

    status, error, forced = "failed", None, False
    try:
        # Route console log lines through tqdm so they do not tear the progress bar.
        with control.installed(), logging_redirect_tqdm():
            loop.run()
        status = "interrupted" if loop.stopped else "completed"
    except KeyboardInterrupt:
        status, forced = "interrupted", True  # mid-step: keep the last good checkpoint
    except RunFailedError as e:
        error = e
    finally:
        if status != "failed":  # completed or interrupted: after the final evaluation
            try:
                logger.hparams(container, {
                    "hparams/final_eval_return": loop.state.last_eval_mean,
                    "hparams/best_eval_return": loop.state.best_eval_mean,
                }, loop.state.step)
            except Exception as e:  # a TensorBoard record must never fail a finished run
                log.warning("could not write the TensorBoard hparams: %s", e)
        logger.close()
        s = loop.state
        try:
            if status == "completed" or (
                status == "interrupted" and not forced and loop.last_checkpoint_step != s.step
            ):
                loop.checkpoint()
        except RunFailedError as e:
            status, error = "failed", e
        loop.sync_wall_time()
        summary = _summary(tc, s, status, error)
        try:
            write_json_atomic(run_dir / "summary.json", summary)
        except OSError as e:
            log.error("could not write %s: %s", run_dir / "summary.json", e)
        env.close()
        eval_env.close()
    log.info("%s: final eval return %.1f ± %.1f (%d steps, %.0f s)", status,
             s.last_eval_mean, s.last_eval_std, s.step, s.wall_time)
    if error is not None:
        if isinstance(error, NonFiniteError):
            kept = (f"the last good checkpoint is {ckpt_path}" if ckpt_path.exists()
                    else "no checkpoint had been written yet")
            raise NonFiniteError(f"{error}; run stopped (status failed), {kept}") from None
        raise error
    if status == "interrupted":
        signum = control.stop_signal if loop.stopped and control.stop_signal else signal.SIGINT
        log.info("interrupted by %s; re-run the same command (or resume=%s) to continue",
                 signal.Signals(signum).name, run_dir)
        sys.exit(128 + signum)
    return summary


def checkpoint_payload(
    tc: TrainConfig,
    config: dict[str, Any],
    agent: Agent,
    buffer: ReplayBuffer,
    loop_state: dict[str, Any],
    env: gym.Env,
    eval_env: gym.Env,
) -> dict[str, Any]:
    """Everything a resume needs, as plain containers of tensors and numbers."""
    return {
        "algo": tc.algo.name,
        "env_id": tc.env.id,
        "config": config,
        "agent": agent.state_dict(),
        # A rollout is spent at every update: only replay buffers are worth saving.
        "buffer": buffer.state_dict()
        if tc.checkpoint.buffer and isinstance(buffer, ReplayBuffer | FrameStackReplayBuffer)
        else None,
        "loop": loop_state,
        "rng": global_rng_state(),
        "env": {"train": env_state(env), "eval": env_state(eval_env)},
    }


def _restore(
    state: dict[str, Any],
    agent: Agent,
    buffer: ReplayBuffer,
    loop: OffPolicyLoop | OnPolicyLoop,
    env: Any,
    eval_env: gym.Env,
    device: torch.device,
) -> None:
    """Put everything a checkpoint carries back in place, RNGs last."""
    agent.load_state_dict(state["agent"])
    if state["buffer"] is not None:
        buffer.load_state_dict(state["buffer"])
    elif isinstance(buffer, ReplayBuffer | FrameStackReplayBuffer):
        log.warning("the checkpoint holds no replay buffer (checkpoint.buffer=false): the "
                    "buffer restarts empty and learning waits for %d new transitions",
                    loop.cfg.algo.batch_size)
    loop.load_state_dict(state["loop"])
    load_env_state(env, state["env"]["train"])
    load_env_state(eval_env, state["env"]["eval"])
    set_global_rng_state(state["rng"])


def _summary(
    tc: TrainConfig, s: LoopState, status: str, error: Exception | None
) -> dict[str, Any]:
    summary: dict[str, Any] = {
        "algo": tc.algo.name,
        "env": tc.env.id,
        "seed": tc.seed,
        "total_steps": tc.total_steps,
        "steps_done": s.step,
        # null (not NaN) when no evaluation happened, so the file stays strict JSON.
        "final_eval_return_mean": _finite(s.last_eval_mean),
        "final_eval_return_std": _finite(s.last_eval_std),
        "best_eval_return_mean": _finite(s.best_eval_mean),
        "wall_time_s": round(s.wall_time, 2),
        "sps": round(s.step / s.wall_time, 2) if s.wall_time > 0 else None,
        "status": status,
    }
    if tc.eval.stop_return is not None:  # did the run end early, at the target return?
        summary["target_reached"] = s.target_reached
    if error is not None:
        summary["error"] = str(error)
    return summary


def _read_summary(run_dir: Path, state: dict[str, Any]) -> dict[str, Any]:
    """The summary of a run that is already complete (rebuilt from its checkpoint if lost)."""
    path = run_dir / "summary.json"
    if path.is_file():
        with open(path) as f:
            data: dict[str, Any] = json.load(f)
        if data.get("status") == "completed":
            return data
    # Only a completed run writes a checkpoint at its last step, so the run is complete;
    # its summary.json was lost (e.g. the disk filled up after the final checkpoint).
    tc = load_train_config(state["config"])
    summary = _summary(tc, LoopState(**state["loop"]["counters"]), "completed", None)
    write_json_atomic(path, summary)
    return summary


def save_hydra_files(cfg: DictConfig, run_dir: Path) -> None:
    """Write Hydra's ``.hydra/`` record (config, hydra config, overrides) into the run dir.

    Hydra's own writing is switched off (``hydra.output_subdir: null``) because it happens
    before the task starts and would overwrite the record of a run we then refuse to touch.
    """
    if not HydraConfig.initialized():
        return  # called from Python rather than through the CLI
    hydra_cfg = HydraConfig.get()
    out = run_dir / ".hydra"
    out.mkdir(parents=True, exist_ok=True)
    OmegaConf.save(cfg, out / "config.yaml")
    OmegaConf.save(OmegaConf.create({"hydra": hydra_cfg}), out / "hydra.yaml")
    OmegaConf.save(OmegaConf.create(list(hydra_cfg.overrides.task)), out / "overrides.yaml")


def _remove_if_empty(run_dir: Path) -> None:
    """A run refused before it started leaves no directory behind (only Hydra's own files)."""
    names = {p.name for p in run_dir.iterdir()} if run_dir.is_dir() else set()
    if not names <= {"train.log"}:
        return
    shutil.rmtree(run_dir, ignore_errors=True)
    # Hydra also made the parents (runs/<Env>/<algo>/); drop those left empty, up to the cwd.
    cwd = Path.cwd().resolve()
    for parent in run_dir.resolve().parents:
        if parent == cwd or cwd not in parent.parents:
            break
        try:
            parent.rmdir()
        except OSError:
            break


def _move_log_file(run_dir: Path) -> None:
    """With ``resume=<run dir>`` Hydra has opened ``train.log`` in a new dir of its own; log
    into the resumed run's ``train.log`` instead, appending."""
    root = logging.getLogger()
    for handler in list(root.handlers):
        if isinstance(handler, logging.FileHandler):
            moved = logging.FileHandler(run_dir / "train.log", mode="a")
            moved.setFormatter(handler.formatter)
            moved.setLevel(handler.level)
            root.removeHandler(handler)
            handler.close()
            root.addHandler(moved)


@hydra.main(version_base=None, config_path="pkg://drlzoo.configs", config_name="config")
def _app(cfg: DictConfig) -> float:
    hydra_cfg = HydraConfig.get()
    hydra_dir = Path(hydra_cfg.runtime.output_dir)
    run_dir, explicit = hydra_dir, None
    try:
        if cfg.get("resume") is not None:
            if hydra_cfg.mode == RunMode.MULTIRUN:
                raise ConfigError(
                    "resume=<run dir> resumes one run; to resume a sweep, re-run the sweep "
                    "command with the same hydra.sweep.dir"
                )
            run_dir, explicit = Path(cfg.resume), override_keys(hydra_cfg.overrides.task)
            if run_dir.is_dir() and run_dir.resolve() != hydra_dir.resolve():
                _move_log_file(run_dir)
                _remove_if_empty(hydra_dir)
        if hydra_cfg.mode == RunMode.MULTIRUN and cfg.threads == "auto":
            # Parallel jobs (joblib, Ray, several per SLURM node) would each start one torch
            # thread per core and fight over them: one each, unless threads= says otherwise.
            torch.set_num_threads(1)
        summary = train(cfg, run_dir, explicit)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        if e.exit_code == 2:
            _remove_if_empty(hydra_dir)
        sys.exit(e.exit_code)
    final = summary["final_eval_return_mean"]
    return float("nan") if final is None else float(final)


def main() -> None:
    """Console-script entry point (``drlzoo-train``)."""
    _app()


if __name__ == "__main__":
    main()
