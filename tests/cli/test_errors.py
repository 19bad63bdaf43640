"""Bad input: one clear error naming the problem, a non-zero exit, no Python traceback."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

from drlzoo.registry import ALGOS
from tests.forked import run_main

VALID_ALGOS = ", ".join(sorted(ALGOS))


def handling(space: gym.Space) -> str:
    """The algorithms the registry lists for an action space, as the error names them."""
    return ", ".join(sorted(n for n, spec in ALGOS.items()
                            if isinstance(space, spec.action_spaces)))


FOR_DISCRETE, FOR_BOX = handling(gym.spaces.Discrete(2)), handling(gym.spaces.Box(-1, 1))
CASES = [
    # (overrides, the whole error line after "drlzoo: error: ")
    (["algo=foo"], f"unknown algo 'foo'; valid: {VALID_ALGOS}"),
    (["env=Hoper"], "unknown env 'Hoper'; did you mean `Hopper`?"),
    (["algo.batch_sz=1"], "unknown key 'algo.batch_sz'; did you mean `batch_size`?"),
    (["eval.evry=1"], "unknown key 'eval.evry'; did you mean `every`?"),
    (["totl_steps=1"], "unknown key 'totl_steps'; did you mean `total_steps`?"),
    (["seed=abc"], "seed=abc: Value 'abc' of type 'str' could not be converted to Integer"),
    (["algo.batch_size=1.5"], "algo.batch_size=1.5: Value '1.5' of type 'float' could not be "
                              "converted to Integer"),
    (["algo.hidden_sizes=["], "cannot parse the override 'algo.hidden_sizes=[': no viable "
                              "alternative at input '['"),
    (["total_steps=0"], "total_steps must be a positive integer, got 0"),
    (["total_steps=-5"], "total_steps must be a positive integer, got -5"),
    (["env=CartPole"], "algo=td3 needs a continuous (Box) action space, but CartPole-v1 has "
                       f"Discrete(2). Algorithms for this action space: {FOR_DISCRETE}"),
    (["env.id=Zzzz-v0"], "env.id='Zzzz-v0' is not a registered Gymnasium environment. If your "
                         "package registers it, pass env.imports=[your.module]."),
    (["env.id=HalfCheeta-v5"], "env.id='HalfCheeta-v5' is not a registered Gymnasium "
                               "environment. Did you mean: HalfCheetah-v5, HalfCheetah-v4, "
                               "HalfCheetah-v3? If your package registers it, pass "
                               "env.imports=[your.module]."),
    (["env.imports=[no_such_module]"], "env.imports: cannot import module 'no_such_module': "
                                       "No module named 'no_such_module'"),
    (["env.imports=['']"], "env.imports: '' is not a module name (e.g. my_pkg.envs)"),
    (["threads=0"], "threads must be 'auto' or a positive integer, got 0"),
    (["device=gpu"], "device must be one of auto, cpu, cuda, cuda:<n>, mps; got 'gpu'"),
    (["precision=fp16"], "precision must be one of fp32, bf16; got 'fp16'"),
    (["resume=somewhere"], "resume=somewhere: no such run dir"),
    (["algo=dqn", "env=CartPole", "algo.n_step=0"], "algo.n_step must be > 0, got 0"),
    (["algo.policy_delay=0"], "algo.policy_delay must be > 0, got 0"),
    (["algo=dqn", "env=Pendulum"], "algo=dqn needs a discrete (Discrete) action space, but "
                                   "Pendulum-v1 has Box(-1.0, 1.0, (1,), float32). Algorithms "
                                   f"for this action space: {FOR_BOX}"),
    (["algo=naf", "env=CartPole"], "algo=naf needs a continuous (Box) action space, but "
                                   "CartPole-v1 has Discrete(2). Algorithms for this action "
                                   f"space: {FOR_DISCRETE}"),
    (["algo=a3c", "env=CartPole", "algo.workers=0"], "algo.workers must be > 0, got 0"),
    (["eval.every=-1"], "eval.every must be >= 0 (0 = only at the end), got -1"),
    (["eval.episodes=0"], "eval.episodes must be a positive integer, got 0"),
    (["eval.epsilon=2"], "eval.epsilon must be in [0, 1], got 2.0"),
    (["eval.max_episode_steps=-3"], "eval.max_episode_steps must be > 0, got -3"),
    (["env.max_episode_steps=0"], "env.max_episode_steps must be > 0, got 0"),
    (["checkpoint.every=-5"], "checkpoint.every must be >= 0, got -5"),
    (["log.every=0"], "log.every must be a positive integer, got 0"),
    (["env.flicker=2"], "env.flicker must be in [0, 1], got 2.0"),
    (["env.frame_stack=0"], "env.frame_stack must be > 0, got 0"),
    (["algo.hidden_sizes=[0]"], "algo.hidden_sizes must be a non-empty list of positive "
                                "layer widths, got [0]"),
]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m drlzoo.train *args``, in a fork of this process (``tests/forked.py``);
    ``test_a_fresh_interpreter_prints_the_same_line`` checks a real one."""
    return run_main("drlzoo.train", *args, cwd=cwd)


def error_lines(proc: subprocess.CompletedProcess[str]) -> list[str]:
    """The ``drlzoo: error:`` lines of a run; the run's output must hold no traceback."""
    out = proc.stdout + proc.stderr
    assert "Traceback" not in out and "HYDRA_FULL_ERROR" not in out, out
    return [line for line in out.splitlines() if line.startswith("drlzoo: error:")]


@pytest.mark.parametrize("overrides,expected", CASES, ids=lambda c: str(c))
def test_bad_input_gives_one_clear_error(overrides, expected, tmp_path: Path) -> None:
    """Exactly one line, exactly this one, exit status 2, and no run dir left behind."""
    run_dir = tmp_path / "run"
    proc = run_cli(*overrides, f"hydra.run.dir={run_dir}", "log.progress=false", cwd=tmp_path)
    assert error_lines(proc) == [f"drlzoo: error: {expected}"]
    assert proc.returncode == 2
    assert not run_dir.exists(), "a refused run leaves no run dir behind"


@pytest.mark.parametrize("overrides,expected", [
    case for case in CASES if case[0] in (["algo=foo"], ["algo.batch_sz=1"], ["env=CartPole"])
], ids=lambda c: str(c))
def test_a_fresh_interpreter_prints_the_same_line(overrides, expected, tmp_path: Path) -> None:
    """The bad-input cases run in forks; three of them (a group choice, a key, an env that
    the algorithm cannot handle) through a real ``python -m drlzoo.train`` as a user types
    it, and the fork answers the same, to the byte."""
    args = [*overrides, f"hydra.run.dir={tmp_path / 'run'}", "log.progress=false"]
    proc = subprocess.run([sys.executable, "-m", "drlzoo.train", *args], capture_output=True,
                          text=True, cwd=tmp_path, timeout=120)
    assert error_lines(proc) == [f"drlzoo: error: {expected}"] and proc.returncode == 2
    forked = run_cli(*args, cwd=tmp_path)
    assert (forked.returncode, forked.stdout, forked.stderr) == (
        proc.returncode, proc.stdout, proc.stderr)


def test_a_run_dir_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("not a run dir")
    proc = run_cli("algo=dqn", "env=CartPole", f"hydra.run.dir={tmp_path / 'file'}",
                   cwd=tmp_path)
    assert error_lines(proc) == [
        f"drlzoo: error: hydra.run.dir={tmp_path / 'file'}: that is a file, not a run dir"]
    assert proc.returncode == 2 and (tmp_path / "file").read_text() == "not a run dir"


@pytest.mark.parametrize("module", ["drlzoo.train", "drlzoo.evaluate"])
def test_help_lists_the_choices_and_keys(module: str) -> None:
    proc = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    out = proc.stdout
    assert out.startswith(f"usage: python -m {module}")
    if module == "drlzoo.train":
        assert f"algo=<{VALID_ALGOS.replace(', ', '|')}>" in out
        assert "env=<Acrobot|" in out and "|Walker2d>" in out
        assert "drlzoo_schema" not in out and "schema/" not in out  # internal groups
        for key in ("seed", "total_steps", "eval.every", "checkpoint.every", "resume"):
            assert re.search(rf"^  {re.escape(key)} +\S", out, re.M), key  # one line each
    else:
        for key in ("run", "episodes", "checkpoint", "video"):
            assert re.search(rf"^  {key} +\S", out, re.M), key


def test_evaluate_bad_input(tmp_path: Path) -> None:
    for args, expected in [
        ([f"run={tmp_path / 'missing'}"], "does not exist"),
        ([f"run={tmp_path}"], "no checkpoint at"),
        ([f"run={tmp_path}", "episodez=3"], "unknown key 'episodez'; did you mean `episodes`?"),
        ([f"run={tmp_path}", "episodes=0"], "episodes must be a positive integer"),
    ]:
        proc = run_main("drlzoo.evaluate", *args)
        assert proc.returncode == 2
        assert expected in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
