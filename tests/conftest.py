"""Shared test helpers: compose the real Hydra config exactly as the CLI does."""

from __future__ import annotations

import os

import pytest
import torch
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig, open_dict, read_write

os.environ.setdefault("MUJOCO_GL", "egl")

from drlzoo.config import TrainConfig
from drlzoo.registry import register_configs
from drlzoo.runs.lifecycle import to_train_config
from drlzoo.train import retuned_overrides

register_configs()


def compose_config(*overrides: str) -> DictConfig:
    """The composed config of ``python -m drlzoo.train <overrides>``, with the tuned file of
    the env actually run, as the CLI picks it (``train.retuned_overrides``)."""
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="drlzoo.configs", version_base=None):
        full = compose(config_name="config", overrides=list(overrides),
                       return_hydra_config=True)
        again = retuned_overrides(full, full.hydra.runtime.choices, overrides)
        if again is not None:
            return compose(config_name="config", overrides=again)
    # The group's own tuned file was right: the task's config is this one without the
    # ``hydra`` node, as ``hydra.main`` hands it to the task (one composition, not two:
    # half of what most tests that compose spend).
    with read_write(full), open_dict(full):
        del full["hydra"]
    return full


def train_config(*overrides: str) -> TrainConfig:
    return to_train_config(compose_config(*overrides))


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    # Tests run on 2 shared cores: one torch thread keeps timings and results stable.
    torch.set_num_threads(1)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The learning runs (minutes each) first: with ``-n 2`` they are then spread over both
    workers from the start, and the many short tests fill the gaps, instead of one long run
    left alone at the end."""
    items.sort(key=lambda item: item.get_closest_marker("learning") is None)
