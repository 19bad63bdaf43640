"""Policy heads for continuous actions in [-1, 1] (the env wrapper maps them to the env's box)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from drlzoo.nets.mlp import OutputLinear, mlp
from drlzoo.nets.policies import gsde_std, resample_gsde_theta

_LOG_2 = math.log(2.0)
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


class DeterministicActor(nn.Module):
    """``mu(s) = tanh(MLP(s))`` (DDPG, TD3)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int]) -> None:
        super().__init__()
        self.net = mlp(obs_dim, act_dim, hidden_sizes, output_activation=nn.Tanh)

    def forward(self, obs: Tensor) -> Tensor:
        return self.net(obs)


def squashed_gaussian_log_prob(eps: Tensor, log_std: Tensor, pre_tanh: Tensor) -> Tensor:
    """Log-density of ``a = tanh(u)``, ``u = mean + std * eps``, summed over action dims.

    ``log pi(a|s) = sum_i [log N(u_i; mean_i, std_i) - log(1 - tanh(u_i)^2)]`` (SAC paper,
    Haarnoja et al. 2018, appendix C, eq. 21). Since ``(u - mean) / std = eps`` the Gaussian
    term needs no division, and ``log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))`` is the
    numerically stable form of the change-of-variables term.
    """
    gaussian = -0.5 * eps.pow(2) - log_std - _HALF_LOG_2PI
    correction = 2.0 * (_LOG_2 - pre_tanh - F.softplus(-2.0 * pre_tanh))
    return (gaussian - correction).sum(-1)


class SquashedGaussianActor(nn.Module):
    """``a = tanh(mean(s) + std(s) * eps)``, ``eps ~ N(0, I)`` (SAC)."""

    # Bounds on log std used by the SAC authors' code; keep exp() finite early in training.
    LOG_STD_MIN = -20.0
    LOG_STD_MAX = 2.0

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int]) -> None:
        super().__init__()
        # Shared trunk up to the last hidden layer, then one linear layer for mean and log std.
        self.trunk = mlp(obs_dim, hidden_sizes[-1], hidden_sizes[:-1], output_activation=nn.ReLU,
                         head=False)
        self.head = OutputLinear(hidden_sizes[-1], 2 * act_dim)
        self.act_dim = act_dim

    def forward(
        self, obs: Tensor, deterministic: bool = False, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor]:
        """Returns ``(action, log_prob)``; deterministic mode returns ``tanh(mean)``."""
        mean, log_std = self.head(self.trunk(obs)).chunk(2, dim=-1)
        log_std = log_std.clamp(self.LOG_STD_MIN, self.LOG_STD_MAX)
        if deterministic:
            eps = torch.zeros_like(mean)
        else:
            eps = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
        pre_tanh = mean + log_std.exp() * eps
        return torch.tanh(pre_tanh), squashed_gaussian_log_prob(eps, log_std, pre_tanh)

    def greedy(self, obs: Tensor) -> Tensor:
        """``tanh(mean(s))``, the action of ``deterministic=True`` (export's form)."""
        return torch.tanh(self.head(self.trunk(obs))[..., : self.act_dim])


class StateDependentSquashedActor(nn.Module):
    """SAC with gSDE (Raffin, Kober & Stulp 2022, "Smooth Exploration for Robotic
    Reinforcement Learning", Sec. 3; SB3's SAC with ``use_sde``):

        a = tanh(u),   u = mu(s) + theta^T z(s),   theta_ij ~ N(0, sigma_ij^2),

    ``z(s)`` the trunk's last hidden features (detached, as SB3's ``learn_features=False``),
    ``sigma = exp(log_std)`` a learned ``(features, act_dim)`` matrix. For a given ``s``, ``u``
    is Gaussian with ``sigma_j(s)^2 = sum_i z_i^2 sigma_ij^2 + 1e-6`` (SB3's floor), which
    gives ``log pi(a|s)`` with the tanh correction of ``squashed_gaussian_log_prob``.

    ``forward`` (the updates) draws a fresh ``theta`` per call, reparameterised
    (``theta = sigma * eps``) so the actor loss trains ``log_std``; SB3 draws one per
    gradient step, shared by the target's and the actor loss's actions. ``explore`` (acting)
    uses the held ``theta`` that ``resample`` draws, so consecutive actions get the same
    smooth, state-dependent push. The mean is clipped to [-2, 2] (SB3's ``clip_mean``) so
    that ``tanh`` does not saturate.
    """

    CLIP_MEAN = 2.0
    theta: Tensor

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int],
                 log_std_init: float) -> None:
        super().__init__()
        self.trunk = mlp(obs_dim, hidden_sizes[-1], hidden_sizes[:-1], output_activation=nn.ReLU,
                         head=False)
        self.head = OutputLinear(hidden_sizes[-1], act_dim)  # the mean
        self.log_std = nn.Parameter(torch.full((hidden_sizes[-1], act_dim), log_std_init))
        self.register_buffer("theta", torch.zeros(hidden_sizes[-1], act_dim))
        self.act_dim = act_dim

    def _features_and_mean(self, obs: Tensor) -> tuple[Tensor, Tensor]:
        z = self.trunk(obs)
        return z.detach(), self.head(z).clamp(-self.CLIP_MEAN, self.CLIP_MEAN)

    def _squashed(self, z: Tensor, mean: Tensor, theta: Tensor) -> tuple[Tensor, Tensor]:
        noise = z @ theta
        std = gsde_std(z, self.log_std)
        pre_tanh = mean + noise
        return torch.tanh(pre_tanh), squashed_gaussian_log_prob(noise / std, std.log(), pre_tanh)

    def forward(
        self, obs: Tensor, deterministic: bool = False, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor]:
        """Returns ``(action, log_prob)`` with a fresh ``theta``; deterministic mode returns
        ``tanh(mu(s))``."""
        z, mean = self._features_and_mean(obs)
        if deterministic:
            eps = torch.zeros_like(self.log_std)
        else:
            eps = torch.randn(self.log_std.shape, generator=generator, device=obs.device,
                              dtype=self.log_std.dtype)
        return self._squashed(z, mean, self.log_std.exp() * eps)

    def explore(self, obs: Tensor) -> Tensor:
        """The exploring action with the held ``theta``."""
        z, mean = self._features_and_mean(obs)
        return torch.tanh(mean + z @ self.theta)

    def resample(self, generator: torch.Generator | None) -> None:
        """A fresh held ``theta ~ N(0, sigma^2)`` for ``explore``."""
        resample_gsde_theta(self.theta, self.log_std, generator)

    def greedy(self, obs: Tensor) -> Tensor:
        """``tanh(mu(s))``, the action of ``deterministic=True``."""
        return torch.tanh(self._features_and_mean(obs)[1])
