"""TD3's defaults on the short MuJoCo tasks: the paper's values against the author's current
ones, 3 seeds, 50k steps each; resumable.

    python benchmarks/td3_defaults.py --workers 2                  # 4 envs x 2 learners x 3 seeds
    python benchmarks/td3_defaults.py --envs Reacher --seeds 0     # a part of it

Which values should ``algo=td3`` ship? Two candidates, differing in exactly the values the
TD3 author changed after the paper:

- ``td3_paper``: Fujimoto et al. (2018), Sec. 6.1 and Table 3: actor and critics 400-300,
  batch 100, Adam 1e-3 (``algo=td3``'s defaults until this comparison; now ``algo=td3_paper``);
- ``td3_current``: the author's reference code since its update (github.com/sfujimoto/TD3,
  ``TD3.py`` and ``main.py``): 256-256, batch 256, Adam 3e-4 (``algo=td3``'s defaults since
  this comparison: configs/algo/td3.yaml gives the results).

Everything else is the same on both sides and given on the command line, so a tuned file
(tuned/td3_Hopper.yaml) changes neither: 1,000 random-action steps first (the paper's;
the reference code's 25,000 would be half of this budget), N(0, 0.1) exploration noise, and
TD3's smoothing, delay and tau from configs/algo/td3.yaml. The tasks are the short ones
outside the README's 1M-step benchmarks: InvertedPendulum, InvertedDoublePendulum, Reacher,
Hopper (Gymnasium v5).

"Robust" is read off two columns: the seeds that reached the env's stated return (below)
within the budget, and the final evaluation's spread. Each (env, learner, seed) is one
ordinary ``python -m drlzoo.train`` run with one torch thread, evaluated every 2,500 steps
(10 deterministic episodes) and checkpointed with its replay six times a run; its record
goes to ``benchmarks/results/td3_defaults_50k/<env>_<learner>_seed<k>.json`` when it
finishes, and the report ``td3_defaults_50k.md`` with one curves PNG per env is rewritten.
Finished runs are skipped and a cut run continues from its checkpoint, so the same command
continues an interrupted benchmark.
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
    train_and_record,
)

RESULTS = Path(__file__).resolve().parent / "results"
NAME = "td3_defaults_50k"
STEPS = 50_000

# The values both learners share, stated so that no tuned file decides them.
SHARED = ["algo=td3", "algo.learning_starts=1000", "algo.exploration_noise=0.1",
          "algo.train_freq=1", "algo.gradient_steps=1"]
LEARNERS: dict[str, list[str]] = {
    "td3_paper": [*SHARED, "algo.hidden_sizes=[400,300]", "algo.batch_size=100",
                  "algo.actor_lr=0.001", "algo.critic_lr=0.001"],
    "td3_current": [*SHARED, "algo.hidden_sizes=[256,256]", "algo.batch_size=256",
                    "algo.actor_lr=0.0003", "algo.critic_lr=0.0003"],
}

# env -> the return whose first crossing counts as solved. InvertedPendulum: the maximum
# (1,000 steps balanced); InvertedDoublePendulum: 9,000 of the ~9,350 maximum (Gymnasium's
# reward threshold is 9,100); Reacher: -5 (Gymnasium's threshold is -3.75); Hopper: 1,000,
# hopping forward for a while without falling, where the TD3 paper's curves stand at 50k.
ENVS: dict[str, float] = {
    "InvertedPendulum": 1000.0,
    "InvertedDoublePendulum": 9000.0,
    "Reacher": -5.0,
    "Hopper": 1000.0,
}


def write_report(argv: list[str]) -> Path:
    """Rewrites ``td3_defaults_50k.md`` and its per-env PNGs from the records there."""
    runs = load_records(RESULTS / NAME)
    lines = [
        f"# TD3 defaults: the paper's against the author's current, {STEPS // 1000}k steps",
        "",
        *provenance_lines("td3_defaults.py", argv, runs),
        "- td3_paper: 400-300, batch 100, lr 1e-3; td3_current: 256-256, batch 256, lr 3e-4; "
        "both 1,000 random steps first, N(0, 0.1) exploration (the script's docstring says why)",
        "- Final: the deterministic evaluation (10 episodes) at the last step, mean ± std over "
        "seeds. Reached: the seeds whose evaluation reached the env's stated return, with the "
        "first step at or above it (never: not within the budget).",
    ]
    for env, target in ENVS.items():
        per_env = {lr: runs.get(f"{env}_{lr}", []) for lr in LEARNERS}
        lines += ["", f"## {env}-v5 (stated return {target:g})", "",
                  *LEARNER_HEADER.format(target=target).splitlines(),
                  *(learner_row(lr, recs, target) for lr, recs in per_env.items())]
        if any(per_env.values()):
            png = plot_median_curves(per_env, list(LEARNERS), f"{env}-v5: TD3 defaults",
                                     RESULTS / f"{NAME}_{env}.png", hline=target)
            lines += ["", f"![{env} eval curves]({png.name})"]
    lines += ["", f"Per-run summaries and eval curves: [`benchmarks/results/{NAME}/`]({NAME}/).",
              ""]
    path = RESULTS / f"{NAME}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--envs", nargs="+", default=list(ENVS), choices=list(ENVS))
    p.add_argument("--learners", nargs="+", default=list(LEARNERS), choices=list(LEARNERS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--runs-root", type=Path, default=Path("runs/benchmarks/td3_defaults"))
    argv = sys.argv[1:]
    args = p.parse_args()
    out_dir = RESULTS / NAME
    out_dir.mkdir(parents=True, exist_ok=True)
    # Seed-major, then env: after a cut every env has the same seeds done, both learners.
    todo = [(env, lr, s) for s in args.seeds for env in args.envs for lr in args.learners
            if not (out_dir / f"{env}_{lr}_seed{s}.json").exists()]
    print(f"{len(todo)} runs to do, results in {out_dir}", flush=True)

    def run(env: str, learner: str, seed: int) -> dict:
        overrides = [*LEARNERS[learner], f"env={env}", f"seed={seed}", f"total_steps={STEPS}",
                     "eval.every=2500", f"checkpoint.every={STEPS // 6}"]
        return train_and_record(overrides, args.runs_root / env / learner / f"seed{seed}",
                                out_dir / f"{env}_{learner}_seed{seed}.json", args.workers)

    run_all([(f"{env} {lr} seed {s}", partial(run, env, lr, s)) for env, lr, s in todo],
            args.workers, lambda: write_report(argv))

if __name__ == "__main__":
    main()
