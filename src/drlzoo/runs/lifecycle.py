"""One run, start to end: validate the config, decide between a new run and a resume,
build env -> agent -> storage -> loop from the registry, run the loop, and leave behind a
checkpoint, ``summary.json`` and an exit status whatever happens. Each evaluation that
beats the best so far also writes the policy-only ``checkpoints/best.pt``.

Statuses (docs/architecture.md, "Contracts"): ``completed``; ``interrupted`` (a stop
signal, exit status 128 + the signal number, the run resumable; a second Ctrl-C stops at
once, keeping the last good checkpoint); ``failed`` (a NaN, a checkpoint that could not be
written: exit status 1, the last good checkpoint kept).
"""

from __future__ import annotations

import logging
import signal
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from tqdm.contrib.logging import logging_redirect_tqdm

from drlzoo.config import TrainConfig, eval_env_config, validate
from drlzoo.envs import make_env
from drlzoo.errors import ConfigError, DrlzooError, NonFiniteError, RunFailedError
from drlzoo.loops.common import LoopBase
from drlzoo.ops.precision import describe
from drlzoo.protocols import Agent
from drlzoo.registry import build_agent, load_train_config, spec_of
from drlzoo.runs.checkpoint import (
    best_path,
    best_payload,
    check_imports,
    checkpoint_path,
    checkpoint_payload,
    first_nonfinite,
    load_checkpoint,
    remove_stale_tmp,
    restore,
    save_checkpoint,
)
from drlzoo.runs.control import RunControl
from drlzoo.runs.logger import RunLogger
from drlzoo.runs.resume import resumed_config
from drlzoo.runs.rng import seed_everything
from drlzoo.runs.rundir import check_writable, has_events, save_hydra_files
from drlzoo.runs.summary import completed_summary, make_summary, write_summary
from drlzoo.runs.tracking import TrackedLogger, Tracking, check_installed

log = logging.getLogger("drlzoo")


def torch_threads(threads: int | str) -> int:
    """Torch intra-op threads for ``threads=<value>``: the integer given, or 1 for ``auto``.

    Why 1: measured by ``benchmarks/threads.py`` (``results/threads.md``) on 2 cores, a
    second thread gains 9-11% for one run (TD3 at 256-256, DQN at 64-64), while two runs at
    once with two threads each (a 2-job sweep, ``pytest -n 2``, two terminals) run 5-12x
    slower: OpenMP's waiting threads spin at every barrier, and each run's spinning thread
    takes the core the other run needs. A user with a large network and idle cores asks for
    more with ``threads=N``."""
    return 1 if threads == "auto" else int(threads)


def resolve_device(name: str, cpu_only: bool = False, algo: str = "") -> torch.device:
    """The torch device of ``device=<name>``. ``cpu_only``: the loop of ``algo`` runs on
    the CPU only (``LoopBase.cpu_only``): ``auto`` then means the CPU, CUDA is refused."""
    if cpu_only:
        if name not in ("auto", "cpu"):
            raise ConfigError(f"device={name}: algo={algo} runs on the CPU only (its "
                              "workers share CPU memory); use device=cpu or device=auto")
        return torch.device("cpu")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    device = torch.device(name)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device={name} requested but CUDA is not available; use device=cpu")
    return device


def to_train_config(cfg: DictConfig) -> TrainConfig:
    """Typed config (dataclass instances), validated; a bad value fails here, named."""
    try:
        tc = OmegaConf.to_object(cfg)
    except OmegaConfBaseException as e:
        raise ConfigError(str(e).splitlines()[0]) from None
    assert isinstance(tc, TrainConfig)
    validate(tc)
    return tc


def build(tc: TrainConfig, device: torch.device) -> tuple[Any, gym.Env, Agent, Any]:
    """Training env(s), evaluation env (its own seed), agent and storage for a config, as
    the algorithm's registry entry says. Seeds every RNG first, so the same config builds
    the same networks."""
    spec = spec_of(tc.algo.name)
    seed_everything(tc.seed)
    eval_env = make_env(eval_env_config(tc), tc.seed + 10_000, training=False)
    env = spec.loop.make_env(tc)
    obs_space, action_space = spec.loop.spaces(env)
    agent = build_agent(tc.algo, obs_space, action_space, device, tc.seed, tc.env.id)
    storage = spec.storage(tc.algo, obs_space, action_space, device, tc.seed)
    return env, eval_env, agent, storage


def _load_for_resume(
    cfg: DictConfig, run_dir: Path, explicit: set[str] | None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The checkpoint of ``run_dir`` and the config to continue it with (see runs.resume).
    Modules the checkpoint names in ``env.imports`` must be named by this command too."""
    ckpt_path = checkpoint_path(run_dir)
    if not run_dir.is_dir():
        raise ConfigError(f"resume={run_dir}: no such run dir")
    if not ckpt_path.is_file():
        raise DrlzooError(f"resume={run_dir}: no checkpoint at {ckpt_path}")
    state = load_checkpoint(ckpt_path)
    command = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(command, dict)
    # Keys a newer drlzoo added are absent from an older checkpoint's config: they take the
    # schema's defaults, so the run resumes unless the command sets them otherwise.
    saved = with_defaults(state["config"])
    given = command["env"]["imports"] if explicit is None or "env.imports" in explicit else None
    check_imports(ckpt_path, saved.get("env", {}).get("imports", []), given,
                  "add env.imports=[...] to the command")
    container = resumed_config(saved, command, run_dir, explicit)  # type: ignore[arg-type]
    return state, container


def with_defaults(config: dict[str, Any]) -> dict[str, Any]:
    """A stored resolved config with every key of today's schemas (defaults where absent)."""
    full = OmegaConf.to_container(OmegaConf.structured(load_train_config(config)))
    assert isinstance(full, dict)
    return full  # type: ignore[return-value]


def _nothing_to_do(tc: TrainConfig, state: dict[str, Any], run_dir: Path) -> bool:
    """Is the run in ``run_dir`` already as long as asked? (``total_steps`` may only grow;
    an on-policy run may have done a little more than its ``total_steps``: whole rollouts.)"""
    counters = state["loop"]["counters"]
    done, asked_before = int(counters["step"]), int(state["config"]["total_steps"])
    if tc.total_steps < min(done, asked_before):
        raise ConfigError(
            f"total_steps={tc.total_steps} is below the {done} steps the run in {run_dir} "
            "has done; on resume total_steps may only grow"
        )
    if done >= tc.total_steps:
        log.info("%s already holds %d of %d steps: nothing to do (raise total_steps to "
                 "extend it)", run_dir, done, tc.total_steps)
        return True
    if counters.get("target_reached", False):
        log.info("%s reached eval.stop_return=%s at step %d: nothing to do", run_dir,
                 tc.eval.stop_return, done)
        return True
    return False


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
        if _nothing_to_do(tc, state, run_dir):
            return completed_summary(run_dir, load_train_config(state["config"]),
                                     state["loop"]["counters"])
    else:
        container = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
    check_installed(tc.log)  # log.wandb / log.mlflow without the package: refused here
    check_writable(run_dir)
    torch.set_num_threads(torch_threads(tc.threads))
    device = resolve_device(tc.device, spec_of(tc.algo.name).loop.cpu_only, tc.algo.name)
    # Before the run dir is written: a cluster that cannot be joined is a refusal (LoopBase).
    with spec_of(tc.algo.name).loop.connect(tc):
        return _start(cfg, tc, container, state, run_dir, device)


def _start(cfg: DictConfig, tc: TrainConfig, container: dict[str, Any],
           state: dict[str, Any] | None, run_dir: Path, device: torch.device
           ) -> dict[str, Any]:
    """Build the run (``state``: the checkpoint it resumes from, if any), write its first
    files and run it."""
    ckpt_path = checkpoint_path(run_dir)
    env, eval_env, agent, storage = build(tc, device)
    # W&B and MLflow, if enabled: the last check (a tracker that cannot start is refused)
    # before the run writes anything.
    tracking = Tracking.start(tc, container, run_dir, resumed=state is not None)
    try:
        start_step = 0
        if state is None:
            save_hydra_files(cfg, run_dir)  # only now: every check above has passed
            # A run killed before its first checkpoint restarts from scratch; hide its points.
            purge_step = 0 if has_events(run_dir) else None
        else:
            start_step = int(state["loop"]["counters"]["step"])
            purge_step = start_step + 1  # points up to the checkpoint's step are kept
        logger = TrackedLogger(tracking, run_dir, tc.total_steps, initial_step=start_step,
                               progress=tc.log.progress, purge_step=purge_step)
        control = RunControl()

        def checkpoint() -> None:
            payload = checkpoint_payload(tc, container, agent, loop)
            bad = first_nonfinite(payload["agent"], "agent")
            if bad is not None:
                raise NonFiniteError(f"non-finite parameter {bad} at step {loop.state.step}")
            save_checkpoint(ckpt_path, payload)
            # The curves up to the checkpoint's step go to disk with it: a run killed later
            # (SIGKILL, the end of a session) resumes from here with no gap in its curves.
            logger.flush()

        def save_best() -> None:  # the policy only: it never changes the training state
            s = loop.state
            save_checkpoint(best_path(run_dir),
                            best_payload(tc, container, agent, s.step, s.best_eval_mean))

        loop: LoopBase = spec_of(tc.algo.name).loop(
            tc, agent, env, eval_env, storage, logger, device, checkpoint, control
        )
        loop.best_fn = save_best
        if state is not None:
            remove_stale_tmp(ckpt_path)
            remove_stale_tmp(best_path(run_dir))
            restore(state, agent, loop)
            log.info("resuming %s on %s from step %d (%s) to %d -> %s", tc.algo.name,
                     tc.env.id, start_step, loop.describe(), tc.total_steps, run_dir)
        else:
            log.info("training %s on %s for %d steps -> %s", tc.algo.name, tc.env.id,
                     tc.total_steps, run_dir)
        log.log(*describe(tc.precision, device))
        return _run(tc, container, loop, logger, control, tracking)
    finally:
        env.close()
        eval_env.close()
        tracking.finish(None, "failed")  # a no-op once _run has finished it with the summary


def _run(tc: TrainConfig, container: dict[str, Any], loop: LoopBase, logger: RunLogger,
         control: RunControl, tracking: Tracking) -> dict[str, Any]:
    """Run the loop and end the run whatever happens: hparams, the final checkpoint,
    summary.json, the tracked runs (W&B, MLflow), then the exit status (an exception or
    ``sys.exit``)."""
    run_dir, ckpt_path = logger.run_dir, checkpoint_path(logger.run_dir)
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
        summary = make_summary(tc, s, status, error)
        try:
            write_summary(run_dir, summary)
        except OSError as e:
            log.error("could not write %s: %s", run_dir / "summary.json", e)
        tracking.finish(summary, status)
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
