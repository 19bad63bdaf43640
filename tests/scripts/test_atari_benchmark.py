"""benchmarks/atari.py is resumable: a benchmark killed in the middle of a run (the whole
process group, as at the end of a session) and given the same command again continues that
run from its last checkpoint, and the finished record's curve spans both segments. Tiny
settings (a 2,000-frame replay, learning from step 100, one short evaluation game); the
benchmark's logic is the same at 2M steps."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ale_py", reason="needs the [atari] extra")

ROOT = Path(__file__).resolve().parent.parent.parent
STEPS = 600


def command(tmp: Path) -> list[str]:
    return [sys.executable, str(ROOT / "benchmarks" / "atari.py"), "run", "--game", "Pong",
            "--algos", "rainbow_lite", "--seeds", "0", "--steps", str(STEPS),
            "--checkpoint-every", "200", "--eval-every", "200", "--final-games", "1",
            "--runs-root", str(tmp / "runs"), "--results", str(tmp / "results"),
            "--extra", "algo.buffer_size=2000", "algo.learning_starts=100",
            "algo.batch_size=8", "eval.episodes=1", "eval.max_episode_steps=50"]


def test_a_killed_benchmark_continues_its_run_when_run_again(tmp_path: Path) -> None:
    run_dir = tmp_path / "runs" / "atari_Pong_0.0006M" / "rainbow_lite" / "seed0"
    checkpoint = run_dir / "checkpoints" / "last.pt"
    proc = subprocess.Popen(command(tmp_path), cwd=ROOT, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while not checkpoint.is_file() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert checkpoint.is_file(), proc.stderr.read().decode() if proc.stderr else ""
    time.sleep(1.0)  # the checkpoint is written atomically; let the run go on past it
    os.killpg(proc.pid, signal.SIGKILL)  # no chance to write anything more
    proc.wait(timeout=30)
    record = tmp_path / "results" / "atari_Pong_0.0006M" / "rainbow_lite_seed0.json"
    assert not record.exists()
    assert not (run_dir / "summary.json").exists()

    # The report of the cut-off run shows its curve so far.
    report = subprocess.run([*command(tmp_path)[:2], "report", *command(tmp_path)[3:]],
                            cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert report.returncode == 0, report.stderr
    md = (tmp_path / "results" / "atari_Pong_0.0006M.md").read_text()
    assert "| rainbow_lite | 0 | in progress |" in md

    again = subprocess.run(command(tmp_path), cwd=ROOT, capture_output=True, text=True,
                           timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    rec = json.loads(record.read_text())
    assert rec["resumed"] is True and "resume=" in rec["command"]
    # The step it was continued from: the killed run's last checkpoint, inside the budget.
    assert len(rec["resumed_at"]) == 1 and 0 < rec["resumed_at"][0] < STEPS
    assert rec["summary"]["steps_done"] == STEPS and rec["summary"]["status"] == "completed"
    # One evaluation every 200 steps, from both segments, none repeated.
    assert [s for s, _ in rec["eval_curve"]] == [200, 400, 600]
    assert len(rec["final_30"]) == 2
    md = (tmp_path / "results" / "atari_Pong_0.0006M.md").read_text()
    assert "| rainbow_lite | 0 | finished | 600 |" in md
