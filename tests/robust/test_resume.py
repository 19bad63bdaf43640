"""Resume after SIGKILL, SIGTERM and SIGUSR1, through the real CLI (issue 3).

A run resumed from any checkpoint must repeat the uninterrupted run exactly: the final
checkpoints (networks, optimizers, alpha, buffer, counters, every RNG) are compared bitwise,
so nothing that a resume should restore can be silently reset. The interrupted runs are real
processes (signals, SIGKILL); the uninterrupted references and the resumed continuations run in
forks of the test process (``common.cli``), so each comparison also holds across the two.
"""

from __future__ import annotations

import json
import re
import signal
import time
from pathlib import Path
from typing import Any

import pytest

from tests.robust.common import (
    FAULT,
    REPO,
    SMALL_SAC,
    TRAIN,
    assert_same,
    cli,
    load,
    run,
    scalars,
    start,
    wait_for,
    wait_for_file,
)

EVAL_LINE = re.compile(r"step (\d+)  eval return")
RESUME_LINE = re.compile(
    r"resuming sac on Pendulum-v1 from step (\d+) \((\d+) transitions in the buffer, "
    r"(\d+) updates\)"
)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("uninterrupted")
    proc = cli([*TRAIN, *SMALL_SAC, f"hydra.run.dir={tmp / 'run'}"], cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    return tmp / "run"


def eval_step(line: str) -> int:
    m = EVAL_LINE.search(line)
    return int(m.group(1)) if m else -1


def resume_and_compare(run_dir: Path, reference: Path, killed_at: int) -> None:
    """Re-run the same command; the result must equal the uninterrupted run bitwise."""
    lost_from = load(run_dir)["loop"]["counters"]["step"] if (
        run_dir / "checkpoints" / "last.pt").exists() else 0
    assert killed_at - lost_from <= 1000, "more than checkpoint.every steps lost"
    proc = cli([*TRAIN, *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    log = (run_dir / "train.log").read_text()
    if lost_from:
        # The resumed process starts where the checkpoint stopped, not from zero.
        m = RESUME_LINE.search(log)
        assert m is not None, log
        ckpt_step = int(m.group(1))
        assert ckpt_step == lost_from and int(m.group(2)) == lost_from
        assert int(m.group(3)) == lost_from - 500 + 1  # one update per step after warm-up
    assert not list((run_dir / "checkpoints").glob("*.tmp"))
    final, ref = load(run_dir), load(reference)
    assert final["loop"]["counters"]["step"] == 3000
    assert_same(final, ref)
    # TensorBoard shows the same curve as the uninterrupted run: points the killed process
    # logged after its checkpoint are purged, none is duplicated, nothing restarts at 0.
    for tag in ("eval/return_mean", "loss/critic", "loss/alpha"):
        assert scalars(run_dir, tag) == scalars(reference, tag), tag
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 3000


def test_sigkill_before_the_first_checkpoint_restarts_cleanly(
    uninterrupted: Path, tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    proc = start([*TRAIN, *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    killed_at = eval_step(wait_for(proc, lambda line: eval_step(line) == 750))
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (run_dir / "checkpoints" / "last.pt").exists()
    resume_and_compare(run_dir, uninterrupted, killed_at)


def test_sigkill_between_checkpoints_resumes_exactly(uninterrupted: Path, tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    proc = start([*TRAIN, *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    killed_at = eval_step(wait_for(proc, lambda line: eval_step(line) == 1750))
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert load(run_dir)["loop"]["counters"]["step"] == 1000
    resume_and_compare(run_dir, uninterrupted, killed_at)


def test_sigkill_during_a_checkpoint_write_keeps_the_previous_one(
    uninterrupted: Path, tmp_path: Path
) -> None:
    run_dir, marker = tmp_path / "run", tmp_path / "writing"
    proc = start([*FAULT, f"hang-in-checkpoint-write=2:{marker}", *SMALL_SAC,
                  f"hydra.run.dir={run_dir}"], cwd=REPO)
    wait_for_file(marker)  # the step-2000 checkpoint is being written
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert (run_dir / "checkpoints" / "last.pt.tmp").exists()  # the unfinished write
    assert load(run_dir)["loop"]["counters"]["step"] == 1000  # the last good one, loadable
    resume_and_compare(run_dir, uninterrupted, killed_at=2000)


def test_sigterm_checkpoints_and_exits_quickly_and_resume_matches(
    uninterrupted: Path, tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    proc = start([*TRAIN, *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    wait_for(proc, lambda line: eval_step(line) == 1250)
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 30
    assert proc.returncode == 128 + signal.SIGTERM, out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    ckpt = load(run_dir)  # loadable, and holds the very step the run stopped at
    assert ckpt["loop"]["counters"]["step"] == summary["steps_done"] >= 1250
    # A SIGTERM checkpoint is an episode boundary like any other, so the resumed run is
    # reproducible, but not the uninterrupted run: that one has no boundary here.
    proc2 = cli([*TRAIN, *SMALL_SAC, f"hydra.run.dir={run_dir}"], cwd=REPO)
    assert proc2.returncode == 0, proc2.stderr
    steps = [s for s, _ in scalars(run_dir, "eval/return_mean")]
    assert steps == sorted(set(steps)) and steps[-1] == 3000


def test_sigusr1_writes_a_checkpoint_and_carries_on(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    args = [a for a in SMALL_SAC if not a.startswith("checkpoint.every")]
    proc = start([*TRAIN, *args, "checkpoint.every=0", f"hydra.run.dir={run_dir}"], cwd=REPO)
    wait_for(proc, lambda line: eval_step(line) == 1000)
    proc.send_signal(signal.SIGUSR1)
    line = wait_for(proc, lambda line: "checkpoint written on request (SIGUSR1)" in line)
    step = int(re.search(r"step (\d+):", line).group(1))  # type: ignore[union-attr]
    assert 1000 <= step < 3000
    out, _ = proc.communicate(timeout=240)
    assert proc.returncode == 0, out
    assert json.loads((run_dir / "summary.json").read_text())["status"] == "completed"
    assert load(run_dir)["loop"]["counters"]["step"] == 3000


def killed_and_resumed(tmp_path: Path, args: list[str], kill_at: int,
                       tags: tuple[str, ...]) -> dict[str, Any]:
    """Run ``args`` uninterrupted; run them again, SIGKILL that process once it logs the
    evaluation at step ``kill_at`` and resume it with the same command. The final
    checkpoints must be equal bitwise and the TensorBoard curves ``tags`` the same. Returns
    the checkpoint the killed process left, for the caller's checks on what it held."""
    reference = tmp_path / "reference"
    proc = cli([*TRAIN, *args, f"hydra.run.dir={reference}"], cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    run_dir = tmp_path / "run"
    killed = start([*TRAIN, *args, f"hydra.run.dir={run_dir}"], cwd=REPO)
    wait_for(killed, lambda line: eval_step(line) == kill_at)
    killed.send_signal(signal.SIGKILL)
    killed.wait(timeout=30)
    state = load(run_dir)
    again = cli([*TRAIN, *args, f"hydra.run.dir={run_dir}"], cwd=REPO)
    assert again.returncode == 0, again.stderr
    assert_same(load(run_dir), load(reference))
    for tag in tags:
        assert scalars(run_dir, tag) == scalars(reference, tag), tag
    return state


# DQN with every switch: the prioritized sampler's trees and RNG, the n-step window (flushed
# at each checkpoint) and epsilon (a function of the restored step) must resume exactly too.
SMALL_DQN = [
    "algo=dqn", "env=CartPole", "total_steps=3000", "algo.double=true", "algo.dueling=true",
    "algo.prioritized=true", "algo.n_step=3", "algo.learning_starts=500", "algo.train_freq=4",
    "algo.gradient_steps=1", "algo.hidden_sizes=[64,64]", "algo.exploration_fraction=0.5",
    "checkpoint.every=1000", "eval.every=250", "eval.episodes=2", "log.every=250",
    "threads=1", "log.progress=false",
]


def test_dqn_with_every_switch_resumes_exactly(tmp_path: Path) -> None:
    state = killed_and_resumed(tmp_path, SMALL_DQN, kill_at=1750,
                               tags=("eval/return_mean", "loss/critic", "loss/epsilon"))
    assert state["loop"]["counters"]["step"] == 1000
    assert 0.0 < state["agent"]["epsilon"] < 1.0  # mid-schedule


# DRQN with R2D2's stored state and burn-in, Double targets and 2-step returns: the sequence
# buffer (steps, episode starts, stored states), the sampler's RNG and epsilon must resume
# exactly; the recurrent state restarts at zero, as at every checkpoint (an episode cut).
SMALL_DRQN = [
    "algo=drqn", "env=CartPoleNoVel", "total_steps=2000", "algo.stored_state=true",
    "algo.burn_in=3", "algo.double=true", "algo.n_step=2", "algo.learning_starts=500",
    "algo.recurrent_hidden=16", "algo.hidden_sizes=[16]", "algo.seq_len=6",
    "algo.exploration_fraction=0.5", "checkpoint.every=1000", "eval.every=250",
    "eval.episodes=2", "log.every=250", "threads=1", "log.progress=false",
]


def test_drqn_with_stored_state_resumes_exactly(tmp_path: Path) -> None:
    state = killed_and_resumed(tmp_path, SMALL_DRQN, kill_at=1500,
                               tags=("eval/return_mean", "loss/critic", "loss/epsilon"))
    assert state["loop"]["counters"]["step"] == 1000
    stored = state["buffer"]["states"]
    assert stored.shape == (1000, 32) and bool(stored[600:].abs().sum() > 0)  # acting states


# A2C over a vector env with observation and reward normalisation: every copy's RNG, the
# running statistics (agent: observations; loop: rewards) and RMSprop's state must resume.
SMALL_A2C = [
    "algo=a2c", "env=Pendulum", "total_steps=6000", "algo.num_envs=4", "algo.n_steps=5",
    "algo.normalize_obs=true", "algo.normalize_reward=true", "algo.hidden_sizes=[32,32]",
    "checkpoint.every=2000", "eval.every=500", "eval.episodes=2", "log.every=500",
    "threads=1", "log.progress=false",
]


def test_a2c_with_normalisation_resumes_exactly(tmp_path: Path) -> None:
    state = killed_and_resumed(tmp_path, SMALL_A2C, kill_at=3000,
                               tags=("eval/return_mean", "loss/critic", "loss/actor"))
    assert state["loop"]["counters"]["step"] == 2000
    assert "obs_norm" in state["agent"] and "reward_scaler" in state["loop"]


# gSDE (PPO): the noise matrices are redrawn from the saved generator at each rollout's
# first step, so they need no checkpoint; the resumed run must still repeat every action.
SMALL_PPO_GSDE = [
    "algo=ppo", "env=Pendulum", "total_steps=6000", "algo.num_envs=2", "algo.n_steps=50",
    "algo.batch_size=50", "algo.n_epochs=2", "algo.use_sde=true", "algo.sde_sample_freq=4",
    "algo.hidden_sizes=[32,32]", "checkpoint.every=2000", "eval.every=500",
    "eval.episodes=2", "log.every=500", "threads=1", "log.progress=false",
]


def test_ppo_with_gsde_resumes_exactly(tmp_path: Path) -> None:
    state = killed_and_resumed(tmp_path, SMALL_PPO_GSDE, kill_at=3000,
                               tags=("eval/return_mean", "loss/actor", "loss/critic",
                                     "loss/entropy"))
    assert state["loop"]["counters"]["step"] == 2000
    assert state["agent"]["policy"]["log_std"].shape == (32, 1)  # gSDE's sigma matrix


# NAF with imagination rollouts: the dynamics ensemble, its optimizer and normalisers, the
# imagined buffer (small, so its ring is full at the checkpoint), the rollouts' RNG and the
# model-step count must resume exactly too.
SMALL_NAF_IMAGINATION = [
    "algo=naf", "env=Pendulum", "total_steps=1200", "algo.imagination=true",
    "algo.learning_starts=300", "algo.gradient_steps=1", "algo.hidden_sizes=[32,32]",
    "algo.batch_size=32", "algo.model_ensemble=3", "algo.model_hidden_sizes=[32,32]",
    "algo.model_warmup=100", "algo.imagination_every=10", "algo.imagination_branches=8",
    "algo.imagination_horizon=5", "algo.imagined_updates=2",
    "algo.imagination_buffer_size=500", "checkpoint.every=600", "eval.every=200",
    "eval.episodes=2", "log.every=200", "threads=1", "log.progress=false",
]


def test_naf_with_imagination_resumes_exactly(tmp_path: Path) -> None:
    state = killed_and_resumed(tmp_path, SMALL_NAF_IMAGINATION, kill_at=1000,
                               tags=("eval/return_mean", "loss/critic", "loss/model_loss",
                                     "loss/imagined_critic", "loss/imagined_size"))
    assert state["loop"]["counters"]["step"] == 600
    # 301 model steps, from the 100th a rollout of 8 branches of up to 5 steps every 10:
    # the 500-slot ring is full (up to 840 written).
    agent = state["agent"]
    assert agent["model_steps"] == 301 and agent["imagined"]["size"] == 500


def stop_delay(tmp_path: Path, episodes: int) -> tuple[float, Path]:
    """Seconds from a SIGTERM sent at a step due for a periodic evaluation (1000, with
    eval.every=250) to the start of the checkpoint write, with ``episodes`` per evaluation."""
    run_dir, log = tmp_path / f"run{episodes}", tmp_path / f"times{episodes}"
    # No updates (learning_starts past the stop): only evaluation could make the stop wait.
    args = [*SMALL_SAC, "algo.learning_starts=2000", f"eval.episodes={episodes}"]
    proc = run([*FAULT, f"sigterm-at-step=1000:{log}", *args, f"hydra.run.dir={run_dir}"],
               cwd=REPO)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr
    times = dict(line.split() for line in log.read_text().splitlines()[-2:])
    assert list(times) == ["signal", "checkpoint"]  # the stop's checkpoint follows the signal
    assert load(run_dir)["loop"]["counters"]["step"] == 1000
    return float(times["checkpoint"]) - float(times["signal"]), run_dir


def test_a_stop_signal_checkpoints_before_a_due_evaluation(tmp_path: Path) -> None:
    """On SIGTERM at a step due for an evaluation the run checkpoints at once: the delay
    does not grow with eval.episodes (40 Pendulum episodes take seconds). The skipped
    evaluation runs first when the run is resumed, so the curve has every point once."""
    short, _ = stop_delay(tmp_path, episodes=1)
    long, run_dir = stop_delay(tmp_path, episodes=40)
    assert long < 0.5 and abs(long - short) < 0.5, (short, long)
    evaluated = [s for s, _ in scalars(run_dir, "eval/return_mean")]
    assert evaluated == [250, 500, 750]  # not 1000: the stop came first
    assert load(run_dir)["loop"]["counters"]["eval_pending"] is True
    args = [*SMALL_SAC, "algo.learning_starts=2000", "eval.episodes=40", "total_steps=1500"]
    proc = cli([*TRAIN, *args, f"hydra.run.dir={run_dir}"], cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    steps = [s for s, _ in scalars(run_dir, "eval/return_mean")]
    assert steps == [250, 500, 750, 1000, 1250, 1500]
