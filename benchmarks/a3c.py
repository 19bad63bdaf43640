"""A3C benchmarks (Mnih et al. 2016): scaling over workers, wall clock to solve CartPole
against A2C, and returns next to A2C at equal env steps; resumable.

    python benchmarks/a3c.py scaling --reps 3                  # CartPole-v1, 1 vs 2 workers
    python benchmarks/a3c.py solve --seeds 0 1 2               # time to >= 475, A3C vs A2C
    python benchmarks/a3c.py returns --env InvertedPendulum    # 3 seeds, A3C vs A2C

``scaling``: env steps per second of ``algo=a3c env=CartPole`` with ``algo.workers`` 1 and 2
(``--workers-list``), each a fresh ``python -m drlzoo.train`` of ``--steps`` steps with
evaluation only at the end; the rate is the median of the run's own ``perf/sps`` scalars
after its first two log intervals (worker start-up excluded). The counts alternate
(1 2 1 2 ...) so that drift in a shared machine's speed hits both. The issue's goal on a
2-core machine: 2 workers >= 1.7x one worker.

``solve``: the wall clock each learner needs to reach a deterministic evaluation >= 475 on
CartPole-v1 (10 episodes every 10,000 steps, ``eval.stop_return=475``, at most 500,000
steps): ``a3c`` (2 workers, tuned/a3c_CartPole.yaml) against ``a2c`` with 2 envs and the
same ``n_steps`` (5), its shipped values otherwise. One run at a time: A3C uses both cores.

``returns``: ``a3c`` with 2 workers next to ``a2c`` (its shipped values for the env, tuned/
where they exist) at the same env-step budget, 3 seeds, one run at a time. A run cut by a
stop signal continues from its checkpoint when the command is run again (``scaling`` and
``solve`` restart it: their figure is wall-clock).

Each run's summary and eval curve go to ``benchmarks/results/a3c_<mode>_<env>/`` as JSON
when it finishes, and ``<name>.md`` is rewritten; runs whose JSON exists are skipped.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, load_records, machine, train_and_record

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"
LOG_EVERY = 2000

LEARNERS: dict[str, list[str]] = {
    "a3c": ["algo=a3c", "algo.workers=2"],
    "a2c": ["algo=a2c", "algo.num_envs=2", "algo.n_steps=5"],
}
BUDGETS = {"CartPole": 500_000, "InvertedPendulum": 200_000, "HalfCheetah": 1_000_000}


def scaling_rate(workers: int, steps: int) -> float:
    """Median ``perf/sps`` of one A3C CartPole run with ``workers`` workers."""
    from drlzoo.analysis.data import read_scalars

    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        cmd = [sys.executable, "-m", "drlzoo.train", "algo=a3c", "env=CartPole",
               f"algo.workers={workers}", f"total_steps={steps}", "eval.every=0",
               "eval.episodes=1", f"log.every={LOG_EVERY}", "checkpoint.every=0",
               "log.progress=false", f"hydra.run.dir={run_dir}"]
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        if out.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{out.stderr[-3000:]}")
        at, sps = read_scalars(run_dir, "perf/sps")
    steady = sps[at > 2 * LOG_EVERY]
    if steady.size == 0:
        raise RuntimeError("no perf/sps scalar after start-up; raise --steps")
    return float(np.median(steady))


def scaling(args: argparse.Namespace) -> Path:
    rates: dict[int, list[float]] = {w: [] for w in args.workers_list}
    for rep in range(args.reps):
        for w in args.workers_list:
            rates[w].append(scaling_rate(w, args.steps))
            print(f"rep {rep} workers={w}: {rates[w][-1]:.0f} env steps/s", flush=True)
    med = {w: statistics.median(r) for w, r in rates.items()}
    base = med[min(med)]
    lines = [
        "# A3C scaling over workers: CartPole-v1",
        "",
        f"- Command: `python benchmarks/a3c.py scaling --reps {args.reps} --steps {args.steps} "
        f"--workers-list {' '.join(map(str, args.workers_list))}`; drlzoo commit {git_commit()}",
        f"- Machine: {machine()}; one torch thread per worker",
        f"- Each rate: the median `perf/sps` of one run ({args.steps} env steps summed over the "
        f"workers, logged every {LOG_EVERY}, the first two intervals left out), then the "
        "median over the reps, which alternate between worker counts.",
        "",
        "| workers | env steps/s (median) | per rep | speed-up |",
        "|---|---|---|---|",
    ]
    for w, r in rates.items():
        lines.append(f"| {w} | {med[w]:.0f} | {', '.join(f'{x:.0f}' for x in r)} "
                     f"| {med[w] / base:.2f}x |")
    lines.append("")
    path = RESULTS / "a3c_scaling_CartPole.md"
    path.write_text("\n".join(lines))
    return path


def runs(args: argparse.Namespace, mode: str, env: str) -> Path:
    name = f"a3c_{mode}_{env}"
    out_dir = RESULTS / name
    out_dir.mkdir(parents=True, exist_ok=True)
    steps = args.steps or BUDGETS[env]
    extra = ["eval.stop_return=475", "eval.every=10000"] if mode == "solve" else []
    for seed in args.seeds:
        for learner, overrides in LEARNERS.items():
            record = out_dir / f"{learner}_seed{seed}.json"
            if record.exists():
                continue
            rec = train_and_record(
                [*overrides, f"env={env}", f"seed={seed}", f"total_steps={steps}", *extra],
                args.runs_root / name / learner / f"seed{seed}", record, workers=1,
                # A wall-clock figure must be one uninterrupted run; a return at a step
                # budget may continue a run cut at a session's end (for A3C not bitwise:
                # its workers are asynchronous; the record says "resumed").
                continue_cut=mode == "returns")
            sm = rec["summary"]
            print(f"{learner} seed {seed}: {sm['steps_done']} steps, final eval "
                  f"{sm['final_eval_return_mean']:.1f}, {sm['wall_time_s']:.0f} s", flush=True)
            write_report(name, mode, env, steps)
    return write_report(name, mode, env, steps)


def write_report(name: str, mode: str, env: str, steps: int) -> Path:
    recs = load_records(RESULTS / name)
    records = [r for rs in recs.values() for r in rs]
    lines = [
        f"# A3C vs A2C, {env}: {'wall clock to 475' if mode == 'solve' else 'returns'}",
        "",
        f"- Command: `python benchmarks/a3c.py {mode} --env {env}`; each run's own command "
        "is in its JSON",
        *[f"- Machine: {m}" for m in sorted({r["machine"] for r in records})],
        f"- drlzoo commits: {', '.join(sorted({r['commit'] for r in records})) or '—'}; one "
        "run of this benchmark at a time (other jobs may have shared the cores: "
        "benchmarks/README.md says which)",
        *([f"- Continued after a cut: {', '.join(resumed)}"]
          if (resumed := [f"{r['summary']['algo']} seed {r['summary']['seed']}"
                          for r in records if r.get("resumed")]) else []),
        "- Learners: " + "; ".join(f"`{k}`: `{' '.join(v)}`" for k, v in LEARNERS.items()),
        "",
    ]
    if mode == "solve":
        lines += ["| learner | seeds | wall time to >= 475, per seed (s) | median (s) "
                  "| env steps, per seed | reached |", "|---|---|---|---|---|---|"]
        for learner in LEARNERS:
            rs = recs.get(learner, [])
            walls = [r["summary"]["wall_time_s"] for r in rs]
            lines.append(
                f"| {learner} | {len(rs)} | {', '.join(f'{w:.0f}' for w in walls) or '—'} "
                f"| {statistics.median(walls) if walls else float('nan'):.0f} "
                f"| {', '.join(str(r['summary']['steps_done']) for r in rs) or '—'} "
                f"| {sum(bool(r['summary'].get('target_reached')) for r in rs)}/{len(rs)} |")
    else:
        lines += [f"| learner | seeds | final eval at {steps}, mean ± std | per seed "
                  "| wall time per seed (min) |", "|---|---|---|---|---|"]
        for learner in LEARNERS:
            rs = recs.get(learner, [])
            finals = [r["summary"]["final_eval_return_mean"] for r in rs]
            spread = statistics.stdev(finals) if len(finals) > 1 else 0.0
            mean = f"{statistics.mean(finals):.1f} ± {spread:.1f}" if finals else "—"
            minutes = ", ".join(str(round(r["summary"]["wall_time_s"] / 60)) for r in rs)
            lines.append(f"| {learner} | {len(rs)} | {mean} "
                         f"| {', '.join(f'{f:.0f}' for f in finals) or '—'} | {minutes} |")
    lines += ["", f"Per-run summaries and eval curves: [`benchmarks/results/{name}/`]({name}/).",
              ""]
    path = RESULTS / f"{name}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("mode", choices=["scaling", "solve", "returns"])
    p.add_argument("--env", default="CartPole", choices=list(BUDGETS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--steps", type=int, default=None,
                   help="scaling: steps per measurement (default 40000); else the budget")
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--workers-list", nargs="+", type=int, default=[1, 2])
    p.add_argument("--runs-root", type=Path, default=Path("runs/benchmarks/a3c"))
    args = p.parse_args()
    if args.mode == "scaling":
        args.steps = args.steps or 40_000
        path = scaling(args)
    else:
        if args.mode == "solve" and args.env != "CartPole":
            p.error("solve is defined on CartPole (>= 475)")
        path = runs(args, args.mode, args.env)
    print(path.read_text())


if __name__ == "__main__":
    main()
