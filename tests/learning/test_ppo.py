"""PPO on CartPole-v1 and InvertedPendulum-v5 within 200,000 env steps, with the tuned
settings (configs/tuned/ppo_CartPole.yaml, ppo_InvertedPendulum.yaml: SB3 rl-zoo's).

The bars are those of the other on-policy learning tests (test_on_policy.py): a mean
deterministic evaluation return >= 475 on CartPole-v1 (max 500) and >= 900 on
InvertedPendulum-v5 (max 1000), reached within 200,000 env steps (summed over the vector
env's copies); SB3 rl-zoo's tuned PPO solves both (CartPole 500 at 1e5 steps,
InvertedPendulum 1000). Evaluations: every 10,000 steps, 10 episodes; "reached" is the best
one, and the run stops there (``eval.stop_return``). ``total_steps=200000`` replaces the
tuned files' own (so CartPole's linear schedules run over 200,000 steps, not rl-zoo's
100,000). Exactly the command a user types, e.g.
``python -m drlzoo.train algo=ppo env=InvertedPendulum total_steps=200000 eval.stop_return=900``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from drlzoo.runs.lifecycle import train
from tests.conftest import compose_config

BARS = {"CartPole": 475.0, "InvertedPendulum": 900.0}


@pytest.mark.learning
@pytest.mark.parametrize("env", ["CartPole", "InvertedPendulum"])
def test_ppo_within_200k_steps(env: str, tmp_path: Path) -> None:
    cfg = compose_config("algo=ppo", f"env={env}", "total_steps=200000", "seed=0",
                         "threads=1", "log.progress=false", "eval.every=10000",
                         f"eval.stop_return={BARS[env]}")
    summary = train(cfg, tmp_path)
    assert summary["status"] == "completed" and summary["steps_done"] <= 200_000
    assert summary["target_reached"], summary
    assert summary["best_eval_return_mean"] >= BARS[env], summary
