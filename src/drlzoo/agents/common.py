"""Pieces shared by the agents: common config keys, small loss helpers.

Kept deliberately small: shared *functions*, not a base class (docs/architecture.md,
principle 2). The protocols the agents satisfy are in ``drlzoo.protocols``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.config import (
    AlgoConfig,
    require_nonnegative,
    require_positive,
    require_probability,
    require_unit_interval,
)
from drlzoo.errors import ConfigError
from drlzoo.nets.normalize import ObsNormalizer
from drlzoo.ops.optim import FlatAdam


@dataclass
class OffPolicyConfig(AlgoConfig):
    """Keys every replay-based algorithm has, named as in SB3. Values come from the YAMLs."""

    learning_starts: int = MISSING  # env steps of uniform random actions before learning
    batch_size: int = MISSING
    buffer_size: int = MISSING
    gamma: float = MISSING
    tau: float = MISSING  # fraction of online weights mixed into the target per update
    train_freq: int = MISSING  # env steps between training phases
    gradient_steps: int = MISSING  # gradient steps per training phase
    hidden_sizes: list[int] = field(default_factory=lambda: [256, 256])
    # n-step returns (1 = the one-step target of the papers of DDPG, TD3 and SAC).
    n_step: int = 1
    # Prioritized replay (Schaul et al. 2016), a sampler any replay-based agent can use.
    prioritized: bool = False
    per_alpha: float = 0.6  # priority exponent (the paper's proportional variant: 0.6)
    per_beta0: float = 0.4  # initial importance-sampling exponent, annealed to 1 (paper: 0.4)
    per_eps: float = 1e-6  # added to |TD error| so no transition has zero priority

    def check(self) -> None:
        super().check()
        require_nonnegative("algo", learning_starts=self.learning_starts)
        require_positive("algo", batch_size=self.batch_size, buffer_size=self.buffer_size,
                         train_freq=self.train_freq, gradient_steps=self.gradient_steps,
                         n_step=self.n_step, per_eps=self.per_eps)
        require_probability("algo", gamma=self.gamma, per_alpha=self.per_alpha,
                            per_beta0=self.per_beta0)
        require_unit_interval("algo", tau=self.tau)
        check_hidden_sizes(self.hidden_sizes)


def obs_normalizer(normalize: bool, obs_space: gym.Space, device: torch.device
                   ) -> ObsNormalizer | None:
    """The running observation statistics ``algo.normalize_obs`` asks for (vectors only:
    frames are scaled by the CNN, so a ``(C, H, W)`` space with it on is a config error)."""
    if not normalize:
        return None
    assert obs_space.shape is not None
    if len(obs_space.shape) != 1:
        raise ConfigError(f"algo.normalize_obs=true needs vector observations, got shape "
                          f"{tuple(obs_space.shape)}: frames are scaled by the CNN; valid: false")
    return ObsNormalizer(tuple(obs_space.shape)).to(device)


def check_hidden_sizes(sizes: list[int]) -> None:
    if not sizes or any(h <= 0 for h in sizes):
        raise ConfigError(f"algo.hidden_sizes must be a non-empty list of positive layer "
                          f"widths, got {list(sizes)}")


def box_dims(obs_space: gym.Space, action_space: gym.Space) -> tuple[int, int]:
    """Flat observation and action sizes of a Box -> Box task."""
    assert isinstance(action_space, gym.spaces.Box) and action_space.shape is not None
    assert obs_space.shape is not None
    return math.prod(obs_space.shape), int(action_space.shape[0])


def adam(
    params: Iterable[Tensor], lr: float, weight_decay: float = 0.0, eps: float = 1e-8
) -> FlatAdam:
    """Adam over the parameters flattened into one buffer: torch's fused kernel called
    directly, without torch.optim's per-step Python (``ops/optim.py``; bitwise
    ``torch.optim.Adam(fused=True)``'s step)."""
    return FlatAdam(params, lr=lr, weight_decay=weight_decay, eps=eps)


@contextlib.contextmanager
def frozen(module: nn.Module) -> Iterator[None]:
    """Freeze ``module`` for one loss: gradients still flow *through* it to its inputs, but
    none are computed *for* its weights. The actor's loss must not train the critic, and
    skipping those weight gradients saves about a third of the critic's backward pass."""
    params = [p for p in module.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


def optimize(optimizer: FlatAdam, loss: Tensor) -> None:
    """One gradient step on ``loss``: clear old gradients, backpropagate, step."""
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()


def bellman_target(
    reward: Tensor, terminated: Tensor, discount: Tensor | float, next_value: Tensor
) -> Tensor:
    """``y = R + gamma^m * (1 - terminated) * V(s')``: bootstrap unless the episode terminated
    (a truncated episode still bootstraps, docs/architecture.md principle 1). ``discount`` is the
    batch's per-sample ``gamma^m`` (``gamma`` itself for one-step transitions)."""
    return reward + discount * (1.0 - terminated) * next_value


def weighted_td_loss(q: Tensor, target: Tensor, weights: Tensor) -> tuple[Tensor, Tensor]:
    """Importance-weighted squared TD error summed over an ensemble of critics.

    ``q`` has shape ``(n_critics, batch)``; returns ``(sum_i mean_b w_b (Q_i - y)_b^2,
    per-sample |TD error| of the first critic)``, the latter for priority updates.
    """
    td = q - target.unsqueeze(0)
    loss = (weights * td.pow(2)).mean(dim=-1).sum()
    return loss, td[0].detach().abs()


def gaussian_exploration(
    action: Tensor, std: float, generator: torch.Generator | None
) -> Tensor:
    """``clip(a + N(0, std^2), -1, 1)``: TD3's exploration noise in the policy's [-1, 1] space."""
    noise = torch.randn(action.shape, generator=generator, device=action.device) * std
    return (action + noise).clamp_(-1.0, 1.0)


NOISE_KINDS = ("ou", "gaussian")


def check_action_noise(noise: str, noise_std: float, ou_theta: float,
                       std_key: str = "noise_std") -> None:
    """The exploration-noise keys of DDPG, NAF and TD3: ``noise`` names the process, its
    sigma (>= 0) is ``algo.<std_key>`` (TD3 calls it ``exploration_noise``), ``ou_theta`` the
    OU mean-reversion rate (in [0, 1], so that ``1 - theta`` keeps the process from flipping
    sign or growing)."""
    if noise not in NOISE_KINDS:
        raise ConfigError(f"algo.noise must be 'ou' or 'gaussian', got {noise!r}")
    require_nonnegative("algo", **{std_key: noise_std})
    require_probability("algo", ou_theta=ou_theta)


def gsde_redraw_due(count: int, period: int, sample_freq: int) -> bool:
    """gSDE's noise schedule (SB3's): with ``count`` exploring steps taken so far, is a new
    noise matrix due now? At the first step of every ``period`` steps (an on-policy rollout's
    ``n_steps``, an off-policy collection's ``train_freq``) and, with ``sample_freq`` >= 1,
    every ``sample_freq`` steps within them (-1: only at the first)."""
    k = count % period
    return k == 0 or (sample_freq > 0 and k % sample_freq == 0)


def check_sde_sample_freq(sample_freq: int, minus_one_means: str) -> None:
    """``algo.sde_sample_freq``: -1 (redraw only at each period's start) or >= 1."""
    if not (sample_freq == -1 or sample_freq >= 1):
        raise ConfigError(f"algo.sde_sample_freq must be -1 ({minus_one_means}) or >= 1, "
                          f"got {sample_freq}")


def ou_exploration(
    action: Tensor, ou_state: Tensor, theta: float, sigma: float,
    generator: torch.Generator | None,
) -> Tensor:
    """``clip(a + x, -1, 1)`` after one step of the Ornstein-Uhlenbeck process
    ``x <- x - theta * x + sigma * N(0, 1)`` (DDPG, Lillicrap et al. 2016, Sec. 7):
    temporally correlated noise, advanced in place in ``ou_state`` (zeroed at each
    training episode start by the agent's ``reset``)."""
    eps = torch.randn(ou_state.shape, generator=generator, device=ou_state.device)
    ou_state.mul_(1.0 - theta).add_(sigma * eps)
    return (action + ou_state).clamp_(-1.0, 1.0)


def make_generator(seed: int, device: torch.device) -> torch.Generator:
    g = torch.Generator(device=device)
    g.manual_seed(seed)
    return g


class ActionNoise:
    """A deterministic policy's exploration in [-1, 1] (DDPG, NAF, TD3): Gaussian or OU noise
    (``noise``, checked by ``check_action_noise``) added to its action, drawn from its own
    seeded generator. Its state (generator and OU process) goes into the agent's checkpoint
    under the keys ``generator`` and ``ou_state``."""

    def __init__(self, noise: str, std: float, ou_theta: float, act_dim: int,
                 device: torch.device, seed: int,
                 generator: torch.Generator | None = None) -> None:
        self.noise, self.std, self.ou_theta = noise, std, ou_theta
        # ``generator``: the owner's own (TD3 draws its target smoothing from the same one).
        self.generator = make_generator(seed, device) if generator is None else generator
        self.ou_state = torch.zeros(act_dim, device=device)

    def reset(self, evaluation: bool = False) -> None:
        """A training episode starts the OU process afresh; evaluation acts without noise."""
        if not evaluation:
            self.ou_state.zero_()

    def __call__(self, action: Tensor) -> Tensor:
        if self.noise == "gaussian":
            return gaussian_exploration(action, self.std, self.generator)
        return ou_exploration(action, self.ou_state, self.ou_theta, self.std, self.generator)

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state(), "ou_state": self.ou_state.clone()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.generator.set_state(state["generator"])
        # TD3's checkpoints written before its algo.noise existed hold no OU state.
        if "ou_state" in state:
            self.ou_state.copy_(state["ou_state"])


def save_parts(owner: object, names: Iterable[str]) -> dict[str, Any]:
    """``state_dict()`` of each named network or optimizer of an agent."""
    return {n: getattr(owner, n).state_dict() for n in names}


def load_parts(owner: object, state: dict[str, Any], names: Iterable[str]) -> None:
    for n in names:
        getattr(owner, n).load_state_dict(state[n])
