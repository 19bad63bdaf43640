"""``python -m drlzoo.train algo=<name> env=<Name> seed=<int> total_steps=<int> ...``

The command line only: Hydra composes ``configs/config.yaml`` (algo, env, the optional
``tuned/<algo>_<Env>`` file of the env actually run) over the schemas of
``drlzoo.registry``, and ``runs.lifecycle.train`` does the run. The task function returns
the final evaluation return, so an Optuna sweep can maximise it. Errors the user can fix
are one ``drlzoo: error:`` line, exit status 2 (1 for a run that started and failed).

From Python, ``drlzoo.train(["algo=dqn", "env=CartPole"])`` (this module is callable:
``run``) does what the same command line does and returns the run's summary.
"""

from __future__ import annotations

import logging
import sys
import types
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from drlzoo.cli import pre_check
from drlzoo.errors import DrlzooError
from drlzoo.registry import register_configs
from drlzoo.runs.job import job, retuned_overrides, run
from drlzoo.runs.rundir import remove_if_empty

__all__ = ["main", "retuned_overrides", "run"]

register_configs()


@hydra.main(version_base=None, config_path="pkg://drlzoo.configs", config_name="config")
def _app(cfg: DictConfig) -> float:
    hydra_cfg = HydraConfig.get()
    try:
        summary = job(cfg, hydra_cfg, logging.getLogger())
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        if e.exit_code == 2:
            remove_if_empty(Path(hydra_cfg.runtime.output_dir))
        sys.exit(e.exit_code)
    final = summary["final_eval_return_mean"]
    return float("nan") if final is None else float(final)


def main() -> None:
    """Console-script entry point (``drlzoo-train``): ``--help`` and bad overrides are
    answered here (``cli.pre_check``: one line, exit 2), everything else goes to Hydra."""
    pre_check(sys.argv[1:])
    _app()


class _CallableModule(types.ModuleType):
    """``drlzoo.train(overrides)`` calls ``run``: the package's ``train`` attribute is this
    module (``python -m drlzoo.train`` and ``from drlzoo.train import main`` still work)."""

    def __call__(self, overrides: Sequence[str] = ()) -> dict[str, Any]:
        return run(overrides)


sys.modules[__name__].__class__ = _CallableModule

if __name__ == "__main__":
    main()
