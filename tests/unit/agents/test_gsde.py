"""gSDE (Raffin, Kober & Stulp 2022) in the on-policy family: the noise schedule of the
rollouts, SB3's (new matrices at each rollout's first step and every ``sde_sample_freq``
steps within it), the config's errors, and the policy the agents build."""

from __future__ import annotations

import pytest
import torch

from drlzoo.errors import ConfigError
from drlzoo.nets.policies import DiagGaussianPolicy, StateDependentGaussianPolicy
from drlzoo.runs.lifecycle import build
from tests.conftest import train_config


def agent_for(*overrides: str):
    tc = train_config(*overrides)
    _env, _eval_env, agent, _storage = build(tc, torch.device("cpu"))
    return agent


def draws(agent, steps: int) -> list[int]:
    """The step indices at which the agent's noise matrices changed."""
    obs = torch.randn(agent.cfg.num_envs, 3)
    changed, before = [], agent.policy.theta.clone()
    for i in range(steps):
        agent.step(obs)
        if not torch.equal(agent.policy.theta, before):
            changed.append(i)
        before = agent.policy.theta.clone()
    return changed


@pytest.mark.parametrize("algo", ["a2c", "ppo", "trpo"])
@pytest.mark.parametrize("freq, expected", [(-1, [0, 6, 12]), (4, [0, 4, 6, 10, 12, 16])])
def test_noise_is_redrawn_at_each_rollouts_start_and_every_sde_sample_freq_steps(
        algo: str, freq: int, expected: list[int]) -> None:
    agent = agent_for(f"algo={algo}", "env=Pendulum", "algo.use_sde=true", "algo.num_envs=2",
                      "algo.n_steps=6", f"algo.sde_sample_freq={freq}", "algo.log_std_init=-1",
                      "algo.hidden_sizes=[16]")
    assert isinstance(agent.policy, StateDependentGaussianPolicy)
    assert agent.policy.theta.shape == (2, 16, 1)  # one matrix per env
    assert torch.equal(agent.policy.log_std, torch.full((16, 1), -1.0))
    assert draws(agent, 18) == expected


def test_the_noise_matrices_are_not_in_the_checkpoint_and_a_resumed_agent_redraws_them() -> None:
    """Checkpoints are written at rollout boundaries, where the next step redraws the
    matrices from the saved generator: an agent restored there acts as the original."""
    args = ("algo=ppo", "env=Pendulum", "algo.use_sde=true", "algo.num_envs=2",
            "algo.n_steps=4", "algo.hidden_sizes=[16]")
    agent = agent_for(*args)
    obs = torch.randn(2, 3)
    for _ in range(8):  # two whole rollouts
        agent.step(obs)
    state = agent.state_dict()
    assert not any("theta" in key for key in state["policy"])
    resumed = agent_for(*args)
    resumed.load_state_dict(state)
    for _ in range(4):
        a, b = agent.step(obs), resumed.step(obs)
        assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_without_use_sde_the_policy_is_the_plain_gaussian_with_log_std_init() -> None:
    agent = agent_for("algo=a2c", "env=Pendulum", "algo.use_sde=false", "algo.log_std_init=-0.5")
    assert isinstance(agent.policy, DiagGaussianPolicy)
    assert torch.equal(agent.policy.log_std.detach(), torch.full((1,), -0.5))


@pytest.mark.parametrize("overrides, message", [
    (["algo=ppo", "env=CartPole", "algo.use_sde=true"],
     "algo.use_sde=true needs Box actions (gSDE perturbs a Gaussian's mean), the env has "
     "Discrete"),
    (["algo=ppo", "env=Pendulum", "algo.use_sde=true", "algo.sde_sample_freq=0"],
     "algo.sde_sample_freq must be -1 (once per rollout) or >= 1, got 0"),
    (["algo=a3c", "env=Pendulum", "algo.use_sde=true"],
     "algo.use_sde is not supported by algo=a3c yet (a2c, ppo and trpo support it)"),
])
def test_bad_gsde_settings_get_one_clear_error(overrides: list[str], message: str) -> None:
    with pytest.raises(ConfigError) as err:
        agent_for(*overrides)
    assert str(err.value) == message


# --- SAC -----------------------------------------------------------------------------------

def sac_agent(*more: str):
    return agent_for("algo=sac", "env=Pendulum", "algo.use_sde=true", "algo.hidden_sizes=[16]",
                     "algo.log_std_init=-1", *more)


def test_sac_gsde_log_prob_is_the_squashed_state_dependent_gaussians() -> None:
    """``a = tanh(u)``, ``u = clip(mu(s), -2, 2) + theta^T z(s)``: ``log pi(a|s) = log N(u;
    mu(s), sigma(s)^2) - sum_j log(1 - tanh(u_j)^2)``, with a fresh reparameterised ``theta``
    per call whose gradient reaches ``log_std``."""
    actor = sac_agent().actor
    obs = torch.randn(32, 3)
    g, twin = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    action, logp = actor(obs, generator=g)
    z = torch.relu(obs @ actor.trunk[0].weight.T + actor.trunk[0].bias)
    mean = (z @ actor.head.weight.T + actor.head.bias).clamp(-2.0, 2.0)
    theta = torch.randn(actor.log_std.shape, generator=twin) * actor.log_std.exp()
    u = mean + z @ theta
    std = (z.pow(2) @ actor.log_std.exp().pow(2) + 1e-6).sqrt()
    expected = (torch.distributions.Normal(mean, std).log_prob(u)
                - torch.log(1 - torch.tanh(u).pow(2))).sum(-1)
    torch.testing.assert_close(action, torch.tanh(u))
    torch.testing.assert_close(logp, expected, rtol=1e-4, atol=1e-4)
    (logp.sum() - action.sum()).backward()
    assert actor.log_std.grad is not None and actor.log_std.grad.abs().sum() > 0
    assert torch.equal(actor.greedy(obs), torch.tanh(mean.detach()))


def test_sac_gsde_acting_holds_the_noise_for_train_freq_steps() -> None:
    """SB3's schedule: a new matrix as each ``train_freq``-step collection starts, and every
    ``sde_sample_freq`` steps within it; the held matrix and the count are checkpointed."""
    agent = sac_agent("algo.train_freq=5", "algo.sde_sample_freq=3")
    obs = torch.randn(1, 3)
    changed, before = [], agent.actor.theta.clone()
    for i in range(15):
        agent.act(obs)
        if not torch.equal(agent.actor.theta, before):
            changed.append(i)
        before = agent.actor.theta.clone()
    assert changed == [0, 3, 5, 8, 10, 13]
    z = torch.relu(obs @ agent.actor.trunk[0].weight.T + agent.actor.trunk[0].bias)
    mean = (z @ agent.actor.head.weight.T + agent.actor.head.bias).clamp(-2.0, 2.0)
    torch.testing.assert_close(agent.act(obs), torch.tanh(mean + z @ agent.actor.theta))
    resumed = sac_agent("algo.train_freq=5", "algo.sde_sample_freq=3")
    resumed.load_state_dict(agent.state_dict())
    for _ in range(7):  # across a redraw (steps 16 and 18)
        assert torch.equal(resumed.act(obs), agent.act(obs))
    assert torch.equal(agent.act(obs, deterministic=True), torch.tanh(mean))


def test_sac_gsde_bad_sample_freq() -> None:
    with pytest.raises(ConfigError) as err:
        sac_agent("algo.sde_sample_freq=-2")
    assert str(err.value) == ("algo.sde_sample_freq must be -1 (every algo.train_freq steps) "
                              "or >= 1, got -2")
