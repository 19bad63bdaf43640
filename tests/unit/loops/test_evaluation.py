"""``run_episodes``: deterministic and epsilon-greedy evaluation episodes (loops/evaluation.py),
and an Atari evaluation game that ends although the agent never presses FIRE."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

from drlzoo.config import EnvConfig
from drlzoo.envs import make_env
from drlzoo.loops.evaluation import run_episodes

CPU = torch.device("cpu")


class ConstantAgent:
    """Always the same action; counts its calls and the episodes it was reset for."""

    def __init__(self, action: Any) -> None:
        self.action, self.calls, self.resets = torch.as_tensor(action), 0, 0

    def act(self, obs: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        assert deterministic
        self.calls += 1
        return self.action.expand(obs.shape[0], *self.action.shape)

    def reset(self, evaluation: bool = False) -> None:
        assert evaluation
        self.resets += 1

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        pass


class RecordActions(gym.Wrapper):
    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.actions: list[Any] = []

    def step(self, action: Any) -> Any:
        self.actions.append(np.asarray(action).copy())
        return self.env.step(action)


def _env(env_id: str, seed: int) -> RecordActions:
    env = RecordActions(gym.make(env_id))
    env.action_space.seed(seed)
    return env


def _rng_state(env: gym.Env) -> dict[str, Any]:
    return copy.deepcopy(dict(env.action_space.np_random.bit_generator.state))


def test_epsilon_zero_draws_nothing_and_always_asks_the_agent() -> None:
    env = _env("CartPole-v1", seed=3)
    before = _rng_state(env)
    agent = ConstantAgent(1)
    returns = run_episodes(agent, env, 2, CPU, seed=0)  # epsilon defaults to 0
    assert _rng_state(env) == before
    assert agent.calls == len(env.actions) == returns.sum()  # CartPole: +1 per step
    assert agent.resets == 2  # once per episode, as evaluation
    assert all(int(a) == 1 for a in env.actions)
    again = _env("CartPole-v1", seed=3)
    np.testing.assert_array_equal(run_episodes(agent, again, 2, CPU, seed=0, epsilon=0.0),
                                  returns)
    assert _rng_state(again) == before


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_epsilon_one_takes_every_action_from_the_action_space_rng(env_id: str) -> None:
    """Each step draws the coin, then the action, from the env's action-space RNG: a copy of
    that space made beforehand replays them exactly. The agent is still asked at every step
    (a recurrent agent's state must see every observation), and its action is discarded."""
    env = _env(env_id, seed=7)
    replay = copy.deepcopy(env.action_space)
    action = np.zeros(1, dtype=np.float32) if env_id == "Pendulum-v1" else 0  # (1,) torque
    agent = ConstantAgent(action)
    run_episodes(agent, env, 1, CPU, seed=0, epsilon=1.0)
    assert agent.calls == len(env.actions)
    expected = []
    for _ in env.actions:
        assert replay.np_random.random() < 1.0
        expected.append(replay.sample())
    assert len(env.actions) > 0
    np.testing.assert_array_equal(np.stack(env.actions), np.stack(expected))
    assert _rng_state(env) == dict(replay.np_random.bit_generator.state)


def test_epsilon_greedy_mixes_and_the_same_seed_gives_the_same_episodes() -> None:
    runs = []
    for _ in range(2):
        env = _env("CartPole-v1", seed=11)
        agent = ConstantAgent(1)
        returns = run_episodes(agent, env, 3, CPU, seed=5, epsilon=0.3)
        runs.append((returns, np.stack(env.actions), agent.calls))
    (r0, a0, calls0), (r1, a1, calls1) = runs
    np.testing.assert_array_equal(r0, r1)
    np.testing.assert_array_equal(a0, a1)
    assert calls0 == calls1 == len(a0)
    # About 30% of the steps were random, half of those 0; the agent always says 1, so the
    # zeros are random steps: about 15% of all.
    assert 0 < int((a0 == 0).sum()) < 0.3 * len(a0)


@pytest.mark.parametrize("epsilon", [-0.1, 1.5])
def test_epsilon_outside_0_1_is_refused(epsilon: float) -> None:
    with pytest.raises(ValueError, match="epsilon"):
        run_episodes(ConstantAgent(0), _env("CartPole-v1", 0), 1, CPU, epsilon=epsilon)


def test_breakout_evaluation_ends_although_the_agent_never_fires() -> None:
    """The evaluation env of ``make_env`` presses FIRE after every lost life: a NOOP agent's
    games end after about 120 steps (5 lives), not at the time limit (2,000 steps here; the
    emulator's own is 27,000)."""
    pytest.importorskip("ale_py", reason="needs the [atari] extra")
    cfg = EnvConfig(id="ALE/Breakout-v5", max_episode_steps=2000,
                    kwargs={"repeat_action_probability": 0.0})
    env = make_env(cfg, seed=0, training=False)
    agent = ConstantAgent(0)  # NOOP
    returns = run_episodes(agent, env, 2, CPU, seed=0)
    env.close()
    np.testing.assert_array_equal(returns, [0.0, 0.0])
    assert agent.calls < 2 * 500


def test_eval_max_episode_steps_caps_evaluation_episodes_only() -> None:
    """``eval.max_episode_steps`` (Atari: Nature DQN's 5 min) truncates evaluation
    episodes; the training env keeps its own limit."""
    import torch

    from drlzoo.runs.lifecycle import build
    from tests.conftest import train_config

    tc = train_config("algo=dqn", "env=CartPole", "eval.max_episode_steps=20",
                      "algo.buffer_size=100")
    env, eval_env, _agent, _buffer = build(tc, torch.device("cpu"))
    assert eval_env.spec is not None and eval_env.spec.max_episode_steps == 20
    assert env.spec is not None and env.spec.max_episode_steps == 500
    eval_env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = eval_env.step(0 if steps % 2 else 1)
        steps, done = steps + 1, terminated or truncated
    assert steps <= 20
