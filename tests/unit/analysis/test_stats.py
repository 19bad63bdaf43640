"""drlzoo.analysis.stats: Student t quantiles and intervals, the CI rule by number of seeds,
IQM, and the stratified bootstrap of the aggregate across envs (Agarwal et al. 2021)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from drlzoo.analysis.data import Group, Run
from drlzoo.analysis.render import ci_header, markdown_table
from drlzoo.analysis.stats import (
    NormRange,
    aggregate,
    betainc,
    bootstrap_ci,
    ci_label,
    ci_method,
    curve_stats,
    iqm,
    iqm_rows,
    normalise,
    resolve_norms,
    stratified_bootstrap_ci,
    stratified_resamples,
    summarize,
    t_cdf,
    t_interval,
    t_quantile,
)
from drlzoo.errors import DrlzooError


def _run(env: str, algo: str, seed: int, final: float, start: float | None = None) -> Run:
    """A two-point eval curve ending at ``final`` (starting at ``start``, default final)."""
    return Run(path=Path(f"/runs/{env}/{algo}/seed{seed}"), env=env, algo=algo, seed=seed,
               config=None, steps=np.array([1000, 2000]),
               values=np.array([final if start is None else start, final]))


def _group(finals: list[float], env: str = "Pendulum-v1", algo: str = "td3",
           starts: list[float] | None = None) -> Group:
    starts_: list[float | None] = list(starts) if starts is not None else [None] * len(finals)
    runs = tuple(_run(env, algo, i, f, s) for i, (f, s) in enumerate(zip(finals, starts_,
                                                                          strict=True)))
    return Group(env, algo, (), runs)


# --------------------------------------------------------------------------- Student t


@pytest.mark.parametrize(("df", "expected"), [
    (1, 12.7062), (2, 4.3027), (3, 3.1824), (4, 2.7764), (9, 2.2622), (29, 2.0452),
])
def test_t_quantile_matches_table_values(df: int, expected: float) -> None:
    assert t_quantile(0.975, df) == pytest.approx(expected, abs=1e-4)


@pytest.mark.parametrize("p", [0.51, 0.6, 0.75, 0.9, 0.95, 0.975, 0.99, 0.995, 0.9999])
def test_t_quantile_matches_closed_forms(p: float) -> None:
    # df=1 (Cauchy): tan(pi (p - 1/2)); df=2: (2p - 1) / sqrt(2 p (1 - p));
    # df=4: 2 sqrt(q - 1), q = cos(arccos(sqrt(a)) / 3) / sqrt(a), a = 4 p (1 - p).
    assert t_quantile(p, 1) == pytest.approx(math.tan(math.pi * (p - 0.5)), rel=1e-9)
    assert t_quantile(p, 2) == pytest.approx((2 * p - 1) / math.sqrt(2 * p * (1 - p)), rel=1e-9)
    a = 4 * p * (1 - p)
    q = math.cos(math.acos(math.sqrt(a)) / 3) / math.sqrt(a)
    assert t_quantile(p, 4) == pytest.approx(2 * math.sqrt(q - 1), rel=1e-9)
    # Symmetric about 0, and the CDF inverts it.
    assert t_quantile(1 - p, 3) == pytest.approx(-t_quantile(p, 3), rel=1e-12)
    assert t_cdf(t_quantile(p, 7), 7) == pytest.approx(p, abs=1e-12)


def test_t_quantile_edges_and_large_df() -> None:
    assert t_quantile(0.5, 3) == 0.0
    assert t_quantile(0.975, 1e6) == pytest.approx(1.959964, abs=1e-5)  # -> normal
    for bad in (0.0, 1.0, -0.1, 1.5):
        with pytest.raises(ValueError, match="0 < p < 1"):
            t_quantile(bad, 3)
    with pytest.raises(ValueError, match="df > 0"):
        t_quantile(0.975, 0)


def test_t_quantile_against_scipy() -> None:
    stats = pytest.importorskip("scipy.stats")
    for df in (1, 2, 3, 4, 5, 7, 10, 29, 30, 100, 1000):
        for p in (0.025, 0.1, 0.5, 0.8, 0.95, 0.975, 0.995, 0.9995):
            assert t_quantile(p, df) == pytest.approx(stats.t.ppf(p, df), rel=1e-8, abs=1e-10)


def test_betainc_closed_forms() -> None:
    for x in (0.0, 0.01, 0.3, 0.5, 0.77, 0.999, 1.0):
        assert betainc(1, 1, x) == pytest.approx(x, abs=1e-14)
        assert betainc(3, 1, x) == pytest.approx(x ** 3, abs=1e-14)
        assert betainc(1, 2.5, x) == pytest.approx(1 - (1 - x) ** 2.5, abs=1e-14)


def test_t_interval_of_known_data() -> None:
    # [1, 2, 3, 4]: mean 2.5, s = 1.290994, s/sqrt(4) = 0.645497, t_{0.975,3} = 3.182446.
    lo, hi = t_interval(np.array([1.0, 2.0, 3.0, 4.0]))
    assert (float(lo), float(hi)) == pytest.approx((0.4457397, 4.5542603), abs=1e-6)
    # [10, 14]: s/sqrt(2) = 2, t_{0.975,1} = 12.706205.
    lo, hi = t_interval(np.array([10.0, 14.0]))
    assert (float(lo), float(hi)) == pytest.approx((-13.41241, 37.41241), abs=1e-5)
    # 90%: t_{0.95,3} = 2.353363.
    lo, hi = t_interval(np.array([1.0, 2.0, 3.0, 4.0]), confidence=0.90)
    assert float(hi) - 2.5 == pytest.approx(2.353363 * 0.6454972, abs=1e-6)
    # 2-D: per column, the same as 1-D.
    x = np.array([[1.0, 10.0], [2.0, 14.0], [3.0, 9.0]])
    lo2, hi2 = t_interval(x)
    for j in range(2):
        lo1, hi1 = t_interval(x[:, j])
        assert (lo2[j], hi2[j]) == pytest.approx((float(lo1), float(hi1)))
    with pytest.raises(ValueError, match="at least 2"):
        t_interval(np.array([1.0]))


# --------------------------------------------------------------------------- CI rule


def test_ci_rule_switches_to_bootstrap_at_five_seeds() -> None:
    assert [ci_method(n) for n in range(1, 8)] == ["none", "t", "t", "t", "bootstrap",
                                                   "bootstrap", "bootstrap"]
    assert ci_label("t") == "95% t-CI" and ci_label("bootstrap") == "95% bootstrap CI"
    assert ci_label("none") == "1 seed"
    four = [100.0, 130.0, 250.0, 90.0]
    row4 = summarize(_group(four), resamples=2000, seed=0)
    assert row4.ci_method == "t"
    assert (row4.ci95_lo, row4.ci95_hi) == pytest.approx(
        tuple(float(v) for v in t_interval(np.array(four))))
    five = [*four, 180.0]
    row5 = summarize(_group(five), resamples=2000, seed=0)
    assert row5.ci_method == "bootstrap"
    lo, hi = bootstrap_ci(np.array(five), resamples=2000, seed=0)
    assert (row5.ci95_lo, row5.ci95_hi) == pytest.approx((float(lo), float(hi)))
    # The table header names the interval; mixed tables mark every cell.
    assert "| 95% t-CI |" in markdown_table([row4], "eval/return_mean")
    assert "| 95% bootstrap CI |" in markdown_table([row5], "eval/return_mean")
    mixed = markdown_table([row4, row5], "eval/return_mean")
    assert "| 95% CI (t / bootstrap) |" in mixed and "] (t) |" in mixed
    assert "] (bootstrap) |" in mixed
    assert ci_header(["none"]) == "95% CI"


def test_single_seed_has_no_interval_and_says_so() -> None:
    row = summarize(_group([42.0]))
    assert row.ci_method == "none" and row.ci95_lo is None and row.ci95_hi is None
    assert row.final_return_std is None and row.final_return_iqm is None
    assert "| — (1 seed) |" in markdown_table([row], "eval/return_mean")


def test_iqm_shown_only_from_four_seeds() -> None:
    # n <= 3: trim_mean(x, 0.25) trims floor(n / 4) = 0 values, so it *is* the mean.
    for x in ([5.0, 1.0], [1.0, 2.0, 9.0]):
        assert iqm(x) == pytest.approx(np.mean(x))
        assert summarize(_group(x)).final_return_iqm is None
    # n = 4: the middle two (the median), which differs from the mean.
    row = summarize(_group([1.0, 2.0, 4.0, 100.0]))
    assert row.final_return_iqm == pytest.approx(3.0) and row.final_return_mean == 26.75
    table = markdown_table([summarize(_group([1.0, 2.0, 9.0])), row], "eval/return_mean")
    assert "| 4.00 | 4.36 | — |" in table  # [1, 2, 9]: mean, std, no IQM
    assert "| 3.00 | [" in table  # the n=4 row's IQM


def test_curve_band_follows_the_run_count() -> None:
    grid = np.array([0, 1, 2])
    # Step 0: one run (no band); step 1: three runs (t); step 2: five runs (bootstrap).
    m = np.full((5, 3), np.nan)
    m[0, 0] = 1.0
    m[:3, 1] = [1.0, 2.0, 4.0]
    m[:, 2] = [1.0, 2.0, 4.0, 8.0, 3.0]
    st = curve_stats(m, grid, resamples=1000, seed=0)
    assert np.isnan(st.lo[0]) and np.isnan(st.hi[0]) and st.mean[0] == 1.0
    lo, hi = t_interval(m[:3, 1])
    assert (st.lo[1], st.hi[1]) == pytest.approx((float(lo), float(hi)))
    lo, hi = bootstrap_ci(m[:, 2:3], resamples=1000, seed=0)
    assert (st.lo[2], st.hi[2]) == pytest.approx((float(lo[0]), float(hi[0])))


# --------------------------------------------------------------------------- IQM


def test_iqm_hand_computed_and_rowwise() -> None:
    # 12 values: drop 3 each end -> mean(4, 5, 6, 7, 8, 50) = 80 / 6.
    x = np.array([-100.0, 1, 2, 4, 5, 6, 7, 8, 50, 900, 1000, 2000])
    assert iqm(x) == pytest.approx(80 / 6)
    assert iqm(x[::-1]) == pytest.approx(80 / 6)  # order does not matter
    rows = np.stack([x, x[::-1] * 2, np.arange(12.0)])
    assert iqm_rows(rows) == pytest.approx([iqm(r) for r in rows])


# --------------------------------------------------------------------------- stratified


SCORES = [np.array([0.1, 0.4, 0.35, 0.8, 0.5]), np.array([0.9, 1.0, 0.7]),
          np.array([0.2, 0.25, 0.0, 0.6])]


def test_stratified_resamples_keep_per_env_counts() -> None:
    res = stratified_resamples(SCORES, resamples=300, seed=1)
    assert [r.shape for r in res] == [(300, 5), (300, 3), (300, 4)]
    for r, x in zip(res, SCORES, strict=True):
        assert np.isin(r, x).all()  # each env resampled from its own runs only
    # Seeded: the same seed gives the same draws, another seed other draws.
    again = stratified_resamples(SCORES, resamples=300, seed=1)
    assert all(np.array_equal(a, b) for a, b in zip(res, again, strict=True))
    other = stratified_resamples(SCORES, resamples=300, seed=2)
    assert not all(np.array_equal(a, b) for a, b in zip(res, other, strict=True))


def test_stratified_bootstrap_ci_properties() -> None:
    point, lo, hi = stratified_bootstrap_ci(SCORES, resamples=2000, seed=0)
    assert point == pytest.approx(iqm(np.concatenate(SCORES)))
    assert lo < point < hi
    assert stratified_bootstrap_ci(SCORES, resamples=2000, seed=0) == (point, lo, hi)
    # Independent computation: IQM of each resample's concatenated (run, env) scores.
    res = stratified_resamples(SCORES, resamples=2000, seed=0)
    iqms = [iqm(np.concatenate([r[i] for r in res])) for i in range(2000)]
    assert (lo, hi) == pytest.approx(tuple(np.percentile(iqms, [2.5, 97.5])))
    # Equal scores: a zero-width interval at that score.
    assert stratified_bootstrap_ci([np.full(4, 0.3), np.full(2, 0.3)], resamples=500) == \
        pytest.approx((0.3, 0.3, 0.3))
    # Each env constant but envs different: every stratified resample keeps 3 zeros and
    # 3 ones, so the IQM never changes (an unstratified bootstrap would vary).
    point, lo, hi = stratified_bootstrap_ci([np.zeros(3), np.ones(3)], resamples=500)
    assert point == lo == hi == pytest.approx(0.5)


def test_stratified_bootstrap_matches_rliable() -> None:
    rly = pytest.importorskip("rliable.library")
    metrics = pytest.importorskip("rliable.metrics")
    rng = np.random.default_rng(7)
    matrix = rng.uniform(size=(5, 3))  # (runs, envs), as rliable takes it
    np.random.seed(0)  # rliable's StratifiedBootstrap draws from the global numpy RNG
    points, intervals = rly.get_interval_estimates(
        {"m": matrix}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=20_000)
    point, lo, hi = stratified_bootstrap_ci(list(matrix.T), resamples=20_000, seed=0)
    assert point == pytest.approx(float(points["m"][0]), abs=1e-12)
    # Different random draws: the bounds agree up to Monte Carlo error.
    assert (lo, hi) == pytest.approx((intervals["m"][0, 0], intervals["m"][1, 0]), abs=0.02)


# --------------------------------------------------------------------------- aggregate


def test_aggregate_normalises_per_env_and_pools_runs() -> None:
    groups = [
        _group([10.0, 20.0, 30.0], "Pendulum-v1", "sac", starts=[0.0, 5.0, 5.0]),
        _group([15.0, 25.0], "Pendulum-v1", "td3", starts=[2.0, 2.0]),
        _group([300.0, 100.0, 200.0], "Hopper-v5", "sac", starts=[-100.0, 0.0, 0.0]),
        _group([400.0, 250.0], "Hopper-v5", "td3", starts=[50.0, 0.0]),
    ]
    agg = aggregate(groups, resamples=1000, seed=0)
    # Default ("sweep"): 0 = the lowest eval anywhere in the env, 1 = its best final return.
    assert agg.norms == {"Hopper-v5": NormRange(-100.0, 400.0, "sweep"),
                         "Pendulum-v1": NormRange(0.0, 30.0, "sweep")}
    sac, td3 = agg.rows
    assert (sac.algo, sac.envs, sac.runs_per_env) == ("sac", ["Hopper-v5", "Pendulum-v1"],
                                                      [3, 3])
    sac_scores = [np.array([400, 200, 300]) / 500, np.array([10, 20, 30]) / 30]
    # IQM over the 6 (run, env) scores: drop 1 each end of the sorted 6, mean of 4.
    assert sac.iqm == pytest.approx(iqm(np.concatenate(sac_scores)))
    assert (sac.iqm, sac.ci95_lo, sac.ci95_hi) == pytest.approx(
        stratified_bootstrap_ci(sac_scores, resamples=1000, seed=0))
    assert td3.ci95_lo <= td3.iqm <= td3.ci95_hi
    # Given scores replace the default for that env (by id or short name).
    agg2 = aggregate(groups, {"Hopper": (0.0, 1000.0)}, resamples=1000, seed=0)
    assert agg2.norms["Hopper-v5"] == NormRange(0.0, 1000.0, "given")
    assert agg2.norms["Pendulum-v1"].source == "sweep"
    assert normalise(np.array([0.0, 500.0]), agg2.norms["Hopper-v5"]) == pytest.approx([0, 0.5])
    text = markdown_table([summarize(g) for g in groups], "eval/return_mean", agg2)
    assert "## Aggregate across envs" in text
    assert "| IQM of normalised score (all envs) | 95% stratified bootstrap CI |" in text
    assert "| Hopper-v5 | 0 | 1000 | given |" in text and "| Pendulum-v1 | 0 | 30 | sweep |" in text


def test_aggregate_errors_name_the_env_and_the_fix() -> None:
    flat = [_group([500.0, 500.0], "CartPole-v1"), _group([1.0, 2.0], "Pendulum-v1")]
    with pytest.raises(DrlzooError, match=r"cannot normalise CartPole-v1.*--normalize "
                                          r"CartPole-v1=LOW:HIGH"):
        aggregate(flat)
    assert aggregate(flat, {"CartPole-v1": (0.0, 500.0)}).norms["CartPole-v1"].high == 500.0
    with pytest.raises(DrlzooError, match=r"Hopper: matches no env.*CartPole-v1, Pendulum-v1"):
        resolve_norms(["CartPole-v1", "Pendulum-v1"], {"Hopper": (0.0, 1.0)})
