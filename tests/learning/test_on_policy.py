"""A2C, TRPO and PPO on CartPole-v1 and InvertedPendulum-v5 within 200,000 env steps, each
with its shipped settings (tuned/ files included: PPO's are SB3 rl-zoo's; for PPO,
``total_steps=200000`` replaces the tuned total, so CartPole's linear schedules run over
200,000 steps, not rl-zoo's 100,000).

The bars are the issue's: a mean deterministic evaluation return >= 475 on CartPole-v1
(max 500) and >= 900 on InvertedPendulum-v5 (max 1000), reached within 200,000 env steps
(summed over the vector env's copies); SB3 rl-zoo's A2C, TRPO and PPO solve both (CartPole 500,
InvertedPendulum 1000). Evaluations: every 10,000 steps, 10 episodes; "reached" is the best
one, as in the DQN tests, and the run stops there (``eval.stop_return``). Exactly the command
a user types, e.g.
``python -m drlzoo.train algo=trpo env=InvertedPendulum total_steps=200000 eval.stop_return=900``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from drlzoo.runs.lifecycle import train
from tests.conftest import compose_config

BARS = {"CartPole": 475.0, "InvertedPendulum": 900.0}


@pytest.mark.learning
@pytest.mark.parametrize("env", ["CartPole", "InvertedPendulum"])
@pytest.mark.parametrize("algo", ["a2c", "trpo", "ppo"])
def test_on_policy_within_200k_steps(algo: str, env: str, tmp_path: Path) -> None:
    cfg = compose_config(f"algo={algo}", f"env={env}", "total_steps=200000", "seed=0",
                         "threads=1", "log.progress=false", "eval.every=10000",
                         f"eval.stop_return={BARS[env]}")
    summary = train(cfg, tmp_path)
    assert summary["status"] == "completed" and summary["steps_done"] <= 200_000
    assert summary["target_reached"], summary
    assert summary["best_eval_return_mean"] >= BARS[env], summary
