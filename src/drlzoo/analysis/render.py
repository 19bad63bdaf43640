"""Rendering for ``drlzoo.plot``: one PNG of mean curves with CI bands per env, the
Markdown results table, and the aggregate across envs (table and PNG)."""

from __future__ import annotations

import re
import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from drlzoo.analysis.data import Group
from drlzoo.analysis.stats import (
    IQM_MIN_SEEDS,
    Aggregate,
    CIMethod,
    CurveStats,
    Row,
    ci_label,
    ci_method,
)
from drlzoo.config import env_short_name
from drlzoo.errors import DrlzooError

# --------------------------------------------------------------------------- rendering


def _num(x: float | None, digits: int = 2) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


CI_NOTE = (
    "95% CI of the mean over runs: Student-t interval (mean ± t_{0.975,n-1}·s/√n) for 2–4 "
    "seeds, percentile bootstrap for 5 or more, none for 1 seed"
)


def ci_header(methods: Iterable[CIMethod], confidence: float = 0.95) -> str:
    """The CI column's header: the one method the rows use, or both when they are mixed."""
    used = set(methods) - {"none"}
    if len(used) == 1:
        return ci_label(used.pop(), confidence)
    if not used:
        return f"{confidence:.0%} CI"
    return f"{confidence:.0%} CI (t / bootstrap)"


def _ci_cell(r: Row, mixed: bool) -> str:
    if r.ci_method == "none" or r.ci95_lo is None:
        return f"— ({ci_label('none')})"
    cell = f"[{_num(r.ci95_lo)}, {_num(r.ci95_hi)}]"
    return f"{cell} ({r.ci_method})" if mixed else cell


def markdown_table(rows: Sequence[Row], tag: str, agg: Aggregate | None = None) -> str:
    """results.md: a note on the definitions, then one row per group; then, when ``agg`` is
    given, the aggregate across envs (``aggregate_table``)."""
    header = ci_header(r.ci_method for r in rows)
    mixed = len({r.ci_method for r in rows} - {"none"}) > 1
    lines = [
        "# Results",
        "",
        f"Final return = the last point of each run's `{tag}` curve; steps = that point's "
        "env step (min–max over the runs). std uses ddof=1; IQM = mean of the middle 50% of "
        "the runs' final returns (trim 25% each end, as scipy.stats.trim_mean and rliable), "
        f"shown from {IQM_MIN_SEEDS} seeds on (with 3 or fewer it trims nothing and equals "
        f"the mean); {CI_NOTE}.",
        "",
        f"| env | algo | overrides | seeds | final return mean | std | IQM | {header} | steps |",
        "|---|---|---|---:|---:|---:|---:|---|---|",
    ]
    for r in rows:
        over = (r.overrides or "—").replace("|", "\\|")
        lines.append(
            f"| {r.env} | {r.algo} | {over} | {r.seeds} | {_num(r.final_return_mean)} | "
            f"{_num(r.final_return_std)} | {_num(r.final_return_iqm)} | {_ci_cell(r, mixed)} | "
            f"{r.steps_min}–{r.steps_max} |"
        )
    text = "\n".join(lines) + "\n"
    return text if agg is None else text + "\n" + aggregate_table(agg)


AGGREGATE_TITLE = "IQM of normalised score (all envs)"


def aggregate_table(agg: Aggregate) -> str:
    """The aggregate section of results.md: one row per method, then the normalisation."""
    all_envs = sorted(agg.norms)
    pct = f"{agg.confidence:.0%}"
    lines = [
        "## Aggregate across envs",
        "",
        f"{AGGREGATE_TITLE}, per algo and settings (Agarwal et al. 2021): each run's final "
        "return is normalised per env as (x − low) / (high − low), then the IQM is taken over "
        f"all (run, env) pairs of the method. {pct} CI = stratified percentile bootstrap: "
        "runs resampled with replacement within each env, independently per env "
        f"({agg.resamples} resamples, seed {agg.seed}). low/high \"sweep\" (the default): "
        "the lowest eval return of any run of the env at any step and the best final return "
        "of any run of the env, so the scores compare the runs of this sweep only; "
        "\"given\": from --normalize ENV=LOW:HIGH (e.g. random-policy and reference scores).",
        "",
        f"| algo | overrides | envs | runs | {AGGREGATE_TITLE} | {pct} stratified bootstrap CI |",
        "|---|---|---|---:|---:|---|",
    ]
    for r in agg.rows:
        over = (r.overrides or "—").replace("|", "\\|")
        envs = f"{len(r.envs)} of {len(all_envs)}"
        if len(r.envs) < len(all_envs):
            envs += f" ({', '.join(r.envs)})"
        runs = "+".join(str(n) for n in r.runs_per_env)
        ci = ("— (1 run per env)" if r.ci95_lo is None
              else f"[{_num(r.ci95_lo, 3)}, {_num(r.ci95_hi, 3)}]")
        lines.append(f"| {r.algo} | {over} | {envs} | {runs} | {_num(r.iqm, 3)} | {ci} |")
    lines += ["", "| env | low (score 0) | high (score 1) | source |", "|---|---:|---:|---|"]
    for env in all_envs:
        n = agg.norms[env]
        lines.append(f"| {env} | {n.low:.10g} | {n.high:.10g} | {n.source} |")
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


def _figure(size: tuple[float, float]) -> Any:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise DrlzooError("plotting needs matplotlib: pip install matplotlib") from None
    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)  # render with Agg, whatever pyplot's default backend is
    return fig


def band_note(methods: Iterable[CIMethod], confidence: float = 0.95) -> str:
    """The title's description of the shaded bands, from the CI methods the plot uses."""
    used = set(methods)
    pct = f"{confidence:.0%}"
    if used <= {"none"}:
        return "a single run per curve: no CI"
    if used - {"none"} == {"t"}:
        note = f"shaded {pct} t-CI of the mean (Student t, fewer than 5 runs)"
    elif used - {"none"} == {"bootstrap"}:
        note = f"shaded {pct} bootstrap CI of the mean"
    else:
        note = f"shaded {pct} CI of the mean: t-CI for 2–4 runs, bootstrap for 5+"
    return note + ("; no band for 1 run" if "none" in used else "")


def curve_label(group: Group, st: CurveStats, confidence: float = 0.95) -> str:
    """Legend entry: the group, its seeds and the CI its solid part shows, e.g.
    ``td3 (n=3, 95% t-CI)``, ``sac (n=5, 95% bootstrap CI; dashed: 3–4 of 5)``, ``ddpg (1
    seed)``."""
    n = len(group.runs)
    what = ci_label("none") if n == 1 else f"n={n}, {ci_label(ci_method(n), confidence)}"
    _, part = _segments(st.count, n)
    if (st.count[part] < n).any():
        fewest = int(st.count[part][st.count[part] < n].min())
        fewer = f"{fewest}" if fewest == n - 1 else f"{fewest}–{n - 1}"
        what += f"; dashed: {fewer} of {n}"
    return f"{group.label} ({what})"


def render_env(
    env: str, curves: Sequence[tuple[Group, CurveStats]], tag: str, path: Path,
    confidence: float = 0.95,
) -> None:
    """One PNG: per group the mean curve (solid where every run covers the step, dashed where
    fewer do) and its shaded CI of the mean across seeds (t-CI or bootstrap by the number of
    runs at the step, see ``stats.ci_method``; none where one run covers it)."""
    fig = _figure((8, 5))
    ax = fig.add_subplot()
    for i, (group, st) in enumerate(curves):
        color = f"C{i % 10}"
        n = len(group.runs)
        full, part = _segments(st.count, n)
        label = curve_label(group, st, confidence)
        ax.plot(st.steps, np.where(full, st.mean, np.nan), color=color, lw=1.8, label=label)
        ax.plot(st.steps, np.where(part, st.mean, np.nan), color=color, lw=1.0, ls="--")
        band = ~np.isnan(st.lo)
        ax.fill_between(st.steps, st.lo, st.hi, where=full & band, color=color, alpha=0.25,
                        lw=0)
        ax.fill_between(st.steps, st.lo, st.hi, where=part & band, color=color, alpha=0.10,
                        lw=0)
    any_partial = any((st.count < len(g.runs)).any() for g, st in curves)
    note = "; dashed where fewer runs reach the step" if any_partial else ""
    methods = {ci_method(int(c)) for _, st in curves for c in st.count if c > 0}
    subtitle = textwrap.fill(f"mean over seeds, {band_note(methods, confidence)}{note}", 90)
    ax.set_title(f"{env}: {tag}\n{subtitle}", fontsize=10)
    ax.set_xlabel("environment steps")
    ax.set_ylabel(tag)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, format="png")


def render_aggregate(agg: Aggregate, path: Path) -> None:
    """One PNG: per method its IQM of normalised score over all envs (a vertical tick) and the
    stratified bootstrap CI (a shaded bar; none with one run per env), as rliable's
    interval-estimate plots."""
    n = len(agg.rows)
    fig = _figure((7, 1.2 + 0.5 * n))
    ax = fig.add_subplot()
    all_envs = len(agg.norms)
    for i, r in enumerate(agg.rows):
        y = n - 1 - i
        color = f"C{i % 10}"
        if r.ci95_lo is not None and r.ci95_hi is not None:  # None: one run per env
            ax.barh(y, r.ci95_hi - r.ci95_lo, left=r.ci95_lo, height=0.6, color=color,
                    alpha=0.35)
        ax.vlines(r.iqm, y - 0.3, y + 0.3, color=color, lw=2.5)
    labels = []
    for r in agg.rows:
        runs = sum(r.runs_per_env)
        labels.append(f"{r.label} ({len(r.envs)}/{all_envs} envs, {runs} "
                      f"run{'s' if runs > 1 else ''})")
    ax.set_yticks(range(n - 1, -1, -1), labels, fontsize=8)
    ax.set_ylim(-0.6, n - 0.4)
    ax.set_xlabel(AGGREGATE_TITLE)
    sources = {v.source for v in agg.norms.values()}
    norm = {"sweep": "0 = worst eval, 1 = best final return in the sweep, per env",
            "given": "normalised with --normalize scores"}
    how = "; ".join(norm[s] for s in sorted(sources))
    subtitle = textwrap.fill(f"{agg.confidence:.0%} stratified bootstrap CI "
                             f"({agg.resamples} resamples); {how}", 80)
    ax.set_title(f"{AGGREGATE_TITLE}\n{subtitle}", fontsize=9)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    fig.savefig(path, format="png")
