"""benchmarks/td3_defaults.py: the two learners differ in exactly the values the TD3 author
changed after the paper, on every env, whatever tuned file the env has.

tuned/td3_Hopper.yaml sets its own batch, learning rate and random-step count; if it leaked
into one side, the comparison would be of settings nobody chose."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
from benchmarks import td3_defaults  # noqa: E402

from tests.conftest import compose_config  # noqa: E402

CHANGED = {"hidden_sizes", "batch_size", "actor_lr", "critic_lr"}


@pytest.mark.parametrize("env", list(td3_defaults.ENVS))
def test_the_learners_differ_only_in_the_changed_values(env: str) -> None:
    algo = {lr: compose_config(*ov, f"env={env}", "total_steps=50000").algo
            for lr, ov in td3_defaults.LEARNERS.items()}
    paper, current = algo["td3_paper"], algo["td3_current"]
    differ = {k for k in paper if paper[k] != current[k]}
    assert differ == CHANGED
    assert (list(paper.hidden_sizes), paper.batch_size, paper.actor_lr, paper.critic_lr) == (
        [400, 300], 100, 1e-3, 1e-3)
    assert (list(current.hidden_sizes), current.batch_size, current.actor_lr) == (
        [256, 256], 256, 3e-4)
    # Not the tuned file's 10,000 on Hopper: the shared value stated on the command line.
    assert paper.learning_starts == current.learning_starts == 1000


def test_the_report_counts_the_seeds_that_reached_the_stated_return(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(td3_defaults, "RESULTS", tmp_path)
    out = tmp_path / td3_defaults.NAME
    out.mkdir()
    curves = {0: [[2500, 400.0], [5000, 1000.0], [50000, 1000.0]],
              1: [[2500, 300.0], [50000, 900.0]]}
    for seed, curve in curves.items():
        record = {"summary": {"seed": seed, "final_eval_return_mean": curve[-1][1],
                              "wall_time_s": 600.0},
                  "eval_curve": curve, "machine": "m", "parallel_runs": 2, "commit": "c"}
        (out / f"InvertedPendulum_td3_paper_seed{seed}.json").write_text(json.dumps(record))
    text = td3_defaults.write_report([]).read_text()
    row = next(line for line in text.splitlines() if line.startswith("| td3_paper | 2"))
    assert "950.0 ± 70.7" in row and "1/2 (0: 5000, 1: never)" in row
    assert "| td3_current | 0 |" in text
    assert (tmp_path / f"{td3_defaults.NAME}_InvertedPendulum.png").is_file()
    assert not (tmp_path / f"{td3_defaults.NAME}_Hopper.png").exists()
