"""``precision=bf16`` through every algorithm's real loop: the run completes with finite
weights that keep their dtypes, its log says what ran, and the arithmetic is bf16's
(drlzoo/ops/precision.py).

Each run is tiny (a few hundred steps, 16-unit networks): what is checked is that every
update path (replay, sequence replay, rollouts, Hogwild workers) runs under the autocast
without a dtype clash, not what it learns. Whether bf16 changes returns is a benchmark
question, asked only where the hardware has native bf16 (README, "Speed")."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from drlzoo.registry import ALGOS
from drlzoo.runs.checkpoint import load_checkpoint
from drlzoo.runs.lifecycle import train
from tests.conftest import compose_config

ENV = {"dqn": "CartPole", "double_dqn": "CartPole", "dueling_dqn": "CartPole",
       "per_dqn": "CartPole", "rainbow_lite": "CartPole", "drqn": "CartPoleNoVel"}
SMALL = {
    "replay": ["algo.learning_starts=100", "algo.batch_size=16", "algo.buffer_size=1000"],
    "drqn": ["algo.recurrent_hidden=16", "algo.hidden_sizes=[16]"],
    "rollout": ["algo.n_steps=64"],
    "ppo": ["algo.batch_size=32"],
    "a3c": ["algo.workers=1", "algo.n_steps=5"],
    "naf": ["algo.gradient_steps=1"],
}


def overrides(algo: str, precision: str) -> list[str]:
    fields = ALGOS[algo].config.__dataclass_fields__
    extra = [*SMALL["replay"]] if "buffer_size" in fields else []
    if algo == "drqn":
        extra += SMALL["drqn"]
    else:
        extra.append("algo.hidden_sizes=[16,16]")
    if algo in ("trpo", "ppo"):  # 2048-step rollouts by default; A2C's are 5 steps
        extra += SMALL["rollout"]
    extra += SMALL.get(algo, [])
    return [f"algo={algo}", f"env={ENV.get(algo, 'Pendulum')}", "total_steps=300", "seed=0",
            "threads=1", "log.progress=false", "eval.every=0", "eval.episodes=1",
            "checkpoint.every=0", "checkpoint.buffer=false", f"precision={precision}", *extra]


def weights(run_dir: Path) -> dict[str, torch.Tensor]:
    agent = load_checkpoint(run_dir / "checkpoints" / "last.pt")["agent"]
    out: dict[str, torch.Tensor] = {}

    def walk(tree: object, prefix: str) -> None:
        if isinstance(tree, torch.Tensor) and tree.is_floating_point():
            out[prefix] = tree
        elif isinstance(tree, dict):
            for k, v in tree.items():
                walk(v, f"{prefix}.{k}")

    walk(agent, "agent")
    return out


@pytest.mark.parametrize("algo", sorted(ALGOS))
def test_every_algorithm_trains_under_bf16_with_full_precision_weights(
        algo: str, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level("INFO", logger="drlzoo"):
        summary = train(compose_config(*overrides(algo, "bf16")), tmp_path)
    assert summary["status"] == "completed"
    assert any(r.getMessage().startswith(("precision bf16", "precision=bf16"))
               for r in caplog.records)
    w = weights(tmp_path)
    # Master weights, optimizer state and statistics keep their dtypes (fp32; the running
    # normalisers' fp64): autocast only rounds the operands of products.
    assert w and all(t.dtype in (torch.float32, torch.float64) and torch.isfinite(t).all()
                     for t in w.values())


# One per deterministic loop kind: the same run in fp32 ends elsewhere, so the autocast was
# in force. Not A3C: two of its runs differ anyway (its workers are asynchronous), so the
# check could not fail there; its worker processes are covered by the run above only.
@pytest.mark.parametrize("algo", ["td3", "drqn", "ppo"])
def test_bf16_changes_the_arithmetic_of_each_loop(algo: str, tmp_path: Path) -> None:
    runs = {}
    for precision in ("fp32", "bf16"):
        train(compose_config(*overrides(algo, precision)), tmp_path / precision)
        runs[precision] = weights(tmp_path / precision)
    assert runs["fp32"].keys() == runs["bf16"].keys()
    assert any(not torch.equal(runs["fp32"][k], runs["bf16"][k]) for k in runs["fp32"])
