"""``SameStepSyncVectorEnv`` (``envs/vector.py``) against Gymnasium's ``SyncVectorEnv`` with
SAME_STEP autoreset: the same arrays, bit for bit, and the same episode-end ``infos``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from drlzoo.envs.make import make_vector_env
from drlzoo.envs.vector import SameStepSyncVectorEnv
from tests.conftest import train_config


def _pair(env_id: str, n: int, **kwargs: object) -> tuple[gym.vector.VectorEnv, ...]:
    fns = [lambda: gym.make(env_id, **kwargs) for _ in range(n)]
    ref = gym.vector.SyncVectorEnv(fns, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    return ref, SameStepSyncVectorEnv(fns)


def _assert_same_episode_ends(ref_info: dict, info: dict) -> None:
    assert ("final_obs" in ref_info) == ("final_obs" in info)
    if "final_obs" not in ref_info:
        assert info == {}  # nothing but episode ends is batched
        return
    np.testing.assert_array_equal(ref_info["_final_obs"], info["_final_obs"])
    for i in np.flatnonzero(ref_info["_final_obs"]):
        np.testing.assert_array_equal(ref_info["final_obs"][i], info["final_obs"][i])
    np.testing.assert_array_equal(ref_info["_final_info"], info["_final_info"])
    assert set(ref_info["final_info"]) == set(info["final_info"])
    for key, value in ref_info["final_info"].items():
        np.testing.assert_array_equal(value, info["final_info"][key])


@pytest.mark.parametrize(("env_id", "n", "steps", "kwargs"), [
    ("CartPole-v1", 3, 400, {}),  # terminations, at different steps per copy
    ("Pendulum-v1", 2, 450, {}),  # time-limit truncations, both copies at once
    ("HalfCheetah-v5", 1, 30, {"max_episode_steps": 12}),  # float64 MuJoCo obs, infos
])
def test_same_arrays_and_episode_end_infos_as_gymnasium(
    env_id: str, n: int, steps: int, kwargs: dict
) -> None:
    ref, env = _pair(env_id, n, **kwargs)
    ref_obs, _ = ref.reset(seed=7)
    obs, _ = env.reset(seed=7)
    np.testing.assert_array_equal(ref_obs, obs)
    ref.action_space.seed(3)
    ends = 0
    for _ in range(steps):
        action = ref.action_space.sample()
        r, out = ref.step(action), env.step(action)
        for a, b in zip(r[:4], out[:4], strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape
            assert a.tobytes() == b.tobytes()
        _assert_same_episode_ends(r[4], out[4])
        ends += int((r[2] | r[3]).sum())
    assert ends >= 2  # the comparison went through episode ends


def test_each_step_returns_a_fresh_observation_array() -> None:
    _, env = _pair("CartPole-v1", 2)
    first, _ = env.reset(seed=0)
    kept = first.copy()
    second, *_ = env.step(np.array([0, 1]))
    third, *_ = env.step(np.array([1, 0]))
    assert second is not third
    np.testing.assert_array_equal(first, kept)
    assert not np.shares_memory(second, third)


def test_the_on_policy_loops_sync_vector_env_is_this_one() -> None:
    cfg = train_config("algo=a2c", "env=CartPole").env
    env = make_vector_env(cfg, 2, seed=0)
    assert isinstance(env, SameStepSyncVectorEnv)
    assert env.autoreset_mode == gym.vector.AutoresetMode.SAME_STEP
    env.close()
