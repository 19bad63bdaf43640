"""On-policy runs through the CLI (in a fork of the test process, ``tests/forked.py``): an
AsyncVectorEnv run, and evaluate on a normalised run."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from tests.forked import run_main


def test_async_a2c_with_normalisation_runs_and_evaluates(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    proc = run_main("drlzoo.train", "algo=a2c", "env=Pendulum", "total_steps=4000",
                    "algo.vector=async", "algo.num_envs=4", "algo.normalize_obs=true",
                    "algo.normalize_reward=true", "eval.every=2000", "eval.episodes=2",
                    "checkpoint.every=2000", "threads=1", "log.progress=false",
                    f"hydra.run.dir={run_dir}", timeout=300)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 4000
    state = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)
    assert state["buffer"] is None  # a rollout is not worth saving
    assert state["agent"]["obs_norm"]["rms.count"] > 4000  # 4 envs x 1000 steps, plus prior
    out = run_main("drlzoo.evaluate", f"run={run_dir}", "episodes=2", timeout=300)
    assert out.returncode == 0 and "over 2 deterministic episodes" in out.stdout, out.stderr
