"""Statistics over the seeds of a group: curves aligned on a common step grid, mean,
interquartile mean and confidence intervals of the mean; and the aggregate across envs
(IQM of normalised scores with a stratified bootstrap CI).

Which interval a group gets depends on its number of seeds ``n`` (``ci_method``):

- ``n = 1``: none (one run says nothing about the spread);
- ``2 <= n <= 4``: the Student-t interval ``mean ± t_{(1+c)/2, n-1} · s / √n`` (Student 1908,
  "The probable error of a mean"; ``s`` the sample std with ddof=1). A percentile bootstrap
  is far too narrow here: with n=2 its resample means can only be ``x1``, ``x2`` and their
  average, so its "95%" interval is at most ``[min, max]`` of the two runs, whose coverage of
  the true mean is about 50% for normal data;
- ``n >= 5``: the percentile bootstrap of the mean (resampling runs with replacement).

The IQM (Agarwal et al. 2021, "Deep Reinforcement Learning at the Edge of the Statistical
Precipice") is reported only for ``n >= 4``: with ``n <= 3`` rliable's definition
(``scipy.stats.trim_mean(x, 0.25)``, which trims ``floor(n / 4) = 0`` values from each end)
*is* the mean, so showing it would suggest a second, robust number where there is none. With
``n = 4`` it is the mean of the middle two, i.e. the median.

The t quantile is computed here with numpy/stdlib only (``t_quantile``: the t CDF through the
regularized incomplete beta function, inverted by bisection; see its docstring for accuracy).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from drlzoo.analysis.data import Group, Run
from drlzoo.config import env_short_name
from drlzoo.errors import DrlzooError

CIMethod = Literal["none", "t", "bootstrap"]

BOOTSTRAP_MIN_SEEDS = 5  # from this many seeds on, the percentile bootstrap; below it, t
IQM_MIN_SEEDS = 4  # below this many values the IQM (trim 25% each end) equals the mean
AGGREGATE_RESAMPLES = 2_000  # stratified bootstrap resamples of the aggregate (as rliable)


@dataclass(frozen=True, eq=False)
class CurveStats:
    """Per grid step: mean, CI bounds (NaN where fewer than 2 runs cover the step: no
    interval) and how many runs cover the step (mean NaN where none)."""

    steps: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray


@dataclass(frozen=True)
class Row:
    """One line of results.md / results.json.

    std and the CI are None for a single seed; the IQM is None below ``IQM_MIN_SEEDS`` seeds
    (where it would equal the mean). ``ci_method`` is ``"none"``, ``"t"`` or ``"bootstrap"``.
    """

    env: str
    algo: str
    overrides: str
    seeds: int
    final_return_mean: float
    final_return_std: float | None
    final_return_iqm: float | None
    ci95_lo: float | None
    ci95_hi: float | None
    steps_min: int
    steps_max: int
    ci_method: CIMethod = "none"
    seed_list: list[int | None] = field(default_factory=list)
    run_dirs: list[str] = field(default_factory=list)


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


# --------------------------------------------------------------------------- Student t


def _log_beta(a: float, b: float) -> float:
    return math.lgamma(a) + math.lgamma(b) - math.lgamma(a + b)


def _beta_continued_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of ``I_x(a, b)`` (its even/odd coefficients ``d_2m``,
    ``d_2m+1``), evaluated with the modified Lentz method; converges fast for
    ``x < (a + 1) / (a + b + 2)``."""
    tiny = 1e-300

    def guard(v: float) -> float:
        return tiny if abs(v) < tiny else v

    c = 1.0
    d = 1.0 / guard(1.0 - (a + b) * x / (a + 1.0))
    h = d
    for m in range(1, 10_000):
        even = m * (b - m) * x / ((a + 2 * m - 1.0) * (a + 2 * m))
        d = 1.0 / guard(1.0 + even * d)
        c = guard(1.0 + even / c)
        h *= d * c
        odd = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1.0))
        d = 1.0 / guard(1.0 + odd * d)
        c = guard(1.0 + odd / c)
        step = d * c
        h *= step
        if abs(step - 1.0) < 1e-16:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function ``I_x(a, b)`` for ``a, b > 0``.

    ``I_x(a, b) = x^a (1-x)^b / (a B(a, b)) · CF``, with the continued fraction ``CF`` used
    directly below ``x = (a + 1) / (a + b + 2)`` and through ``I_x(a, b) = 1 - I_{1-x}(b, a)``
    above it (Abramowitz & Stegun 26.5.8).
    """
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    if x > (a + 1.0) / (a + b + 2.0):
        return 1.0 - betainc(b, a, 1.0 - x)
    front = math.exp(a * math.log(x) + b * math.log1p(-x) - _log_beta(a, b)) / a
    return front * _beta_continued_fraction(a, b, x)


def t_sf(t: float, df: float) -> float:
    """Upper tail ``P(T > t)`` of Student's t with ``df`` degrees of freedom:
    ``I_{df/(df+t²)}(df/2, 1/2) / 2`` for ``t >= 0`` (Abramowitz & Stegun 26.7.1)."""
    if t < 0:
        return 1.0 - t_sf(-t, df)
    return 0.5 * betainc(df / 2.0, 0.5, df / (df + t * t))


def t_cdf(t: float, df: float) -> float:
    """``P(T <= t)`` of Student's t with ``df`` degrees of freedom."""
    return 1.0 - t_sf(t, df) if t >= 0 else t_sf(-t, df)


def t_quantile(p: float, df: float) -> float:
    """The ``p`` quantile of Student's t distribution with ``df > 0`` degrees of freedom
    (Student 1908), e.g. ``t_quantile(0.975, 4) = 2.7764``.

    numpy/stdlib only: the upper tail ``t_sf`` (via the regularized incomplete beta
    function) is bracketed by doubling and inverted by bisection to a relative width of
    1e-13. It agrees with ``scipy.stats.t.ppf`` to ~1e-8 for ``df <= 1e4`` (the tests check
    1e-4 against published table values and exact closed forms for df = 1, 2, 4).
    """
    if not 0.0 < p < 1.0:
        raise ValueError(f"t_quantile needs 0 < p < 1, got {p}")
    if not (df > 0 and math.isfinite(df)):
        raise ValueError(f"t_quantile needs finite df > 0, got {df}")
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    tail = 1.0 - p
    lo, hi = 0.0, 1.0
    while t_sf(hi, df) > tail:
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_sf(mid, df) > tail:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    return 0.5 * (lo + hi)


def t_interval(x: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """The Student-t confidence interval of the mean over axis 0 (the runs):
    ``mean ± t_{(1+confidence)/2, n-1} · s / √n``, ``s`` the std with ddof=1 (Student 1908;
    the standard interval for the mean of a normal sample with unknown variance).

    Needs ``n >= 2`` rows; returns arrays of the shape of one row (0-d for a 1-D ``x``).
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if n < 2:
        raise ValueError(f"a t interval needs at least 2 values, got {n}")
    half = t_quantile((1.0 + confidence) / 2.0, n - 1) * x.std(axis=0, ddof=1) / math.sqrt(n)
    mean = x.mean(axis=0)
    return np.asarray(mean - half), np.asarray(mean + half)


# --------------------------------------------------------------------------- statistics


def ci_method(n: int) -> CIMethod:
    """The interval for the mean of ``n`` seeds: none for 1, Student t for 2 to
    ``BOOTSTRAP_MIN_SEEDS - 1``, the percentile bootstrap from ``BOOTSTRAP_MIN_SEEDS`` on."""
    if n <= 1:
        return "none"
    return "t" if n < BOOTSTRAP_MIN_SEEDS else "bootstrap"


def ci_label(method: CIMethod, confidence: float = 0.95) -> str:
    """How the plots and tables name an interval: ``95% t-CI``, ``95% bootstrap CI``, or
    ``1 seed`` where there is none."""
    if method == "none":
        return "1 seed"
    return f"{confidence:.0%} t-CI" if method == "t" else f"{confidence:.0%} bootstrap CI"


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


def iqm_rows(x: np.ndarray) -> np.ndarray:
    """``iqm`` of each row of a 2-D array (the same trimming as ``iqm``), vectorised."""
    a = np.sort(np.asarray(x, dtype=float), axis=1)
    k = a.shape[1] // 4
    return np.asarray(a[:, k:a.shape[1] - k].mean(axis=1))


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


def mean_ci(
    x: np.ndarray, confidence: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> tuple[CIMethod, np.ndarray | None, np.ndarray | None]:
    """The CI of the mean over axis 0 by ``ci_method(n)``: ``(method, lo, hi)``, with
    ``lo = hi = None`` for a single run."""
    x = np.asarray(x, dtype=float)
    method = ci_method(x.shape[0])
    if method == "none":
        return method, None, None
    if method == "t":
        return (method, *t_interval(x, confidence))
    return (method, *bootstrap_ci(x, confidence, resamples, seed))


def curve_stats(
    aligned: np.ndarray, grid: np.ndarray, confidence: float = 0.95,
    resamples: int = 2_000, seed: int = 0,
) -> CurveStats:
    """Mean and CI per grid step over the runs covering it (NaN entries ignored).

    The CI follows ``ci_method`` of the number of runs covering the step (t below
    ``BOOTSTRAP_MIN_SEEDS``, bootstrap from it on); steps covered by the same subset of runs
    share one bootstrap draw; a step covered by one run has no band (NaN bounds); a step
    covered by none is NaN.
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
        _, sub_lo, sub_hi = mean_ci(sub, confidence, resamples, seed)
        if sub_lo is not None and sub_hi is not None:
            lo[cols], hi[cols] = sub_lo, sub_hi
    return CurveStats(grid, mean, lo, hi, count)


def summarize(
    group: Group, confidence: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> Row:
    """The table row of a group, from each run's final return (last point of its curve)."""
    finals = np.array([r.final_return for r in group.runs])
    n = finals.size
    method, ci_lo, ci_hi = mean_ci(finals, confidence, resamples, seed)
    steps = [r.final_step for r in group.runs]
    return Row(
        env=group.env, algo=group.algo, overrides=group.overrides_text, seeds=n,
        final_return_mean=float(finals.mean()),
        final_return_std=float(finals.std(ddof=1)) if n > 1 else None,
        final_return_iqm=iqm(finals) if n >= IQM_MIN_SEEDS else None,
        ci95_lo=None if ci_lo is None else float(ci_lo),
        ci95_hi=None if ci_hi is None else float(ci_hi),
        steps_min=min(steps), steps_max=max(steps), ci_method=method,
        seed_list=[r.seed for r in group.runs], run_dirs=[str(r.path) for r in group.runs],
    )


# --------------------------------------------------------------------------- across envs


def stratified_resamples(
    scores: Sequence[np.ndarray], resamples: int = AGGREGATE_RESAMPLES, seed: int = 0
) -> list[np.ndarray]:
    """Stratified bootstrap resamples (Agarwal et al. 2021, appendix A.1; rliable's
    ``StratifiedBootstrap`` without task resampling): for each env (stratum) ``e`` with
    ``n_e`` runs, a ``(resamples, n_e)`` array of its own runs' scores drawn with replacement,
    independently per env. Every resample therefore keeps each env's run count. Seeded by
    ``np.random.default_rng(seed)``, drawing the envs in the given order."""
    rng = np.random.default_rng(seed)
    out = []
    for x in scores:
        x = np.asarray(x, dtype=float).ravel()
        if x.size == 0:
            raise ValueError("a stratum (env) without runs")
        out.append(x[rng.integers(0, x.size, size=(resamples, x.size))])
    return out


def stratified_bootstrap_ci(
    scores: Sequence[np.ndarray],
    statistic: Callable[[np.ndarray], np.ndarray] = iqm_rows,
    confidence: float = 0.95, resamples: int = AGGREGATE_RESAMPLES, seed: int = 0,
) -> tuple[float, float, float]:
    """``(point estimate, lo, hi)`` of an aggregate over envs with a stratified percentile
    bootstrap CI (Agarwal et al. 2021): ``statistic`` maps a ``(k, N)`` array (each row all
    ``N`` (run, env) scores) to ``k`` values (default ``iqm_rows``: the IQM over all runs of
    all envs, as rliable's ``aggregate_iqm``). The CI is the ``(1 - confidence) / 2`` and
    ``(1 + confidence) / 2`` percentiles (``np.percentile``, linear) of the statistic over the
    ``stratified_resamples``.
    """
    flat = np.concatenate([np.asarray(x, dtype=float).ravel() for x in scores])
    point = float(statistic(flat[None, :])[0])
    stats = statistic(np.concatenate(stratified_resamples(scores, resamples, seed), axis=1))
    tail = (1.0 - confidence) / 2.0 * 100.0
    lo, hi = np.percentile(stats, [tail, 100.0 - tail])
    return point, float(lo), float(hi)


@dataclass(frozen=True)
class NormRange:
    """Normalised score = ``(x - low) / (high - low)``; ``source`` says where the two came
    from: ``"given"`` (``--normalize``) or ``"sweep"`` (the default, ``sweep_norm_range``)."""

    low: float
    high: float
    source: str


def normalise(x: np.ndarray, norm: NormRange) -> np.ndarray:
    """Min-max normalisation of returns: ``low`` maps to 0, ``high`` to 1."""
    return (np.asarray(x, dtype=float) - norm.low) / (norm.high - norm.low)


def sweep_norm_range(runs: Sequence[Run]) -> NormRange:
    """The default normalisation of an env when no random/reference scores are given: 0 =
    the lowest eval return of any run of the env at any step (usually an early, near-untrained
    evaluation: a stand-in for the random-policy score, which the runs do not record), 1 = the
    best final return of any run of the env. Scores are then relative to this sweep only.

    Raises :class:`DrlzooError` when the two are equal (every point of every run the same).
    """
    low = float(min(np.min(r.values) for r in runs))
    high = float(max(r.final_return for r in runs))
    if not high > low:
        env = runs[0].env
        raise DrlzooError(
            f"cannot normalise {env}: every eval return of its runs is {high:g}; give its "
            f"random and reference scores with --normalize {env}=LOW:HIGH"
        )
    return NormRange(low, high, "sweep")


@dataclass(frozen=True)
class AggregateRow:
    """One method (algo + settings) across envs: IQM of the normalised final returns of all
    its (run, env) pairs and the stratified bootstrap CI (None when every env has a single
    run: resampling within the envs could not change anything, so there is no interval)."""

    algo: str
    overrides: str
    envs: list[str]
    runs_per_env: list[int]
    iqm: float
    ci95_lo: float | None
    ci95_hi: float | None

    @property
    def label(self) -> str:
        return f"{self.algo} {self.overrides}".strip()


@dataclass(frozen=True)
class Aggregate:
    """The aggregate table: one row per method, the normalisation used per env, and the
    bootstrap settings."""

    rows: list[AggregateRow]
    norms: dict[str, NormRange]
    resamples: int
    seed: int
    confidence: float = 0.95


def resolve_norms(
    envs: Sequence[str], given: Mapping[str, tuple[float, float]]
) -> dict[str, tuple[float, float]]:
    """``given`` keyed by env id, or by its short name (``Pendulum`` for ``Pendulum-v1``);
    raises :class:`DrlzooError` for a name that matches no env (naming the valid ones) or
    more than one, and for an env given twice (by id and by short name)."""
    out: dict[str, tuple[float, float]] = {}
    for name, pair in given.items():
        hits = [e for e in envs if name in (e, env_short_name(e))]
        if len(hits) != 1:
            valid = ", ".join(sorted(envs))
            why = "matches no env of the runs" if not hits else "matches several envs"
            raise DrlzooError(f"--normalize {name}: {why} (envs: {valid})")
        if hits[0] in out:
            raise DrlzooError(f"--normalize given more than once for {hits[0]}")
        out[hits[0]] = pair
    return out


def aggregate(
    groups: Sequence[Group], given: Mapping[str, tuple[float, float]] | None = None,
    confidence: float = 0.95, resamples: int = AGGREGATE_RESAMPLES, seed: int = 0,
) -> Aggregate:
    """IQM of normalised scores across envs per method, with a stratified bootstrap CI
    (Agarwal et al. 2021, as rliable's ``get_interval_estimates(..., aggregate_iqm)``).

    A method is an (algo, settings) pair; its groups in the different envs are its strata.
    Each run's final return is normalised with its env's ``NormRange`` (``given`` as
    ``{env: (low, high)}``, e.g. random-policy and reference scores, else
    ``sweep_norm_range`` of all runs of the env). Envs a method has no runs in are left out of
    its row (``AggregateRow.envs`` lists the ones in it); a method with one run per env gets
    no CI.
    """
    envs = sorted({g.env for g in groups})
    fixed = resolve_norms(envs, given or {})
    norms: dict[str, NormRange] = {}
    for env in envs:
        if env in fixed:
            norms[env] = NormRange(*fixed[env], "given")
        else:
            norms[env] = sweep_norm_range([r for g in groups if g.env == env for r in g.runs])
    methods: dict[tuple[str, str], list[Group]] = {}
    for g in groups:
        methods.setdefault((g.algo, g.overrides_text), []).append(g)
    rows = []
    for (algo, overrides), gs in sorted(methods.items()):
        gs = sorted(gs, key=lambda g: g.env)
        scores = [normalise(np.array([r.final_return for r in g.runs]), norms[g.env])
                  for g in gs]
        point, lo, hi = stratified_bootstrap_ci(scores, iqm_rows, confidence, resamples, seed)
        counts = [len(g.runs) for g in gs]
        single = max(counts) == 1  # zero-width by construction: no interval, not a fake one
        rows.append(AggregateRow(algo, overrides, [g.env for g in gs], counts, point,
                                 None if single else lo, None if single else hi))
    return Aggregate(rows, norms, resamples, seed, confidence)
