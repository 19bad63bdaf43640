"""Shared test helpers: compose the real Hydra config exactly as the CLI does."""

from __future__ import annotations

import os

import pytest
import torch
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

os.environ.setdefault("MUJOCO_GL", "egl")

from drlzoo.config import TrainConfig, register_configs
from drlzoo.train import to_train_config

register_configs()


def compose_config(*overrides: str) -> DictConfig:
    """The composed config of ``python -m drlzoo.train <overrides>``."""
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="drlzoo.configs", version_base=None):
        return compose(config_name="config", overrides=list(overrides))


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
