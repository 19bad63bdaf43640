"""Atari smoke tests: 5,000 steps of DQN on Pong through the CLI run, log and checkpoint;
DRQN on FlickeringPong and A2C, A3C, TRPO and PPO on Pong train and evaluate; the Atari env
configs' evaluation protocol. The commands run in forks of the test process
(``tests/forked.py``): the same ``main`` as ``python -m``, without its seconds of imports."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from tests.conftest import train_config
from tests.forked import run_main

pytest.importorskip("ale_py", reason="needs the [atari] extra")


@pytest.mark.parametrize("env", ["Pong", "Breakout"])
def test_atari_env_configs_set_the_evaluation_protocol(env: str) -> None:
    """configs/env/<Game>.yaml override config.yaml's eval (Nature DQN's epsilon = 0.05, 10
    games every 250,000 steps), and the command line still wins over them."""
    tc = train_config("algo=dqn", f"env={env}")
    assert tc.env.id == f"ALE/{env}-v5" and tc.env.kwargs == {"repeat_action_probability": 0.0}
    assert (tc.eval.every, tc.eval.episodes, tc.eval.epsilon) == (250_000, 10, 0.05)
    assert tc.eval.stop_return is None  # config.yaml's, untouched
    tc = train_config("algo=dqn", f"env={env}", "eval.episodes=3", "eval.epsilon=0")
    assert (tc.eval.every, tc.eval.episodes, tc.eval.epsilon) == (250_000, 3, 0.0)
    assert train_config("algo=dqn", f"env={env}", "env.id=ALE/Freeway-v5").env.id == (
        "ALE/Freeway-v5")
    # Other envs keep config.yaml's evaluation.
    tc = train_config("algo=dqn", "env=CartPole")
    assert (tc.eval.every, tc.eval.episodes, tc.eval.epsilon) == (5000, 10, 0.0)


def test_dqn_on_pong_runs_logs_and_checkpoints(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    # Small buffer and warm-up so that learning happens within the 2,000 steps (251 updates
    # of the Nature CNN: about 30 s on one core).
    proc = run_main("drlzoo.train", "algo=dqn", "env=Pong", "total_steps=2000",
                    "algo.buffer_size=10000", "algo.learning_starts=1000", "eval.every=0",
                    "eval.episodes=1", "checkpoint.every=1000", "log.every=500", "threads=1",
                    "log.progress=false", f"hydra.run.dir={run_dir}", timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 2000
    assert summary["env"] == "ALE/Pong-v5"
    # Pong scores lie in [-21, 21]: the evaluation env reports raw game scores (no clipping).
    assert -21 <= summary["final_eval_return_mean"] <= 21

    acc = EventAccumulator(str(run_dir))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"loss/critic", "loss/q_mean", "loss/epsilon", "train/episode_return",
            "eval/return_mean", "perf/sps"} <= tags
    assert [e.step for e in acc.Scalars("loss/critic")] == list(range(1000, 2001, 500))
    assert "train/game_score" in tags  # whole games' raw scores (training episodes are lives)

    ckpt = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)
    assert ckpt["loop"]["counters"]["step"] == 2000
    assert ckpt["agent"]["updates"] == (2000 - 1000) // 4 + 1
    frames = ckpt["buffer"]["frames"]
    assert frames.dtype == torch.uint8 and frames.shape[1:] == (84, 84)  # one frame per slot

    out = run_main("drlzoo.evaluate", f"run={run_dir}", "episodes=1", timeout=300)
    assert out.returncode == 0, out.stderr
    # The run's evaluation is epsilon-greedy (eval.epsilon=0.05) once drlzoo.evaluate uses it.
    assert re.search(r"over 1 (deterministic|epsilon-greedy .*) episodes", out.stdout), out.stdout


def test_drqn_on_flickering_pong_trains_and_evaluates(tmp_path: Path) -> None:
    """The frame path of DRQN through the CLI: single flickering frames in the frame store,
    windows through the Nature CNN and the LSTM, an evaluation, a checkpoint."""
    run_dir = tmp_path / "run"
    cmd = ["algo=drqn", "env=FlickeringPong",
           "total_steps=600", "algo.learning_starts=300", "algo.buffer_size=2000",
           "algo.batch_size=4", "algo.seq_len=4", "algo.recurrent_hidden=32",
           "algo.stored_state=true", "algo.burn_in=1", "eval.every=300", "eval.episodes=1",
           "eval.max_episode_steps=100", "threads=1", "log.progress=false",
           f"hydra.run.dir={run_dir}"]
    proc = run_main("drlzoo.train", *cmd, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 600
    assert -21 <= summary["final_eval_return_mean"] <= 21  # a raw Pong score
    state = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)
    assert state["agent"]["updates"] == (600 - 300) // 4 + 1
    frames = state["buffer"]["steps"]["frames"]
    assert frames.dtype == torch.uint8 and tuple(frames.shape[1:]) == (84, 84)  # one frame per slot


@pytest.mark.parametrize("algo,extra", [
    ("a2c", ["algo.num_envs=2"]),
    ("a3c", ["algo.workers=2"]),
    ("ppo", ["algo.num_envs=2", "algo.n_steps=32", "algo.batch_size=32", "algo.n_epochs=2"]),
    ("trpo", ["algo.num_envs=2", "algo.n_steps=32", "algo.vf_batch_size=32", "algo.cg_iters=3",
              "algo.vf_epochs=1"]),
])
def test_on_policy_algorithms_on_pong_train_and_evaluate(algo: str, extra: list[str],
                                                         tmp_path: Path) -> None:
    """The frame path of the on-policy family through the CLI: the Nature CNN, uint8 frames
    in the rollout store, raw game scores logged, an evaluation, best.pt and drlzoo.evaluate.
    Training games are cut at 100 agent steps so that whole games end within the run."""
    run_dir = tmp_path / "run"
    cmd = [f"algo={algo}", "env=Pong", "total_steps=320",
           "env.max_episode_steps=100", "eval.every=160", "eval.episodes=1",
           "eval.max_episode_steps=100", "log.every=64", "threads=1", "log.progress=false",
           f"hydra.run.dir={run_dir}", *extra]
    proc = run_main("drlzoo.train", *cmd, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] >= 320
    assert -21 <= summary["final_eval_return_mean"] <= 21  # a raw Pong score
    acc = EventAccumulator(str(run_dir))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {"train/episode_return", "train/game_score", "eval/return_mean"} <= tags
    assert all(-21 <= e.value <= 21 for e in acc.Scalars("train/game_score"))
    state = torch.load(run_dir / "checkpoints" / "last.pt", weights_only=True)
    conv = state["agent"]["policy"]["logits.0.1.weight"]
    assert conv.shape == (32, 4, 8, 8)  # the Nature CNN's first layer
    if algo != "trpo":  # one torso for policy and value
        assert torch.equal(conv, state["agent"]["value"]["v.0.1.weight"])
    out = run_main("drlzoo.evaluate", f"run={run_dir}", "checkpoint=best", "episodes=1",
                   timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
