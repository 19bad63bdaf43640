"""A3C's asynchronous loop under faults and signals, through the real CLI (issue 15): a
worker killed or raising fails the run with one line and leaves no worker behind; a stop
signal to the whole process group (Ctrl-C at a terminal, a cluster's SIGTERM) stops every
worker, checkpoints and exits 128 + the signal; a resumed run continues its counters and
curves without a rewind. (It cannot repeat the run bit for bit, as the other loops'
resumes do: which worker's update lands first is up to the scheduler.)"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from tests.robust.common import REPO, TRAIN, cli, load, run, scalars, start, wait_for
from tests.robust.test_bad_input import one_error

A3C = ["algo=a3c", "env=CartPole", "algo.workers=2", "algo.hidden_sizes=[16,16]",
       "eval.every=1000", "eval.episodes=2", "log.every=500", "threads=1",
       "log.progress=false"]
READY = re.compile(r"a3c: 2 workers \(pids (\d+), (\d+)\)")
EVAL_LINE = re.compile(r"step (\d+)  eval return")


def eval_step(line: str) -> int:
    m = EVAL_LINE.search(line)
    return int(m.group(1)) if m else -1


def alive(pid: int) -> bool:
    """Is ``pid`` a live process (not gone, not a zombie waiting to be reaped)?"""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def worker_pids(line: str) -> list[int]:
    m = READY.search(line)
    assert m is not None, line
    return [int(m.group(1)), int(m.group(2))]


def assert_no_worker_left(pids: list[int]) -> None:
    deadline = time.monotonic() + 5  # the main process joined them before it exited
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(p) for p in pids), pids


def failed_in_one_line(out: str, returncode: int, expected: str) -> None:
    errors = [line for line in out.splitlines() if line.startswith("drlzoo: error:")]
    assert returncode == 1, out
    assert errors == [f"drlzoo: error: {expected}"], out


def test_a_worker_killed_with_sigkill_fails_the_run_in_one_line(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    proc = start([*TRAIN, *A3C, "total_steps=1000000", f"hydra.run.dir={run_dir}"], cwd=REPO)
    pids = worker_pids(wait_for(proc, lambda line: READY.search(line) is not None))
    wait_for(proc, lambda line: eval_step(line) >= 1000)  # training is under way
    os.kill(pids[0], signal.SIGKILL)
    out, _ = proc.communicate(timeout=60)
    failed_in_one_line(out, proc.returncode, f"a3c worker 0 (pid {pids[0]}) was killed by "
                                             "SIGKILL")
    assert_no_worker_left(pids)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and "killed by SIGKILL" in summary["error"]


def test_a_worker_that_raises_fails_the_run_with_its_error(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    proc = run([*TRAIN, *A3C, "env.id=FaultyCartPole-v0", "env.imports=[tests.robust.faulty_env]",
                "total_steps=1000000",
                f"hydra.run.dir={run_dir}"], cwd=REPO, timeout=120)
    out = proc.stdout + proc.stderr
    failed_in_one_line(out, proc.returncode,
                       "a3c worker 1 failed: RuntimeError: injected fault after 300 steps")
    assert "faulty_env.py" in out  # the worker's traceback is in the log, above the line
    assert_no_worker_left(worker_pids(out))
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "failed" and "injected fault" in summary["error"]


def start_in_own_group(args: list[str]) -> subprocess.Popen[str]:
    return subprocess.Popen([*TRAIN, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, cwd=REPO, start_new_session=True)


def test_sigterm_to_the_group_checkpoints_exits_143_and_resume_continues(
    tmp_path: Path,
) -> None:
    run_dir = tmp_path / "run"
    args = [*A3C, "total_steps=4000", "checkpoint.every=2000", f"hydra.run.dir={run_dir}"]
    proc = start_in_own_group(args)
    pids = worker_pids(wait_for(proc, lambda line: READY.search(line) is not None))
    wait_for(proc, lambda line: eval_step(line) >= 1000)
    sent = time.monotonic()
    os.killpg(proc.pid, signal.SIGTERM)  # workers included, as a cluster's pre-emption does
    out, _ = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 30
    assert proc.returncode == 128 + signal.SIGTERM, out
    assert_no_worker_left(pids)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    stopped = load(run_dir)  # written after the workers stopped: the step the run ended at
    step = stopped["loop"]["counters"]["step"]
    assert step == summary["steps_done"] and 1000 <= step < 4000
    assert stopped["agent"]["optimizer"]["steps"] > 0

    again = run([*TRAIN, *args], cwd=REPO, timeout=240)
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"resuming a3c on CartPole-v1 from step {step} " in (run_dir / "train.log").read_text()
    final = load(run_dir)
    before, after = stopped["loop"]["counters"], final["loop"]["counters"]
    assert after["step"] >= 4000
    for key in ("updates", "episodes", "eval_rounds"):  # continued, not restarted
        assert after[key] > before[key], key
    assert final["agent"]["optimizer"]["steps"] > stopped["agent"]["optimizer"]["steps"]
    # The evaluation curve continues: strictly increasing steps, the first process's points
    # kept up to its checkpoint, the resumed process's after it, none back at 0.
    steps = [s for s, _ in scalars(run_dir, "eval/return_mean")]
    assert steps == sorted(set(steps)) and steps[-1] >= 4000
    # (A stop at a step due for an evaluation leaves it to the resumed run, at that step.)
    assert len([s for s in steps if s <= step]) == before["eval_rounds"] + before["eval_pending"]
    assert min(s for s, _ in scalars(run_dir, "train/episode_return")) < 1000
    assert json.loads((run_dir / "summary.json").read_text())["status"] == "completed"


def test_ctrl_c_to_the_group_stops_every_worker_and_exits_130(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    proc = start_in_own_group([*A3C, "total_steps=1000000", f"hydra.run.dir={run_dir}"])
    pids = worker_pids(wait_for(proc, lambda line: READY.search(line) is not None))
    wait_for(proc, lambda line: eval_step(line) >= 1000)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends on Ctrl-C
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGINT, out
    assert "drlzoo: error:" not in out and "Traceback" not in out, out
    assert_no_worker_left(pids)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert load(run_dir)["loop"]["counters"]["step"] == summary["steps_done"]


NO_RAY = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="the [ray] extra")


@pytest.mark.parametrize("overrides,expected", [
    ("algo.workers=0", "algo.workers must be > 0, got 0"),
    ("device=cuda", "device=cuda: algo=a3c runs on the CPU only"),
    # ray.init would wait for minutes there: the address is probed first (a closed port).
    pytest.param("algo.backend=ray algo.ray_address=127.0.0.1:1",
                 "algo.ray_address=127.0.0.1:1: no Ray cluster answers at 127.0.0.1:1 "
                 "(Connection refused)", marks=NO_RAY),
])
def test_bad_a3c_settings_are_refused_before_any_worker_starts(
    overrides: str, expected: str, tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    # Refused before any worker starts, so a fork of the test process serves (no signals).
    proc = cli([*TRAIN, *A3C, *overrides.split(), f"hydra.run.dir={run_dir}"], cwd=tmp_path,
               timeout=120)
    one_error(proc, expected)  # exit status 2, one line, no traceback
    assert not run_dir.exists(), "a refused run leaves no run dir behind"
