"""State-action value critics."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from drlzoo.nets.mlp import OutputLinear, mlp


class QEnsemble(nn.Module):
    """``n`` independent critics ``Q_i(s, a) = MLP_i([s, a])``; ``n=2`` is TD3/SAC's twin Q.

    Plain separate MLPs rather than one batched (bmm) network: on CPU in fp32 the batched
    form measured slower (a critic step 1.04x at HalfCheetah's sizes,
    ``benchmarks/kernel_levers.py``; docs/architecture.md, principle 8).
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int], n: int = 2) -> None:
        super().__init__()
        self.qs = nn.ModuleList(mlp(obs_dim + act_dim, 1, hidden_sizes) for _ in range(n))

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        """Q-values of shape ``(n, batch)``."""
        x = torch.cat([obs, action], dim=-1)
        return torch.stack([q(x).squeeze(-1) for q in self.qs])

    def q1(self, obs: Tensor, action: Tensor) -> Tensor:
        """The first critic alone (TD3's actor loss uses only Q1)."""
        return self.qs[0](torch.cat([obs, action], dim=-1)).squeeze(-1)


def dueling_aggregate(value: Tensor, advantages: Tensor) -> Tensor:
    """Wang et al. 2016, eq. 9: ``Q(s, a) = V(s) + A(s, a) - mean_a' A(s, a')``.

    Subtracting the mean makes V and A identifiable (any constant could otherwise move
    between them) and, unlike the max, keeps the advantages' changes as fast as Q's.
    """
    return value + advantages - advantages.mean(dim=-1, keepdim=True)


class DiscreteQNetwork(nn.Module):
    """``Q(s, .)`` for every discrete action: a torso (an MLP for vector observations, the
    Nature CNN for frames) then one linear head, or a value and an advantage head combined
    by ``dueling_aggregate``. The dueling streams split after the torso's last hidden layer
    (the paper splits before the fully connected layer; one shared layer is cheaper)."""

    def __init__(self, torso: nn.Module, features: int, n_actions: int, dueling: bool) -> None:
        super().__init__()
        self.torso, self.dueling = torso, dueling
        self.head = OutputLinear(features, n_actions)
        self.value = OutputLinear(features, 1) if dueling else None

    def forward(self, obs: Tensor) -> Tensor:
        """Q-values of shape ``(batch, n_actions)``."""
        h = self.torso(obs)
        if self.value is None:
            out: Tensor = self.head(h)
            return out
        return dueling_aggregate(self.value(h), self.head(h))


def mlp_torso(obs_dim: int, hidden_sizes: Sequence[int]) -> tuple[nn.Module, int]:
    """``obs -> [Linear, ReLU] * len(hidden_sizes)``, and its output size."""
    if not hidden_sizes:
        return nn.Flatten(), obs_dim
    *inner, last = hidden_sizes
    return mlp(obs_dim, last, inner, output_activation=nn.ReLU, head=False), last
