"""The helpers in scripts/: reproduce (its plan from a committed results file), export then
evaluate (the exported file plays the same episodes as the run's own policy), and the SLURM
array template (USR1 -> checkpoint and requeue, the requeue's SIGTERM -> exit 143, the
requeued task continues the run), the last with a stand-in for scontrol. And the planning
and report of benchmarks/matrix.py, without its training runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import pytest
from benchmarks.matrix import CLASSIC, NAME, PUBLISHED, Pair, plan, write_report
from omegaconf import OmegaConf

from drlzoo.registry import ALGOS
from tests.conftest import train_config

ROOT = Path(__file__).resolve().parent.parent.parent
SCRIPTS = ROOT / "scripts"
TINY_DQN = ["algo=dqn", "env=CartPole", "algo.hidden_sizes=[16,16]", "algo.batch_size=16",
            "algo.buffer_size=2000", "algo.learning_starts=100", "threads=1",
            "eval.episodes=2"]


def test_reproduce_reads_the_command_and_commit_of_a_results_file() -> None:
    out = subprocess.run([sys.executable, str(SCRIPTS / "reproduce.py"),
                          "benchmarks/results/a3c_solve_CartPole.md", "--dry-run"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "results file: benchmarks/results/a3c_solve_CartPole.md"
    assert lines[1] == "command:      python benchmarks/a3c.py solve --env CartPole"
    assert lines[2].startswith("commit:       7149c11")


def test_reproduce_refuses_a_file_without_a_command(tmp_path: Path) -> None:
    (tmp_path / "table.md").write_text("| a | b |\n")
    out = subprocess.run([sys.executable, str(SCRIPTS / "reproduce.py"),
                          str(tmp_path / "table.md"), "--dry-run"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode != 0
    assert "names no '- Command: `...`' line" in out.stderr


@pytest.fixture(scope="module")
def dqn_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run_dir = tmp_path_factory.mktemp("dqn") / "run"
    proc = subprocess.run([sys.executable, "-m", "drlzoo.train", *TINY_DQN, "total_steps=600",
                           "eval.every=300", "log.progress=false", f"hydra.run.dir={run_dir}"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return run_dir


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_export_then_evaluate_plays_the_same_episodes(dqn_run: Path, fmt: str,
                                                      tmp_path: Path) -> None:
    if fmt == "onnx":
        pytest.importorskip("onnxruntime")
    out_file = tmp_path / f"policy.{'onnx' if fmt == 'onnx' else 'pt'}"
    proc = subprocess.run([sys.executable, str(SCRIPTS / "export_and_evaluate.py"), str(dqn_run),
                           "--format", fmt, "--checkpoint", "best", "--episodes", "3",
                           "--out", str(out_file)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert out_file.is_file()
    rows = [line.split() for line in proc.stdout.splitlines() if line[:7].strip().isdigit()]
    assert len(rows) == 3 and all(float(a) == float(b) for _, a, b in rows)
    assert "(3 episodes)" in proc.stdout


def wait_for(predicate, timeout: float) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError("timed out")
        time.sleep(0.2)


def test_slurm_array_checkpoints_requeues_and_continues(tmp_path: Path) -> None:
    fake_bin = tmp_path / "bin"
    fake_bin.mkdir()
    calls = tmp_path / "scontrol.calls"
    (fake_bin / "scontrol").write_text(f'#!/bin/sh\necho "$@" >> {calls}\n')
    (fake_bin / "scontrol").chmod(0o755)
    env = {**os.environ, "PATH": f"{fake_bin}{os.pathsep}{os.environ['PATH']}",
           "SLURM_ARRAY_JOB_ID": "77", "SLURM_ARRAY_TASK_ID": "1", "SLURM_JOB_ID": "78",
           "DRLZOO_RUNS": str(tmp_path / "runs")}
    cmd = ["bash", str(SCRIPTS / "slurm_array.sbatch"), *TINY_DQN, "total_steps=10000",
           "eval.every=0", "checkpoint.every=0", "checkpoint.buffer=false"]
    run_dir = tmp_path / "runs" / "77" / "seed1"
    log = run_dir / "train.log"
    job = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    try:
        wait_for(lambda: log.is_file() and "training dqn" in log.read_text(), 120)
        time.sleep(2)  # into the training loop
        job.send_signal(signal.SIGUSR1)  # SLURM's --signal=B:USR1@300
        wait_for(lambda: "checkpoint written on request" in log.read_text(), 60)
        wait_for(lambda: calls.is_file(), 30)
        assert calls.read_text().split() == ["requeue", "78"]
        job.send_signal(signal.SIGTERM)  # what the requeue sends
        assert job.wait(timeout=60) == 143
    finally:
        if job.poll() is None:
            job.kill()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["steps_done"] < 10000
    # The requeued task: the same command into the same run dir continues the run.
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "resuming dqn" in log.read_text()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps_done"] == 10000


def test_matrix_plans_pairs_by_the_registrys_action_spaces_and_the_tuned_budgets() -> None:
    """A pair is an algorithm whose registry entry handles the env's action space; its budget
    is the total_steps of its tuned file (or of the one that file takes its defaults from),
    which is what ``python -m drlzoo.train algo=<a> env=<E>`` runs; every published rl-zoo
    number belongs to a planned pair at the zoo's own n_timesteps."""
    pairs = {(p.algo, p.env): p for p in plan(sorted(ALGOS), CLASSIC)}
    assert len(pairs) == len(ALGOS) * len(CLASSIC)
    for env in CLASSIC:
        space = gym.make(OmegaConf.load(ROOT / "configs" / "env" / f"{env}.yaml").id).action_space
        for algo, spec in ALGOS.items():
            why = pairs[(algo, env)].why_not or ""
            assert why.startswith("action space") != isinstance(space, spec.action_spaces)
    assert pairs[("dqn", "Pendulum")].why_not == (
        "action space: Pendulum has Box, dqn handles Discrete")
    for algo, env in [("dqn", "CartPole"), ("per_dqn", "MountainCar"), ("ppo", "Pendulum"),
                      ("a2c", "MountainCarContinuous")]:
        assert pairs[(algo, env)].steps == train_config(f"algo={algo}", f"env={env}").total_steps
    assert pairs[("per_dqn", "MountainCar")].source == "configs/tuned/dqn_MountainCar.yaml"
    assert pairs[("a3c", "CartPole")].steps is None  # its tuned file sets no total_steps
    assert pairs[("a3c", "CartPole")].why_not == (
        "no budget: configs/tuned/a3c_CartPole.yaml sets no total_steps")
    assert pairs[("naf", "Pendulum")].why_not == "no budget: no configs/tuned/naf_Pendulum.yaml"
    assert {k: pairs[k].steps for k in PUBLISHED} == {k: p.n_timesteps
                                                      for k, p in PUBLISHED.items()}


def test_matrix_list_prints_the_plan() -> None:
    """``--list``: the planned pairs with their budgets and files, then those not run."""
    out = subprocess.run([sys.executable, "benchmarks/matrix.py", "--list", "--algos", "dqn",
                          "sac", "--envs", "CartPole", "Pendulum", "--seeds", "0", "1"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = [line.split() for line in out.stdout.splitlines()]
    assert out.stdout.splitlines()[0] == "planned: 2 pairs x 2 seeds = 4 runs, 140,000 env steps"
    assert lines[1][:4] == ["dqn", "CartPole", "50,000", "configs/tuned/dqn_CartPole.yaml"]
    assert lines[2][:4] == ["sac", "Pendulum", "20,000", "configs/tuned/sac_Pendulum.yaml"]
    assert lines[3] == ["not", "run:"]
    assert {tuple(line[:3]) for line in lines[4:]} == {
        ("sac", "CartPole", "action"), ("dqn", "Pendulum", "action")}


def test_matrix_report_puts_each_pair_next_to_its_published_number(tmp_path: Path) -> None:
    (tmp_path / NAME).mkdir()
    record = {"summary": {"seed": 0, "steps_done": 50_000, "final_eval_return_mean": 500.0,
                          "wall_time_s": 90.0},
              "machine": "test CPU", "parallel_runs": 2, "commit": "abc1234"}
    (tmp_path / NAME / "dqn_CartPole_seed0.json").write_text(json.dumps(record))
    pairs = [Pair("dqn", "CartPole", 50_000, None, "configs/tuned/dqn_CartPole.yaml"),
             Pair("double_dqn", "CartPole", 50_000, None, "configs/tuned/dqn_CartPole.yaml"),
             Pair("a3c", "CartPole", None, "no budget: it has none"),
             Pair("sac", "CartPole", None, "action space: CartPole has Discrete")]
    md = write_report(pairs, ["--seeds", "0"], results=tmp_path).read_text()
    assert "- Command (latest invocation): `python benchmarks/matrix.py --seeds 0`" in md
    assert ("| CartPole | dqn | 50,000 | 1 | 500.0 | 0: 500.0 | 90 s | 500.0 ± 0.0 at 50k "
            "| benchmark.md line 77 | ✅ ≥ 475.0, 1 of 3 seeds | — |") in md
    assert ("| CartPole | double_dqn | 50,000 | 0 | — | — | — | — (no rl-zoo number) | — | — "
            "| — |" in md)
    assert "- a3c on CartPole: no budget: it has none" in md
    assert "sac on CartPole" not in md and "| CartPole | sac |" not in md


def test_naf_report_gives_each_seeds_first_step_at_the_early_marks() -> None:
    from benchmarks.naf import early_rows

    def rec(seed: int, curve: list[tuple[int, float]]) -> dict:
        return {"summary": {"seed": seed}, "eval_curve": curve}

    runs = {"naf": [rec(0, [(2500, 100.0), (5000, 600.0), (7500, 1200.0)]),
                    rec(1, [(2500, 400.0), (5000, 450.0)])],
            "ddpg": [rec(0, [(2500, 1000.0)])]}
    assert early_rows(runs, (500.0, 1000.0)) == [
        "| learner | first step at ≥ 500, per seed | first step at ≥ 1000, per seed |",
        "|---|---|---|",
        "| naf | 0: 5000, 1: never | 0: 7500, 1: never |",
        "| naf_imagination | — | — |",
        "| ddpg | 0: 2500 | 0: 2500 |",
    ]


def test_matrix_holds_a_pair_to_rl_zoos_mean_less_its_std_or_5_percent() -> None:
    from benchmarks.matrix import bar, verdict

    assert bar(PUBLISHED[("dqn", "CartPole")]) == 475.0  # 500 ± 0: 5% of 500
    assert bar(PUBLISHED[("dqn", "Acrobot")]) == pytest.approx(-76.639 - 11.752)  # the std
    assert verdict(-90.0, 3, "dqn", "Acrobot") == "❌ < -88.4"
    assert verdict(-80.0, 3, "per_dqn", "Acrobot") == "✅ ≥ -88.4 (rl-zoo's dqn)"
    assert verdict(480.0, 2, "ppo", "CartPole") == "✅ ≥ 475.0, 2 of 3 seeds"
    assert verdict(0.0, 3, "a3c", "CartPole") == "— (no reference)"


def test_rlzoo_here_reports_rl_zoos_own_runs_and_the_matrix_shows_their_median(
        tmp_path: Path) -> None:
    import numpy as np
    from benchmarks.rlzoo_here import NAME as HERE
    from benchmarks.rlzoo_here import callback_curve, experiment_dir
    from benchmarks.rlzoo_here import write_report as here_report

    # rl-zoo's layout: <folder>/<algo>/<EnvId>_<n>/evaluations.npz, 2 evaluations x 3 episodes.
    exp = tmp_path / "run" / "dqn" / "CartPole-v1_1"
    exp.mkdir(parents=True)
    np.savez(exp / "evaluations.npz", timesteps=np.array([5000, 10000]),
             results=np.array([[10.0, 20.0, 30.0], [500.0, 500.0, 500.0]]))
    assert experiment_dir(tmp_path / "run", "dqn", "CartPole") == exp
    assert callback_curve(exp) == [(5000, 20.0), (10000, 500.0)]
    with pytest.raises(FileNotFoundError, match="expected one rl-zoo experiment"):
        experiment_dir(tmp_path / "run", "dqn", "Acrobot")

    (tmp_path / HERE).mkdir()
    for seed, final in ((0, 500.0), (1, 120.0), (2, 300.0)):
        rec = {"algo": "dqn", "env": "CartPole", "seed": seed, "final_eval_return_mean": final,
               "callback_curve": [[5000, 50.0], [50000, final]], "wall_s": 100.0 + seed,
               "machine": "test CPU", "rl_zoo3": "2.9.2"}
        (tmp_path / HERE / f"dqn_CartPole_seed{seed}.json").write_text(json.dumps(rec))
    md = here_report(["--algos", "dqn"], results=tmp_path).read_text()
    assert ("| CartPole | dqn | 3 | 300.0 | 0: 500.0, 1: 120.0, 2: 300.0 | 500.0, 120.0, 300.0 "
            "| 100 s, 101 s, 102 s | 500.0 ± 0.0 at 50k |") in md
    # The matrix row of DQN and of a DQN preset (held to rl-zoo's DQN) show that median.
    pairs = [Pair("dqn", "CartPole", 50_000, None, "configs/tuned/dqn_CartPole.yaml"),
             Pair("dueling_dqn", "CartPole", 50_000, None, "configs/tuned/dqn_CartPole.yaml")]
    md = write_report(pairs, ["--report"], results=tmp_path).read_text()
    assert "| benchmark.md line 77 | — | 300.0 (3) |" in md
    assert "| — (no rl-zoo number) | — | — | 300.0 (3, dqn) |" in md


def test_matrix_readme_rewrites_only_the_table_between_its_markers(tmp_path: Path) -> None:
    from benchmarks.matrix import README_BEGIN, README_END, rewrite_readme

    (tmp_path / NAME).mkdir()
    for seed, final in ((0, 500.0), (1, 137.8)):
        record = {"summary": {"seed": seed, "steps_done": 50_000,
                              "final_eval_return_mean": final, "wall_time_s": 60.0},
                  "machine": "test CPU", "parallel_runs": 2, "commit": "abc1234"}
        (tmp_path / NAME / f"dqn_CartPole_seed{seed}.json").write_text(json.dumps(record))
    readme = tmp_path / "README.md"
    readme.write_text(f"before\n{README_BEGIN}\n| old | row |\n{README_END}\nafter\n")
    pairs = [Pair("dqn", "CartPole", 50_000, None, "configs/tuned/dqn_CartPole.yaml"),
             Pair("ppo", "CartPole", 100_000, None, "configs/tuned/ppo_CartPole.yaml"),
             Pair("a3c", "CartPole", None, "no budget")]
    rewrite_readme(pairs, readme, results=tmp_path)
    assert readme.read_text().split("\n") == [
        "before", README_BEGIN, "*2 of 6 runs done.*", "",
        "| env | algo | budget | seeds | final eval, median | per seed | rl-zoo "
        "| matches rl-zoo | rl-zoo here |", "|---|---|---|---|---|---|---|---|---|",
        "| CartPole | dqn | 50,000 | 2 | 318.9 | 500.0, 137.8 | 500.0 ± 0.0 "
        "| ❌ < 475.0, 2 of 3 seeds | — |",
        "", "† resumed after a stop signal (the report gives the step): the stop's checkpoint "
        "is an episode boundary that the same command run without a stop does not have, so "
        "from there on the run is another trajectory of the same algorithm "
        "(docs/architecture.md, principle 7).",
        README_END, "after", ""]
    readme.write_text("no markers\n")
    with pytest.raises(SystemExit, match="no matrix table markers"):
        rewrite_readme(pairs, readme, results=tmp_path)


def test_a_resumed_matrix_run_says_where_it_was_cut(tmp_path: Path) -> None:
    from benchmarks.common import resume_steps, resumed_note

    run = tmp_path / "run"
    run.mkdir()
    assert resume_steps(run) == []  # no log
    (run / "train.log").write_text(
        "[t][drlzoo][INFO] - interrupted: final eval return 109.0 ± 3.7 (21249 steps, 23 s)\n"
        "[t][drlzoo][INFO] - resuming dqn on CartPole-v1 from step 21249 (21249 transitions "
        "in the buffer, 10240 updates) to 50000 -> run\n"
        "[t][drlzoo][INFO] - resuming dqn on CartPole-v1 from step 40000 (...) to 50000 -> run\n")
    assert resume_steps(run) == [21249, 40000]
    assert resumed_note({"resumed": True, "resumed_at": [21249, 40000]}) == \
        " (resumed at 21,249, 40,000)"
    assert resumed_note({"resumed": False, "resumed_at": []}) == ""
    assert resumed_note({"resumed": False}) == ""  # a record from before the field


def test_the_returns_report_marks_resumed_runs_and_runs_without_the_record(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import argparse

    from benchmarks import returns

    monkeypatch.setattr(returns, "RESULTS", tmp_path)
    out = tmp_path / "bench"
    out.mkdir()

    def record(seed: int, final: float, **resume: object) -> dict:
        return {"commit": "abc1234", "machine": "m", "parallel_runs": 1, **resume,
                "summary": {"seed": seed, "final_eval_return_mean": final,
                            "best_eval_return_mean": final, "wall_time_s": 60.0, "sps": 100.0}}

    recs = {"ppo_seed0": record(0, 996.2, resumed=True, resumed_at=[238592]),
            "ppo_seed1": record(1, 995.0, resumed=False, resumed_at=[]),
            "ppo_seed2": record(2, 680.3)}  # recorded before the field existed
    for stem, rec in recs.items():
        (out / f"{stem}.json").write_text(json.dumps(rec))
    args = argparse.Namespace(env="Hopper", steps=1_000_000, algos=["ppo"])
    text = returns.write_report("bench", args, ["--env", "Hopper"]).read_text()
    assert "| 0: 996 (resumed at 238,592), 1: 995, 2: 680 |" in text
    assert "continued after a stop signal" in text
    assert "(no `resumed` field): ppo_seed2;" in text


def test_rlzoo_here_without_rl_zoo3_is_one_clear_error_before_any_training() -> None:
    out = subprocess.run([sys.executable, "benchmarks/rlzoo_here.py", "--algos", "dqn",
                          "--envs", "CartPole", "--seeds", "999", "--python", "/nonexistent"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1] == (
        "rlzoo_here.py: error: --python /nonexistent cannot import rl_zoo3; install it there "
        "(pip install rl_zoo3) or set $DRLZOO_RLZOO_PYTHON")
    assert not (ROOT / "benchmarks" / "results" / "rlzoo_here" / "dqn_CartPole_seed999.json"
                ).exists()


def test_kernel_levers_checks_both_forms_compute_the_same_then_reports(tmp_path: Path) -> None:
    import torch
    from benchmarks import kernel_levers

    out = tmp_path / "levers.md"
    threads = torch.get_num_threads()  # main() sets one thread for the whole process
    try:
        assert kernel_levers.main(["--probes", "twin_critic", "channels_last", "--reps", "1",
                                   "--iters", "1", "--warmup", "1", "--out", str(out)]) == 0
    finally:
        torch.set_num_threads(threads)
    rows = [line for line in out.read_text().splitlines() if line.startswith(("| TD3", "| Nature"))]
    forms = [row.split(" | ")[1] for row in rows]
    assert forms == ["two MLPs (QEnsemble, kept)", "one baddbmm network",
                     "contiguous (kept)", "channels_last"]
