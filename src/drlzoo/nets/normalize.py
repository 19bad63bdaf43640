"""Running normalisation statistics (the observation and reward normalisation of on-policy
methods, as SB3's VecNormalize and OpenAI baselines do it).

``RunningMeanStd`` merges batch moments with the parallel algorithm of Chan et al. (1979);
its buffers are part of the owner's ``state_dict``, so checkpoints carry the statistics and
an evaluation (which never calls ``update``) sees them frozen. A loaded policy
(``drlzoo.load``) sets ``frozen``, so that even its stochastic actions never move them.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor, nn


class RunningMeanStd(nn.Module):
    mean: Tensor
    var: Tensor
    count: Tensor

    def __init__(self, shape: tuple[int, ...] = (), epsilon: float = 1e-4) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(shape, dtype=torch.float64))
        self.register_buffer("var", torch.ones(shape, dtype=torch.float64))
        # epsilon: a prior count, so the first batch does not divide by a zero variance.
        self.register_buffer("count", torch.tensor(epsilon, dtype=torch.float64))
        self.frozen = False  # True: ``update`` is a no-op (a loaded policy acts, never learns)

    @torch.no_grad()
    def update(self, x: Tensor) -> None:
        """Merge the moments of a batch ``x`` of shape ``(batch, *shape)`` (unless frozen)."""
        if self.frozen:
            return
        x = x.detach().to(self.mean.device, torch.float64).reshape(-1, *self.mean.shape)
        if x.shape[0] == 1:  # one sample's moments, exactly as torch's mean and var give them
            b_mean, b_var = x[0], x.new_zeros(())
        else:
            b_mean, b_var = x.mean(dim=0), x.var(dim=0, unbiased=False)
        stats: list[Any] = [self.mean, self.var, self.count, b_mean, b_var]
        if self.mean.device.type == "cpu":
            # The same float64 operations in the same order on NumPy views, so the statistics
            # are bit for bit the tensor arithmetic's (which CUDA runs). The batches are one
            # env step or one vector-env row of a few floats, where torch's dispatch of each
            # of the dozen operations costs more than the arithmetic: 0.5 ms per DRQN step
            # on the EPYC, 8% of a CartPoleNoVel run.
            stats = [t.numpy() for t in stats]
        mean, var, count, b_mean, b_var = stats
        _merge(mean, var, count, b_mean, b_var, x.shape[0])


def _merge(mean: Any, var: Any, count: Any, b_mean: Any, b_var: Any, b_count: int) -> None:
    """Chan et al.'s merge of a batch's moments into ``mean``, ``var`` and ``count``, in place;
    the arrays are the buffers or NumPy views of them (the same float64 arithmetic)."""
    delta, total = b_mean - mean, count + b_count
    mean += delta * b_count / total
    m2 = var * count + b_var * b_count + delta * delta * count * b_count / total
    var[...] = m2 / total
    count[...] = total


class ObsNormalizer(nn.Module):
    """``clip((obs - mean) / sqrt(var + eps), -clip, clip)`` with running statistics."""

    def __init__(self, shape: tuple[int, ...], clip: float = 10.0, eps: float = 1e-8) -> None:
        super().__init__()
        self.rms, self.clip, self.eps = RunningMeanStd(shape), clip, eps

    def forward(self, obs: Tensor) -> Tensor:
        mean, var = self.rms.mean.to(obs.dtype), self.rms.var.to(obs.dtype)
        return ((obs - mean) / torch.sqrt(var + self.eps)).clamp(-self.clip, self.clip)


class RewardScaler(nn.Module):
    """Divide rewards by the running std of the discounted return (no mean subtraction, so
    the sign of rewards is kept), per vector-env copy; clipped like the observations."""

    returns: Tensor

    def __init__(self, num_envs: int, gamma: float, clip: float = 10.0,
                 eps: float = 1e-8) -> None:
        super().__init__()
        self.rms, self.gamma, self.clip, self.eps = RunningMeanStd(()), gamma, clip, eps
        self.register_buffer("returns", torch.zeros(num_envs, dtype=torch.float64))

    @torch.no_grad()
    def forward(self, reward: Tensor, episode_end: Tensor) -> Tensor:
        self.returns.mul_(self.gamma).add_(reward.to(torch.float64))
        self.rms.update(self.returns)
        self.returns[episode_end] = 0.0
        scaled = reward / torch.sqrt(self.rms.var.to(reward.dtype) + self.eps)
        return scaled.clamp(-self.clip, self.clip)
