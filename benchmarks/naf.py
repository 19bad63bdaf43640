"""NAF benchmark: NAF, NAF with imagination rollouts and DDPG, 3 seeds; resumable.

    python benchmarks/naf.py --env Pendulum --workers 2              # 30k steps
    python benchmarks/naf.py --env InvertedPendulum --workers 2      # 50k steps
    python benchmarks/naf.py --env HalfCheetah --workers 2           # 100k steps

Gu et al. (2016) claim NAF matches or beats DDPG on most of their tasks and that imagination
rollouts help most early in training. Three learners, each with its shipped defaults:

- ``naf``: ``algo=naf`` (configs/algo/naf.yaml);
- ``naf_imagination``: ``algo=naf algo.imagination=true`` (the model-based acceleration);
- ``ddpg``: ``algo=ddpg`` (configs/algo/ddpg.yaml).

Each (learner, seed) is one ordinary ``python -m drlzoo.train`` run with one torch thread,
evaluated every ``--eval-every`` steps (10 deterministic episodes); its summary and eval
curve go to ``benchmarks/results/naf_<env>_<k>k/<learner>_seed<k>.json`` when it finishes,
and the report ``.md`` (final evaluation mean ± std over seeds, and the steps each seed
needed to reach the env's stated return) and the curves ``.png`` are rewritten. Runs whose
JSON exists are skipped, and a run that was cut off continues from its last checkpoint
(written six times a run, replay included), so the same command continues an interrupted
benchmark.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import (
    LEARNER_HEADER,
    learner_row,
    load_records,
    plot_median_curves,
    provenance_lines,
    run_all,
    steps_to,
    train_and_record,
)

RESULTS = Path(__file__).resolve().parent / "results"

LEARNERS: dict[str, list[str]] = {
    "naf": ["algo=naf"],
    "naf_imagination": ["algo=naf", "algo.imagination=true"],
    "ddpg": ["algo=ddpg"],
}

# env -> (default steps, the return whose first crossing is reported). Pendulum: the learning
# test's bar for NAF; InvertedPendulum: the task's maximum (1,000 steps balanced);
# HalfCheetah: 3,000, about where the TD3 paper's DDPG stands at 100k steps.
ENVS: dict[str, tuple[int, float]] = {
    "Pendulum": (30_000, -300.0),
    "InvertedPendulum": (50_000, 1000.0),
    "HalfCheetah": (100_000, 3000.0),
}

# Lower marks, reported beside the stated return. HalfCheetah's were added after its runs
# (2026-12-21): no learner reached 3,000 within 100k steps, so that column could not say
# whether imagination learns sooner; 500 and 1,000 are marks every DDPG seed passes.
EARLY_MARKS: dict[str, tuple[float, ...]] = {"HalfCheetah": (500.0, 1000.0)}


def early_rows(runs: dict[str, list[dict]], marks: tuple[float, ...]) -> list[str]:
    """A table of the first evaluation step at or above each mark, per learner and seed."""
    lines = ["| learner | " + " | ".join(f"first step at ≥ {m:g}, per seed" for m in marks)
             + " |", "|---|" + "---|" * len(marks)]
    for learner in LEARNERS:
        recs = runs.get(learner, [])
        cells = [", ".join(f"{r['summary']['seed']}: {steps_to(r['eval_curve'], m) or 'never'}"
                           for r in recs) or "—" for m in marks]
        lines.append(f"| {learner} | " + " | ".join(cells) + " |")
    return lines


def write_report(name: str, env: str, target: float, argv: list[str]) -> Path:
    runs = load_records(RESULTS / name)
    lines = [
        f"# NAF benchmark: {env}",
        "",
        *provenance_lines("naf.py", argv, runs),
        "- Final: the deterministic evaluation (10 episodes) at the last step, mean ± std over "
        f"seeds. Steps to {target:g}: the first evaluation at or above it, per seed "
        "(never: not within the budget).",
        "",
        *LEARNER_HEADER.format(target=target).splitlines(),
    ]
    lines += [learner_row(learner, runs.get(learner, []), target) for learner in LEARNERS]
    if env in EARLY_MARKS:
        lines += ["", "Earlier marks (chosen after the runs; see `EARLY_MARKS` in naf.py):", "",
                  *early_rows(runs, EARLY_MARKS[env])]
    png = plot_median_curves(runs, list(LEARNERS), f"{env}: NAF, NAF + imagination, DDPG",
                             RESULTS / f"{name}.png", hline=target)
    lines += ["", f"![eval curves]({png.name})", "",
              f"Per-run summaries and eval curves: [`benchmarks/results/{name}/`]({name}/).", ""]
    path = RESULTS / f"{name}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", required=True, choices=list(ENVS))
    p.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--steps", type=int, default=None, help="default: the env's budget")
    p.add_argument("--eval-every", type=int, default=2500)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs-root", type=Path, default=Path("runs/benchmarks/naf"))
    argv = sys.argv[1:]
    args = p.parse_args()
    steps = args.steps or ENVS[args.env][0]
    name = f"naf_{args.env}_{steps // 1000}k"
    out_dir = RESULTS / name
    out_dir.mkdir(parents=True, exist_ok=True)
    # Seed-major: after a cut, every learner has the same seeds done.
    todo = [(lr, s) for s in args.seeds for lr in args.learners
            if not (out_dir / f"{lr}_seed{s}.json").exists()]
    print(f"{len(todo)} runs to do, results in {out_dir}", flush=True)

    def run(learner: str, seed: int) -> dict:
        overrides = [*LEARNERS[learner], f"env={args.env}", f"seed={seed}",
                     f"total_steps={steps}", f"eval.every={args.eval_every}",
                     # Checkpoints with the replay (small for these budgets) six times a
                     # run: a run cut off at a session's end continues exactly from its last.
                     f"checkpoint.every={steps // 6}"]
        return train_and_record(overrides, args.runs_root / name / learner / f"seed{seed}",
                                out_dir / f"{learner}_seed{seed}.json", args.workers)

    run_all([(f"{lr} seed {s}", partial(run, lr, s)) for lr, s in todo], args.workers,
            lambda: write_report(name, args.env, ENVS[args.env][1], argv))

if __name__ == "__main__":
    main()
