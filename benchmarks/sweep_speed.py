"""A 4-job sweep in parallel (Hydra's joblib launcher) vs the same 4 jobs one after another.

    python benchmarks/sweep_speed.py                # TD3 and SAC x seeds 0, 1 on Pendulum-v1
    python benchmarks/sweep_speed.py --steps 5000 --reps 2

Both commands are the same ``python -m drlzoo.train -m algo=td3,sac seed=0,1 ...`` multirun;
only the launcher differs: Hydra's basic launcher runs the jobs one after another in one
process, ``hydra/launcher=joblib`` runs them in parallel worker processes (one per core,
one torch thread per job). The goal on a 2-core machine is a parallel wall time <= 0.6 x the
sequential one (perfect scaling would be 0.5). Reps alternate the order of the two commands,
so drift in a shared machine's speed hits both; the report quotes medians. Run it on an
otherwise idle machine: a background job takes a core away from the parallel sweep.
Writes ``benchmarks/results/sweep_speed.md``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine

RESULTS = Path(__file__).resolve().parent / "results"


def sweep(launcher: str, steps: int, root: Path) -> float:
    """Wall time of one 4-job multirun with ``launcher`` (basic | joblib)."""
    sweep_dir = Path(tempfile.mkdtemp(prefix=f"sweep_{launcher}_"))
    cmd = [sys.executable, "-m", "drlzoo.train", "-m", f"hydra/launcher={launcher}",
           "algo=td3,sac", "env=Pendulum", "seed=0,1", f"total_steps={steps}",
           "eval.every=0", "eval.episodes=1", "log.progress=false",
           f"hydra.sweep.dir={sweep_dir}"]
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root)
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr[-3000:]}")
    done = [json.loads(p.read_text()) for p in sweep_dir.rglob("summary.json")]
    if len(done) != 4 or any(s["status"] != "completed" for s in done):
        raise RuntimeError(f"{sweep_dir}: expected 4 completed runs, found {len(done)}")
    return wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--steps", type=int, default=5000, help="env steps per job")
    p.add_argument("--reps", type=int, default=2)
    args = p.parse_args()
    root = Path(__file__).resolve().parent.parent
    t0 = time.time()
    times: dict[str, list[float]] = {"basic": [], "joblib": []}
    for rep in range(args.reps):
        for launcher in (["basic", "joblib"] if rep % 2 == 0 else ["joblib", "basic"]):
            times[launcher].append(sweep(launcher, args.steps, root))
            print(f"rep {rep} {launcher}: {times[launcher][-1]:.1f} s", flush=True)
    seq, par = statistics.median(times["basic"]), statistics.median(times["joblib"])
    lines = [
        "# Sweep speed: 4 jobs in parallel (joblib launcher) vs one after another",
        "",
        f"- Command: `python benchmarks/sweep_speed.py {' '.join(sys.argv[1:])}`".rstrip(),
        f"- Machine: {machine()}",
        f"- drlzoo commit: {git_commit()}; finished {time.strftime('%Y-%m-%d %H:%M')}, "
        f"{(time.time() - t0) / 60:.1f} min",
        f"- Jobs: `python -m drlzoo.train -m algo=td3,sac env=Pendulum seed=0,1 "
        f"total_steps={args.steps} eval.every=0 eval.episodes=1` (4 jobs, one torch thread "
        "each); sequential = Hydra's basic launcher, parallel = `hydra/launcher=joblib` "
        f"(n_jobs = all cores). Wall time of the whole command, {args.reps} reps alternating, "
        "medians.",
        "",
        "| launcher | wall time (median) | reps |",
        "|---|---|---|",
        f"| basic (one after another) | {seq:.1f} s | {[round(x, 1) for x in times['basic']]} |",
        f"| joblib (parallel) | {par:.1f} s | {[round(x, 1) for x in times['joblib']]} |",
        "",
        f"Parallel / sequential: **{par / seq:.2f}** (goal <= 0.6; 0.5 = perfect on 2 cores).",
        "",
    ]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "sweep_speed.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
