"""Classic-control matrix: every (algo, env) pair at SB3 rl-zoo's budget, 3 seeds; resumable.

    python benchmarks/matrix.py --list                     # the planned pairs, no training
    python benchmarks/matrix.py --report                   # rewrite the report, no training
    python benchmarks/matrix.py --readme                   # rewrite the README's table
    python benchmarks/matrix.py --workers 2                # every pair, seeds 0-2
    python benchmarks/matrix.py --algos dqn ppo --envs CartPole Acrobot --seeds 0

The pairs: every algorithm of the registry (``drlzoo.registry.ALGOS``) on CartPole-v1,
Acrobot-v1, MountainCar-v0, Pendulum-v1 and MountainCarContinuous-v0. A pair runs when

- the algorithm handles the env's action space (its registry entry's ``action_spaces``), and
- its tuned file, ``configs/tuned/<algo>_<Env>.yaml`` or a tuned file it takes its defaults
  from, sets ``total_steps``: the budget, SB3 rl-zoo's ``n_timesteps`` for the entry the file
  translates (the files say which). A pair without one has no rl-zoo budget: it is listed as
  not run, with the reason.

Each (algo, env, seed) is exactly ``python -m drlzoo.train algo=<a> env=<E> seed=<k>``: the
shipped settings, tuned file and budget included, with only what does not change what is
learned added (one torch thread, no progress bar, the run dir, and ``eval.every`` when
``--eval-every`` is given; default: the trainer's, every 5,000 steps, 10 episodes). Its
summary and eval curve go to ``benchmarks/results/matrix_classic/<algo>_<Env>_seed<k>.json``
when it finishes, and the report ``benchmarks/results/matrix_classic.md`` (final evaluation
per seed and their median, next to rl-zoo's published number) is rewritten. Runs whose JSON
exists are skipped, and a run that was cut off continues from its checkpoint
(``benchmarks/common.py``'s ``train_and_record``), so the same command continues an
interrupted matrix; such a run is marked "resumed at <step>" in the report, since the cut is
an episode boundary that an uncut run of its command does not have. A failed run is
reported and left without a JSON; the others go on.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks import rlzoo_here
from benchmarks.common import (
    RESUMED_KEY,
    RESUMED_MEANING,
    RunningElsewhere,
    load_records,
    provenance_lines,
    resumed_note,
    train_and_record,
)

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"
RESULTS = Path(__file__).resolve().parent / "results"
NAME = "matrix_classic"

CLASSIC: tuple[str, ...] = ("CartPole", "Acrobot", "MountainCar", "Pendulum",
                            "MountainCarContinuous")


class Published(NamedTuple):
    mean: float
    std: float
    n_timesteps: int  # the agent's training budget
    line: int  # the row's line in benchmark.md


# SB3 rl-zoo's published mean return per pair: DLR-RM/rl-baselines3-zoo, commit 22e3ff2
# (2026-04-23), benchmark.md, "Performance of trained agents" (columns mean_reward,
# std_reward, n_timesteps). Each is one trained agent, run with its deterministic policy for
# about 150,000 env steps (eval_timesteps, 300-2,300 episodes); TRPO is sb3-contrib's. The
# zoo's table has no row for the Double, Dueling or PER DQN presets (it has DQN only) nor for
# A3C, DRQN or NAF.
ZOO_SOURCE = "DLR-RM/rl-baselines3-zoo, commit 22e3ff2, benchmark.md"
PUBLISHED: dict[tuple[str, str], Published] = {
    ("a2c", "Acrobot"): Published(-83.353, 17.213, 500_000, 23),
    ("a2c", "CartPole"): Published(500.000, 0.000, 500_000, 31),
    ("a2c", "MountainCar"): Published(-111.263, 24.087, 1_000_000, 40),
    ("a2c", "MountainCarContinuous"): Published(91.166, 0.255, 100_000, 41),
    ("a2c", "Pendulum"): Published(-162.965, 103.210, 1_000_000, 43),
    ("ddpg", "MountainCarContinuous"): Published(93.512, 0.048, 300_000, 69),
    ("ddpg", "Pendulum"): Published(-152.099, 94.282, 20_000, 70),
    ("dqn", "Acrobot"): Published(-76.639, 11.752, 100_000, 73),
    ("dqn", "CartPole"): Published(500.000, 0.000, 50_000, 77),
    ("dqn", "MountainCar"): Published(-100.849, 9.925, 120_000, 80),
    ("ppo", "Acrobot"): Published(-73.506, 18.201, 1_000_000, 87),
    ("ppo", "CartPole"): Published(500.000, 0.000, 100_000, 96),
    ("ppo", "MountainCar"): Published(-110.423, 19.473, 1_000_000, 115),
    ("ppo", "MountainCarContinuous"): Published(88.343, 2.572, 20_000, 116),
    ("ppo", "Pendulum"): Published(-172.225, 104.159, 100_000, 118),
    ("sac", "MountainCarContinuous"): Published(94.679, 1.134, 50_000, 156),
    ("sac", "Pendulum"): Published(-156.995, 88.714, 20_000, 157),
    ("td3", "MountainCarContinuous"): Published(93.483, 0.075, 300_000, 172),
    ("td3", "Pendulum"): Published(-151.855, 90.227, 20_000, 173),
    ("trpo", "Acrobot"): Published(-83.114, 18.648, 100_000, 204),
    ("trpo", "CartPole"): Published(500.000, 0.000, 100_000, 208),
    ("trpo", "MountainCar"): Published(-107.278, 13.231, 100_000, 215),
    ("trpo", "MountainCarContinuous"): Published(92.489, 0.355, 50_000, 216),
    ("trpo", "Pendulum"): Published(-174.631, 127.577, 100_000, 217),
}


# The DQN presets have no row of their own in rl-zoo's table; they are held to rl-zoo's DQN.
DQN_PRESETS = ("double_dqn", "dueling_dqn", "per_dqn")


def reference(algo: str, env: str) -> tuple[Published, str] | None:
    """rl-zoo's number a pair is held to, and whose it is: the pair's own, else (a DQN
    preset) rl-zoo's DQN on the env; None when there is neither."""
    if (algo, env) in PUBLISHED:
        return PUBLISHED[(algo, env)], algo
    if algo in DQN_PRESETS and ("dqn", env) in PUBLISHED:
        return PUBLISHED[("dqn", env)], "dqn"
    return None


def bar(pub: Published) -> float:
    """The lowest median that counts as matching rl-zoo: its mean less one of its standard
    deviations, or less 5% of |mean| where that is wider. The 5% is for the entries whose
    std is about 0 (CartPole's 500 ± 0 gives 475, the env's own solved threshold;
    MountainCarContinuous's 93.5 ± 0.05 gives 88.8, near its threshold of 90)."""
    return pub.mean - max(pub.std, 0.05 * abs(pub.mean))


def verdict(median: float, n_seeds: int, algo: str, env: str, seeds_planned: int = 3) -> str:
    """``✅``/``❌`` against ``bar`` of the pair's reference; provisional below 3 seeds."""
    ref = reference(algo, env)
    if ref is None:
        return "— (no reference)"
    pub, whose = ref
    mark = f"✅ ≥ {bar(pub):.1f}" if median >= bar(pub) else f"❌ < {bar(pub):.1f}"
    if whose != algo:
        mark += f" (rl-zoo's {whose})"
    if n_seeds < seeds_planned:
        mark += f", {n_seeds} of {seeds_planned} seeds"
    return mark


@dataclass(frozen=True)
class Pair:
    algo: str
    env: str
    steps: int | None  # the budget (the tuned total_steps); None: not run
    why_not: str | None = None  # why it is not run (None: it runs)
    source: str | None = None  # the tuned file that sets the budget


def tuned_total_steps(name: str) -> tuple[int, str] | None:
    """``(total_steps, file)`` of ``configs/tuned/<name>.yaml`` as Hydra composes it: its own
    key, else the last of the tuned files in its defaults list that has one (each followed
    the same way); None when no file in the chain sets it."""
    from omegaconf import DictConfig, OmegaConf

    path = CONFIGS / "tuned" / f"{name}.yaml"
    if not path.is_file():
        return None
    cfg = OmegaConf.load(path)
    assert isinstance(cfg, DictConfig)
    if "total_steps" in cfg:
        return int(cfg.total_steps), f"configs/tuned/{name}.yaml"
    parents = [d for d in cfg.get("defaults", []) if isinstance(d, str) and d != "_self_"]
    for parent in reversed(parents):  # a later default overrides an earlier one
        found = tuned_total_steps(parent)
        if found is not None:
            return found
    return None


def action_space_kind(env: str) -> type:
    """The class of the env config's action space (``configs/env/<env>.yaml``)."""
    import gymnasium as gym
    from omegaconf import OmegaConf

    cfg = OmegaConf.load(CONFIGS / "env" / f"{env}.yaml")
    kwargs = OmegaConf.to_container(cfg.kwargs)
    assert isinstance(kwargs, dict)
    probe = gym.make(cfg.id, **{str(k): v for k, v in kwargs.items()})
    kind = type(probe.action_space)
    probe.close()
    return kind


def plan(algos: Iterable[str], envs: Iterable[str]) -> list[Pair]:
    """Every (algo, env): its budget, or why it is not run. Not a pair: an algorithm whose
    registry entry does not handle the env's action space; not run: no tuned budget."""
    from drlzoo.registry import ALGOS

    kinds = {env: action_space_kind(env) for env in envs}
    pairs = []
    for env, kind in kinds.items():
        for algo in algos:
            handled = ALGOS[algo].action_spaces
            if not issubclass(kind, handled):
                names = " or ".join(s.__name__ for s in handled)
                pairs.append(Pair(algo, env, None, f"action space: {env} has {kind.__name__}, "
                                                   f"{algo} handles {names}"))
                continue
            found = tuned_total_steps(f"{algo}_{env}")
            if found is None:
                why = (f"no budget: configs/tuned/{algo}_{env}.yaml sets no total_steps"
                       if (CONFIGS / "tuned" / f"{algo}_{env}.yaml").is_file() else
                       f"no budget: no configs/tuned/{algo}_{env}.yaml")
                pairs.append(Pair(algo, env, None, why))
                continue
            pairs.append(Pair(algo, env, found[0], None, found[1]))
    return pairs


def steps_label(n: int) -> str:
    """rl-zoo's way: 1M, 500k."""
    return f"{n / 1e6:g}M" if n >= 1_000_000 else f"{n / 1000:g}k"


def duration(seconds: float) -> str:
    return (f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"
            if seconds < 7200 else f"{seconds / 3600:.1f} h")


def run_one(pair: Pair, seed: int, eval_every: int | None, runs_root: Path, out_dir: Path,
            workers: int) -> dict:
    overrides = [f"algo={pair.algo}", f"env={pair.env}", f"seed={seed}"]
    if eval_every is not None:
        overrides.append(f"eval.every={eval_every}")
    return train_and_record(overrides, runs_root / pair.env / pair.algo / f"seed{seed}",
                            out_dir / f"{pair.algo}_{pair.env}_seed{seed}.json", workers)


def here_cell(here: dict[tuple[str, str], tuple[float, list[dict]]], algo: str,
              env: str) -> str:
    """The "rl-zoo here" cell: the median of rl-zoo's own runs of the pair's reference
    algorithm (rl-zoo's DQN for the DQN presets), with its seed count; "—" when none ran."""
    ref = reference(algo, env)
    whose = algo if ref is None else ref[1]
    if (whose, env) not in here:
        return "—"
    median, recs = here[(whose, env)]
    return f"{median:.1f} ({len(recs)}{'' if whose == algo else ', ' + whose})"


def write_report(pairs: list[Pair], argv: list[str], results: Path = RESULTS) -> Path:
    """``<results>/matrix_classic.md`` from the JSONs in ``<results>/matrix_classic/``, one
    row per planned pair (those without a run yet too), then the pairs not run."""
    runs = load_records(results / NAME)
    lines = [
        "# Classic-control matrix: every algorithm at SB3 rl-zoo's budget",
        "",
        *provenance_lines("matrix.py", argv, runs),
        "- Each run: `python -m drlzoo.train algo=<algo> env=<Env> seed=<k>`, the shipped "
        "settings with the tuned file `configs/tuned/<algo>_<Env>.yaml` (SB3 rl-zoo's entry "
        "translated; each file says where it is not exactly rl-zoo's, e.g. A2C's lr "
        "schedule) and its "
        "`total_steps`, rl-zoo's `n_timesteps`",
        "- Final: the deterministic evaluation at the last step (10 episodes), per seed and "
        "the median over seeds. Steps: the budget (on-policy runs end with a whole rollout; "
        "`done` when more were run)",
        f"- rl-zoo: `mean_reward ± std_reward` of one trained agent over about 150,000 "
        f"deterministic evaluation steps, at its `n_timesteps` ({ZOO_SOURCE}, the row's line "
        "given); a different protocol from ours, for scale",
        "- Matches rl-zoo: the median over seeds is at least rl-zoo's mean less its std, or "
        "less 5% of |mean| where that is wider (for the entries with std ≈ 0: CartPole's 500 "
        "gives 475, the env's solved threshold); the DQN presets, which have no rl-zoo row, "
        "against rl-zoo's DQN; provisional until 3 seeds are in",
        "- rl-zoo here: rl-zoo's own training command on this machine with its own "
        "hyperparameters, the median final return over its seeds (how many in brackets) "
        "scored with our protocol (`benchmarks/rlzoo_here.py`, report `rlzoo_here.md`); "
        "run for the pairs that miss, to tell a drlzoo shortfall from a seed-sensitive "
        "setting",
        RESUMED_KEY,
        "",
        "| env | algo | steps | seeds | final eval, median | per seed | wall time per seed "
        "| rl-zoo published | source | matches rl-zoo | rl-zoo here |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    here = rlzoo_here.medians(results)
    for pair in pairs:
        if pair.steps is None:
            continue
        pub = PUBLISHED.get((pair.algo, pair.env))
        zoo = ("— (no rl-zoo number)" if pub is None else
               f"{pub.mean:.1f} ± {pub.std:.1f} at {steps_label(pub.n_timesteps)}")
        src = "—" if pub is None else f"benchmark.md line {pub.line}"
        recs = runs.get(f"{pair.algo}_{pair.env}", [])
        steps = f"{pair.steps:,}"
        if not recs:
            lines.append(f"| {pair.env} | {pair.algo} | {steps} | 0 | — | — | — | {zoo} | {src} "
                         f"| — | {here_cell(here, pair.algo, pair.env)} |")
            continue
        done = max(r["summary"]["steps_done"] for r in recs)
        if done != pair.steps:
            steps += f" (done {done:,})"
        finals = [r["summary"]["final_eval_return_mean"] for r in recs]
        per_seed = ", ".join(f"{r['summary']['seed']}: {f:.1f}{resumed_note(r)}"
                             for r, f in zip(recs, finals, strict=True))
        walls = ", ".join(duration(r["summary"]["wall_time_s"]) for r in recs)
        median = statistics.median(finals)
        lines.append(f"| {pair.env} | {pair.algo} | {steps} | {len(recs)} "
                     f"| {median:.1f} | {per_seed} | {walls} | {zoo} | {src} "
                     f"| {verdict(median, len(recs), pair.algo, pair.env)} "
                     f"| {here_cell(here, pair.algo, pair.env)} |")
    not_run = [p for p in pairs if p.steps is None and p.why_not is not None
               and not p.why_not.startswith("action space")]
    if not_run:
        lines += ["", "Not run (the algorithm handles the env, but no tuned file gives it a "
                  "budget):", ""]
        lines += [f"- {p.algo} on {p.env}: {p.why_not}" for p in not_run]
    lines += ["", "Not pairs: an algorithm on an env whose action space its registry entry "
              "(`drlzoo.registry.ALGOS[...].action_spaces`) does not handle.", "",
              f"Per-run summaries and eval curves: [`benchmarks/results/{NAME}/`]({NAME}/).", ""]
    path = results / f"{NAME}.md"
    path.write_text("\n".join(lines))
    return path


README_BEGIN = "<!-- matrix_classic table: python benchmarks/matrix.py --readme -->"
README_END = "<!-- end of matrix_classic table -->"


def readme_table(pairs: list[Pair], results: Path = RESULTS, seeds_planned: int = 3) -> list[str]:
    """The README's matrix table (fewer columns than the report), led by a line counting
    the runs done."""
    runs = load_records(results / NAME)
    here = rlzoo_here.medians(results)
    planned = [p for p in pairs if p.steps is not None]
    done = sum(len(runs.get(f"{p.algo}_{p.env}", [])) for p in planned)
    lines = [f"*{done} of {len(planned) * seeds_planned} runs done.*", "",
             "| env | algo | budget | seeds | final eval, median | per seed | rl-zoo "
             "| matches rl-zoo | rl-zoo here |", "|---|---|---|---|---|---|---|---|---|"]
    for pair in planned:
        recs = runs.get(f"{pair.algo}_{pair.env}", [])
        if not recs:
            continue
        pub = PUBLISHED.get((pair.algo, pair.env))
        zoo = "—" if pub is None else f"{pub.mean:.1f} ± {pub.std:.1f}"
        finals = [r["summary"]["final_eval_return_mean"] for r in recs]
        median = statistics.median(finals)
        per_seed = ", ".join(f"{f:.1f}{'†' if resumed_note(r) else ''}"
                             for r, f in zip(recs, finals, strict=True))
        lines.append(f"| {pair.env} | {pair.algo} | {pair.steps:,} | {len(recs)} | {median:.1f} "
                     f"| {per_seed} | {zoo} "
                     f"| {verdict(median, len(recs), pair.algo, pair.env, seeds_planned)} "
                     f"| {here_cell(here, pair.algo, pair.env)} |")
    lines += ["", f"† resumed after a stop signal (the report gives the step): "
              f"{RESUMED_MEANING}."]
    return lines


def rewrite_readme(pairs: list[Pair], readme: Path, results: Path = RESULTS) -> None:
    """Replaces the lines between ``README_BEGIN`` and ``README_END`` in ``readme`` by
    ``readme_table``; the file is written whole, then renamed."""
    text = readme.read_text().split("\n")
    try:
        begin, end = text.index(README_BEGIN), text.index(README_END)
    except ValueError:
        raise SystemExit(f"{readme}: no matrix table markers ({README_BEGIN!r} ... "
                         f"{README_END!r})") from None
    new = [*text[:begin + 1], *readme_table(pairs, results), *text[end:]]
    tmp = readme.with_suffix(".md.tmp")
    tmp.write_text("\n".join(new))
    tmp.replace(readme)


def print_plan(pairs: list[Pair], seeds: list[int]) -> None:
    planned = [p for p in pairs if p.steps is not None]
    total = sum(p.steps or 0 for p in planned) * len(seeds)
    print(f"planned: {len(planned)} pairs x {len(seeds)} seeds = {len(planned) * len(seeds)} "
          f"runs, {total:,} env steps")
    for p in planned:
        pub = PUBLISHED.get((p.algo, p.env))
        zoo = ("no rl-zoo number" if pub is None
               else f"rl-zoo {pub.mean:.1f} at {steps_label(pub.n_timesteps)}")
        print(f"  {p.algo:12s} {p.env:22s} {p.steps:>10,}  {p.source}  ({zoo})")
    print("not run:")
    for p in pairs:
        if p.steps is None:
            print(f"  {p.algo:12s} {p.env:22s} {p.why_not}")


def main() -> None:
    from drlzoo.registry import ALGOS

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--algos", nargs="+", default=sorted(ALGOS), choices=sorted(ALGOS))
    p.add_argument("--envs", nargs="+", default=list(CLASSIC), choices=list(CLASSIC))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--eval-every", type=int, default=None,
                   help="eval.every for every run (default: the trainer's, 5,000 steps)")
    p.add_argument("--list", action="store_true",
                   help="print the planned pairs with their budgets and exit (no training)")
    p.add_argument("--report", action="store_true",
                   help="rewrite the report from the finished runs' JSONs and exit (no training)")
    p.add_argument("--readme", action="store_true",
                   help="rewrite the README's matrix table from the JSONs and exit (no training)")
    p.add_argument("--runs-root", type=Path, default=Path(f"runs/benchmarks/{NAME}"))
    argv = sys.argv[1:]
    args = p.parse_args()
    selected = plan(args.algos, args.envs)
    if args.list:
        print_plan(selected, args.seeds)
        return
    everything = plan(sorted(ALGOS), CLASSIC)  # the report covers the whole matrix
    if args.report:
        print(f"report: {write_report(everything, argv)}")
        return
    if args.readme:
        rewrite_readme(everything, ROOT / "README.md")
        print(f"README table: {ROOT / 'README.md'}")
        return
    out_dir = RESULTS / NAME
    out_dir.mkdir(parents=True, exist_ok=True)
    # Seed-major, cheapest first: after a cut every pair has the same seeds done.
    todo = sorted(((s, pr) for s in args.seeds for pr in selected if pr.steps is not None
                   and not (out_dir / f"{pr.algo}_{pr.env}_seed{s}.json").exists()),
                  key=lambda t: (t[0], t[1].steps, t[1].env, t[1].algo))
    print(f"{len(todo)} runs to do, results in {out_dir}", flush=True)
    failed = []
    with ThreadPoolExecutor(max_workers=args.workers) as pool:
        futures = {pool.submit(run_one, pr, s, args.eval_every, args.runs_root, out_dir,
                               args.workers): (pr, s) for s, pr in todo}
        for fut in as_completed(futures):
            pr, s = futures[fut]
            try:
                sm = fut.result()["summary"]
            except RunningElsewhere as err:  # a second invocation (the other core) has it
                print(f"{pr.algo} {pr.env} seed {s}: skipped, {err}", flush=True)
                continue
            except RuntimeError as err:  # a failed run: the others go on
                failed.append(f"{pr.algo} {pr.env} seed {s}")
                print(f"{pr.algo} {pr.env} seed {s} FAILED: {err}", flush=True)
                continue
            print(f"{pr.algo} {pr.env} seed {s}: final eval {sm['final_eval_return_mean']:.1f} "
                  f"({duration(sm['wall_time_s'])})", flush=True)
            print(f"report: {write_report(everything, argv)}", flush=True)
    if failed:
        sys.exit(f"{len(failed)} run(s) failed: {', '.join(failed)}")


if __name__ == "__main__":
    main()
