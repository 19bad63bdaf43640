"""The Python API over every registered algorithm: ``drlzoo.train`` trains a tiny run (one
per algorithm, shared by the module), ``drlzoo.load`` loads its ``last.pt`` and its
policy-only ``best.pt``, and ``predict`` acts in the env's own action space exactly as
``drlzoo.evaluate`` acts; plus the errors, the package's version and its light import."""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

import drlzoo
from drlzoo.config import eval_env_config
from drlzoo.envs import make_env
from drlzoo.errors import ConfigError, DrlzooError
from drlzoo.evaluate import EvaluateConfig, evaluate
from drlzoo.evaluate import main as evaluate_main
from drlzoo.loops.evaluation import obs_tensor
from drlzoo.registry import ALGOS, build_agent, load_train_config
from drlzoo.runs.checkpoint import best_path, checkpoint_path

OFF = ["algo.hidden_sizes=[16,16]", "algo.batch_size=16", "algo.buffer_size=1000",
       "algo.learning_starts=100"]
ON = ["algo.hidden_sizes=[16,16]"]
# algo -> its env and overrides: small nets, few steps; the maths is unchanged. Between
# them: both action spaces (Pendulum's [-2, 2] is rescaled), masked observations
# (CartPoleNoVel), a vector frame stack and observation normalisation (off- and on-policy).
CASES: dict[str, tuple[str, list[str]]] = {
    "ddpg": ("Pendulum", OFF),
    "td3": ("Pendulum", OFF),
    "td3_paper": ("Pendulum", OFF),
    "sac": ("Pendulum", OFF),
    "naf": ("Pendulum", [*OFF, "algo.gradient_steps=1"]),
    "dqn": ("CartPole", [*OFF, "algo.normalize_obs=true"]),
    "double_dqn": ("CartPole", [*OFF, "env.frame_stack=3"]),
    "dueling_dqn": ("CartPole", OFF),
    "per_dqn": ("CartPole", OFF),
    "rainbow_lite": ("CartPole", OFF),
    "drqn": ("CartPoleNoVel", [*OFF, "algo.recurrent_hidden=8", "algo.seq_len=4"]),
    "a2c": ("Pendulum", [*ON, "algo.normalize_obs=true", "algo.num_envs=2"]),
    "ppo": ("Pendulum", [*ON, "algo.num_envs=2", "algo.n_steps=50", "algo.batch_size=50",
                         "algo.normalize_obs=true"]),
    "trpo": ("CartPole", [*ON, "algo.n_steps=100", "algo.vf_batch_size=50"]),
    "a3c": ("CartPole", [*ON, "algo.workers=2"]),
}
COMMON = ["total_steps=300", "eval.every=100", "eval.episodes=1", "eval.max_episode_steps=50",
          "log.progress=false", "checkpoint.every=0"]


def train_tiny(algo: str, run_dir: Path, *more: str) -> dict[str, Any]:
    env, extra = CASES[algo]
    return drlzoo.train([f"algo={algo}", f"env={env}", *extra, *COMMON, *more,
                         f"hydra.run.dir={run_dir}"])


@pytest.fixture(scope="module", params=sorted(ALGOS))
def run(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
        ) -> tuple[str, Path, dict[str, Any]]:
    torch.set_num_threads(1)
    algo = request.param
    run_dir = tmp_path_factory.mktemp(algo) / "run"
    return algo, run_dir, train_tiny(algo, run_dir)


def test_every_registered_algorithm_has_a_case() -> None:
    assert set(CASES) == set(ALGOS)


def test_train_returns_the_summary_and_writes_a_policy_only_best_model(run) -> None:
    algo, run_dir, summary = run
    assert summary == json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["algo"] == algo
    assert (run_dir / ".hydra" / "overrides.yaml").is_file() and (run_dir / "train.log").is_file()
    best = torch.load(best_path(run_dir), weights_only=True)
    assert best["kind"] == "policy" and best["config"]["algo"]["name"] == algo
    assert summary["best_eval_step"] == best["step"] and 0 < best["step"] <= summary["steps_done"]
    assert summary["best_eval_return_mean"] == pytest.approx(best["eval_return_mean"])
    assert "buffer" not in best and "rng" not in best and "loop" not in best
    for name, part in best["agent"].items():  # no optimizer, no target network
        assert "opt" not in name and "target" not in name, name
        assert not (isinstance(part, dict) and "param_groups" in part), name
    last = torch.load(checkpoint_path(run_dir), weights_only=True)
    assert best["agent"].keys() < last["agent"].keys()
    assert os.path.getsize(best_path(run_dir)) < os.path.getsize(checkpoint_path(run_dir))


@pytest.mark.parametrize("name", ["last", "best"])
def test_predict_takes_numpy_or_torch_one_or_a_batch(run, name: str) -> None:
    _, run_dir, _ = run
    policy = drlzoo.load(run_dir, name)
    env = policy.env()
    own = gym.make(policy.config.env.id).action_space  # the env's own, not [-1, 1]
    assert env.action_space == own == policy.action_space
    obs = [env.reset(seed=0)[0]]
    for _ in range(2):
        obs.append(env.step(env.action_space.sample())[0])
    batch = np.stack(obs)

    policy.reset()
    one = policy.predict(obs[0])
    assert env.action_space.contains(one)
    assert isinstance(one, int) == isinstance(own, gym.spaces.Discrete)
    policy.reset()
    np.testing.assert_array_equal(policy.predict(torch.as_tensor(obs[0])), one)
    policy.reset()
    many = policy.predict(batch)
    assert len(many) == 3 and all(env.action_space.contains(a) for a in many)
    policy.reset()
    np.testing.assert_array_equal(policy.predict(torch.as_tensor(batch)), many)
    # Row 0 of a fresh batch: the same action (up to a batched matmul's rounding).
    np.testing.assert_allclose(many[0], one, rtol=1e-5, atol=1e-6)
    policy.reset()
    explored = policy.predict(batch, deterministic=False)
    assert all(env.action_space.contains(a) for a in explored)
    env.step(one)
    env.close()
    with pytest.raises(ValueError, match=r"the observations of policy\.env\(\)"):
        policy.predict(np.zeros(99))


def test_deterministic_predict_acts_as_evaluate_does(run) -> None:
    """Step by step against the agent as evaluate built it before ``drlzoo.load`` existed
    (its full state loaded into a fresh agent, acting on the env in [-1, 1]), through an
    episode, so a recurrent state is carried as in evaluation; then whole episodes against
    ``drlzoo.evaluate`` itself, from last.pt and best.pt."""
    _, run_dir, _ = run
    state = torch.load(checkpoint_path(run_dir), weights_only=True)
    tc = load_train_config(state["config"])
    env = make_env(eval_env_config(tc), 5, training=False)
    ref = build_agent(tc.algo, env.observation_space, env.action_space, torch.device("cpu"),
                      tc.seed)
    ref.load_state_dict(state["agent"])
    ref.reset(evaluation=True)
    policy = drlzoo.load(run_dir, "last")
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        action = ref.act(obs_tensor(obs, torch.device("cpu")), deterministic=True)[0].numpy()
        if isinstance(env.action_space, gym.spaces.Box):
            action = np.clip(action, -1.0, 1.0)
            np.testing.assert_allclose(policy.predict(obs), env.action(action), rtol=1e-6)
        else:
            assert policy.predict(obs) == int(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()

    for name in ("last", "best"):
        policy = drlzoo.load(run_dir, name)
        result = evaluate(EvaluateConfig(run=str(run_dir), episodes=1, seed=7, checkpoint=name))
        env, total, done = policy.env(), 0.0, False
        obs, _ = env.reset(seed=7)
        policy.reset()
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy.predict(obs))
            total, done = total + float(reward), terminated or truncated
        env.close()
        assert total == pytest.approx(result.mean, rel=1e-6, abs=1e-6), name


def test_a_recurrent_policy_carries_its_state_until_reset(run) -> None:
    algo, run_dir, _ = run
    policy = drlzoo.load(run_dir, "best")
    assert policy.recurrent == (algo == "drqn")
    if not policy.recurrent:
        return
    env = policy.env()
    obs, _ = env.reset(seed=0)
    states = policy.agent.states  # DRQN's two streams
    policy.predict(obs)
    assert states[True] is not None  # the evaluation stream's state, carried
    with pytest.raises(ValueError, match="call reset"):
        policy.predict(np.stack([obs, obs]))  # another batch: that state does not fit it
    policy.reset()
    assert states[True] is None and states[False] is None
    policy.predict(np.stack([obs, obs]))
    env.close()


def test_load_errors_name_the_problem_and_the_choices(run, tmp_path: Path) -> None:
    _, run_dir, _ = run
    with pytest.raises(DrlzooError, match="does not exist"):
        drlzoo.load(tmp_path / "missing")
    (tmp_path / "file").write_text("")
    with pytest.raises(DrlzooError, match="is a file, not a run dir"):
        drlzoo.load(tmp_path / "file")
    with pytest.raises(DrlzooError, match=r"no checkpoint at .* is not a drlzoo run dir"):
        drlzoo.load(tmp_path)
    with pytest.raises(DrlzooError, match=r"checkpoint='worst' is not a checkpoint name; "
                                          r"valid: best, last, or the path of a \.pt file"):
        drlzoo.load(run_dir, "worst")
    only_last = tmp_path / "only_last" / "checkpoints"
    only_last.mkdir(parents=True)
    (only_last / "last.pt").write_bytes(checkpoint_path(run_dir).read_bytes())
    with pytest.raises(DrlzooError, match=r"best\.pt .*; checkpoints in this run dir: last$"):
        drlzoo.load(only_last.parent, "best")
    assert drlzoo.load(only_last.parent).step == drlzoo.load(run_dir).step
    assert drlzoo.load(run_dir, best_path(run_dir)).checkpoint == best_path(run_dir)


def test_evaluate_refuses_an_unknown_checkpoint_name_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        evaluate_main([f"run={tmp_path}", "checkpoint=worst"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["drlzoo: error: checkpoint='worst' is not a checkpoint name; valid: best, "
                   "last, or the path of a .pt file"]


def test_train_refuses_a_bad_config_and_a_sweep_leaving_no_run_dir(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    for bad, message in [
        (["algo=dqn", "env=CartPole", "algo.n_step=0"], "algo.n_step must be > 0, got 0"),
        (["algo=nope"], "^unknown algo 'nope'; valid: a2c, a3c, ddpg"),
        (["algo.bach_size=1"], r"^unknown key 'algo.bach_size'; did you mean `batch_size` or "
                               r"`buffer_size`\?$"),
        (["seed=abc"], r"^seed=abc: Value 'abc' of type 'str' could not be converted to "
                       r"Integer$"),
        (["-m", "seed=0,1"], "drlzoo.train runs one run; -m"),
    ]:
        with pytest.raises(ConfigError, match=message):
            drlzoo.train([*bad, f"hydra.run.dir={run_dir}"])
        assert not run_dir.exists()


def test_a_resumed_run_keeps_its_best_so_far(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    first = train_tiny("dqn", run_dir, "total_steps=200")
    best = torch.load(best_path(run_dir), weights_only=True)
    second = train_tiny("dqn", run_dir, "total_steps=400")  # extends it
    assert second["steps_done"] == 400
    assert second["best_eval_return_mean"] >= first["best_eval_return_mean"]
    now = torch.load(best_path(run_dir), weights_only=True)
    assert now["step"] == second["best_eval_step"]
    if second["best_eval_step"] == first["best_eval_step"]:  # no later evaluation beat it
        assert now["step"] == best["step"] and now["eval_return_mean"] == best["eval_return_mean"]


def test_the_package_names_its_version_and_imports_lightly() -> None:
    assert drlzoo.__version__ == importlib.metadata.version("drlzoo")
    assert callable(drlzoo.train) and drlzoo.train is sys.modules["drlzoo.train"]
    code = ("import sys, drlzoo; heavy = [m for m in ('torch', 'hydra', 'gymnasium') "
            "if m in sys.modules]; assert not heavy, heavy")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
