"""Frames for the on-policy family (A2C, A3C, TRPO): the Nature CNN torso, shared by policy
and value where the algorithm shares it, orthogonal init of its convolutions, uint8 frames in
the rollout store, and the one clear error for running observation statistics on frames."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import nn

from drlzoo.agents.a2c import a2c_optimizer
from drlzoo.agents.onpolicy_common import policy_and_value
from drlzoo.buffers.rollout import make_rollout
from drlzoo.errors import ConfigError
from drlzoo.nets.policies import unique_parameters
from drlzoo.registry import build_agent
from tests.conftest import train_config

FRAMES = gym.spaces.Box(0, 255, (4, 84, 84), np.uint8)
ACTIONS = gym.spaces.Discrete(6)


def frames(n: int, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.randint(0, 256, (n, 4, 84, 84), generator=g, dtype=torch.uint8)


def test_a_shared_torso_is_one_module_listed_once() -> None:
    policy, value = policy_and_value(FRAMES, ACTIONS, [64, 64], share_torso=True)
    torso = policy.logits[0]
    assert value.v[0] is torso  # one CNN, two linear outputs
    assert [type(m) for m in torso if isinstance(m, nn.Conv2d | nn.Linear)] == [
        nn.Conv2d, nn.Conv2d, nn.Conv2d, nn.Linear]  # the Nature torso, 3136 -> 512
    assert policy.logits[1].in_features == 512 and value.v[1].out_features == 1
    unique = unique_parameters(policy, value)
    torso_n = sum(p.numel() for p in torso.parameters())
    assert sum(p.numel() for p in unique) == torso_n + (512 * 6 + 6) + (512 + 1)
    # A2C's and A3C's flat RMSprop buffer holds each shared parameter once.
    cfg = train_config("algo=a2c", "env=CartPole").algo
    assert a2c_optimizer(policy, value, cfg).flat.numel() == sum(p.numel() for p in unique)


def test_separate_torsos_for_trpo() -> None:
    """TRPO's value steps must not move the policy: each net gets its own CNN."""
    tc = train_config("algo=trpo", "env=CartPole")
    agent = build_agent(tc.algo, FRAMES, ACTIONS, torch.device("cpu"), 0)
    assert agent.policy.logits[0] is not agent.value.v[0]
    policy_ids = {id(p) for p in agent.policy.parameters()}
    assert not policy_ids & {id(p) for p in agent.value.parameters()}


def test_orthogonal_init_covers_the_convolutions() -> None:
    """Gains sqrt(2) for the torso's layers (convolutions as matrices of flattened filters),
    0.01 for the policy's output, 1 for the value's, zero biases (as SB3's CnnPolicy)."""
    torch.manual_seed(0)
    policy, value = policy_and_value(FRAMES, ACTIONS, [], share_torso=True)
    for layer, gain in [(policy.logits[0][1], math.sqrt(2)), (policy.logits[0][3], math.sqrt(2)),
                        (policy.logits[1], 0.01), (value.v[1], 1.0)]:
        w = layer.weight.detach().reshape(layer.weight.shape[0], -1)
        rows = min(w.shape)
        gram = w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w
        torch.testing.assert_close(gram, gain**2 * torch.eye(rows), atol=1e-4, rtol=1e-4)
        assert torch.all(layer.bias == 0)


def test_rollout_store_keeps_frames_as_uint8() -> None:
    cfg = train_config("algo=a2c", "env=CartPole", "algo.num_envs=2", "algo.n_steps=3").algo
    rollout = make_rollout(cfg, FRAMES, ACTIONS, torch.device("cpu"), 0)
    assert rollout.obs.dtype == torch.uint8 and rollout.obs.shape == (3, 2, 4, 84, 84)
    obs = [frames(2, seed=t) for t in range(3)]
    rollout.reset(fresh_episodes=True)
    for t in range(3):
        rollout.add(obs[t], torch.zeros(2, dtype=torch.int64), torch.zeros(2), np.zeros(2),
                    torch.zeros(2), np.zeros(2, bool), np.zeros(2, bool))
    rollout.compute_returns_and_advantages(torch.zeros(2), 0.99, 1.0)
    batch = rollout.get()
    assert batch.obs.dtype == torch.uint8
    assert torch.equal(batch.obs, torch.cat(obs))  # time-major, bit for bit


def test_an_a2c_update_on_frames_moves_the_shared_torso() -> None:
    tc = train_config("algo=a2c", "env=CartPole", "algo.num_envs=2", "algo.n_steps=4")
    agent = build_agent(tc.algo, FRAMES, ACTIONS, torch.device("cpu"), 0)
    rollout = make_rollout(tc.algo, FRAMES, ACTIONS, torch.device("cpu"), 0)
    rollout.reset(fresh_episodes=True)
    for t in range(4):
        action, log_prob, obs = agent.step(frames(2, seed=t))
        assert obs.dtype == torch.uint8  # stored as acted on: no float copy
        rollout.add(obs, action, log_prob, np.array([1.0, -1.0]), None, np.zeros(2, bool),
                    np.zeros(2, bool))
    rollout.set_values(agent.values(rollout.stored_obs(), normalized=True))
    rollout.compute_returns_and_advantages(torch.zeros(2), 0.99, 1.0)
    conv = agent.policy.logits[0][1].weight
    before = conv.detach().clone()
    metrics = agent.update(rollout.get())
    assert all(torch.isfinite(v) for v in metrics.values())
    assert not torch.equal(before, conv)
    assert agent.value.v[0][1].weight is conv  # still one tensor after the step


@pytest.mark.parametrize("algo", ["a2c", "trpo", "a3c"])
def test_observation_statistics_on_frames_are_refused(algo: str) -> None:
    tc = train_config(f"algo={algo}", "env=CartPole", "algo.normalize_obs=true")
    with pytest.raises(ConfigError, match=r"algo.normalize_obs=true needs vector observations, "
                                          r"got shape \(4, 84, 84\).*valid: false"):
        build_agent(tc.algo, FRAMES, ACTIONS, torch.device("cpu"), 0)
