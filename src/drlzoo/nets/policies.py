"""Stochastic policy heads and the state-value head of the on-policy actor-critics.

- ``CategoricalPolicy``: logits over discrete actions.
- ``DiagGaussianPolicy``: a state-dependent mean and a *state-independent* log-std
  parameter (as in TRPO, Schulman et al. 2015, Sec. 8, and A3C's continuous variant), so the
  exploration noise is learned but not a function of the state.
- ``StateDependentGaussianPolicy``: gSDE (Raffin et al. 2022), exploration noise that is a
  held random linear function of the policy's last hidden features (``algo.use_sde``).
- ``ValueHead``: ``V(s)``.

Sampling takes an explicit ``torch.Generator`` so that an agent's actions are reproducible
from its own seed and its checkpointed generator state; log-probabilities, entropies and
KL divergences come from ``torch.distributions``.

Each head is an MLP from the (flat) observation, or, given a ``torso`` (a module and its
output size, e.g. ``nets.cnn.cnn_torso``'s Nature CNN for frames), one linear layer on the
torso's features. Two heads given the same torso module share it (A2C/A3C on frames: "with all
non-output layers shared", Mnih et al. 2016, Sec. 4); its parameters then appear in
both heads' ``parameters()``, so an optimizer over both must list them once
(``unique_parameters``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from drlzoo.nets.mlp import MLP, OutputLinear, mlp

Torso = tuple[nn.Module, int]  # a feature extractor and the size of its output

_LOG_2PI = math.log(2 * math.pi)
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


def head_net(in_dim: int, out_dim: int, hidden_sizes: Sequence[int],
             activation: type[nn.Module], torso: Torso | None) -> MLP:
    """An MLP ``in_dim -> hidden_sizes -> out_dim``, or, with a ``torso``, the torso followed
    by one linear layer (``in_dim`` and ``hidden_sizes`` are then unused)."""
    if torso is None:
        return mlp(in_dim, out_dim, hidden_sizes, activation)
    module, features = torso
    return MLP(module, OutputLinear(features, out_dim))


def unique_parameters(*modules: nn.Module) -> list[nn.Parameter]:
    """The parameters of ``modules`` in order, each once (a shared torso is in several)."""
    return list(dict.fromkeys(p for m in modules for p in m.parameters()))


class CategoricalPolicy(nn.Module):
    def __init__(self, obs_dim: int, n_actions: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh, torso: Torso | None = None) -> None:
        super().__init__()
        self.logits = head_net(obs_dim, n_actions, hidden_sizes, activation, torso)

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

    def log_prob_entropy(self, obs: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        """``(log pi(a|s), H[pi(.|s)])`` per sample, the update's hot path:
        ``H = -sum_a pi(a|s) log pi(a|s)``."""
        logp = torch.log_softmax(self.logits(obs), dim=-1)
        log_prob = logp.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1)
        return log_prob, -(logp.exp() * logp).sum(-1)

    def sample(self, dist: Distribution, generator: torch.Generator | None) -> Tensor:
        assert isinstance(dist, Categorical)
        return torch.multinomial(dist.probs, 1, generator=generator).squeeze(-1)

    def mode(self, dist: Distribution) -> Tensor:
        assert isinstance(dist, Categorical)
        return dist.probs.argmax(dim=-1)

    def greedy(self, obs: Tensor) -> Tensor:
        """The deterministic action, ``argmax_a pi(a|s)``: ``mode(distribution(obs))``."""
        return self.mode(self.distribution(obs))


class _GaussianHead(nn.Module):
    """Sampling, mode and greedy action shared by the two Gaussian heads: each has a
    ``mean`` network and builds ``Independent(Normal(mean, scale))`` in ``distribution``."""

    mean: MLP

    def sample(self, dist: Distribution, generator: torch.Generator | None) -> Tensor:
        assert isinstance(dist, Independent) and isinstance(dist.base_dist, Normal)
        normal = dist.base_dist
        eps = torch.randn(normal.loc.shape, generator=generator, device=normal.loc.device)
        return normal.loc + normal.scale * eps

    def mode(self, dist: Distribution) -> Tensor:
        assert isinstance(dist, Independent) and isinstance(dist.base_dist, Normal)
        return dist.base_dist.loc

    def greedy(self, obs: Tensor) -> Tensor:
        """The deterministic action, the mean ``mu(s)``: ``mode(distribution(obs))`` without
        the scale and the two distribution objects, which at batch 1 cost a quarter of an
        evaluation step of a 256-256 MLP (issue 18)."""
        out: Tensor = self.mean(obs)
        return out


class DiagGaussianPolicy(_GaussianHead):
    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh, log_std_init: float = 0.0,
                 torso: Torso | None = None) -> None:
        super().__init__()
        self.mean = head_net(obs_dim, act_dim, hidden_sizes, activation, torso)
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

    def log_prob_entropy(self, obs: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        """``(log pi(a|s), H[pi(.|s)])`` per sample, the update's hot path:
        ``log pi = -sum_i ((a_i - mu_i)^2 / (2 sigma_i^2) + log sigma_i) - d/2 log(2 pi)``,
        ``H = sum_i (1/2 + 1/2 log(2 pi) + log sigma_i)`` (the same for every state)."""
        mean = self.mean(obs)
        # The same operations, in the same order, as torch.distributions.Normal (so results
        # are bit-identical to ``distribution``), without building the objects.
        # (Even the entropy's own log: sharing one would change the gradient's rounding.)
        scale = self.log_std.exp().expand_as(mean)
        log_prob = -((actions - mean) ** 2) / (2 * scale**2) - scale.log() - _LOG_SQRT_2PI
        entropy = 0.5 + 0.5 * math.log(2 * math.pi) + torch.log(scale)
        return log_prob.sum(-1), entropy.sum(-1)


GSDE_VARIANCE_FLOOR = 1e-6  # SB3's, added to gSDE's per-dimension variance


def gsde_std(z: Tensor, log_std: Tensor) -> Tensor:
    """gSDE's per-dimension std for features ``z``: ``sqrt(sum_i z_i^2 sigma_ij^2 + 1e-6)``,
    ``sigma = exp(log_std)`` the ``(features, act_dim)`` matrix (on-policy and SAC)."""
    return (z.pow(2) @ (2 * log_std).exp() + GSDE_VARIANCE_FLOOR).sqrt()


@torch.no_grad()
def resample_gsde_theta(theta: Tensor, log_std: Tensor,
                        generator: torch.Generator | None) -> None:
    """Fill the held noise matrices ``theta`` (one or one per env) with draws of
    ``N(0, sigma^2)``."""
    eps = torch.randn(theta.shape, generator=generator, device=theta.device)
    theta.copy_(eps * log_std.exp())


class StateDependentGaussianPolicy(_GaussianHead):
    """Generalized state-dependent exploration, gSDE (Raffin, Kober & Stulp 2022, "Smooth
    Exploration for Robotic Reinforcement Learning", CoRL 2021, Sec. 3): the noise is a
    linear function of the policy's own last hidden features ``z(s)``,

        a = mu(s) + theta^T z(s),   theta_ij ~ N(0, sigma_ij^2),

    with ``theta`` drawn afresh only every few steps (``resample``), so consecutive actions
    get the same, smoothly state-varying push instead of white noise; ``sigma`` is a learned
    ``(features, act_dim)`` matrix (``log_std``, SB3's ``full_std``). For a given ``s`` the
    action is Gaussian with per-dimension variance

        sigma_j(s)^2 = sum_i z_i(s)^2 sigma_ij^2 (+ 1e-6, SB3's floor),

    which is the distribution the log-probabilities, entropies and KL divergences use. As in
    SB3 (``learn_features=False``) the variance sees ``z`` detached: the features learn only
    through the mean. One ``theta`` per env (``n_envs``); a batch of another size (a
    stochastic evaluation) samples the state-dependent Gaussian directly.
    """

    theta: Tensor

    def __init__(self, obs_dim: int, act_dim: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh, log_std_init: float = 0.0,
                 n_envs: int = 1) -> None:
        super().__init__()
        # The same network as DiagGaussianPolicy's mean (init, export, greedy unchanged);
        # z(s) is the output of its last hidden layer.
        self.mean = mlp(obs_dim, act_dim, hidden_sizes, activation)
        # The mean network's layers, split once (not per acting step): the hidden ones give z.
        # A plain tuple, so the layers are not registered a second time as submodules.
        *hidden, out = self.mean._modules.values()
        self._layers = (tuple(hidden), out)
        features = hidden_sizes[-1] if hidden_sizes else obs_dim
        self.log_std = nn.Parameter(torch.full((features, act_dim), log_std_init))
        # theta per env: drawn by ``resample``, not saved (see RolloutActor.step).
        self.register_buffer("theta", torch.zeros(n_envs, features, act_dim), persistent=False)

    def features_and_mean(self, obs: Tensor) -> tuple[Tensor, Tensor]:
        """``(z(s) detached, mu(s))`` in one pass through the mean network."""
        hidden, out = self._layers
        x = obs
        for layer in hidden:
            x = layer.forward(x)
        return x.detach(), out.forward(x)

    def std(self, z: Tensor) -> Tensor:
        """``sigma_j(s) = sqrt(sum_i z_i^2 sigma_ij^2 + 1e-6)``."""
        return gsde_std(z, self.log_std)

    def resample(self, generator: torch.Generator | None) -> None:
        """A fresh ``theta ~ N(0, sigma^2)`` for every env."""
        resample_gsde_theta(self.theta, self.log_std, generator)

    def distribution(self, obs: Tensor) -> Distribution:
        z, mean = self.features_and_mean(obs)
        return Independent(Normal(mean, self.std(z), validate_args=False), 1,
                           validate_args=False)

    def sample_with_log_prob(
        self, obs: Tensor, generator: torch.Generator | None
    ) -> tuple[Tensor, Tensor]:
        """The rollout step: ``a = mu(s) + theta_env^T z(s)`` with each env's held ``theta``,
        and ``log N(a; mu(s), sigma(s)^2)`` summed over action dims."""
        z, mean = self.features_and_mean(obs)
        noise = torch.bmm(z.unsqueeze(1), self.theta).squeeze(1)
        std = self.std(z)
        logp = (-0.5 * (noise / std).pow(2) - std.log()).sum(-1) - 0.5 * mean.shape[-1] * _LOG_2PI
        return mean + noise, logp

    def log_prob_entropy(self, obs: Tensor, actions: Tensor) -> tuple[Tensor, Tensor]:
        """``(log pi(a|s), H[pi(.|s)])`` per sample, of the state-dependent Gaussian:
        ``H = sum_j (1/2 + 1/2 log(2 pi) + log sigma_j(s))``."""
        z, mean = self.features_and_mean(obs)
        std = self.std(z)
        log_std = std.log()
        log_prob = -((actions - mean) ** 2) / (2 * std**2) - log_std - _LOG_SQRT_2PI
        entropy = 0.5 + 0.5 * math.log(2 * math.pi) + log_std
        return log_prob.sum(-1), entropy.sum(-1)


# A policy head of the on-policy family, for either action space.
Policy = CategoricalPolicy | DiagGaussianPolicy | StateDependentGaussianPolicy


class ValueHead(nn.Module):
    def __init__(self, obs_dim: int, hidden_sizes: Sequence[int],
                 activation: type[nn.Module] = nn.Tanh, torso: Torso | None = None) -> None:
        super().__init__()
        self.v = head_net(obs_dim, 1, hidden_sizes, activation, torso)

    def forward(self, obs: Tensor) -> Tensor:
        """``V(s)`` of shape ``(batch,)``."""
        out: Tensor = self.v(obs).squeeze(-1)
        return out
