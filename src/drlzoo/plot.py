"""``python -m drlzoo.plot <run dirs or sweep dirs> --out <dir>``: learning curves and a table.

Deep RL results vary a lot from seed to seed, so one run says little and a mean without an
interval says little more (Henderson et al. 2018, "Deep Reinforcement Learning that Matters").
This module therefore reports, for each group of runs that differ only in their seed:

- ``<out>/<Env>.png``: the mean eval curve with a shaded 95% percentile-bootstrap confidence
  interval of the mean across seeds, against environment steps;
- ``<out>/results.md`` (also printed) and ``<out>/results.json``: one row per group with the
  number of seeds, the final return's mean, std (ddof=1), interquartile mean (IQM, Agarwal et
  al. 2021, "Deep Reinforcement Learning at the Edge of the Statistical Precipice"), the 95%
  bootstrap CI of the mean and the steps the runs reached.

A run's *final return* is the last point of its eval curve (the ``--tag`` scalar, by default
``eval/return_mean``; the trainer always evaluates once more at the end of training, so for a
completed run it is the final evaluation). Its *steps reached* is that point's step.

The pipeline is split into small functions so each can be tested alone: discovery
(:func:`find_run_dirs`), loading (:func:`load_run`), grouping (:func:`group_runs`), alignment
(:func:`step_grid`, :func:`align`), statistics (:func:`iqm`, :func:`bootstrap_ci`,
:func:`curve_stats`, :func:`summarize`), rendering (:func:`render_env`, :func:`markdown_table`).
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from drlzoo.config import env_short_name
from drlzoo.errors import ConfigError, DrlzooError

DEFAULT_TAG = "eval/return_mean"
EVENTS_GLOB = "events.out.tfevents.*"

# Config keys that never split runs into groups: the seed (runs differing only in it are one
# group), runtime switches that do not change what is learned, measurement settings (eval.*
# changes where and how precisely a curve is sampled, not the agent), and total_steps (runs
# of different lengths are aligned on a common step grid instead of being split).
IGNORED_KEYS = frozenset({"seed", "total_steps", "threads", "device", "resume"})
IGNORED_PREFIXES = ("log.", "checkpoint.", "eval.")

_UNSET = "(unset)"  # shown for a key that some runs' configs lack


@dataclass(frozen=True, eq=False)
class Run:
    """One run dir: what it ran and its eval curve (steps strictly increasing)."""

    path: Path
    env: str
    algo: str
    seed: int | None
    config: Mapping[str, Any] | None  # flattened .hydra/config.yaml; None when it is absent
    steps: np.ndarray
    values: np.ndarray
    status: str | None = None

    @property
    def final_return(self) -> float:
        return float(self.values[-1])

    @property
    def final_step(self) -> int:
        return int(self.steps[-1])


@dataclass(frozen=True, eq=False)
class Group:
    """Runs of one env and algo with the same settings, apart from the seed."""

    env: str
    algo: str
    overrides: tuple[tuple[str, str], ...]  # (dotted key, formatted value) that set it apart
    runs: tuple[Run, ...]
    note: str = ""  # e.g. "config unknown" for runs without .hydra/config.yaml

    @property
    def overrides_text(self) -> str:
        parts = [f"{k}={v}" for k, v in self.overrides]
        if self.note:
            parts.append(f"({self.note})")
        return " ".join(parts)

    @property
    def label(self) -> str:
        return f"{self.algo} {self.overrides_text}".strip()


@dataclass(frozen=True, eq=False)
class CurveStats:
    """Per grid step: mean, CI bounds and how many runs cover the step (NaN where none)."""

    steps: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray


@dataclass(frozen=True)
class Row:
    """One line of results.md / results.json (std and CI are None for a single seed)."""

    env: str
    algo: str
    overrides: str
    seeds: int
    final_return_mean: float
    final_return_std: float | None
    final_return_iqm: float
    ci95_lo: float | None
    ci95_hi: float | None
    steps_min: int
    steps_max: int
    seed_list: list[int | None] = field(default_factory=list)
    run_dirs: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------- discovery


def is_run_dir(path: Path) -> bool:
    """A run dir holds a ``summary.json`` or a TensorBoard events file directly."""
    return (path / "summary.json").is_file() or any(path.glob(EVENTS_GLOB))


def find_run_dirs(paths: Iterable[Path]) -> list[Path]:
    """All run dirs at or below ``paths`` (any depth), sorted, without duplicates.

    The search does not descend into a run dir (its sub-dirs are ``.hydra/`` and
    ``checkpoints/``) nor into hidden dirs. Raises :class:`DrlzooError` for a path that does
    not exist and when no run dir is found at all.
    """
    paths = list(paths)
    found: dict[Path, Path] = {}
    for path in paths:
        if not path.exists():
            raise DrlzooError(f"path {path} does not exist")
        if not path.is_dir():
            raise DrlzooError(f"path {path} is not a directory (give run dirs or sweep dirs)")
        for run_dir in _walk(path):
            found.setdefault(run_dir.resolve(), run_dir)
    if not found:
        where = ", ".join(str(p) for p in paths)
        raise DrlzooError(
            f"no run dirs (a dir with summary.json or {EVENTS_GLOB} files) found under {where}"
        )
    return sorted(found.values())


def _walk(path: Path) -> Iterable[Path]:
    if is_run_dir(path):
        yield path
        return
    for child in sorted(path.iterdir()):
        if child.is_dir() and not child.name.startswith("."):
            yield from _walk(child)


# --------------------------------------------------------------------------- loading


def flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"algo": {"lr": 1e-3}}`` -> ``{"algo.lr": 1e-3}``; lists stay leaf values."""
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{dotted}."))
        else:
            flat[dotted] = value
    return flat


def format_value(value: Any) -> str:
    """A config value in Hydra's override syntax: ``0.001``, ``true``, ``null``, ``[64,64]``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, list | tuple):
        return "[" + ",".join(format_value(v) for v in value) + "]"
    return str(value)


def read_config(run_dir: Path) -> dict[str, Any] | None:
    """The flattened ``.hydra/config.yaml`` of a run, or None when the run has none."""
    path = run_dir / ".hydra" / "config.yaml"
    if not path.is_file():
        return None
    try:
        node = OmegaConf.load(path)
        try:
            data = OmegaConf.to_container(node, resolve=True)
        except OmegaConfBaseException:  # e.g. an interpolation with an unregistered resolver
            data = OmegaConf.to_container(node, resolve=False)
    except (OmegaConfBaseException, OSError, ValueError) as e:
        raise ConfigError(f"cannot read {path}: {str(e).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path} is not a mapping")
    return flatten({str(k): v for k, v in data.items()})


def read_summary(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / "summary.json"
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise DrlzooError(f"cannot read {path}: {e}") from None
    if not isinstance(data, dict):
        raise DrlzooError(f"{path} is not a JSON object")
    return data


def last_per_step(steps: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort by step and keep the last value logged at each step (strictly increasing steps)."""
    steps, values = np.asarray(steps), np.asarray(values, dtype=float)
    # np.unique returns the first occurrence; on the reversed arrays that is the last one.
    uniq, idx = np.unique(steps[::-1], return_index=True)
    return uniq.astype(np.int64), values[::-1][idx]


def read_scalars(run_dir: Path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, values)`` of ``tag`` from every events file in ``run_dir``.

    TensorBoard's own ``EventAccumulator`` reads the files in order and applies the purge of
    a resumed run (``SummaryWriter(purge_step=...)``: points the earlier process logged at or
    after the resume step are dropped). ``size_guidance`` 0 keeps every point (no sampling).
    """
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tb_log = logging.getLogger("tensorboard")
    level = tb_log.level
    tb_log.setLevel(logging.ERROR)  # the purge of a resumed run is logged as a warning
    try:
        acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0})
        acc.Reload()
    except Exception as e:  # corrupt files surface as TensorBoard's own error classes
        raise DrlzooError(f"cannot read TensorBoard events in {run_dir}: {e}") from None
    finally:
        tb_log.setLevel(level)
    tags = sorted(acc.Tags().get("scalars", []))
    events = acc.Scalars(tag) if tag in tags else []
    if not events:
        existing = ", ".join(tags) if tags else "none"
        raise DrlzooError(
            f"run {run_dir} has no points for tag {tag!r} (scalar tags there: {existing})"
        )
    steps = np.array([e.step for e in events], dtype=np.int64)
    values = np.array([e.value for e in events], dtype=float)
    return last_per_step(steps, values)


def load_run(run_dir: Path, tag: str = DEFAULT_TAG) -> Run:
    """Read a run's identity from ``.hydra/config.yaml`` (else ``summary.json``) and its curve."""
    config, summary = read_config(run_dir), read_summary(run_dir)
    meta = summary or {}
    env = (config or {}).get("env.id", meta.get("env"))
    algo = (config or {}).get("algo.name", meta.get("algo"))
    seed = (config or {}).get("seed", meta.get("seed"))
    if env is None or algo is None:
        raise DrlzooError(
            f"cannot tell the env and algo of run {run_dir}: it has neither summary.json "
            "nor .hydra/config.yaml"
        )
    steps, values = read_scalars(run_dir, tag)
    return Run(
        path=run_dir, env=str(env), algo=str(algo),
        seed=None if seed is None else int(seed), config=config,
        steps=steps, values=values, status=meta.get("status"),
    )


# --------------------------------------------------------------------------- grouping


def is_setting(key: str) -> bool:
    """Whether a config key may split runs into groups (see ``IGNORED_KEYS``)."""
    return key not in IGNORED_KEYS and not key.startswith(IGNORED_PREFIXES)


def varying_keys(configs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The setting keys whose (formatted) values are not the same in all ``configs``."""
    keys: set[str] = set().union(*configs) if configs else set()
    return sorted(
        k for k in keys
        if is_setting(k) and len({format_value(c.get(k, _UNSET)) for c in configs}) > 1
    )


def group_runs(runs: Sequence[Run]) -> list[Group]:
    """Group by (env id, algo name, the settings that differ within that env and algo).

    Runs without ``.hydra/config.yaml`` have unknown hyperparameters: they form one group per
    env and algo, marked "config unknown" when runs with a config share that env and algo.
    """
    by_env_algo: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        by_env_algo.setdefault((run.env, run.algo), []).append(run)
    groups: list[Group] = []
    for (env, algo), members in sorted(by_env_algo.items()):
        known = [r for r in members if r.config is not None]
        unknown = [r for r in members if r.config is None]
        keys = varying_keys([r.config for r in known if r.config is not None])
        split: dict[tuple[tuple[str, str], ...], list[Run]] = {}
        for run in known:
            assert run.config is not None
            sig = tuple((k, format_value(run.config.get(k, _UNSET))) for k in keys)
            split.setdefault(sig, []).append(run)
        for sig, rs in sorted(split.items()):
            groups.append(Group(env, algo, sig, tuple(rs)))
        if unknown:
            groups.append(Group(env, algo, (), tuple(unknown), "config unknown" if known else ""))
    return groups


# --------------------------------------------------------------------------- alignment


def step_grid(runs: Sequence[Run], max_points: int = 500) -> np.ndarray:
    """The common x axis of a group: the union of its runs' eval steps.

    When the union has more than ``max_points`` steps, an even grid of ``max_points`` steps
    over the whole range is used instead, plus every run's first and last step (so each run's
    end is a grid point and its coverage is exact).
    """
    union = np.unique(np.concatenate([r.steps for r in runs]))
    if union.size <= max_points:
        return union
    even = np.linspace(union[0], union[-1], max_points).round().astype(np.int64)
    ends = [s for r in runs for s in (r.steps[0], r.steps[-1])]
    return np.unique(np.concatenate([even, np.array(ends, dtype=np.int64)]))


def align(runs: Sequence[Run], grid: np.ndarray) -> np.ndarray:
    """``(runs, grid)`` matrix: each run linearly interpolated at the grid steps inside its
    own ``[first step, last step]``, NaN outside it (never extrapolated)."""
    out = np.full((len(runs), grid.size), np.nan)
    for i, run in enumerate(runs):
        inside = (grid >= run.steps[0]) & (grid <= run.steps[-1])
        out[i, inside] = np.interp(grid[inside], run.steps, run.values)
    return out


# --------------------------------------------------------------------------- statistics


def iqm(x: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean (Agarwal et al. 2021): the mean of the middle 50% of the values.

    Same definition as ``scipy.stats.trim_mean(x, 0.25)``, which rliable (the paper's
    library) uses: sort the n values, drop ``k = floor(n / 4)`` from each end, average the
    remaining ``n - 2k``. When n is not divisible by 4 slightly more than 50% is kept (n=5:
    the middle 3; n=6: the middle 4; n <= 3: nothing is dropped, so the IQM is the mean).
    """
    a = np.sort(np.asarray(x, dtype=float).ravel())
    if a.size == 0:
        raise ValueError("iqm of an empty sequence")
    k = a.size // 4
    return float(a[k:a.size - k].mean())


def bootstrap_ci(
    x: np.ndarray, confidence: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile-bootstrap confidence interval of the mean over axis 0 (the runs).

    Draws ``idx = np.random.default_rng(seed).integers(0, n, size=(resamples, n))`` (runs
    with replacement), takes each resample's mean, and returns the ``(1 - confidence) / 2``
    and ``(1 + confidence) / 2`` quantiles of those means (``np.percentile``, linear
    interpolation). For a 2-D ``x`` of shape ``(n, m)`` the same resampled runs are used for
    every column, so a curve's band resamples whole runs. A fixed seed makes it reproducible.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    idx = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    # How often each run is drawn per resample; counts @ x / n is each resample's mean
    # without materialising a (resamples, n, m) array.
    offsets = (np.arange(resamples) * n)[:, None]
    counts = np.bincount((idx + offsets).ravel(), minlength=resamples * n).reshape(resamples, n)
    means = counts @ x / n
    tail = (1.0 - confidence) / 2.0 * 100.0
    lo, hi = np.percentile(means, [tail, 100.0 - tail], axis=0)
    return lo, hi


def curve_stats(
    aligned: np.ndarray, grid: np.ndarray, confidence: float = 0.95,
    resamples: int = 2_000, seed: int = 0,
) -> CurveStats:
    """Mean and bootstrap CI per grid step over the runs covering it (NaN entries ignored).

    Steps covered by the same subset of runs share one bootstrap draw; a step covered by one
    run has a zero-width band; a step covered by none is NaN.
    """
    count = np.sum(~np.isnan(aligned), axis=0)
    mean = np.full(grid.size, np.nan)
    lo, hi = mean.copy(), mean.copy()
    masks = ~np.isnan(aligned)
    for cover in {tuple(m) for m in masks.T}:
        rows = np.array(cover, dtype=bool)
        if not rows.any():
            continue
        cols = np.all(masks == rows[:, None], axis=0)
        sub = aligned[np.ix_(rows, cols)]
        mean[cols] = sub.mean(axis=0)
        if sub.shape[0] == 1:
            lo[cols] = hi[cols] = sub[0]
        else:
            lo[cols], hi[cols] = bootstrap_ci(sub, confidence, resamples, seed)
    return CurveStats(grid, mean, lo, hi, count)


def summarize(
    group: Group, confidence: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> Row:
    """The table row of a group, from each run's final return (last point of its curve)."""
    finals = np.array([r.final_return for r in group.runs])
    n = finals.size
    lo: float | None = None
    hi: float | None = None
    if n > 1:
        ci = bootstrap_ci(finals, confidence, resamples, seed)
        lo, hi = float(ci[0]), float(ci[1])
    steps = [r.final_step for r in group.runs]
    return Row(
        env=group.env, algo=group.algo, overrides=group.overrides_text, seeds=n,
        final_return_mean=float(finals.mean()),
        final_return_std=float(finals.std(ddof=1)) if n > 1 else None,
        final_return_iqm=iqm(finals), ci95_lo=lo, ci95_hi=hi,
        steps_min=min(steps), steps_max=max(steps),
        seed_list=[r.seed for r in group.runs], run_dirs=[str(r.path) for r in group.runs],
    )


# --------------------------------------------------------------------------- rendering


def _num(x: float | None) -> str:
    return "—" if x is None else f"{x:.2f}"


def markdown_table(rows: Sequence[Row], tag: str) -> str:
    """results.md: a note on the definitions, then one row per group."""
    lines = [
        "# Results",
        "",
        f"Final return = the last point of each run's `{tag}` curve; steps = that point's "
        "env step (min–max over the runs). std uses ddof=1; IQM = mean of the middle 50% of "
        "the runs' final returns (trim 25% each end, as scipy.stats.trim_mean); 95% CI = "
        "percentile bootstrap of the mean over runs.",
        "",
        "| env | algo | overrides | seeds | final return mean | std | IQM | 95% CI | steps |",
        "|---|---|---|---:|---:|---:|---:|---|---|",
    ]
    for r in rows:
        ci = "—" if r.ci95_lo is None else f"[{_num(r.ci95_lo)}, {_num(r.ci95_hi)}]"
        over = (r.overrides or "—").replace("|", "\\|")
        lines.append(
            f"| {r.env} | {r.algo} | {over} | {r.seeds} | {_num(r.final_return_mean)} | "
            f"{_num(r.final_return_std)} | {_num(r.final_return_iqm)} | {ci} | "
            f"{r.steps_min}–{r.steps_max} |"
        )
    return "\n".join(lines) + "\n"


def plot_names(envs: Iterable[str]) -> dict[str, str]:
    """PNG file stem per env id: the run-dir name (``HalfCheetah``) unless two ids share it."""
    envs = sorted(set(envs))
    short = {e: env_short_name(e) for e in envs}
    clash = {s for s in short.values() if list(short.values()).count(s) > 1}
    return {e: re.sub(r"[^\w.-]", "_", e) if short[e] in clash else short[e] for e in envs}


def _segments(count: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the solid part (all n runs cover the step) and the dashed part (fewer),
    each widened by one point at its ends so the two pieces join up."""
    full = count == n
    part = (count > 0) & ~full
    widen = part.copy()
    widen[1:] |= part[:-1]
    widen[:-1] |= part[1:]
    return full, widen & (count > 0)


def render_env(
    env: str, curves: Sequence[tuple[Group, CurveStats]], tag: str, path: Path,
    confidence: float = 0.95,
) -> None:
    """One PNG: per group the mean curve (solid where every run covers the step, dashed where
    fewer do) and its shaded bootstrap CI of the mean across seeds."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise DrlzooError("plotting needs matplotlib: pip install matplotlib") from None
    fig = Figure(figsize=(8, 5), dpi=100)
    FigureCanvasAgg(fig)  # render with Agg, whatever pyplot's default backend is
    ax = fig.add_subplot()
    for i, (group, st) in enumerate(curves):
        color = f"C{i % 10}"
        n = len(group.runs)
        full, part = _segments(st.count, n)
        label = f"{group.label} (n={n})"
        if (st.count[part] < n).any():
            fewest = int(st.count[part][st.count[part] < n].min())
            fewer = f"{fewest}" if fewest == n - 1 else f"{fewest}–{n - 1}"
            label = f"{group.label} (n={n}; dashed: {fewer} of {n})"
        ax.plot(st.steps, np.where(full, st.mean, np.nan), color=color, lw=1.8, label=label)
        ax.plot(st.steps, np.where(part, st.mean, np.nan), color=color, lw=1.0, ls="--")
        ax.fill_between(st.steps, st.lo, st.hi, where=full, color=color, alpha=0.25, lw=0)
        ax.fill_between(st.steps, st.lo, st.hi, where=part, color=color, alpha=0.10, lw=0)
    any_partial = any((st.count < len(g.runs)).any() for g, st in curves)
    note = "; dashed where fewer runs reach the step" if any_partial else ""
    ax.set_title(
        f"{env}: {tag}\nmean over seeds, shaded {confidence:.0%} bootstrap CI of the mean{note}",
        fontsize=10,
    )
    ax.set_xlabel("environment steps")
    ax.set_ylabel(tag)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, format="png")


# --------------------------------------------------------------------------- command line


@dataclass(frozen=True)
class PlotArgs:
    paths: list[Path]
    out: Path
    tag: str = DEFAULT_TAG
    resamples: int = 10_000
    seed: int = 0


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one `drlzoo: error:` line, like train.py
        raise DrlzooError(f"{message} (see python -m drlzoo.plot --help)")


def parse_args(argv: Sequence[str]) -> PlotArgs:
    p = _Parser(
        prog="python -m drlzoo.plot",
        description="Mean learning curves with 95% bootstrap CIs over seeds (PNG per env) "
        "and a results table (results.md, results.json).",
    )
    p.add_argument("paths", nargs="+", type=Path, help="run dirs or sweep dirs (any depth)")
    p.add_argument("--out", type=Path, default=Path("plots"), help="output dir (plots/)")
    p.add_argument("--tag", default=DEFAULT_TAG, help=f"scalar to plot ({DEFAULT_TAG})")
    p.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples")
    p.add_argument("--seed", type=int, default=0, help="bootstrap RNG seed (0)")
    ns = p.parse_args(list(argv))
    if ns.resamples <= 0:
        raise DrlzooError(f"--resamples must be a positive integer, got {ns.resamples}")
    return PlotArgs(ns.paths, ns.out, ns.tag, ns.resamples, ns.seed)


def plot(args: PlotArgs) -> tuple[list[Row], list[Path]]:
    """Discover, load, group, align, summarise and write; returns the rows and files written."""
    runs = [load_run(d, args.tag) for d in find_run_dirs(args.paths)]
    groups = group_runs(runs)
    rows = [summarize(g, resamples=args.resamples, seed=args.seed) for g in groups]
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
        md = args.out / "results.md"
        md.write_text(markdown_table(rows, args.tag))
        js = args.out / "results.json"
        payload = {"tag": args.tag, "bootstrap": {"resamples": args.resamples, "seed": args.seed,
                                                   "confidence": 0.95},
                   "rows": [asdict(r) for r in rows]}
        js.write_text(json.dumps(payload, indent=2) + "\n")
    except OSError as e:
        raise DrlzooError(f"cannot write the results to {args.out}: {e}") from None
    return rows, [*written, md, js]


def main(argv: Sequence[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        rows, written = plot(args)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(e.exit_code)
    print(markdown_table(rows, args.tag), end="")
    for path in written:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
