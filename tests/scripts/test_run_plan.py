"""benchmarks/run_plan.py: a plan of commands on N lanes; a stop signal reaches every command.

What the next session's resume depends on is that each running command gets SIGTERM (so a
training run checkpoints) and that the queue waits for it before exiting."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "run_plan.py"


def run_queue(plan: Path, log_dir: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(SCRIPT), str(plan), "--log-dir", str(log_dir),
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_every_command_runs_on_two_lanes_and_a_failure_is_reported(tmp_path: Path) -> None:
    out = tmp_path / "out"
    plan = tmp_path / "plan.txt"
    plan.write_text(f"# a comment\necho a >> {out}\n\necho b >> {out}\nexit 3\necho c >> {out}\n")
    proc = run_queue(plan, tmp_path / "logs", "--lanes", "2")
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert sorted(out.read_text().split()) == ["a", "b", "c"]
    assert "failed: line 5 (exit 3): exit 3" in stderr
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == [
        "line2.log", "line4.log", "line5.log", "line6.log"]


def test_sigterm_reaches_each_running_command_and_the_queue_waits(tmp_path: Path) -> None:
    # Each command traps SIGTERM like a training run: it writes its "checkpoint", then exits.
    plan = tmp_path / "plan.txt"
    lines = [f"trap 'sleep 1; echo saved > {tmp_path}/ck{i}; exit 143' TERM; "
             f"touch {tmp_path}/up{i}; while true; do sleep 0.1; done" for i in range(3)]
    plan.write_text("\n".join(lines) + "\n")
    proc = run_queue(plan, tmp_path / "logs", "--lanes", "2")
    deadline = time.time() + 30
    while not ((tmp_path / "up0").exists() and (tmp_path / "up1").exists()):
        assert time.time() < deadline, "the two lanes did not start"
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=30)
    assert proc.returncode == 143
    # Both running commands finished their handler before the queue exited; the third
    # never started.
    assert (tmp_path / "ck0").read_text() == "saved\n" == (tmp_path / "ck1").read_text()
    assert not (tmp_path / "up2").exists()
    assert "1 command(s) not started" in stdout


def test_the_plan_is_read_again_when_a_lane_frees(tmp_path: Path) -> None:
    # One lane, held by a command that waits for `go`. Meanwhile the plan is edited: the
    # line after it removed, a new one appended. The queue must run the new plan's rest.
    out, go = tmp_path / "out", tmp_path / "go"
    first = f"touch {tmp_path}/up; while [ ! -e {go} ]; do sleep 0.1; done; echo a >> {out}"
    plan = tmp_path / "plan.txt"
    plan.write_text(f"{first}\necho removed >> {out}\n")
    proc = run_queue(plan, tmp_path / "logs", "--lanes", "1")
    deadline = time.time() + 30
    while not (tmp_path / "up").exists():
        assert time.time() < deadline, "the first command did not start"
        time.sleep(0.1)
    plan.write_text(f"# edited while running\n{first}\necho added >> {out}\n")
    go.touch()
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0
    assert out.read_text().split() == ["a", "added"]
    # The running command is known by its text, so its move to line 2 does not run it twice.
    assert "start line 3: echo added" in stdout and stdout.count("start line") == 2


def test_dry_run_lists_the_plan_and_bad_lanes_are_one_error(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text("# nothing\necho x\n")
    dry = subprocess.run([sys.executable, str(SCRIPT), str(plan), "--dry-run"],
                         capture_output=True, text=True, check=True)
    assert dry.stdout.split() == ["2", "echo", "x"]
    bad = subprocess.run([sys.executable, str(SCRIPT), str(plan), "--lanes", "0"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--lanes must be at least 1, got 0" in bad.stderr


def test_no_benchmark_script_shadows_a_standard_library_module() -> None:
    # `python benchmarks/x.py` puts benchmarks/ first on sys.path, so a benchmarks/queue.py
    # (this script's first name) hid the stdlib's queue from every other benchmark.
    names = {p.stem for p in (ROOT / "benchmarks").glob("*.py")} | {
        p.stem for p in (ROOT / "scripts").glob("*.py")}
    assert not names & set(sys.stdlib_module_names)


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs 2 CPUs")
def test_each_lane_owns_a_cpu_and_a_freed_lane_keeps_its_cpu(tmp_path: Path) -> None:
    # Line 1 ends at once; line 2 holds the other lane until `go`; line 3 takes the lane
    # line 1 freed, so it must run on line 1's CPU and never on line 2's.
    go = tmp_path / "go"
    cpus = "python -c 'import os; print(*sorted(os.sched_getaffinity(0)))'"
    plan = tmp_path / "plan.txt"
    plan.write_text(f"{cpus} > {tmp_path}/a\n"
                    f"{cpus} > {tmp_path}/b; while [ ! -e {go} ]; do sleep 0.1; done\n"
                    f"{cpus} > {tmp_path}/c; touch {go}\n")
    proc = run_queue(plan, tmp_path / "logs", "--lanes", "2")
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0
    first, second = sorted(os.sched_getaffinity(0))[:2]
    seen = {k: (tmp_path / k).read_text().split() for k in "abc"}
    assert seen == {"a": [str(first)], "b": [str(second)], "c": [str(first)]}
    assert f"CPU {first}: start line 3:" in stdout


def test_no_pin_leaves_the_affinity_alone(tmp_path: Path) -> None:
    plan = tmp_path / "plan.txt"
    plan.write_text(f"python -c 'import os; print(len(os.sched_getaffinity(0)))' > {tmp_path}/a\n")
    proc = run_queue(plan, tmp_path / "logs", "--lanes", "1", "--no-pin")
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0
    assert (tmp_path / "a").read_text().split() == [str(len(os.sched_getaffinity(0)))]
    assert "CPU" not in stdout
