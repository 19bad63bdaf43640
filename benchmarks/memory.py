"""Memory benchmark: DRQN against memory-less DQN where memory matters; resumable.

    python benchmarks/memory.py --seeds 0 1 2 --steps 300000 --workers 2

CartPoleNoVel (CartPole-v1 seeing cart position and pole angle only), four learners:

- ``drqn``: ``algo=drqn env=CartPoleNoVel`` (its tuned values, tuned/drqn_CartPoleNoVel.yaml);
- ``dqn_masked``: ``algo=dqn env=CartPoleNoVel``, the same observations without memory;
- ``dqn_stack4``: the same with ``env.frame_stack=4`` (the last 4 observations: velocities
  can be read off differences, the classic fix of a memory-less agent);
- ``dqn_full``: ``algo=dqn env=CartPole``, the full state, for scale.

All DQN runs use DQN's CartPole values (tuned/dqn_CartPole.yaml); on CartPoleNoVel with the
running observation normalisation DRQN has there too (tuned/dqn_CartPoleNoVel.yaml), so
the masked learners differ only in memory. ``dqn_full`` is DQN's plain CartPole setting.

Each (learner, seed) is one ordinary ``python -m drlzoo.train`` run with one torch thread;
its summary and eval curve go to ``benchmarks/results/<name>/<learner>_seed<k>.json`` when
it finishes, and the report ``<name>.md`` and the curves ``<name>.png`` are rewritten. Runs
whose JSON exists are skipped, so the same command continues an interrupted benchmark.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import (
    load_records,
    plot_median_curves,
    provenance_lines,
    run_all,
    train_and_record,
)

RESULTS = Path(__file__).resolve().parent / "results"

LEARNERS: dict[str, list[str]] = {
    "drqn": ["algo=drqn", "env=CartPoleNoVel"],
    "dqn_masked": ["algo=dqn", "env=CartPoleNoVel"],
    "dqn_stack4": ["algo=dqn", "env=CartPoleNoVel", "env.frame_stack=4"],
    "dqn_full": ["algo=dqn", "env=CartPole"],
}

# For scale (not run here): what others report on stateless CartPole.
CONTEXT = (
    "For scale: memory-less policies plateau near 150-160 steps on POPGym's stateless "
    "CartPole even after 15M PPO steps; SB3 contrib's RecurrentPPO reaches 500 on "
    "CartPoleNoVel within 100k steps (its rl-zoo benchmark); RLlib tests R2D2 on stateless "
    "CartPole against 150 within 1M steps."
)


def run_one(learner: str, seed: int, steps: int, runs_root: Path, out_dir: Path,
            workers: int, extra: list[str] | None = None) -> dict:
    """One (learner, seed). ``extra``: more overrides for a tuning trial (with its own
    ``--name``); ``checkpoint.buffer=true`` among them makes a cut-off trial resumable."""
    extra = extra or []
    buffer = [] if any(o.startswith("checkpoint.buffer=") for o in extra) else \
        ["checkpoint.buffer=false"]
    return train_and_record(
        [*LEARNERS[learner], f"seed={seed}", f"total_steps={steps}", *buffer, *extra],
        runs_root / learner / f"seed{seed}", out_dir / f"{learner}_seed{seed}.json", workers)


def plot(name: str, runs: dict[str, list[dict]]) -> Path:
    return plot_median_curves(runs, list(LEARNERS), "CartPoleNoVel: memory vs none",
                              RESULTS / f"{name}.png", hline=500)


def write_report(name: str, argv: list[str]) -> Path:
    out_dir = RESULTS / name
    runs = load_records(out_dir)
    lines = [
        "# Memory benchmark: CartPoleNoVel",
        "",
        *provenance_lines("memory.py", argv, runs),
        "- Score: the final deterministic evaluation (10 episodes) at the last step; the "
        "median and the per-seed values over seeds. Best: the best evaluation of the run "
        "(every 5,000 steps).",
        "",
        "| learner | observations | seeds | final eval, median | per seed | best eval, median "
        "| wall time per seed | steps/s per seed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for learner, overrides in LEARNERS.items():
        recs = runs.get(learner, [])
        obs = " ".join(o for o in overrides if not o.startswith("algo="))
        if not recs:
            lines.append(f"| {learner} | `{obs}` | 0 | — | — | — | — | — |")
            continue
        finals = [r["summary"]["final_eval_return_mean"] for r in recs]
        bests = [r["summary"]["best_eval_return_mean"] for r in recs]
        per_seed = ", ".join(f"{r['summary']['seed']}: {f:.0f}"
                             for r, f in zip(recs, finals, strict=True))
        walls = ", ".join(f"{r['summary']['wall_time_s'] / 60:.0f} min" for r in recs)
        sps = ", ".join(f"{r['summary']['sps']:.0f}" for r in recs)
        lines.append(
            f"| {learner} | `{obs}` | {len(recs)} | {statistics.median(finals):.1f} "
            f"| {per_seed} | {statistics.median(bests):.1f} "
            f"| {walls} | {sps} |"
        )
    png = plot(name, runs)
    lines += ["", f"![eval curves]({png.name})", "", CONTEXT, "",
              f"Per-run summaries and eval curves: [`benchmarks/results/{name}/`]({name}/).", ""]
    path = RESULTS / f"{name}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--steps", type=int, default=300_000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--name", default=None, help="results name (default cartpolenovel_<k>k)")
    p.add_argument("--runs-root", type=Path, default=Path("runs/benchmarks/memory"))
    p.add_argument("--extra", nargs="*", default=[],
                   help="more trainer overrides for a tuning trial, e.g. --learners drqn "
                        "--name drqn_burnin4 --extra algo.burn_in=4 algo.seq_len=14")
    argv = sys.argv[1:]
    args = p.parse_args()
    name = args.name or f"cartpolenovel_{args.steps // 1000}k"
    out_dir = RESULTS / name
    out_dir.mkdir(parents=True, exist_ok=True)
    # Learner by learner, in the order given: DRQN and memory-less DQN (the two the goals
    # are about) finish all their seeds first if the benchmark is cut off.
    todo = [(lr, s) for lr in args.learners for s in args.seeds
            if not (out_dir / f"{lr}_seed{s}.json").exists()]
    print(f"{len(todo)} runs to do, results in {out_dir}", flush=True)
    run_all([(f"{lr} seed {s}", partial(run_one, lr, s, args.steps, args.runs_root / name,
                                         out_dir, args.workers, args.extra))
             for lr, s in todo], args.workers, lambda: write_report(name, argv))
    if not todo:  # every run done already: the report is rewritten from the JSONs
        print(f"report: {write_report(name, argv)}", flush=True)


if __name__ == "__main__":
    main()
