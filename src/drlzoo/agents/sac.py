"""SAC: Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and Applications" (arXiv:1812.05905),
the version with twin critics, no value network, and automatic entropy tuning (Algorithm 1).

Critic loss (eq. 5, with the clipped double-Q target and importance weights ``w``):
    a' ~ pi(.|s'),   y = r + gamma * (1 - terminated) * (min_i Q'_i(s', a') - alpha * log pi(a'|s'))
    L(Q) = sum_i mean_b w_b (Q_i(s, a) - y)^2
Actor loss (eq. 7, reparameterised: a = tanh(mean + std * eps)):
    L(pi) = mean_b [alpha * log pi(a|s) - min_i Q_i(s, a)]
Temperature loss, driving the policy's entropy towards ``target_entropy``. Eq. 18 is
J(alpha) = mean_b [-alpha log pi(a|s) - alpha target_entropy]; it is optimised here over
log(alpha) (so alpha stays positive), as SB3 and the authors' code do:
    L(alpha) = -mean_b log(alpha) * (log pi(a|s) + target_entropy)
Both give the same sign of the step: alpha grows while the entropy is below the target.

With ``algo.use_sde`` the actor explores with gSDE (Raffin et al. 2022; SB3's ``use_sde``,
rl-zoo's MountainCarContinuous setting): ``a = tanh(mu(s) + theta^T z(s))``, the noise matrix
``theta`` held over ``train_freq`` acting steps (``nets/actors.py``); the losses are the same,
with ``log pi`` that of the state-dependent Gaussian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor

from drlzoo.agents.common import (
    OffPolicyConfig,
    adam,
    bellman_target,
    box_dims,
    check_sde_sample_freq,
    frozen,
    gsde_redraw_due,
    load_parts,
    make_generator,
    optimize,
    save_parts,
    weighted_td_loss,
)
from drlzoo.buffers import Batch
from drlzoo.config import require_positive
from drlzoo.nets import QEnsemble, SquashedGaussianActor, StateDependentSquashedActor
from drlzoo.ops.targets import make_target, soft_update_


@dataclass
class SACConfig(OffPolicyConfig):
    actor_lr: float = MISSING
    critic_lr: float = MISSING
    alpha_lr: float = MISSING
    autotune: bool = MISSING  # learn alpha (eq. 18); false keeps alpha = init_alpha
    init_alpha: float = MISSING
    target_entropy: float | None = MISSING  # null: -dim(A), the paper's heuristic
    # gSDE exploration (nets/actors.py, StateDependentSquashedActor; SB3's use_sde):
    use_sde: bool = False
    sde_sample_freq: int = -1  # new acting noise every k steps; -1: every train_freq steps
    log_std_init: float = -3.0  # initial log sigma of gSDE's noise matrix (SB3's SAC default)

    def check(self) -> None:
        super().check()
        require_positive("algo", actor_lr=self.actor_lr, critic_lr=self.critic_lr,
                         alpha_lr=self.alpha_lr, init_alpha=self.init_alpha)
        check_sde_sample_freq(self.sde_sample_freq, "every algo.train_freq steps")


class SAC:
    """Soft Actor-Critic with automatic temperature."""

    # Networks and optimizers saved in checkpoints.
    PARTS = ("actor", "critic", "critic_target", "actor_opt", "critic_opt", "alpha_opt")
    ACTING_PARTS = ("actor",)  # what checkpoints/best.pt keeps (runs/checkpoint.py)

    def __init__(
        self, cfg: SACConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        obs_dim, act_dim = box_dims(obs_space, action_space)
        self.cfg, self.device = cfg, device
        self.actor: SquashedGaussianActor | StateDependentSquashedActor = (
            StateDependentSquashedActor(obs_dim, act_dim, cfg.hidden_sizes, cfg.log_std_init)
            if cfg.use_sde else SquashedGaussianActor(obs_dim, act_dim, cfg.hidden_sizes)
        ).to(device)
        self.critic = QEnsemble(obs_dim, act_dim, cfg.hidden_sizes, n=2).to(device)
        self.critic_target = make_target(self.critic)
        self.actor_opt = adam(self.actor.parameters(), cfg.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.critic_lr)
        self.log_alpha = torch.tensor(
            math.log(cfg.init_alpha), device=device, requires_grad=cfg.autotune
        )
        self.alpha_opt = adam([self.log_alpha], cfg.alpha_lr)
        self.target_entropy = (
            -float(act_dim) if cfg.target_entropy is None else float(cfg.target_entropy)
        )
        self.generator = make_generator(seed, device)
        self.explore_steps = 0  # exploring actions taken (gSDE's resampling schedule)

    def reset(self, evaluation: bool = False) -> None:
        """The policy's own sampling noise is independent per step (gSDE's is held for a
        number of steps, not per episode): nothing to reset."""

    def set_progress(self, fraction: float) -> None:
        """No schedules: every coefficient is constant (or learned, like SAC's alpha)."""

    @torch.no_grad()
    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        if isinstance(self.actor, StateDependentSquashedActor) and not deterministic:
            return self.explore(obs)
        action, _ = self.actor(obs, deterministic=deterministic, generator=self.generator)
        return action

    def explore(self, obs: Tensor) -> Tensor:
        """gSDE's acting, SB3's schedule: a new noise matrix at the first step of every
        ``train_freq`` steps of collection (SB3 redraws it as each ``collect_rollouts``
        starts) and, with ``sde_sample_freq``, every that many steps within them."""
        assert isinstance(self.actor, StateDependentSquashedActor)
        if gsde_redraw_due(self.explore_steps, self.cfg.train_freq, self.cfg.sde_sample_freq):
            self.actor.resample(self.generator)
        self.explore_steps += 1
        return self.actor.explore(obs)

    def critic_loss(self, batch: Batch, alpha: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        with torch.no_grad():
            next_action, next_logp = self.actor(batch.next_obs, generator=self.generator)
            next_q = self.critic_target(batch.next_obs, next_action).min(dim=0).values
            # The soft value: Q minus alpha times the log-probability (entropy bonus).
            y = bellman_target(
                batch.reward, batch.terminated, batch.discount, next_q - alpha * next_logp
            )
        q = self.critic(batch.obs, batch.action)
        loss, td = weighted_td_loss(q, y, batch.weights)
        return loss, td, q

    def actor_loss(self, batch: Batch, alpha: Tensor | None = None) -> tuple[Tensor, Tensor]:
        """Returns ``(loss, log pi(a|s))``; the critic is frozen so only the actor learns."""
        if alpha is None:
            alpha = self.log_alpha.detach().exp()
        action, logp = self.actor(batch.obs, generator=self.generator)
        with frozen(self.critic):
            q = self.critic(batch.obs, action).min(dim=0).values
        return (alpha * logp - q).mean(), logp

    def update(self, batch: Batch) -> dict[str, Tensor]:
        alpha = self.log_alpha.detach().exp()
        # The per-sample TD errors go back to the sampler (prioritized replay).
        critic_loss, batch.td_errors, q = self.critic_loss(batch, alpha)
        optimize(self.critic_opt, critic_loss)

        actor_loss, logp = self.actor_loss(batch, alpha)
        optimize(self.actor_opt, actor_loss)

        metrics = {
            "critic": critic_loss.detach(),
            "actor": actor_loss.detach(),
            "q_mean": q.detach().mean(),
            "alpha": alpha,
            "entropy": -logp.detach().mean(),
        }
        if self.cfg.autotune:
            alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            optimize(self.alpha_opt, alpha_loss)
            metrics["alpha_loss"] = alpha_loss.detach()

        soft_update_(self.critic_target, self.critic, self.cfg.tau)
        return metrics

    def state_dict(self) -> dict[str, Any]:
        return {
            **save_parts(self, self.PARTS),
            "log_alpha": self.log_alpha.detach().clone(),
            "explore_steps": self.explore_steps,
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_parts(self, state, self.PARTS)
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.generator.set_state(state["generator"])
        # Checkpoints written before gSDE existed have no count: they explore without it.
        self.explore_steps = int(state.get("explore_steps", 0))
