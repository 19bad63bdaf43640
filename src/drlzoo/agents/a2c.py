"""A2C: the synchronous variant of Mnih et al. 2016, "Asynchronous Methods for Deep
Reinforcement Learning" (Algorithm S3, advantage actor-critic), as in OpenAI baselines.

``num_envs`` environments step in lockstep for ``n_steps`` steps; advantages are the n-step
returns minus the value (``gae_lambda = 1``; GAE(lambda) with < 1):

    A_t = sum_{k<n} gamma^k r_{t+k} + gamma^n V(s_{t+n}) - V(s_t)

One loss, one RMSprop step over policy and value networks, gradients clipped to a global
norm (``optim.ClippedRMSprop``, the paper's RMSProp without the sharing across threads):

    L = -mean(A_t log pi(a_t|s_t)) + vf_coef * mean((R_t - V(s_t))^2) - ent_coef * H[pi]
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import torch
import torch.nn.functional as F
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.agents.onpolicy_common import OnPolicyConfig, RolloutActor
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.config import require_nonnegative, require_positive, require_probability
from drlzoo.nets.policies import (
    Policy,
    ValueHead,
    unique_parameters,
)
from drlzoo.ops.optim import ClippedRMSprop


@dataclass
class A2CConfig(OnPolicyConfig):
    lr: float = MISSING
    ent_coef: float = MISSING  # entropy bonus beta
    vf_coef: float = MISSING  # weight of the value loss in the single loss
    max_grad_norm: float = MISSING
    rms_prop_alpha: float = MISSING  # RMSprop decay
    rms_prop_eps: float = MISSING

    def check(self) -> None:
        super().check()
        require_positive("algo", lr=self.lr, max_grad_norm=self.max_grad_norm,
                         rms_prop_eps=self.rms_prop_eps)
        require_nonnegative("algo", ent_coef=self.ent_coef, vf_coef=self.vf_coef)
        require_probability("algo", rms_prop_alpha=self.rms_prop_alpha)


def a2c_losses(
    log_prob: Tensor, entropy: Tensor, value: Tensor, advantages: Tensor, returns: Tensor
) -> tuple[Tensor, Tensor, Tensor]:
    """``(policy loss, value loss, mean entropy)`` of one rollout (see the module docstring).
    The advantages are constants: the policy gradient must not flow into the critic."""
    policy_loss = -(advantages.detach() * log_prob).mean()
    value_loss = F.mse_loss(value, returns.detach())
    return policy_loss, value_loss, entropy.mean()


def a2c_optimizer(policy: nn.Module, value: nn.Module, cfg: A2CConfig) -> ClippedRMSprop:
    """RMSprop over policy and value parameters in one flat buffer: clipping and the RMSprop
    step are then a few ops on one tensor (see optim.py for why that matters at this size),
    and A3C can share it (agents/a3c.py). A torso shared by both (frames) is listed once."""
    return ClippedRMSprop(
        unique_parameters(policy, value), lr=cfg.lr, alpha=cfg.rms_prop_alpha,
        eps=cfg.rms_prop_eps, max_grad_norm=cfg.max_grad_norm,
    )


def a2c_backward(
    policy: Policy, value: ValueHead,
    optimizer: ClippedRMSprop, batch: RolloutBatch, advantages: Tensor, cfg: A2CConfig,
) -> dict[str, Tensor]:
    """The gradient of the single loss of the module docstring on one rollout, at the
    networks' parameters, into ``optimizer.grads`` (replacing what was there); returns the
    detached terms. A3C's Ray actors stop here and ship the gradient (``agents/a3c.py``)."""
    log_prob, entropy_per_sample = policy.log_prob_entropy(batch.obs, batch.actions)
    policy_loss, value_loss, entropy = a2c_losses(
        log_prob, entropy_per_sample, value(batch.obs), advantages, batch.returns
    )
    loss = policy_loss + cfg.vf_coef * value_loss - cfg.ent_coef * entropy
    optimizer.zero_grad()
    loss.backward()
    return {"actor": policy_loss.detach(), "critic": value_loss.detach(),
            "entropy": entropy.detach()}


def a2c_step(
    policy: Policy, value: ValueHead,
    optimizer: ClippedRMSprop, batch: RolloutBatch, advantages: Tensor, cfg: A2CConfig,
) -> dict[str, Tensor]:
    """One update on one rollout: ``a2c_backward``, then one clipped RMSprop step (of those
    parameters, or of the shared ones an A3C worker's optimizer steps). Returns the detached
    terms and the gradient norm before clipping."""
    metrics = a2c_backward(policy, value, optimizer, batch, advantages, cfg)
    grad_norm = optimizer.step()  # norm before clipping
    return {**metrics, "grad_norm": grad_norm.detach()}


class A2C(RolloutActor):
    PARTS = ("policy", "value", "optimizer")

    def __init__(
        self, cfg: A2CConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        super().__init__(cfg, obs_space, action_space, device, seed)
        self.cfg: A2CConfig = cfg
        self.optimizer = a2c_optimizer(self.policy, self.value, cfg)

    def update(self, batch: RolloutBatch) -> dict[str, Tensor]:
        return a2c_step(self.policy, self.value, self.optimizer, batch, self.advantages(batch),
                        self.cfg)
