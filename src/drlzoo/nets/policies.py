"""Stochastic policy heads and the state-value head of the on-policy actor-critics.

- ``CategoricalPolicy``: logits over discrete actions.
- ``DiagGaussianPolicy``: a state-dependent mean and a *state-independent* log-std
  parameter (as in TRPO, Schulman et al. 2015, Sec. 8, and A3C's continuous variant), so the
  exploration noise is learned but not a function of the state.
- ``ValueHead``: ``V(s)``.

Sampling takes an explicit ``torch.Generator`` so that an agent's actions are reproducible
from its own seed and its checkpointed generator state; log-probabilities, entropies and
KL divergences come from ``torch.distributions``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from drlzoo.nets.mlp import mlp

_LOG_2PI = math.log(2 * math.pi)


class CategoricalPolicy(nn.Module):
    def __init__(self, obs_dim: int, n_actions: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh) -> None:
        super().__init__()
        self.logits = mlp(obs_dim, n_actions, hidden_sizes, activation)

    def distribution(self, obs: Tensor) -> Distribution:
        # validate_args=False: the checks cost more than the whole sampling on small nets.
        return Categorical(logits=self.logits(obs), validate_args=False)

    def sample_with_log_prob(
        self, obs: Tensor, generator: torch.Generator | None
    ) -> tuple[Tensor, Tensor]:
        """The rollout hot path: ``(a ~ pi(.|s), log pi(a|s))`` without building a
        distribution object (one log-softmax, one multinomial draw, one gather)."""
        logp = torch.log_softmax(self.logits(obs), dim=-1)
        action = torch.multinomial(logp.exp(), 1, generator=generator)
        return action.squeeze(-1), logp.gather(-1, action).squeeze(-1)

    def sample(self, dist: Distribution, generator: torch.Generator | None) -> Tensor:
        assert isinstance(dist, Categorical)
        return torch.multinomial(dist.probs, 1, generator=generator).squeeze(-1)

    def mode(self, dist: Distribution) -> Tensor:
        assert isinstance(dist, Categorical)
        return dist.probs.argmax(dim=-1)


class DiagGaussianPolicy(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh, log_std_init: float = 0.0) -> None:
        super().__init__()
        self.mean = mlp(obs_dim, act_dim, hidden_sizes, activation)
        self.log_std = nn.Parameter(torch.full((act_dim,), log_std_init))

    def distribution(self, obs: Tensor) -> Distribution:
        mean = self.mean(obs)
        normal = Normal(mean, self.log_std.exp().expand_as(mean), validate_args=False)
        return Independent(normal, 1, validate_args=False)

    def sample_with_log_prob(
        self, obs: Tensor, generator: torch.Generator | None
    ) -> tuple[Tensor, Tensor]:
        """``(a = mu + sigma * eps, log N(a; mu, sigma^2))`` summed over action dims:
        ``log pi(a|s) = -sum_i (eps_i^2 / 2 + log sigma_i) - d/2 log(2 pi)``."""
        mean = self.mean(obs)
        eps = torch.randn(mean.shape, generator=generator, device=mean.device)
        action = mean + self.log_std.exp() * eps
        logp = -(0.5 * eps.pow(2) + self.log_std).sum(-1) - 0.5 * mean.shape[-1] * _LOG_2PI
        return action, logp

    def sample(self, dist: Distribution, generator: torch.Generator | None) -> Tensor:
        assert isinstance(dist, Independent) and isinstance(dist.base_dist, Normal)
        normal = dist.base_dist
        eps = torch.randn(normal.loc.shape, generator=generator, device=normal.loc.device)
        return normal.loc + normal.scale * eps

    def mode(self, dist: Distribution) -> Tensor:
        assert isinstance(dist, Independent) and isinstance(dist.base_dist, Normal)
        return dist.base_dist.loc


class ValueHead(nn.Module):
    def __init__(self, obs_dim: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh) -> None:
        super().__init__()
        self.v = mlp(obs_dim, 1, hidden_sizes, activation)

    def forward(self, obs: Tensor) -> Tensor:
        """``V(s)`` of shape ``(batch,)``."""
        out: Tensor = self.v(obs).squeeze(-1)
        return out
