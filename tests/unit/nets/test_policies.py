"""The policy heads' rollout fast path agrees with their torch.distributions form."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from drlzoo.nets.policies import (
    CategoricalPolicy,
    DiagGaussianPolicy,
    StateDependentGaussianPolicy,
)


@pytest.mark.parametrize("policy", [CategoricalPolicy(3, 4, [8]), DiagGaussianPolicy(3, 2, [8])])
def test_sample_with_log_prob_matches_the_distribution(policy) -> None:
    obs = torch.randn(256, 3)
    action, logp = policy.sample_with_log_prob(obs, torch.Generator().manual_seed(0))
    assert torch.allclose(logp, policy.distribution(obs).log_prob(action), atol=1e-5)
    again, _ = policy.sample_with_log_prob(obs, torch.Generator().manual_seed(0))
    assert torch.equal(action, again)  # reproducible from the generator alone


def test_categorical_sampling_frequencies() -> None:
    policy = CategoricalPolicy(1, 3, [])
    with torch.no_grad():
        policy.logits[0].weight.zero_()
        policy.logits[0].bias.copy_(torch.log(torch.tensor([0.2, 0.3, 0.5])))
    a, _ = policy.sample_with_log_prob(torch.zeros(20000, 1), torch.Generator().manual_seed(1))
    freq = torch.bincount(a, minlength=3).float() / 20000
    assert torch.allclose(freq, torch.tensor([0.2, 0.3, 0.5]), atol=0.015)


@pytest.mark.parametrize("policy", [CategoricalPolicy(3, 4, [8]), DiagGaussianPolicy(3, 2, [8]),
                                    StateDependentGaussianPolicy(3, 2, [8], log_std_init=-1.0)])
def test_log_prob_entropy_matches_the_distribution(policy) -> None:
    obs = torch.randn(64, 3)
    actions = policy.sample(policy.distribution(obs), torch.Generator().manual_seed(0))
    log_prob, entropy = policy.log_prob_entropy(obs, actions)
    dist = policy.distribution(obs)
    torch.testing.assert_close(log_prob, dist.log_prob(actions))
    torch.testing.assert_close(entropy, dist.entropy())
    # The gradients flow to every parameter as through the distribution's form.
    (log_prob.sum() + entropy.sum()).backward()
    assert all(p.grad is not None for p in policy.parameters())


def test_categorical_sampling_per_row_and_never_an_impossible_action() -> None:
    policy = CategoricalPolicy(2, 3, [])
    with torch.no_grad():  # row 0 of the input picks p = (0.7, 0, 0.3), row 1 (0, 0.1, 0.9)
        policy.logits[0].bias.zero_()
        probs = torch.tensor([[0.7, 0.0], [0.0, 0.1], [0.3, 0.9]])
        policy.logits[0].weight.copy_(probs.clamp_min(1e-30).log())  # "0" = 1e-30
    obs = torch.eye(2).repeat(10000, 1)
    a, logp = policy.sample_with_log_prob(obs, torch.Generator().manual_seed(2))
    assert (logp > -30).all()  # an action of probability ~0 is never drawn
    for row, probs in ((0, [0.7, 0.0, 0.3]), (1, [0.0, 0.1, 0.9])):
        freq = torch.bincount(a[row::2], minlength=3).float() / 10000
        assert torch.allclose(freq, torch.tensor(probs), atol=0.015), (row, freq)


@pytest.mark.parametrize("policy", [CategoricalPolicy(3, 4, [8]),
                                    DiagGaussianPolicy(3, 2, [8], log_std_init=-2.0),
                                    StateDependentGaussianPolicy(3, 2, [8], nn.Tanh, -2.0)])
@pytest.mark.parametrize("batch", [1, 33])
def test_greedy_is_the_mode_of_the_distribution_bit_for_bit(policy, batch: int) -> None:
    obs = torch.randn(batch, 3)
    with torch.no_grad():
        assert torch.equal(policy.greedy(obs), policy.mode(policy.distribution(obs)))


def hidden_by_hand(policy: StateDependentGaussianPolicy, obs: torch.Tensor) -> torch.Tensor:
    """``z(s) = tanh(W obs + b)``: the one hidden layer of a ``[8]`` policy."""
    first = policy.mean[0]
    return torch.tanh(obs @ first.weight.T + first.bias)


def test_gsde_noise_is_each_envs_held_matrix_on_the_hidden_features() -> None:
    """Raffin et al. 2022, Sec. 3: ``a = mu(s) + theta_k^T z(s)`` with env k's own ``theta``,
    ``theta ~ N(0, sigma^2)`` drawn by ``resample`` and held until the next draw; the
    log-probability is that of ``N(mu(s), sigma(s)^2)``, ``sigma_j(s)^2 = sum_i z_i^2
    sigma_ij^2 + 1e-6``."""
    policy = StateDependentGaussianPolicy(3, 2, [8], log_std_init=-1.0, n_envs=4)
    with torch.no_grad():
        policy.log_std.add_(0.3 * torch.randn(8, 2))
    g = torch.Generator().manual_seed(0)
    twin = torch.Generator().manual_seed(0)
    policy.resample(g)
    theta = torch.randn((4, 8, 2), generator=twin) * policy.log_std.exp()
    assert torch.equal(policy.theta, theta)
    obs = torch.randn(4, 3)
    with torch.no_grad():
        action, logp = policy.sample_with_log_prob(obs, g)
        z = hidden_by_hand(policy, obs)
        mu = policy.mean(obs)
        noise = torch.stack([z[k] @ theta[k] for k in range(4)])
        torch.testing.assert_close(action, mu + noise)
        std = (z.pow(2) @ policy.log_std.exp().pow(2) + 1e-6).sqrt()
        expected = torch.distributions.Normal(mu, std).log_prob(action).sum(-1)
        torch.testing.assert_close(logp, expected)
        torch.testing.assert_close(policy.distribution(obs).base_dist.scale, std)
        # Held: the same state gets the same push until the next resample.
        again, _ = policy.sample_with_log_prob(obs, g)
        assert torch.equal(again, action)
        policy.resample(g)
        assert not torch.equal(policy.sample_with_log_prob(obs, g)[0], action)


def test_gsde_noise_has_the_distributions_variance() -> None:
    """Over many draws of ``theta``, ``theta^T z(s)`` has variance ``sigma_j(s)^2``: the
    density the updates use is the one the rollouts sampled from."""
    n = 20000
    policy = StateDependentGaussianPolicy(3, 2, [8], log_std_init=-0.5, n_envs=n)
    obs = torch.randn(1, 3).expand(n, 3)
    policy.resample(torch.Generator().manual_seed(3))
    with torch.no_grad():
        action, _ = policy.sample_with_log_prob(obs, None)
        dist = policy.distribution(obs[:1]).base_dist
    noise = action - dist.loc
    torch.testing.assert_close(noise.mean(0), torch.zeros(2), atol=0.03 * float(dist.scale.max()),
                               rtol=0)
    torch.testing.assert_close(noise.std(0), dist.scale[0], rtol=0.03, atol=0)


def test_gsde_variance_does_not_train_the_features() -> None:
    """SB3's ``learn_features=False``: the features enter ``sigma(s)`` detached, so a loss on
    the log-std alone moves ``log_std`` and no layer of the mean network."""
    policy = StateDependentGaussianPolicy(3, 2, [8, 8], log_std_init=-1.0)
    _, entropy = policy.log_prob_entropy(torch.randn(16, 3), torch.zeros(16, 2))
    entropy.sum().backward()
    assert policy.log_std.grad is not None and policy.log_std.grad.abs().sum() > 0
    assert all(p.grad is None for p in policy.mean.parameters())
