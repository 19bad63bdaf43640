"""Run a plan of long benchmark commands on N lanes (one per core), continuing where the last
session stopped.

    nohup python benchmarks/run_plan.py benchmarks/plan.txt --lanes 2 > run_plan.log 2>&1 &
    python benchmarks/run_plan.py benchmarks/plan.txt --dry-run     # the plan, nothing run
    kill -TERM <run_plan pid>                                       # before a session ends

The plan is one shell command per line (a line starting with ``#`` is a comment), in
priority order. Each lane
takes the next command when its last one ends, so two cores stay busy with no one watching.
The queue keeps no state of its own: every benchmark script it runs is resumable by itself
(finished seeds are skipped, a run cut by a stop signal continues from its checkpoint), so
running the same plan again next session continues it, and a finished command costs a few
seconds to confirm.

The plan file is read again each time a lane is free, so a line added, moved or removed
while the queue runs takes effect without stopping the commands already running: the lane
takes the first command of the current file that this queue has not started yet (a command
is known by its text). A file that cannot be read then leaves the last plan read in force.

SIGTERM or SIGINT to the queue is passed on as SIGTERM to every running command's process
group, so each training run writes its checkpoint and marks itself interrupted, which is
what lets the next session resume it rather than restart it; the queue then waits for them
and exits 143 (130 for SIGINT). Each command's output goes to ``<log-dir>/<line>.log``.

Lane k owns one core: its commands are pinned to the k-th CPU the queue itself may run on
(``os.sched_setaffinity``, inherited by everything the command starts), so a lane that frees
never puts its next command on the core the other lane's command is using. ``--no-pin``
leaves the affinity alone (and a plan line may still pin itself with ``taskset``); with more
lanes than CPUs the queue does not pin and says so.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def read_plan(path: Path) -> list[tuple[int, str]]:
    """``(line number, command)`` for every non-empty, non-comment line of the plan."""
    plan = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        command = line.strip()
        if command and not command.startswith("#"):
            plan.append((number, command))
    return plan


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("plan", type=Path)
    p.add_argument("--lanes", type=int, default=2, help="commands at a time (one per core)")
    p.add_argument("--log-dir", type=Path, default=ROOT / "runs" / "plan")
    p.add_argument("--dry-run", action="store_true", help="print the plan and exit")
    p.add_argument("--no-pin", action="store_true",
                   help="do not pin lane k's commands to the k-th CPU")
    args = p.parse_args(argv)
    if args.lanes < 1:
        p.error(f"--lanes must be at least 1, got {args.lanes}")
    if not args.plan.is_file():
        p.error(f"no plan file {args.plan}")
    plan = read_plan(args.plan)
    if args.dry_run:
        for number, command in plan:
            print(f"{number:4d}  {command}")
        return 0
    args.log_dir.mkdir(parents=True, exist_ok=True)
    cpus = sorted(os.sched_getaffinity(0))
    pin = not args.no_pin and args.lanes <= len(cpus)
    if not args.no_pin and not pin:
        print(f"{args.lanes} lanes on {len(cpus)} CPUs: commands are not pinned", flush=True)

    stopping: list[int] = []

    def stop(signum: int, _frame: object) -> None:
        stopping.append(signum)

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    started: set[str] = set()

    def pending() -> list[tuple[int, str]]:
        nonlocal plan
        with contextlib.suppress(OSError, UnicodeDecodeError):  # mid-edit: keep the last plan
            plan = read_plan(args.plan)
        return [(n, c) for n, c in plan if c not in started]

    running: dict[subprocess.Popen[bytes], tuple[int, str, int]] = {}  # line, command, lane
    failed: list[str] = []
    while (running or pending()) and not stopping:
        while len(running) < args.lanes and (todo := pending()):
            number, command = todo[0]
            lane = min(set(range(args.lanes)) - {lane for _, _, lane in running.values()})
            cpu = {cpus[lane]} if pin else None
            started.add(command)
            # The child keeps its own copy of the log's descriptor; ours closes at once.
            with (args.log_dir / f"line{number}.log").open("ab") as log:
                log.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} $ {command}\n".encode())
                log.flush()
                # A process group per command: the stop signal reaches all it starts.
                proc = subprocess.Popen(
                    ["bash", "-c", command], cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                    start_new_session=True,
                    preexec_fn=None if cpu is None else partial(os.sched_setaffinity, 0, cpu))
            running[proc] = (number, command, lane)
            where = f" CPU {cpus[lane]}:" if pin else ""
            print(f"{time.strftime('%H:%M:%S')}{where} start line {number}: {command}",
                  flush=True)
        time.sleep(1.0)
        for proc in [q for q in running if q.poll() is not None]:
            number, command, _ = running.pop(proc)
            print(f"{time.strftime('%H:%M:%S')} line {number} exit {proc.returncode}",
                  flush=True)
            if proc.returncode != 0:
                failed.append(f"line {number} (exit {proc.returncode}): {command}")
    if stopping:
        for proc in running:
            with contextlib.suppress(ProcessLookupError):  # it ended meanwhile
                os.killpg(proc.pid, signal.SIGTERM)
        for proc, (number, _, _) in running.items():
            proc.wait()
            print(f"{time.strftime('%H:%M:%S')} line {number} stopped (exit {proc.returncode})",
                  flush=True)
        print(f"stopped by signal {stopping[0]}; {len(pending())} command(s) not started",
              flush=True)
        return 130 if stopping[0] == signal.SIGINT else 143
    for line in failed:
        print(f"failed: {line}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

