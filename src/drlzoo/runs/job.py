"""One Hydra job of the trainer, for the command line (``drlzoo.train``'s ``hydra.main``
app) and for Python (``run``, which ``drlzoo.train(overrides)`` calls): the tuned file of
the env actually run (``retuned_overrides``), ``resume=``, then ``runs.lifecycle.train``.
``run`` composes as ``hydra.main`` does for one job and turns Hydra's errors into one-line
``ConfigError``s."""

from __future__ import annotations

import copy
import importlib.resources
import logging
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import hydra
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import OmegaConfBaseException

from drlzoo.cli import check_run_dir, composition_error
from drlzoo.config import env_short_name
from drlzoo.errors import ConfigError, DrlzooError
from drlzoo.registry import register_configs
from drlzoo.runs.lifecycle import train
from drlzoo.runs.resume import override_keys
from drlzoo.runs.rundir import move_log_file, remove_if_empty

log = logging.getLogger("drlzoo")


def _config_file(group: str, name: str) -> Any:
    return importlib.resources.files("drlzoo.configs") / group / f"{name}.yaml"


def group_env_id(env_choice: str) -> str | None:
    """The ``env.id`` that the env group file ``configs/env/<choice>.yaml`` sets."""
    path = _config_file("env", env_choice)
    if not path.is_file():
        return None
    node = OmegaConf.load(str(path))
    found = OmegaConf.select(node, "env.id") or OmegaConf.select(node, "id")
    return None if found is None else str(found)


def retuned_overrides(
    cfg: DictConfig, choices: Mapping[str, Any], overrides: Sequence[str]
) -> list[str] | None:
    """The overrides to compose again with when Hydra picked the wrong tuned file, else None.

    Hydra picks ``tuned/<algo>_<env>`` by the env *group* (``${env}`` in the defaults
    list). When ``env.id`` names another env than the group's own, the tuned file of that
    env (``<algo>_<short name of env.id>``) or none is chosen here and the config composed
    again, so e.g. ``algo=a2c env.id=CartPole-v1`` gets A2C's own defaults, not the
    default env group's HalfCheetah settings.
    """
    env_id = str(cfg.env.id)
    if env_id == group_env_id(str(choices.get("env"))):
        return None  # the group's own env: its tuned file is the right one
    name = f"{choices.get('algo')}_{env_short_name(env_id)}"
    applied, wanted = choices.get("tuned"), name if _config_file("tuned", name).is_file() else None
    if applied == wanted:
        return None
    log.info("env.id=%s: %s instead of the env group's %s", env_id,
             f"tuned/{wanted}.yaml" if wanted else "no tuned file", f"tuned/{applied}.yaml")
    kept = [o for o in overrides if o.lstrip("~+").split("=")[0] != "tuned"]
    return [*kept, f"tuned={wanted}" if wanted else "~tuned"]


def job(cfg: DictConfig, hydra_cfg: Any, logger: logging.Logger) -> dict[str, Any]:
    """One job, from the command line or from ``run`` (Python): the tuned file of the env actually
    run, ``resume=``, then the run; returns its summary.
    ``logger``: the one whose file handler writes ``train.log`` (moved with ``resume=``)."""
    hydra_dir = Path(hydra_cfg.runtime.output_dir)
    run_dir, explicit = hydra_dir, None
    again = retuned_overrides(cfg, hydra_cfg.runtime.choices, hydra_cfg.overrides.task)
    if again is not None:
        cfg = hydra.compose(config_name="config", overrides=again)
    if cfg.get("resume") is not None:
        if hydra_cfg.mode == RunMode.MULTIRUN:
            raise ConfigError(
                "resume=<run dir> resumes one run; to resume a sweep, re-run the sweep "
                "command with the same hydra.sweep.dir"
            )
        run_dir, explicit = Path(cfg.resume), override_keys(hydra_cfg.overrides.task)
        if run_dir.is_dir() and run_dir.resolve() != hydra_dir.resolve():
            move_log_file(run_dir, logger)
            remove_if_empty(hydra_dir)
    return train(cfg, run_dir, explicit)


LOG_FORMAT = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s"  # Hydra's job log lines


@contextmanager
def _hydra_job(overrides: list[str]) -> Iterator[tuple[DictConfig, Any]]:
    """Compose as ``hydra.main`` does for one job, and set ``HydraConfig`` as while its task
    runs (the run dir, ``.hydra/`` and ``resume=`` read it); everything is restored after.
    Yields the task's config and the Hydra config."""
    hydra_config = HydraConfig.instance()
    saved = hydra_config.cfg
    saved_global = GlobalHydra.instance().hydra
    GlobalHydra.instance().clear()
    try:
        with hydra.initialize_config_module("drlzoo.configs", job_name="train",
                                            version_base=None):
            try:
                full = hydra.compose(config_name="config", overrides=overrides,
                                     return_hydra_config=True)
            except (HydraException, OmegaConfBaseException) as e:
                raise composition_error(e, overrides) from None
            hydra_config.set_config(full)  # resolves hydra.run.dir's interpolations
            with read_write(full.hydra), open_dict(full.hydra):
                full.hydra.runtime.output_dir = str(Path(str(full.hydra.run.dir)).absolute())
                full.hydra.mode = RunMode.RUN
            hydra_config.set_config(full)
            cfg = copy.deepcopy(full)
            with read_write(cfg), open_dict(cfg):
                del cfg["hydra"]
            yield cfg, HydraConfig.get()
    finally:
        hydra_config.cfg = saved
        if saved_global is not None:
            GlobalHydra.instance().clear()
            GlobalHydra.instance().initialize(saved_global)


def run(overrides: Sequence[str] = ()) -> dict[str, Any]:
    """Train as ``python -m drlzoo.train <overrides>`` does and return the summary (the
    contents of ``summary.json``). The same composition (tuned files included), run dir
    (``hydra.run.dir=...`` chooses it), ``.hydra/`` record, ``train.log``, resume and
    checkpoints. One run: a sweep (``-m``) is the command line's. A refused config raises
    ``ConfigError``, a failed run ``RunFailedError`` (both ``DrlzooError``); a stop signal
    ends the run as on the command line (``SystemExit`` with 128 + the signal number).

    Log lines go to ``train.log``; the console gets what the caller's logging config
    routes from the ``drlzoo`` logger (and the progress bar, ``log.progress``)."""
    overrides = list(overrides)
    multirun = [o for o in overrides if o in ("-m", "--multirun")]
    if multirun:
        raise ConfigError(f"drlzoo.train runs one run; {multirun[0]} (a sweep) is the command "
                          "line's: python -m drlzoo.train -m ...")
    register_configs()
    with _hydra_job(overrides) as (cfg, hydra_cfg):
        run_dir = Path(hydra_cfg.runtime.output_dir)
        check_run_dir(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(run_dir / f"{hydra_cfg.job.name}.log")
        handler.setFormatter(logging.Formatter(LOG_FORMAT))
        level, before = log.level, list(log.handlers)
        log.addHandler(handler)
        log.setLevel(logging.INFO)

        def close_log() -> None:  # ours, or the one resume= moved into the resumed run
            for h in [h for h in log.handlers if h not in before]:
                log.removeHandler(h)
                h.close()
            log.setLevel(level)

        try:
            return job(cfg, hydra_cfg, log)
        except DrlzooError as e:
            if e.exit_code == 2:
                close_log()
                remove_if_empty(run_dir)
            raise
        finally:
            close_log()
