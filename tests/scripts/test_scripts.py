"""The helpers in scripts/: reproduce (its plan from a committed results file), export then
evaluate (the exported file plays the same episodes as the run's own policy), and the SLURM
array template (USR1 -> checkpoint and requeue, the requeue's SIGTERM -> exit 143, the
requeued task continues the run), the last with a stand-in for scontrol."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent.parent
SCRIPTS = ROOT / "scripts"
TINY_DQN = ["algo=dqn", "env=CartPole", "algo.hidden_sizes=[16,16]", "algo.batch_size=16",
            "algo.buffer_size=2000", "algo.learning_starts=100", "threads=1",
            "eval.episodes=2"]


def test_reproduce_reads_the_command_and_commit_of_a_results_file() -> None:
    out = subprocess.run([sys.executable, str(SCRIPTS / "reproduce.py"),
                          "benchmarks/results/a3c_solve_CartPole.md", "--dry-run"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "results file: benchmarks/results/a3c_solve_CartPole.md"
    assert lines[1] == "command:      python benchmarks/a3c.py solve --env CartPole"
    assert lines[2].startswith("commit:       7149c11")


def test_reproduce_refuses_a_file_without_a_command(tmp_path: Path) -> None:
    (tmp_path / "table.md").write_text("| a | b |\n")
    out = subprocess.run([sys.executable, str(SCRIPTS / "reproduce.py"),
                          str(tmp_path / "table.md"), "--dry-run"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode != 0
    assert "names no '- Command: `...`' line" in out.stderr


@pytest.fixture(scope="module")
def dqn_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run_dir = tmp_path_factory.mktemp("dqn") / "run"
    proc = subprocess.run([sys.executable, "-m", "drlzoo.train", *TINY_DQN, "total_steps=600",
                           "eval.every=300", "log.progress=false", f"hydra.run.dir={run_dir}"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return run_dir


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_export_then_evaluate_plays_the_same_episodes(dqn_run: Path, fmt: str,
                                                      tmp_path: Path) -> None:
    if fmt == "onnx":
        pytest.importorskip("onnxruntime")
    out_file = tmp_path / f"policy.{'onnx' if fmt == 'onnx' else 'pt'}"
    proc = subprocess.run([sys.executable, str(SCRIPTS / "export_and_evaluate.py"), str(dqn_run),
                           "--format", fmt, "--checkpoint", "best", "--episodes", "3",
                           "--out", str(out_file)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert out_file.is_file()
    rows = [line.split() for line in proc.stdout.splitlines() if line[:7].strip().isdigit()]
    assert len(rows) == 3 and all(float(a) == float(b) for _, a, b in rows)
    assert "(3 episodes)" in proc.stdout


def wait_for(predicate, timeout: float) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError("timed out")
        time.sleep(0.2)


def test_slurm_array_checkpoints_requeues_and_continues(tmp_path: Path) -> None:
    fake_bin = tmp_path / "bin"
    fake_bin.mkdir()
    calls = tmp_path / "scontrol.calls"
    (fake_bin / "scontrol").write_text(f'#!/bin/sh\necho "$@" >> {calls}\n')
    (fake_bin / "scontrol").chmod(0o755)
    env = {**os.environ, "PATH": f"{fake_bin}{os.pathsep}{os.environ['PATH']}",
           "SLURM_ARRAY_JOB_ID": "77", "SLURM_ARRAY_TASK_ID": "1", "SLURM_JOB_ID": "78",
           "DRLZOO_RUNS": str(tmp_path / "runs")}
    cmd = ["bash", str(SCRIPTS / "slurm_array.sbatch"), *TINY_DQN, "total_steps=10000",
           "eval.every=0", "checkpoint.every=0", "checkpoint.buffer=false"]
    run_dir = tmp_path / "runs" / "77" / "seed1"
    log = run_dir / "train.log"
    job = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    try:
        wait_for(lambda: log.is_file() and "training dqn" in log.read_text(), 120)
        time.sleep(2)  # into the training loop
        job.send_signal(signal.SIGUSR1)  # SLURM's --signal=B:USR1@300
        wait_for(lambda: "checkpoint written on request" in log.read_text(), 60)
        wait_for(lambda: calls.is_file(), 30)
        assert calls.read_text().split() == ["requeue", "78"]
        job.send_signal(signal.SIGTERM)  # what the requeue sends
        assert job.wait(timeout=60) == 143
    finally:
        if job.poll() is None:
            job.kill()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["steps_done"] < 10000
    # The requeued task: the same command into the same run dir continues the run.
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "resuming dqn" in log.read_text()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 10000
