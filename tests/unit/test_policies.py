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
