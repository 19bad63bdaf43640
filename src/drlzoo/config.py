"""Structured (dataclass) configs for the trainer, and the checks types cannot express.

Hydra composes ``configs/config.yaml`` over the schemas that ``drlzoo.registry`` stores in
its ConfigStore, so an unknown key or a value of the wrong type fails at composition time
with a message that names the key. Each algorithm's own config dataclass lives at the top of
its agent file and extends ``AlgoConfig``; its ``check()`` refuses bad values (a zero
``policy_delay``, a ``tau`` outside (0, 1], ...) before training starts, naming the key.
This module imports no algorithm: the registry imports this one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from typing import Any

from omegaconf import MISSING

from drlzoo.errors import ConfigError

# ``precision=``: what the updates compute in (drlzoo/ops/precision.py).
PRECISIONS = ("fp32", "bf16")


@dataclass
class EnvConfig:
    """Which environment to build and how (``env.id=<any Gymnasium id>`` works on top of any)."""

    id: str = MISSING
    # Modules imported before gymnasium.make, so user packages can register their own envs.
    imports: list[str] = field(default_factory=list)
    # Overrides the registered TimeLimit; null keeps the env's own.
    max_episode_steps: int | None = None
    # Extra keyword arguments for gymnasium.make (e.g. {ctrl_cost_weight: 0.1}).
    kwargs: dict[str, Any] = field(default_factory=dict)
    # Partial observability (envs/partial.py): observation indices to drop, the probability
    # of a blanked observation per step, and how many observations to stack (None: the
    # env's own, 4 frames for Atari, none for vector observations).
    mask_obs: list[int] = field(default_factory=list)
    flicker: float = 0.0
    frame_stack: int | None = None


@dataclass
class EvalConfig:
    every: int = 5000  # env steps between deterministic evaluations (TD3 paper: 5000)
    episodes: int = 10  # episodes per evaluation (TD3 paper: 10)
    # End training at the first evaluation whose mean return reaches this (as SB3's
    # StopTrainingOnRewardThreshold); that evaluation is then the final one. None: never.
    stop_return: float | None = None
    # Probability of a uniformly random action in evaluation episodes (Nature DQN's Atari
    # protocol: 0.05); 0 = the deterministic policy.
    epsilon: float = 0.0
    # Evaluation episodes end after this many agent steps (truncated); None: the env's own
    # limit. Training episodes are unaffected (env.max_episode_steps caps both).
    max_episode_steps: int | None = None


@dataclass
class CheckpointConfig:
    every: int = 100_000  # env steps between checkpoints; 0 = only at the end
    buffer: bool = True  # include the replay buffer, so a resume loses no experience


@dataclass
class LogConfig:
    every: int = 1000  # env steps between loss/perf scalars (metrics are reduced in between)
    progress: bool = True  # console progress bar
    # Experiment tracking (runs/tracking.py, the [tracking] extra). W&B: the config and the
    # TensorBoard scalars; the group defaults to the sweep dir's name in a multirun.
    wandb: bool = False
    wandb_project: str = "drlzoo"
    wandb_entity: str | None = None  # None: the W&B account's default entity
    wandb_group: str | None = None
    wandb_tags: list[str] = field(default_factory=list)
    # MLflow: params, metrics, summary.json and checkpoints/best.pt. mlflow_uri None:
    # $MLFLOW_TRACKING_URI, else MLflow's own default (MLflow 3: sqlite:///mlflow.db).
    mlflow: bool = False
    mlflow_uri: str | None = None
    mlflow_experiment: str = "drlzoo"


def require_positive(prefix: str, **values: float) -> None:
    """Each of ``values`` must be > 0 (counts, sizes, learning rates)."""
    for key, v in values.items():
        if not v > 0:
            raise ConfigError(f"{prefix}.{key} must be > 0, got {v}")


def require_nonnegative(prefix: str, **values: float) -> None:
    for key, v in values.items():
        if not v >= 0:
            raise ConfigError(f"{prefix}.{key} must be >= 0, got {v}")


def require_probability(prefix: str, **values: float) -> None:
    """Each of ``values`` must lie in [0, 1] (probabilities, exponents, fractions)."""
    for key, v in values.items():
        if not 0.0 <= v <= 1.0:
            raise ConfigError(f"{prefix}.{key} must be in [0, 1], got {v}")


def require_unit_interval(prefix: str, **values: float) -> None:
    """Each of ``values`` must lie in (0, 1] (a target-update fraction ``tau``)."""
    for key, v in values.items():
        if not 0.0 < v <= 1.0:
            raise ConfigError(f"{prefix}.{key} must be in (0, 1], got {v}")


@dataclass
class AlgoConfig:
    """Keys common to every algorithm; each agent's config dataclass extends it."""

    name: str = MISSING

    def check(self) -> None:
        """Refuse values the algorithm cannot run with (``ConfigError`` naming the key).
        Each config class extends this with its own keys, calling ``super().check()``."""


@dataclass
class TrainConfig:
    """Top-level keys of ``python -m drlzoo.train`` (docs/architecture.md, "Contracts")."""

    algo: Any = MISSING
    env: EnvConfig = MISSING
    seed: int = 0
    total_steps: int = 1_000_000
    device: str = "auto"  # auto | cpu | cuda | cuda:<n>
    threads: Any = "auto"  # torch intra-op threads: auto (torch's default) or a positive int
    precision: str = "fp32"  # fp32 | bf16: the updates under bf16 autocast (ops/precision.py)
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    log: LogConfig = field(default_factory=LogConfig)
    resume: str | None = None  # a run dir to continue (also: re-run the same command into it)


def eval_env_config(cfg: TrainConfig) -> EnvConfig:
    """The env config of evaluation episodes: ``cfg.env`` with ``eval.max_episode_steps``."""
    if cfg.eval.max_episode_steps is None:
        return cfg.env
    return replace(cfg.env, max_episode_steps=cfg.eval.max_episode_steps)


def env_short_name(env_id: str) -> str:
    """``HalfCheetah-v5`` -> ``HalfCheetah``, ``ALE/Pong-v5`` -> ``Pong``: the run-dir level."""
    name = env_id.rsplit("/", 1)[-1]
    return re.sub(r"-v\d+$", "", name)


def sweep_variant(override_dirname: str) -> str:
    """The run-dir level of a multirun job's own settings: ``algo.lr=0.001,algo.tau=0.01/``
    (Hydra's ``override_dirname``, algo/env/seed and runtime keys excluded, see
    configs/config.yaml), or nothing when the job differs from the defaults only in those."""
    return f"{override_dirname}/" if override_dirname else ""


def _check_tracking(cfg: LogConfig) -> None:
    """Names W&B and MLflow would refuse only once the run has started."""
    if cfg.wandb:
        if not re.fullmatch(r"[^/\\#?%:]{1,128}", cfg.wandb_project):
            raise ConfigError("log.wandb_project must be 1 to 128 characters without "
                              f"/ \\ # ? % :, got {cfg.wandb_project!r}")
        for tag in cfg.wandb_tags:
            if not 1 <= len(str(tag)) <= 64:
                raise ConfigError(f"log.wandb_tags: {tag!r}: a W&B tag has 1 to 64 characters")
    if cfg.mlflow and not cfg.mlflow_experiment.strip():
        raise ConfigError("log.mlflow_experiment must be a non-empty experiment name")


def validate(cfg: TrainConfig) -> None:
    """Checks that types alone cannot express; raises ConfigError naming the key."""
    if cfg.total_steps <= 0:
        raise ConfigError(f"total_steps must be a positive integer, got {cfg.total_steps}")
    if cfg.eval.every < 0:
        raise ConfigError(f"eval.every must be >= 0 (0 = only at the end), got {cfg.eval.every}")
    if cfg.eval.episodes <= 0:
        raise ConfigError(f"eval.episodes must be a positive integer, got {cfg.eval.episodes}")
    if cfg.checkpoint.every < 0:
        raise ConfigError(f"checkpoint.every must be >= 0, got {cfg.checkpoint.every}")
    if cfg.log.every <= 0:
        raise ConfigError(f"log.every must be a positive integer, got {cfg.log.every}")
    _check_tracking(cfg.log)
    require_probability("eval", epsilon=cfg.eval.epsilon)
    require_probability("env", flicker=cfg.env.flicker)
    if cfg.env.frame_stack is not None:
        require_positive("env", frame_stack=cfg.env.frame_stack)
    if cfg.eval.max_episode_steps is not None:
        require_positive("eval", max_episode_steps=cfg.eval.max_episode_steps)
    if cfg.env.max_episode_steps is not None:
        require_positive("env", max_episode_steps=cfg.env.max_episode_steps)
    for name in cfg.env.imports:
        if not re.fullmatch(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*", str(name)):
            raise ConfigError(f"env.imports: {name!r} is not a module name (e.g. my_pkg.envs)")
    cfg.algo.check()
    threads = cfg.threads
    if threads != "auto" and not (isinstance(threads, int) and threads > 0):
        raise ConfigError(f"threads must be 'auto' or a positive integer, got {threads!r}")
    if cfg.precision not in PRECISIONS:
        raise ConfigError(f"precision must be one of {', '.join(PRECISIONS)}; "
                          f"got {cfg.precision!r}")
    if not re.fullmatch(r"auto|cpu|cuda(:\d+)?|mps", str(cfg.device)):
        raise ConfigError(
            f"device must be one of auto, cpu, cuda, cuda:<n>, mps; got {cfg.device!r}"
        )
