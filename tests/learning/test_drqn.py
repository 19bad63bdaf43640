"""DRQN on CartPoleNoVel (CartPole-v1 seeing cart position and pole angle only).

The bar is the issue's: a mean deterministic evaluation return >= 400 within 300,000 env
steps, seed 0, with the command a user would type and DRQN's tuned values
(configs/tuned/drqn_CartPoleNoVel.yaml). Memory is what this needs: memory-less policies
plateau near 150-160 on this task (POPGym's stateless CartPole, 15M PPO steps), and
memory-less DQN with the same observations stays far below the bar
(benchmarks/results/cartpolenovel_300k.md, which also holds the other seeds). The run
stops at the evaluation that reaches the bar (``eval.stop_return``).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from drlzoo.runs.lifecycle import train
from tests.conftest import compose_config

THRESHOLD = 400.0


@pytest.mark.learning
def test_drqn_cartpole_novel_within_300k_steps(tmp_path: Path) -> None:
    cfg = compose_config("algo=drqn", "env=CartPoleNoVel", "total_steps=300000", "seed=0",
                         "threads=1", "log.progress=false", "checkpoint.buffer=false",
                         f"eval.stop_return={THRESHOLD}")
    summary = train(cfg, tmp_path)
    assert summary["status"] == "completed" and summary["steps_done"] <= 300_000
    assert summary["target_reached"], summary
    assert summary["best_eval_return_mean"] >= THRESHOLD, summary
