"""``python -m drlzoo.plot <run dirs or sweep dirs> --out <dir>``: learning curves and a table.

Deep RL results vary a lot from seed to seed, so one run says little and a mean without an
interval says little more (Henderson et al. 2018, "Deep Reinforcement Learning that Matters").
This module therefore reports, for each group of runs that differ only in their seed:

- ``<out>/<Env>.png``: the mean eval curve with a shaded 95% confidence interval of the mean
  across seeds, against environment steps. The interval depends on the number of seeds n
  (``analysis/stats.py``, ``ci_method``): a Student-t interval (Student 1908) for 2 to 4
  seeds, where a percentile bootstrap would be far too narrow, the percentile bootstrap for 5
  or more, none for a single seed; the legend names it ("95% t-CI", "95% bootstrap CI",
  "1 seed");
- ``<out>/results.md`` (also printed) and ``<out>/results.json``: one row per group with the
  number of seeds, the final return's mean, std (ddof=1), interquartile mean (IQM, Agarwal et
  al. 2021, "Deep Reinforcement Learning at the Edge of the Statistical Precipice"; only from
  4 seeds on, below that it equals the mean), the 95% CI of the mean as above and the steps
  the runs reached.

When the runs span two or more envs (``--aggregate auto``, the default; ``on`` forces it,
``off`` drops it) there is also an aggregate per method (algo + settings) across envs: the
IQM of the runs' normalised final returns over all (run, env) pairs with a 95% stratified
bootstrap CI (runs resampled within each env, 2,000 resamples, seeded), as rliable computes it
(Agarwal et al. 2021): ``<out>/aggregate.png`` and an "Aggregate across envs" section in
results.md / results.json. Scores are normalised per env as ``(x - low) / (high - low)``,
with ``--normalize ENV=LOW:HIGH`` (e.g. random-policy and reference scores; repeatable) or by
default ``low`` = the lowest eval return of any run of that env and ``high`` = its best final
return in the sweep (``stats.sweep_norm_range``).

A run's *final return* is the last point of its eval curve (the ``--tag`` scalar, by default
``eval/return_mean``; the trainer always evaluates once more at the end of training, so for a
completed run it is the final evaluation). Its *steps reached* is that point's step.

The pipeline is split into small functions so each can be tested alone: discovery, loading
and grouping (``analysis/data.py``: ``find_run_dirs``, ``load_run``, ``group_runs``),
alignment and statistics (``analysis/stats.py``: ``step_grid``, ``align``, ``iqm``,
``t_quantile``, ``t_interval``, ``bootstrap_ci``, ``curve_stats``, ``summarize``,
``stratified_bootstrap_ci``, ``aggregate``), rendering (``analysis/render.py``:
``render_env``, ``markdown_table``, ``render_aggregate``); this module is the command line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NoReturn

from drlzoo.analysis.data import DEFAULT_TAG, find_run_dirs, group_runs, load_run
from drlzoo.analysis.render import markdown_table, plot_names, render_aggregate, render_env
from drlzoo.analysis.stats import (
    AGGREGATE_RESAMPLES,
    BOOTSTRAP_MIN_SEEDS,
    Aggregate,
    Row,
    aggregate,
    align,
    curve_stats,
    step_grid,
    summarize,
)
from drlzoo.errors import DrlzooError

# --------------------------------------------------------------------------- command line


@dataclass(frozen=True)
class PlotArgs:
    paths: list[Path]
    out: Path
    tag: str = DEFAULT_TAG
    resamples: int = 10_000
    seed: int = 0
    aggregate: str = "auto"  # auto (when the runs span >= 2 envs), on, off
    normalize: tuple[tuple[str, float, float], ...] = ()  # (env, low, high)
    aggregate_resamples: int = AGGREGATE_RESAMPLES


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one `drlzoo: error:` line, like train.py
        raise DrlzooError(f"{message} (see python -m drlzoo.plot --help)")


AGGREGATE_CHOICES = ("auto", "on", "off")
NORMALIZE_FORM = "ENV=LOW:HIGH (e.g. Pendulum-v1=-1200:-150)"


def parse_normalize(text: str) -> tuple[str, float, float]:
    """``Pendulum-v1=-1200:-150`` -> ``("Pendulum-v1", -1200.0, -150.0)``."""
    env, _, pair = text.partition("=")
    low, _, high = pair.rpartition(":")
    try:
        lo, hi = float(low), float(high)
    except ValueError:
        raise DrlzooError(f"--normalize expects {NORMALIZE_FORM}, got {text!r}") from None
    if not env or not (math.isfinite(lo) and math.isfinite(hi)):
        raise DrlzooError(f"--normalize expects {NORMALIZE_FORM}, got {text!r}")
    if not hi > lo:
        raise DrlzooError(f"--normalize {text}: HIGH must be greater than LOW")
    return env, lo, hi


def parse_args(argv: Sequence[str]) -> PlotArgs:
    p = _Parser(
        prog="python -m drlzoo.plot",
        description="Mean learning curves with 95% CIs over seeds (t-CI for 2-4 seeds, "
        "bootstrap for 5 or more; PNG per env), a results table (results.md, results.json) "
        "and, across envs, the IQM of normalised scores with a stratified bootstrap CI.",
    )
    p.add_argument("paths", nargs="+", type=Path, help="run dirs or sweep dirs (any depth)")
    p.add_argument("--out", type=Path, default=Path("plots"), help="output dir (plots/)")
    p.add_argument("--tag", default=DEFAULT_TAG, help=f"scalar to plot ({DEFAULT_TAG})")
    p.add_argument("--resamples", type=int, default=10_000,
                   help=f"bootstrap resamples of a group with {BOOTSTRAP_MIN_SEEDS}+ seeds "
                   "(10000)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap RNG seed (0)")
    p.add_argument("--aggregate", choices=AGGREGATE_CHOICES, default="auto",
                   help="IQM of normalised scores across envs: auto = when the runs span 2+ "
                   "envs or --normalize is given (auto)")
    p.add_argument("--normalize", action="append", default=[], metavar="ENV=LOW:HIGH",
                   help="per-env scores mapped to 0 and 1 in the aggregate (e.g. random "
                   "policy and reference); repeatable; default: the sweep's lowest eval "
                   "return and best final return of that env")
    p.add_argument("--aggregate-resamples", type=int, default=AGGREGATE_RESAMPLES,
                   help=f"stratified bootstrap resamples of the aggregate ({AGGREGATE_RESAMPLES})")
    ns = p.parse_args(list(argv))
    for name in ("resamples", "aggregate_resamples"):
        if getattr(ns, name) <= 0:
            flag = "--" + name.replace("_", "-")
            raise DrlzooError(f"{flag} must be a positive integer, got {getattr(ns, name)}")
    normalize = tuple(parse_normalize(t) for t in ns.normalize)
    envs = [e for e, _, _ in normalize]
    if len(set(envs)) < len(envs):
        twice = sorted({e for e in envs if envs.count(e) > 1})
        raise DrlzooError(f"--normalize given more than once for {', '.join(twice)}")
    if normalize and ns.aggregate == "off":
        raise DrlzooError("--normalize is for the aggregate across envs: drop --aggregate off")
    return PlotArgs(ns.paths, ns.out, ns.tag, ns.resamples, ns.seed, ns.aggregate, normalize,
                    ns.aggregate_resamples)


def wants_aggregate(args: PlotArgs, envs: set[str]) -> bool:
    if args.aggregate == "auto":
        return len(envs) >= 2 or bool(args.normalize)
    return args.aggregate == "on"


def plot(args: PlotArgs) -> tuple[list[Row], Aggregate | None, list[Path]]:
    """Discover, load, group, align, summarise and write; returns the rows, the aggregate
    across envs (None when there is none) and the files written. Every error in the input
    (including ``--normalize``) is raised before anything is written."""
    runs = [load_run(d, args.tag) for d in find_run_dirs(args.paths)]
    groups = group_runs(runs)
    rows = [summarize(g, resamples=args.resamples, seed=args.seed) for g in groups]
    agg: Aggregate | None = None
    if wants_aggregate(args, {g.env for g in groups}):
        given = {env: (lo, hi) for env, lo, hi in args.normalize}
        agg = aggregate(groups, given, resamples=args.aggregate_resamples, seed=args.seed)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        names = plot_names(g.env for g in groups)
        written: list[Path] = []
        for env, stem in names.items():
            curves = []
            for g in groups:
                if g.env == env:
                    grid = step_grid(g.runs)
                    curves.append((g, curve_stats(align(g.runs, grid), grid, seed=args.seed)))
            path = args.out / f"{stem}.png"
            render_env(env, curves, args.tag, path)
            written.append(path)
        if agg is not None:
            stem = "aggregate"
            while stem in names.values():  # an env whose short name is "aggregate"
                stem += "_all_envs"
            path = args.out / f"{stem}.png"
            render_aggregate(agg, path)
            written.append(path)
        md = args.out / "results.md"
        md.write_text(markdown_table(rows, args.tag, agg))
        js = args.out / "results.json"
        payload: dict[str, Any] = {
            "tag": args.tag,
            "ci": {"confidence": 0.95, "bootstrap_min_seeds": BOOTSTRAP_MIN_SEEDS,
                   "rule": f"none for 1 seed, Student t for 2-{BOOTSTRAP_MIN_SEEDS - 1}, "
                   f"percentile bootstrap for {BOOTSTRAP_MIN_SEEDS}+"},
            "bootstrap": {"resamples": args.resamples, "seed": args.seed, "confidence": 0.95},
            "rows": [asdict(r) for r in rows],
            "aggregate": None if agg is None else {
                "metric": "IQM of normalised final return over all (run, env) pairs",
                "ci": "stratified percentile bootstrap (runs resampled within each env)",
                "resamples": agg.resamples, "seed": agg.seed, "confidence": agg.confidence,
                "normalization": {e: asdict(n) for e, n in agg.norms.items()},
                "rows": [asdict(r) for r in agg.rows],
            },
        }
        js.write_text(json.dumps(payload, indent=2) + "\n")
    except OSError as e:
        raise DrlzooError(f"cannot write the results to {args.out}: {e}") from None
    return rows, agg, [*written, md, js]


def main(argv: Sequence[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        rows, agg, written = plot(args)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(e.exit_code)
    print(markdown_table(rows, args.tag, agg), end="")
    for path in written:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
