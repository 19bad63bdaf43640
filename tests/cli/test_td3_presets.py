"""algo=td3 ships the TD3 author's current network, batch and learning rate, algo=td3_paper
the paper's (configs/algo/td3.yaml gives the comparison that chose them); HalfCheetah and
Ant keep the paper's values under both names, as the README's results were run with them."""

from __future__ import annotations

from typing import Any

import pytest

from tests.conftest import compose_config

CHANGED = {"name", "hidden_sizes", "batch_size", "actor_lr", "critic_lr"}
PAPER = ([400, 300], 100, 1e-3, 1e-3)
CURRENT = ([256, 256], 256, 3e-4, 3e-4)


def values(algo: Any) -> tuple[list[int], int, float, float]:
    """The four values the two names differ in, from a composed ``algo`` node."""
    return (list(algo.hidden_sizes), algo.batch_size, algo.actor_lr, algo.critic_lr)


@pytest.mark.parametrize("env", ["InvertedPendulum", "Reacher"])
def test_td3_is_the_current_values_and_td3_paper_the_papers(env: str) -> None:
    td3 = compose_config("algo=td3", f"env={env}").algo
    paper = compose_config("algo=td3_paper", f"env={env}").algo
    assert values(td3) == CURRENT and values(paper) == PAPER
    assert {k for k in td3 if td3[k] != paper[k]} == CHANGED
    assert td3.learning_starts == paper.learning_starts == 1000


@pytest.mark.parametrize("env", ["HalfCheetah", "Ant"])
def test_halfcheetah_and_ant_keep_the_papers_protocol_under_both_names(env: str) -> None:
    td3 = compose_config("algo=td3", f"env={env}").algo
    paper = compose_config("algo=td3_paper", f"env={env}").algo
    assert values(td3) == values(paper) == PAPER
    assert td3.learning_starts == paper.learning_starts == 10_000
    assert {k for k in td3 if td3[k] != paper[k]} == {"name"}


def test_td3_paper_by_env_id_finds_its_tuned_file() -> None:
    """env.id instead of the env group: the retune picks tuned/td3_paper_Ant.yaml."""
    assert compose_config("algo=td3_paper", "env.id=Ant-v5").algo.learning_starts == 10_000
