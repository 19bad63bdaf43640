"""Multi-seed returns benchmark against published numbers; resumable.

    python benchmarks/returns.py --env HalfCheetah --algos td3 sac --seeds 0 1 2 \
        --steps 100000 --workers 2 --name halfcheetah_100k

Each (algo, seed) is one ordinary ``python -m drlzoo.train`` run (one torch thread). Its
summary and eval curve are saved as ``benchmarks/results/<name>/<algo>_seed<k>.json`` the
moment it finishes, and ``benchmarks/results/<name>.md`` is rewritten; runs whose JSON exists
are skipped, so re-running the same command continues an interrupted benchmark.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.common import RESUMED_KEY, resumed_note, run_all, train_and_record

RESULTS = Path(__file__).resolve().parent / "results"

# Published means at the same budget; the TD3 authors' curves and
# Tianshou both report 10-seed means of deterministic evaluations.
PUBLISHED = {
    ("td3", "HalfCheetah", 100_000): "5513.5 ± 553.7 (TD3 authors' curves, v1, 10 seeds)",
    ("sac", "HalfCheetah", 100_000): "6514.6 ± 514.2 (Tianshou, v3, 10 seeds)",
    ("td3", "Hopper", 100_000): "659.5 ± 752.3 (TD3 authors' curves, v1, 10 seeds)",
    ("sac", "Hopper", 100_000): "2613.5 ± 990.8 (Tianshou, v3, 10 seeds)",
    ("dqn", "CartPole", 50_000): "500 (SB3 rl-zoo benchmark, 5e4 steps)",
    ("a2c", "HalfCheetah", 1_000_000): "3041.2 ± 157.3 (SB3 rl-zoo, v3)",
    ("a2c", "Hopper", 1_000_000): "733.5 ± 376.6 (SB3 rl-zoo, v3)",
    ("trpo", "HalfCheetah", 1_000_000): "1785.5 ± 68.7 (SB3 rl-zoo, sb3-contrib, v3)",
    ("trpo", "Hopper", 1_000_000): "3618.4 ± 356.8 (SB3 rl-zoo, sb3-contrib, v3)",
    ("ppo", "HalfCheetah", 1_000_000): "5819.1 ± 663.5 (SB3 rl-zoo, v3)",
    ("ppo", "Hopper", 1_000_000): "2410.4 ± 10.0 (SB3 rl-zoo, v3)",
}


def run_one(algo: str, env: str, seed: int, steps: int, runs_root: Path, extra: list[str],
            out_dir: Path, workers: int) -> dict:
    return train_and_record(
        [f"algo={algo}", f"env={env}", f"seed={seed}", f"total_steps={steps}", *extra],
        runs_root / env / algo / f"seed{seed}", out_dir / f"{algo}_seed{seed}.json", workers)


def write_report(name: str, args: argparse.Namespace, argv: list[str]) -> Path:
    out_dir = RESULTS / name
    done = sorted(out_dir.glob("*_seed*.json"))
    records = [json.loads(p.read_text()) for p in done]
    commits = ", ".join(sorted({r.get("commit", "?") for r in records}))
    machines: dict[str, list[str]] = {}
    for p, r in zip(done, records, strict=True):
        where = (f"{r.get('machine', 'not recorded')}, "
                 f"{r.get('parallel_runs', '?')} run(s) at a time")
        machines.setdefault(where, []).append(p.stem)
    lines = [
        f"# Returns benchmark: {args.env}, {args.steps:,} env steps",
        "",
        f"- Command (latest invocation): `python benchmarks/returns.py {' '.join(argv)}`; "
        "the runs themselves are the `command` in each JSON",
        *[f"- Machine of {', '.join(sorted(runs))}: {where}" for where, runs in machines.items()],
        f"- drlzoo commits of the runs: {commits}; one torch thread per run",
        "- Score: final deterministic evaluation (10 episodes) at the last step; ± is the std "
        "over seeds. Best = best evaluation of the run (every 5,000 steps).",
        *([RESUMED_KEY] if any(resumed_note(r) for r in records) else []),
        *([f"- Runs recorded before resumes were recorded (no `resumed` field): "
           f"{', '.join(p.stem for p, r in zip(done, records, strict=True) if 'resumed' not in r)};"
           " whether they were cut is not known from their records"]
          if any("resumed" not in r for r in records) else []),
        "",
        "| algo | seeds | final eval, mean ± std over seeds | per seed | best eval (mean) "
        "| wall time per seed | steps/s per seed | published at this budget |",
        "|---|---|---|---|---|---|---|---|",
    ]
    # Report every finished run of this benchmark, also those from earlier invocations.
    for algo in sorted({p.name.split("_seed")[0] for p in done} | set(args.algos)):
        recs = [json.loads(p.read_text()) for p in done if p.name.split("_seed")[0] == algo]
        recs.sort(key=lambda r: r["summary"]["seed"])
        if not recs:
            lines.append(f"| {algo} | 0 | — | — | — | — | — | — |")
            continue
        finals = [r["summary"]["final_eval_return_mean"] for r in recs]
        bests = [r["summary"]["best_eval_return_mean"] for r in recs]
        walls = [r["summary"]["wall_time_s"] for r in recs]
        sps = [r["summary"]["sps"] for r in recs]
        std = statistics.stdev(finals) if len(finals) > 1 else 0.0
        per_seed = ", ".join(f"{r['summary']['seed']}: {f:.0f}{resumed_note(r)}"
                             for r, f in zip(recs, finals, strict=True))
        pub = PUBLISHED.get((algo, args.env, args.steps), "—")
        lines.append(
            f"| {algo} | {len(recs)} | {statistics.mean(finals):.1f} ± {std:.1f} "
            f"| {per_seed} | {statistics.mean(bests):.1f} "
            f"| {', '.join(f'{w / 60:.0f} min' for w in walls)} "
            f"| {', '.join(f'{x:.0f}' for x in sps)} | {pub} |"
        )
    lines += ["", "Per-run summaries and eval curves: "
              f"[`benchmarks/results/{name}/`]({name}/).", ""]
    path = RESULTS / f"{name}.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--env", default="HalfCheetah")
    p.add_argument("--algos", nargs="+", default=["td3", "sac"])
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--name", default=None, help="results name (default <env>_<steps/1000>k)")
    p.add_argument("--runs-root", type=Path, default=Path("runs/benchmarks"))
    p.add_argument("overrides", nargs="*", help="extra Hydra overrides for every run")
    argv = sys.argv[1:]
    args = p.parse_args()
    name = args.name or f"{args.env.lower()}_{args.steps // 1000}k"
    out_dir = RESULTS / name
    out_dir.mkdir(parents=True, exist_ok=True)
    todo = [(a, s) for s in args.seeds for a in args.algos
            if not (out_dir / f"{a}_seed{s}.json").exists()]
    print(f"{len(todo)} runs to do, results in {out_dir}", flush=True)
    write_report(name, args, argv)
    run_all([(f"{a} seed {s}", partial(run_one, a, args.env, s, args.steps, args.runs_root,
                                        args.overrides, out_dir, args.workers))
             for a, s in todo], args.workers, lambda: write_report(name, args, argv))

if __name__ == "__main__":
    main()
