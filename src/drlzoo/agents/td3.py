"""TD3: Fujimoto, van Hoof & Meger 2018, "Addressing Function Approximation Error in
Actor-Critic Methods" (Algorithm 1).

Three changes to DDPG:
1. Clipped double Q: the target takes the minimum of two target critics,
       y = r + gamma * (1 - terminated) * min_{i=1,2} Q'_i(s', a~)
2. Target policy smoothing: a~ = clip(mu'(s') + clip(N(0, sigma~^2), -c, c), -1, 1)
3. Delayed updates: the actor and all targets are updated every ``policy_delay`` critic steps.
Critic loss: ``L = sum_i mean_b w_b (Q_i(s, a) - y)^2``; actor loss: ``-mean_b Q_1(s, mu(s))``.

Exploration is Gaussian, ``a = clip(mu(s) + N(0, sigma^2), -1, 1)`` (Sec. 6.1; the paper found
OU noise no better), or, with ``algo.noise=ou``, DDPG's Ornstein-Uhlenbeck process with
``sigma = algo.exploration_noise``: SB3 rl-zoo's setting for MountainCarContinuous, where the
car only reaches the flag with noise that keeps pushing one way for hundreds of steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor

from drlzoo.agents.common import (
    ActionNoise,
    OffPolicyConfig,
    adam,
    bellman_target,
    box_dims,
    check_action_noise,
    load_parts,
    make_generator,
    optimize,
    save_parts,
    weighted_td_loss,
)
from drlzoo.agents.ddpg import deterministic_actor_loss
from drlzoo.buffers import Batch
from drlzoo.config import require_nonnegative, require_positive
from drlzoo.nets import DeterministicActor, QEnsemble
from drlzoo.ops.targets import make_target, soft_update_


@dataclass
class TD3Config(OffPolicyConfig):
    actor_lr: float = MISSING
    critic_lr: float = MISSING
    exploration_noise: float = MISSING  # std of Gaussian exploration noise, in [-1, 1] units
    policy_noise: float = MISSING  # sigma~ of target policy smoothing
    noise_clip: float = MISSING  # c, the clip of the smoothing noise
    policy_delay: int = MISSING  # d, critic updates per actor/target update
    noise: str = "gaussian"  # exploration: "gaussian" (paper) or "ou" (DDPG's process)
    ou_theta: float = 0.15  # mean-reversion rate of the OU process (noise=ou only)

    def check(self) -> None:
        super().check()
        require_positive("algo", actor_lr=self.actor_lr, critic_lr=self.critic_lr,
                         policy_delay=self.policy_delay)
        # A negative clip would flip the clamp's bounds and bias every target.
        require_nonnegative("algo", policy_noise=self.policy_noise, noise_clip=self.noise_clip)
        check_action_noise(self.noise, self.exploration_noise, self.ou_theta,
                           std_key="exploration_noise")


def smoothed_target_action(
    target_action: Tensor, policy_noise: float, noise_clip: float,
    generator: torch.Generator | None,
) -> Tensor:
    """``clip(mu'(s') + clip(eps, -c, c), -1, 1)``, ``eps ~ N(0, sigma~^2)`` (TD3 eq. 15)."""
    eps = torch.randn(target_action.shape, generator=generator, device=target_action.device)
    eps = (eps * policy_noise).clamp_(-noise_clip, noise_clip)
    return (target_action + eps).clamp_(-1.0, 1.0)


class TD3:
    """Twin Delayed DDPG."""

    # Networks and optimizers saved in checkpoints.
    PARTS = ("actor", "critic", "actor_target", "critic_target", "actor_opt", "critic_opt")
    ACTING_PARTS = ("actor",)  # what checkpoints/best.pt keeps (runs/checkpoint.py)

    def __init__(
        self, cfg: TD3Config, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        obs_dim, act_dim = box_dims(obs_space, action_space)
        self.cfg, self.device = cfg, device
        self.actor = DeterministicActor(obs_dim, act_dim, cfg.hidden_sizes).to(device)
        self.critic = QEnsemble(obs_dim, act_dim, cfg.hidden_sizes, n=2).to(device)
        self.actor_target = make_target(self.actor)
        self.critic_target = make_target(self.critic)
        self.actor_opt = adam(self.actor.parameters(), cfg.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.critic_lr)
        self.generator = make_generator(seed, device)
        self.updates = 0
        self.exploration = ActionNoise(cfg.noise, cfg.exploration_noise, cfg.ou_theta, act_dim,
                                       device, seed, generator=self.generator)

    def reset(self, evaluation: bool = False) -> None:
        """A training episode restarts the OU process; Gaussian noise has no state."""
        self.exploration.reset(evaluation)

    def set_progress(self, fraction: float) -> None:
        """No schedules: every coefficient is constant (or learned, like SAC's alpha)."""

    @torch.no_grad()
    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        action = self.actor(obs)
        return action if deterministic else self.exploration(action)

    def critic_loss(self, batch: Batch) -> tuple[Tensor, Tensor, Tensor]:
        cfg = self.cfg
        with torch.no_grad():
            next_action = smoothed_target_action(
                self.actor_target(batch.next_obs), cfg.policy_noise, cfg.noise_clip, self.generator
            )
            # Clipped double Q: the minimum of the twin targets curbs overestimation.
            next_q = self.critic_target(batch.next_obs, next_action).min(dim=0).values
            y = bellman_target(batch.reward, batch.terminated, batch.discount, next_q)
        q = self.critic(batch.obs, batch.action)
        loss, td = weighted_td_loss(q, y, batch.weights)
        return loss, td, q

    def actor_loss(self, batch: Batch) -> Tensor:
        return deterministic_actor_loss(self.critic, self.actor, batch.obs)

    def update(self, batch: Batch) -> dict[str, Tensor]:
        # The per-sample TD errors go back to the sampler (prioritized replay).
        critic_loss, batch.td_errors, q = self.critic_loss(batch)
        optimize(self.critic_opt, critic_loss)
        self.updates += 1
        metrics = {"critic": critic_loss.detach(), "q_mean": q.detach().mean()}

        # Delayed policy update: let the critic settle before the actor follows it.
        if self.updates % self.cfg.policy_delay == 0:
            actor_loss = self.actor_loss(batch)
            optimize(self.actor_opt, actor_loss)
            soft_update_(self.critic_target, self.critic, self.cfg.tau)
            soft_update_(self.actor_target, self.actor, self.cfg.tau)
            metrics["actor"] = actor_loss.detach()
        return metrics

    def state_dict(self) -> dict[str, Any]:
        return {
            **save_parts(self, self.PARTS),
            **self.exploration.state_dict(),  # the shared generator and the OU state
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_parts(self, state, self.PARTS)
        self.exploration.load_state_dict(state)
        self.updates = int(state["updates"])
