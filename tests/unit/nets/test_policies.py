"""The policy heads' rollout fast path agrees with their torch.distributions form."""

from __future__ import annotations

import pytest
import torch

from drlzoo.nets.policies import CategoricalPolicy, DiagGaussianPolicy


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


@pytest.mark.parametrize("policy", [CategoricalPolicy(3, 4, [8]), DiagGaussianPolicy(3, 2, [8])])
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
                                    DiagGaussianPolicy(3, 2, [8], log_std_init=-2.0)])
@pytest.mark.parametrize("batch", [1, 33])
def test_greedy_is_the_mode_of_the_distribution_bit_for_bit(policy, batch: int) -> None:
    obs = torch.randn(batch, 3)
    with torch.no_grad():
        assert torch.equal(policy.greedy(obs), policy.mode(policy.distribution(obs)))
