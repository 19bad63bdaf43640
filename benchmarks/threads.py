"""What ``threads=auto`` should mean: torch thread counts for one run and for two at once.

    python benchmarks/threads.py                          # td3 and dqn, 2 rounds
    python benchmarks/threads.py --algos td3 --rounds 3 --steps td3=8000

Whole ``drlzoo.train`` processes, with the task, network sizes and schedule of
``benchmarks/speed.py``'s specs, on the first two cores (``taskset -c 0,1``), in two
situations:

- **single**: one training process has both cores (a user's one run);
- **pair**: two identical processes run at once, one per seed (a 2-job sweep, ``pytest -n 2``,
  or two runs started in two terminals).

and three thread settings per process:

- ``1``: ``threads=1``;
- ``2``: ``threads=2`` (torch's default on this machine), OpenMP's default wait policy, under
  which a thread that reaches a barrier spins before it sleeps;
- ``2 passive``: ``threads=2`` with ``OMP_WAIT_POLICY=PASSIVE``, so waiting threads sleep.

The rate of a process is its steady state, as in ``speed.py``: every setting runs N and N/4
steps, and ``(N - N/4) / (t_N - t_N/4)`` cancels start-up and the random warm-up. In the pair
situation both processes of a size start together and t is their mean wall time; the rate
given is per process, and "total" is the two together. Rounds rotate the settings' order;
medians over rounds are reported.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine
from benchmarks.speed import (
    SPECS,
    checked_steps,
    drlzoo_overrides,
    quarter,
    round_order,
    steady_rate,
)

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
SETTINGS: dict[str, tuple[int, dict[str, str]]] = {
    "1": (1, {}),
    "2": (2, {}),
    "2 passive": (2, {"OMP_WAIT_POLICY": "PASSIVE"}),
}
SITUATIONS = {"single": 1, "pair": 2}
DEFAULT_STEPS = {"td3": 6000, "sac": 4000, "dqn": 40000}


def command(spec_key: str, steps: int, threads: int, seed: int, run_dir: str) -> list[str]:
    spec = SPECS[spec_key]
    return ["taskset", "-c", "0,1", sys.executable, "-m", "drlzoo.train",
            *drlzoo_overrides(spec), f"total_steps={steps}", f"seed={seed}",
            f"threads={threads}", "device=cpu", "eval.every=0", "eval.episodes=1",
            "checkpoint.every=0", "checkpoint.buffer=false", "log.progress=false",
            f"hydra.run.dir={run_dir}"]


def timed_jobs(spec_key: str, steps: int, setting: str, jobs: int) -> float:
    """Mean wall seconds of ``jobs`` identical processes (seeds 0, 1, ...) started together."""
    threads, extra_env = SETTINGS[setting]
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads),
           **extra_env}
    if "OMP_WAIT_POLICY" not in extra_env:
        env.pop("OMP_WAIT_POLICY", None)
    dirs = [tempfile.mkdtemp(prefix=f"threads_{spec_key}_") for _ in range(jobs)]
    try:
        t0 = time.perf_counter()
        procs = [subprocess.Popen(command(spec_key, steps, threads, seed, d), cwd=ROOT, env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for seed, d in enumerate(dirs)]
        walls = []
        for p in procs:
            _, err = p.communicate()
            walls.append(time.perf_counter() - t0)
            if p.returncode != 0:
                raise RuntimeError(f"{spec_key} {setting} ({steps} steps) failed, exit "
                                   f"{p.returncode}:\n{err[-3000:]}")
    finally:
        for d in dirs:
            shutil.rmtree(d, ignore_errors=True)
    return statistics.mean(walls)


def measure(spec_key: str, n: int, rounds: int) -> list[dict]:
    runs = []
    settings = tuple(SETTINGS)
    for r in range(rounds):
        for situation, jobs in SITUATIONS.items():
            for setting in round_order(settings, r):
                walls = {}
                for steps in ([quarter(n), n] if r % 2 == 0 else [n, quarter(n)]):
                    walls[steps] = timed_jobs(spec_key, steps, setting, jobs)
                rate = steady_rate(n, walls[n], quarter(n), walls[quarter(n)])
                runs.append({"algo": spec_key, "round": r, "situation": situation,
                             "setting": setting, "n": n, "wall_n": round(walls[n], 2),
                             "wall_quarter": round(walls[quarter(n)], 2),
                             "steady_per_process": round(rate, 1)})
                print(f"{spec_key} round {r} {situation:6s} threads {setting:9s}: "
                      f"{rate:8.1f} steps/s per process (N {walls[n]:.1f} s, "
                      f"N/4 {walls[quarter(n)]:.1f} s)", flush=True)
    return runs


def render(runs: list[dict], argv: list[str]) -> str:
    lines = ["# Torch threads for one run and for two runs at once", "",
             f"Command: `python benchmarks/threads.py {' '.join(argv)}`. Commit {git_commit()}.",
             f"Machine: {machine()}. Steady-state env steps/s per training process, median "
             "over rounds (every run in the JSON next to this file).", "",
             "| algo, task | situation | threads 1 | threads 2 | threads 2, OMP passive |",
             "|---|---|---|---|---|"]
    for algo in dict.fromkeys(r["algo"] for r in runs):
        spec = SPECS[algo]
        for situation, jobs in SITUATIONS.items():
            cells = []
            for setting in SETTINGS:
                rates = [r["steady_per_process"] for r in runs if r["algo"] == algo
                         and r["situation"] == situation and r["setting"] == setting]
                med = statistics.median(rates)
                cells.append(f"{med:,.0f}" + (f" (total {jobs * med:,.0f})" if jobs > 1 else ""))
            label = "one run" if jobs == 1 else "two runs at once"
            lines.append(f"| {algo.upper()}, {spec.task} | {label} | " + " | ".join(cells) + " |")
    algos = ", ".join(dict.fromkeys(r["algo"] for r in runs))
    lines += ["", f"Settings: as `benchmarks/speed.py`'s `{algos}` specs (drlzoo side), N from "
              "the JSON, seeds 0 (and 1 for the second process).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algos", nargs="+", default=["td3", "dqn"], choices=sorted(DEFAULT_STEPS))
    ap.add_argument("--steps", nargs="*", default=[], help="algo=N overrides, e.g. td3=8000")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", type=Path, default=RESULTS / "threads.md")
    args = ap.parse_args(argv)
    if (os.cpu_count() or 1) < 2:
        ap.error("needs at least 2 cores")
    steps = dict(DEFAULT_STEPS)
    for tok in args.steps:
        key, _, val = tok.partition("=")
        if key not in steps or not val.isdigit():
            ap.error(f"--steps takes algo=N with algo one of {sorted(steps)}, got {tok!r}")
        steps[key] = int(val)
    runs = []
    for algo in args.algos:
        runs += measure(algo, checked_steps(SPECS[algo], steps[algo]), args.rounds)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(
        {"machine": machine(), "commit": git_commit(), "argv": argv, "runs": runs}, indent=1))
    args.out.write_text(render(runs, argv))
    print(args.out.read_text())


if __name__ == "__main__":
    main()
