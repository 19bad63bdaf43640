"""drlzoo.plot: discovery, grouping, alignment, statistics and the CLI on synthetic runs."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from omegaconf import OmegaConf
from torch.utils.tensorboard import SummaryWriter

from drlzoo.analysis.data import Run, find_run_dirs, group_runs, load_run, read_scalars
from drlzoo.analysis.render import band_note, curve_label
from drlzoo.analysis.stats import (
    align,
    bootstrap_ci,
    curve_stats,
    iqm,
    step_grid,
    stratified_bootstrap_ci,
    summarize,
)
from drlzoo.errors import DrlzooError

TAG = "eval/return_mean"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# Final returns per Pendulum group; each curve rises linearly to its final value.
FINALS = {
    ("td3", 0.001): [100.0, 130.0, 250.0],
    ("sac", 0.001): [300.0, 310.0, 420.0],
    ("td3", 0.0003): [50.0, 80.0],
}


def _config(algo: str, env: str, seed: int, lr: float, eval_every: int, total: int) -> Any:
    return {
        "algo": {"name": algo, "lr": lr, "batch_size": 256, "hidden_sizes": [256, 256]},
        "env": {"id": env, "imports": [], "kwargs": {}},
        "seed": seed, "total_steps": total, "device": "auto", "threads": 1,
        "eval": {"every": eval_every, "episodes": 10},
        "checkpoint": {"every": 100000, "buffer": True},
        "log": {"every": 1000, "progress": False}, "resume": None,
    }


def make_run(
    run_dir: Path, algo: str, env: str, seed: int, steps: list[int], values: list[float],
    lr: float = 0.001, hydra: bool = True,
) -> Path:
    """A run dir as the trainer leaves it: events, summary.json and (optionally) .hydra/."""
    run_dir.mkdir(parents=True)
    writer = SummaryWriter(log_dir=str(run_dir))
    for s, v in zip(steps, values, strict=True):
        writer.add_scalar(TAG, v, s)
        writer.add_scalar("train/episode_return", v - 1.0, s)
    writer.close()
    summary = {
        "algo": algo, "env": env, "seed": seed, "total_steps": steps[-1],
        "steps_done": steps[-1], "final_eval_return_mean": values[-1],
        "final_eval_return_std": 0.0, "best_eval_return_mean": max(values),
        "wall_time_s": 1.0, "sps": 1.0, "status": "completed",
    }
    (run_dir / "summary.json").write_text(json.dumps(summary))
    if hydra:
        (run_dir / ".hydra").mkdir()
        every = steps[1] - steps[0]
        cfg = OmegaConf.create(_config(algo, env, seed, lr, every, steps[-1]))
        OmegaConf.save(cfg, run_dir / ".hydra" / "config.yaml")
        overrides = [f"algo={algo}", f"seed={seed}", f"algo.lr={lr}"]
        OmegaConf.save(OmegaConf.create(overrides), run_dir / ".hydra" / "overrides.yaml")
    return run_dir


@pytest.fixture(scope="module")
def sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Pendulum: td3 and sac x 3 seeds, td3 with another lr x 2 seeds (eval every 1000 up to
    10000). Hopper: ddpg x 3 seeds with different eval intervals and lengths."""
    root = tmp_path_factory.mktemp("sweep")
    steps = list(range(1000, 10001, 1000))
    for (algo, lr), finals in FINALS.items():
        for seed, final in enumerate(finals):
            values = [final * s / steps[-1] for s in steps]
            make_run(root / "Pendulum" / algo / f"lr{lr}_seed{seed}", algo, "Pendulum-v1",
                     seed, steps, values, lr=lr)
    hopper = {  # seed: (steps, offset); value = step / 10 + offset
        0: (list(range(1000, 10001, 1000)), 0.0),
        1: ([2500, 5000], 50.0),  # shorter run, coarser evals
        2: (list(range(500, 10001, 500)), 100.0),
    }
    for seed, (st, off) in hopper.items():
        make_run(root / "deep" / "Hopper" / "ddpg" / f"seed{seed}", "ddpg", "Hopper-v5", seed,
                 st, [s / 10 + off for s in st])
    return root


def _groups(sweep: Path) -> dict[str, Any]:
    runs = [load_run(d) for d in find_run_dirs([sweep])]
    return {f"{g.env} {g.label}": g for g in group_runs(runs)}


def test_iqm_hand_examples() -> None:
    # n=8: drop 2 each end -> mean(3, 4, 100, 200) = 307 / 4
    assert iqm([1, 2, 3, 4, 100, 200, 300, 400]) == pytest.approx(76.75)
    assert iqm([100, 1, 4, 2, 3]) == pytest.approx(3.0)  # n=5: drop 1 each end -> (2, 3, 4)
    assert iqm([1, 2, 3, 4, 5, 1000]) == pytest.approx(3.5)  # n=6: middle 4
    assert iqm([1, 2, 9]) == pytest.approx(4.0)  # n<4: nothing dropped
    assert iqm([7]) == 7.0


def test_bootstrap_ci_matches_independent_computation() -> None:
    x = np.array([100.0, 130.0, 250.0, 90.0])
    lo, hi = bootstrap_ci(x, resamples=5000, seed=3)
    idx = np.random.default_rng(3).integers(0, 4, size=(5000, 4))
    means = x[idx].mean(axis=1)
    assert (lo, hi) == pytest.approx(tuple(np.percentile(means, [2.5, 97.5])))
    assert lo < x.mean() < hi
    # 2-D: each column gets the same resampled runs as the 1-D computation.
    lo2, hi2 = bootstrap_ci(np.stack([x, 2 * x], axis=1), resamples=5000, seed=3)
    assert lo2 == pytest.approx([lo, 2 * lo]) and hi2 == pytest.approx([hi, 2 * hi])


def test_discovers_all_runs_at_any_depth(sweep: Path) -> None:
    dirs = find_run_dirs([sweep])
    assert len(dirs) == 11
    assert not any(".hydra" in d.parts for d in dirs)
    # Overlapping paths do not count a run twice.
    assert len(find_run_dirs([sweep, sweep / "Pendulum"])) == 11


def test_groups_by_env_algo_and_differing_settings(sweep: Path) -> None:
    groups = _groups(sweep)
    assert sorted(groups) == [
        "Hopper-v5 ddpg",  # eval.every and total_steps differ: still one group
        "Pendulum-v1 sac",
        "Pendulum-v1 td3 algo.lr=0.0003",
        "Pendulum-v1 td3 algo.lr=0.001",
    ]
    assert {k: len(g.runs) for k, g in groups.items()} == {
        "Hopper-v5 ddpg": 3, "Pendulum-v1 sac": 3, "Pendulum-v1 td3 algo.lr=0.0003": 2,
        "Pendulum-v1 td3 algo.lr=0.001": 3,
    }
    # sac's configs all have lr=0.001: the lr only splits td3, where it differs.
    assert groups["Pendulum-v1 sac"].overrides == ()


# t_{0.975, n-1} for n = 2, 3 (Student t; 4.302653 = 0.95 / sqrt(2 * 0.975 * 0.025)).
T975 = {2: 12.706205, 3: 4.302653}


def test_summary_rows_match_hand_computation(sweep: Path) -> None:
    for key, (algo, lr) in [("Pendulum-v1 td3 algo.lr=0.001", ("td3", 0.001)),
                            ("Pendulum-v1 sac", ("sac", 0.001)),
                            ("Pendulum-v1 td3 algo.lr=0.0003", ("td3", 0.0003))]:
        row = summarize(_groups(sweep)[key], resamples=2000, seed=0)
        x = np.array(FINALS[(algo, lr)])
        assert row.seeds == x.size and sorted(row.seed_list) == list(range(x.size))
        assert row.final_return_mean == pytest.approx(x.mean())
        assert row.final_return_std == pytest.approx(x.std(ddof=1))
        assert row.final_return_iqm is None  # 2-3 seeds: the IQM would equal the mean
        # 2-3 seeds: the Student-t interval mean ± t * s / sqrt(n).
        half = T975[x.size] * x.std(ddof=1) / np.sqrt(x.size)
        assert row.ci_method == "t"
        assert [row.ci95_lo, row.ci95_hi] == pytest.approx([x.mean() - half, x.mean() + half],
                                                           rel=1e-6)
        assert row.ci95_lo is not None and row.ci95_hi is not None
        assert row.ci95_lo <= row.final_return_mean <= row.ci95_hi
        assert (row.steps_min, row.steps_max) == (10000, 10000)
    hopper = summarize(_groups(sweep)["Hopper-v5 ddpg"])
    assert (hopper.steps_min, hopper.steps_max) == (5000, 10000)
    assert hopper.final_return_mean == pytest.approx((1000 + 550 + 1100) / 3)


def test_alignment_interpolates_within_each_run_only(sweep: Path) -> None:
    group = _groups(sweep)["Hopper-v5 ddpg"]
    runs = sorted(group.runs, key=lambda r: r.seed or 0)
    grid = step_grid(runs)
    assert grid.tolist() == list(range(500, 10001, 500))  # union of the eval steps
    m = align(runs, grid)
    col = {int(s): i for i, s in enumerate(grid)}
    # Step 1500: seed 0 interpolated between (1000, 100) and (2000, 200); seed 1 starts at 2500.
    assert m[0, col[1500]] == pytest.approx(150.0)
    assert np.isnan(m[1, col[1500]]) and m[2, col[1500]] == pytest.approx(250.0)
    # Past the short run's end (5000) it is NaN: never extrapolated.
    assert np.isnan(m[1, col[5500]]) and np.isnan(m[1, col[10000]])
    assert np.isnan(m[0, col[500]])  # nor before a run's first point
    st = curve_stats(m, grid, resamples=500)
    assert st.count[col[5000]] == 3 and st.mean[col[5000]] == pytest.approx(550.0)
    # 7500: only the two longer runs contribute (750 and 850).
    assert st.count[col[7500]] == 2 and st.mean[col[7500]] == pytest.approx(800.0)
    assert st.lo[col[7500]] <= 800.0 <= st.hi[col[7500]]
    # 500: one run covers it -> its value, no band (NaN bounds).
    assert st.count[col[500]] == 1 and st.mean[col[500]] == pytest.approx(150.0)
    assert np.isnan(st.lo[col[500]]) and np.isnan(st.hi[col[500]])


def test_resumed_run_keeps_the_purged_curve(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    writer = SummaryWriter(log_dir=str(run_dir))
    for s in range(0, 60, 10):
        writer.add_scalar(TAG, float(s), s)
    writer.close()
    time.sleep(1.05)  # a new events file name (its timestamp is in seconds)
    writer = SummaryWriter(log_dir=str(run_dir), purge_step=30)  # resumed from step 30
    for s in range(30, 80, 10):
        writer.add_scalar(TAG, s + 1000.0, s)
    writer.close()
    assert len(list(run_dir.glob("events.out.tfevents.*"))) == 2
    steps, values = read_scalars(run_dir, TAG)
    assert steps.tolist() == list(range(0, 80, 10))
    assert values.tolist() == [0, 10, 20, 1030, 1040, 1050, 1060, 1070]


def test_runs_without_hydra_config_group_by_algo_and_env(tmp_path: Path) -> None:
    for seed in range(2):
        make_run(tmp_path / f"s{seed}", "dqn", "CartPole-v1", seed, [100, 200], [1.0, 2.0 + seed],
                 lr=0.1 * (seed + 1), hydra=False)
    runs = [load_run(d) for d in find_run_dirs([tmp_path])]
    assert [r.config for r in runs] == [None, None]
    (group,) = group_runs(runs)
    assert group.label == "dqn" and len(group.runs) == 2


def test_missing_tag_names_the_tag_and_the_existing_ones(sweep: Path) -> None:
    run_dir = find_run_dirs([sweep])[0]
    with pytest.raises(DrlzooError, match=r"'eval/nope'.*eval/return_mean, train/episode_ret"):
        load_run(run_dir, "eval/nope")


def _run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "drlzoo.plot", *args],
                          capture_output=True, text=True, timeout=120)


def test_cli_writes_png_markdown_and_json(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _run_cli(str(sweep), "--out", str(out), "--resamples", "1000")
    assert proc.returncode == 0, proc.stderr
    for env in ("Pendulum", "Hopper"):
        png = (out / f"{env}.png").read_bytes()
        assert png.startswith(PNG_SIGNATURE) and len(png) > 1000
    md = (out / "results.md").read_text()
    assert md in proc.stdout
    groups_md = md.split("## Aggregate across envs")[0]
    table = [line for line in groups_md.splitlines()
             if line.startswith("| ") and "---" not in line]
    assert len(table) == 1 + 4  # header + one row per group
    assert "| Pendulum-v1 | td3 | algo.lr=0.0003 | 2 |" in md
    assert "| 95% t-CI |" in table[0]  # 2-3 seeds everywhere: Student t
    payload = json.loads((out / "results.json").read_text())
    rows = payload["rows"]
    assert [(r["algo"], r["overrides"], r["seeds"]) for r in rows] == [
        ("ddpg", "", 3), ("sac", "", 3), ("td3", "algo.lr=0.0003", 2), ("td3", "algo.lr=0.001", 3),
    ]
    # Two envs: the aggregate comes automatically (here each method has runs in one env).
    assert (out / "aggregate.png").read_bytes().startswith(PNG_SIGNATURE)
    assert [len(r["envs"]) for r in payload["aggregate"]["rows"]] == [1, 1, 1, 1]
    assert "| 1 of 2 (Hopper-v5) |" in md


@pytest.mark.parametrize("case", ["missing", "empty"])
def test_cli_bad_paths_give_one_error_line(case: str, tmp_path: Path) -> None:
    path = tmp_path / "nowhere"
    if case == "empty":
        path.mkdir()
    proc = _run_cli(str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drlzoo: error:"), proc.stderr
    assert str(path) in lines[0]
    assert ("does not exist" if case == "missing" else "no run dirs") in lines[0]
    assert not (tmp_path / "out").exists()


def test_single_seed_row_has_no_std_or_ci(tmp_path: Path) -> None:
    make_run(tmp_path / "r", "sac", "Pendulum-v1", 0, [10, 20], [1.0, 5.0])
    runs: list[Run] = [load_run(tmp_path / "r")]
    row = summarize(group_runs(runs)[0])
    assert row.seeds == 1 and row.final_return_mean == 5.0 and row.final_return_iqm is None
    assert row.final_return_std is None and row.ci95_lo is None and row.ci95_hi is None
    assert row.ci_method == "none"


# --------------------------------------------------------------------------- several envs

# (env, algo): (first eval return, final returns per seed).
MULTI = {
    ("Pendulum-v1", "td3"): (-1300.0, [-200.0, -180.0, -150.0, -400.0, -170.0]),
    ("Pendulum-v1", "sac"): (-1200.0, [-160.0, -190.0, -300.0]),
    ("Pendulum-v1", "ddpg"): (-1250.0, [-350.0]),
    ("Hopper-v5", "td3"): (10.0, [3000.0, 2500.0, 2800.0, 1000.0, 3100.0]),
    ("Hopper-v5", "sac"): (20.0, [2000.0, 2600.0, 2200.0]),
}


@pytest.fixture(scope="module")
def multi_env(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two envs: td3 x 5 seeds (bootstrap CI) and sac x 3 seeds (t-CI) in both, ddpg x 1
    seed (no CI) in Pendulum only; each curve goes from its first eval return to its final."""
    root = tmp_path_factory.mktemp("multi_env")
    for (env, algo), (start, finals) in MULTI.items():
        for seed, final in enumerate(finals):
            make_run(root / env.split("-")[0] / algo / f"seed{seed}", algo, env, seed,
                     [1000, 2000], [start, final])
    return root


def _expected_aggregate(algo: str) -> tuple[float, list[np.ndarray]]:
    """Hand computation: per env 0 = the lowest eval return, 1 = the best final return."""
    scores = []
    for env in ("Hopper-v5", "Pendulum-v1"):  # the strata in sorted env order
        mine = [v for (e, _), v in MULTI.items() if e == env]
        low = min(min(start, *finals) for start, finals in mine)
        high = max(max(finals) for _, finals in mine)
        scores.append((np.array(MULTI[(env, algo)][1]) - low) / (high - low))
    return iqm(np.concatenate(scores)), scores


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    from drlzoo.analysis.plot import main

    code = 0
    try:
        main(list(args))
    except SystemExit as e:
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_aggregate_across_envs(multi_env: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = _run_cli(str(multi_env), "--out", str(out), "--resamples", "1000")
    assert proc.returncode == 0, proc.stderr
    for name in ("Pendulum", "Hopper", "aggregate"):
        assert (out / f"{name}.png").read_bytes().startswith(PNG_SIGNATURE)
    md = (out / "results.md").read_text()
    assert md in proc.stdout
    # Per group: the CI named by the number of seeds, IQM only from 4 seeds on.
    assert "| 95% CI (t / bootstrap) |" in md
    lines = {tuple(c.strip() for c in line.split("|")[1:4]): line for line in md.splitlines()
             if line.startswith("| ") and "---" not in line}
    assert lines[("Pendulum-v1", "ddpg", "—")].endswith("| — | — | — (1 seed) | 2000–2000 |")
    assert "] (t) |" in lines[("Hopper-v5", "sac", "—")]
    assert "| — | [" in lines[("Hopper-v5", "sac", "—")]  # 3 seeds: no IQM
    assert "] (bootstrap) |" in lines[("Hopper-v5", "td3", "—")]
    # IQM of 5: the middle 3 of 1000, 2500, 2800, 3000, 3100.
    assert "| 2766.67 | [" in lines[("Hopper-v5", "td3", "—")]
    # Across envs: IQM of normalised scores, stratified bootstrap CI.
    assert "## Aggregate across envs" in md and "IQM of normalised score (all envs)" in md
    payload = json.loads((out / "results.json").read_text())
    agg = payload["aggregate"]
    assert agg["resamples"] == 2000 and agg["seed"] == 0
    assert agg["normalization"]["Hopper-v5"] == {"low": 10.0, "high": 3100.0, "source": "sweep"}
    assert agg["normalization"]["Pendulum-v1"] == {"low": -1300.0, "high": -150.0,
                                                   "source": "sweep"}
    by_algo = {r["algo"]: r for r in agg["rows"]}
    assert by_algo["ddpg"]["envs"] == ["Pendulum-v1"]
    # One run per env: resampling cannot vary it, so no (fake zero-width) interval.
    assert by_algo["ddpg"]["ci95_lo"] is None and by_algo["ddpg"]["ci95_hi"] is None
    assert "| 1 of 2 (Pendulum-v1) | 1 | 0.826 | — (1 run per env) |" in md
    for algo in ("sac", "td3"):
        point, scores = _expected_aggregate(algo)
        r = by_algo[algo]
        assert r["envs"] == ["Hopper-v5", "Pendulum-v1"]
        assert r["runs_per_env"] == [len(s) for s in scores]
        assert r["iqm"] == pytest.approx(point)
        assert (r["iqm"], r["ci95_lo"], r["ci95_hi"]) == pytest.approx(
            stratified_bootstrap_ci(scores, resamples=2000, seed=0))
        assert r["ci95_lo"] <= r["iqm"] <= r["ci95_hi"]


def test_legend_names_the_interval(multi_env: Path) -> None:
    groups = {f"{g.env} {g.algo}": g for g in group_runs(
        [load_run(d) for d in find_run_dirs([multi_env])])}
    labels = {}
    for key, g in groups.items():
        grid = step_grid(g.runs)
        labels[key] = curve_label(g, curve_stats(align(g.runs, grid), grid, resamples=200))
    assert labels["Pendulum-v1 td3"] == "td3 (n=5, 95% bootstrap CI)"
    assert labels["Pendulum-v1 sac"] == "sac (n=3, 95% t-CI)"
    assert labels["Pendulum-v1 ddpg"] == "ddpg (1 seed)"
    assert band_note({"t", "bootstrap", "none"}) == (
        "shaded 95% CI of the mean: t-CI for 2–4 runs, bootstrap for 5+; no band for 1 run")


def test_cli_normalize_and_aggregate_off(
    multi_env: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "given"
    code, stdout, err = _main(capsys, str(multi_env), "--out", str(out), "--resamples", "200",
                              "--aggregate-resamples", "500", "--normalize",
                              "Pendulum=-1500:0", "--normalize", "Hopper-v5=0:4000")
    assert code == 0, err
    agg = json.loads((out / "results.json").read_text())["aggregate"]
    assert agg["resamples"] == 500
    assert agg["normalization"] == {
        "Hopper-v5": {"low": 0.0, "high": 4000.0, "source": "given"},
        "Pendulum-v1": {"low": -1500.0, "high": 0.0, "source": "given"},
    }
    sac = next(r for r in agg["rows"] if r["algo"] == "sac")
    scores = [np.array(MULTI[("Hopper-v5", "sac")][1]) / 4000,
              (np.array(MULTI[("Pendulum-v1", "sac")][1]) + 1500) / 1500]
    assert sac["iqm"] == pytest.approx(iqm(np.concatenate(scores)))
    assert "| Hopper-v5 | 0 | 4000 | given |" in stdout
    off = tmp_path / "off"
    code, stdout, err = _main(capsys, str(multi_env), "--out", str(off), "--resamples", "200",
                              "--aggregate", "off")
    assert code == 0, err
    assert json.loads((off / "results.json").read_text())["aggregate"] is None
    assert not (off / "aggregate.png").exists() and "Aggregate" not in stdout


@pytest.mark.parametrize(("args", "message"), [
    (["--aggregate", "maybe"], r"--aggregate: invalid choice: 'maybe' \(choose from "
                               r"'?auto'?, '?on'?, '?off'?\)"),
    (["--normalize", "Pendulum"], r"--normalize expects ENV=LOW:HIGH .*got 'Pendulum'"),
    (["--normalize", "Hopper=1:x"], r"--normalize expects ENV=LOW:HIGH"),
    (["--normalize", "Hopper=5:1"], r"--normalize Hopper=5:1: HIGH must be greater than LOW"),
    (["--normalize", "Walker2d=0:1"], r"--normalize Walker2d: matches no env of the runs "
                                      r"\(envs: Hopper-v5, Pendulum-v1\)"),
    (["--normalize", "Hopper=0:1", "--normalize", "Hopper=0:2"], r"more than once for Hopper"),
    (["--aggregate", "off", "--normalize", "Hopper=0:1"], r"drop --aggregate off"),
    (["--aggregate-resamples", "0"], r"--aggregate-resamples must be a positive integer"),
])
def test_cli_aggregate_errors_give_one_line(
    args: list[str], message: str, multi_env: Path, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = _main(capsys, str(multi_env), "--out", str(tmp_path / "out"), *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drlzoo: error:"), err
    assert re.search(message, lines[0]), lines[0]
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_cli_refuses_an_env_it_cannot_normalise(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for env in ("CartPole-v1", "Acrobot-v1"):
        for seed in range(2):
            value = 500.0 if env == "CartPole-v1" else -100.0 + seed
            make_run(tmp_path / "runs" / env / f"seed{seed}", "dqn", env, seed, [1000, 2000],
                     [value, value])
    code, _, err = _main(capsys, str(tmp_path / "runs"), "--out", str(tmp_path / "out"))
    assert code == 2 and err.count("\n") == 1
    assert "cannot normalise CartPole-v1: every eval return of its runs is 500" in err
    assert "--normalize CartPole-v1=LOW:HIGH" in err
    code, _, err = _main(capsys, str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
                         "--normalize", "CartPole=0:500")
    assert code == 0, err
