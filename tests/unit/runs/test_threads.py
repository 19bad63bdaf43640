"""``threads=``: ``auto`` is one torch thread (``runs.lifecycle.torch_threads``, measured in
``benchmarks/results/threads.md``), an integer is taken as given."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

import drlzoo
from drlzoo.runs.lifecycle import torch_threads

TINY = ["algo=dqn", "env=CartPole", "total_steps=60", "algo.learning_starts=20",
        "algo.buffer_size=100", "eval.every=0", "eval.episodes=1", "checkpoint.every=0",
        "log.progress=false"]


def test_torch_threads() -> None:
    assert torch_threads("auto") == 1
    assert torch_threads(3) == 3


@pytest.mark.parametrize(("setting", "expected"), [("auto", 1), ("2", 2)])
def test_a_run_sets_its_threads(tmp_path: Path, setting: str, expected: int) -> None:
    # Start from the other count, so the assertion can only pass if the run set it.
    torch.set_num_threads(3 - expected)
    try:
        drlzoo.train([*TINY, f"threads={setting}", f"hydra.run.dir={tmp_path / 'run'}"])
        assert torch.get_num_threads() == expected
    finally:
        torch.set_num_threads(1)
