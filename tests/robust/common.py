"""Helpers for the robustness tests: a small SAC run through the real CLI, and checkpoint
comparison."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from tests.forked import run_main

# SAC on Pendulum with small nets: seconds per run, but every moving part a resume must
# restore is there (warm-up, replay, three optimizers, alpha, every RNG, evaluation).
SMALL_SAC = [
    "algo=sac", "env=Pendulum", "total_steps=3000", "algo.learning_starts=500",
    "algo.hidden_sizes=[64,64]", "checkpoint.every=1000", "eval.every=250", "eval.episodes=2",
    "log.every=250", "threads=1", "log.progress=false",
]
TRAIN = [sys.executable, "-m", "drlzoo.train"]
EVALUATE = [sys.executable, "-m", "drlzoo.evaluate"]
FAULT = [sys.executable, "-m", "tests.robust.fault_runner"]
REPO = Path(__file__).resolve().parents[2]


def run(
    cmd: list[str], cwd: Path, timeout: float = 300, **kw: Any
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=timeout, **kw)


def cli(cmd: list[str], cwd: Path, timeout: float = 300,
        preexec_fn: Callable[[], None] | None = None) -> subprocess.CompletedProcess[str]:
    """``run`` for ``[python, "-m", "drlzoo.<tool>", *args]`` (``TRAIN``, ``EVALUATE``), in a
    fork of the test process (``tests/forked.py``): what the command prints and its exit
    status, without the seconds of a fresh interpreter's imports."""
    assert cmd[:2] == [sys.executable, "-m"], cmd
    return run_main(cmd[2], *cmd[3:], cwd=cwd, timeout=timeout, preexec_fn=preexec_fn)


def start(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            cwd=cwd, env=env)


def wait_for(proc: subprocess.Popen[str], seen: Callable[[str], bool], timeout: float = 240) -> str:
    """Read the process's output until a line satisfies ``seen``; returns that line."""
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout
    for line in proc.stdout:
        if seen(line):
            return line
        if time.monotonic() > deadline:
            break
    proc.kill()
    raise AssertionError("the awaited line never appeared")


def wait_for_file(path: Path, timeout: float = 240) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.01)


def load(run_dir: Path) -> dict[str, Any]:
    return torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)


def assert_same(a: Any, b: Any, where: str = "checkpoint") -> None:
    """Bitwise equality of two checkpoint trees (wall-clock time aside)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            if k != "wall_time":
                assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, torch.Tensor):
        assert isinstance(b, torch.Tensor) and torch.equal(a, b), where
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}.{i}")
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def scalars(run_dir: Path, tag: str) -> list[tuple[int, float]]:
    """(step, value) of a tag as TensorBoard shows it (orphaned points purged)."""
    acc = EventAccumulator(str(run_dir))
    acc.Reload()
    return [(e.step, e.value) for e in acc.Scalars(tag)]
