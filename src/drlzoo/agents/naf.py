"""NAF: Gu, Lillicrap, Sutskever & Levine (2016), "Continuous Deep Q-Learning with
Model-based Acceleration", ICML (arXiv:1603.00748): normalized advantage functions and,
with ``algo.imagination``, the paper's imagination rollouts in a learned (neural) model.

Q-learning with continuous actions through a Q-function whose maximum is known in closed
form (the paper's section "Continuous Q-Learning with Normalized Advantage Functions";
``nets.naf.NAFNetwork``):
    Q(s, a) = V(s) + A(s, a)
    A(s, a) = -1/2 (a - mu(s))^T P(s) (a - mu(s)),    P(s) = L(s) L(s)^T
with ``L`` lower triangular and its diagonal exponentiated, so ``P`` is positive definite,
``max_a Q(s, a) = V(s)`` and ``argmax_a Q(s, a) = mu(s)``. The target needs no actor and no
maximisation (Algorithm 1), with importance weights ``w`` (ones when uniform):
    y = r + gamma^m * (1 - terminated) * V'(s')
    L(Q) = mean_b w_b (Q(s, a) - y)^2
``V'`` is the value head of a target network that tracks the online one with Polyak
averaging, rate ``tau``, after every gradient step. Exploration adds OU or Gaussian noise
to ``mu(s)``, as DDPG does.

Imagination rollouts (Sec. 5, Algorithm 2; ``agents/imagination.py``, ``nets/dynamics.py``).
With ``algo.imagination`` each update on a real batch also takes one gradient step of a
dynamics-model ensemble on that batch. Once the model has had ``model_warmup`` steps, every
``imagination_every`` updates it rolls the exploration policy out in the model for
``imagination_horizon`` steps from the batch's first ``imagination_branches`` observations,
into a separate imagined replay buffer; and each update is followed by ``imagined_updates``
NAF steps on minibatches of imagined transitions (Algorithm 2's imagined iterations per
real one). The agent only ever receives real batches from the loop and holds no reference
to the real buffer, so model output cannot reach it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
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
    save_parts,
    weighted_td_loss,
)
from drlzoo.agents.imagination import branch_exploration, fit_model, imagine, store
from drlzoo.buffers import Batch, ReplayBuffer
from drlzoo.config import require_nonnegative, require_positive
from drlzoo.errors import ConfigError
from drlzoo.nets import DynamicsEnsemble, NAFNetwork
from drlzoo.ops.targets import make_target, soft_update_


@dataclass
class NAFConfig(OffPolicyConfig):
    lr: float = MISSING  # Adam's step size for the one network
    noise: str = MISSING  # exploration noise: "ou" or "gaussian"
    noise_std: float = MISSING  # sigma of the OU process or of the Gaussian
    ou_theta: float = MISSING  # mean-reversion rate of the OU process
    # Clip the gradient's global L2 norm to this before each step; 0 does not clip.
    max_grad_norm: float = 0.0
    # Imagination rollouts in a learned model (Sec. 5). The schema defaults equal naf.yaml's
    # values, so a checkpoint written before these keys existed still resumes.
    imagination: bool = False
    imagination_horizon: int = 10  # model steps per branch
    imagination_branches: int = 10  # branches per rollout: the real batch's first obs
    imagination_every: int = 50  # updates between rollouts
    imagined_updates: int = 1  # NAF steps on imagined minibatches after each real update
    imagination_buffer_size: int = 50_000  # capacity of the imagined replay buffer
    model_ensemble: int = 5  # members of the dynamics ensemble
    model_hidden_sizes: list[int] = field(default_factory=lambda: [200, 200])
    model_lr: float = 1e-3  # Adam's step size for the dynamics model
    model_warmup: int = 1000  # model gradient steps before the first rollout

    def check(self) -> None:
        super().check()
        check_action_noise(self.noise, self.noise_std, self.ou_theta)
        require_positive("algo", lr=self.lr)
        require_nonnegative("algo", max_grad_norm=self.max_grad_norm)
        if self.imagination:
            self.check_imagination()

    def check_imagination(self) -> None:
        """The imagination keys, checked only when ``imagination`` is on."""
        when = "when algo.imagination=true"
        for key in ("imagination_horizon", "imagination_branches", "imagination_every",
                    "imagined_updates", "imagination_buffer_size", "model_ensemble"):
            if getattr(self, key) < 1:
                raise ConfigError(f"algo.{key} must be >= 1 {when}, got {getattr(self, key)}")
        if not self.model_lr > 0:
            raise ConfigError(f"algo.model_lr must be > 0 {when}, got {self.model_lr}")
        if self.model_warmup < 0:
            raise ConfigError(f"algo.model_warmup must be >= 0 {when}, got {self.model_warmup}")
        if not self.model_hidden_sizes or any(h <= 0 for h in self.model_hidden_sizes):
            raise ConfigError(f"algo.model_hidden_sizes must be a non-empty list of positive "
                              f"layer widths {when}, got {list(self.model_hidden_sizes)}")
        if self.imagination_branches > self.batch_size:
            raise ConfigError(
                f"algo.imagination_branches={self.imagination_branches} must be <= "
                f"algo.batch_size={self.batch_size}: rollouts start from the real batch's "
                f"observations")
        if self.n_step != 1:
            raise ConfigError(f"algo.imagination=true needs algo.n_step=1 (the model learns "
                              f"one-step dynamics from the real batches), got {self.n_step}")


def naf_target(q_target: NAFNetwork, batch: Batch) -> Tensor:
    """``y = r + gamma^m (1 - terminated) V'(s')``: the target network's value head alone,
    since ``max_a Q'(s', a) = V'(s')`` by construction (Algorithm 1)."""
    with torch.no_grad():
        next_v = q_target.value(batch.next_obs)
        return bellman_target(batch.reward, batch.terminated, batch.discount, next_v)


class NAF:
    """Continuous Q-learning with normalized advantage functions: one network, no actor;
    with ``cfg.imagination`` also a dynamics model and a buffer of imagined transitions."""

    # Networks and optimizer saved in checkpoints.
    PARTS = ("q", "q_target", "optimizer")
    ACTING_PARTS = ("q",)  # mu(s) is a head of q; what checkpoints/best.pt keeps
    # With imagination, also saved: the model (its normalisers are buffers), its optimizer
    # and the imagined buffer; the imagination RNG and the model-step count go alongside.
    IMAGINATION_PARTS = ("model", "model_optimizer", "imagined")

    def __init__(
        self, cfg: NAFConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        obs_dim, act_dim = box_dims(obs_space, action_space)
        self.cfg, self.device, self.act_dim = cfg, device, act_dim
        self.q = NAFNetwork(obs_dim, act_dim, cfg.hidden_sizes).to(device)
        self.q_target = make_target(self.q)
        self.optimizer = adam(self.q.parameters(), cfg.lr)
        self.exploration = ActionNoise(cfg.noise, cfg.noise_std, cfg.ou_theta, act_dim, device,
                                       seed)
        self.parts: tuple[str, ...] = self.PARTS
        if cfg.imagination:  # built after q, so q's initial weights do not depend on it
            self.parts = self.PARTS + self.IMAGINATION_PARTS
            self.model = DynamicsEnsemble(obs_dim, act_dim, cfg.model_hidden_sizes,
                                          cfg.model_ensemble).to(device)
            self.model_optimizer = adam(self.model.parameters(), cfg.model_lr)
            # Seeds apart from the exploration's and the real buffer's sampler's (``seed``).
            self.imagined = ReplayBuffer(cfg.imagination_buffer_size, (obs_dim,), (act_dim,),
                                         device=device, seed=seed + 1, gamma=cfg.gamma)
            self.imagination_generator = make_generator(seed + 2, device)
            self.model_steps = 0

    # -- acting ------------------------------------------------------------------------------
    def reset(self, evaluation: bool = False) -> None:
        """A training episode restarts the OU process; evaluation acts without noise."""
        self.exploration.reset(evaluation)

    def set_progress(self, fraction: float) -> None:
        """No schedules: every coefficient is constant."""

    @torch.no_grad()
    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        """The greedy action ``mu(s)``, plus exploration noise when training."""
        action = self.q.mu(obs)
        return action if deterministic else self.exploration(action)

    # -- learning ----------------------------------------------------------------------------
    def critic_loss(self, batch: Batch) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """``(L(Q), per-sample |TD error|, Q(s, a), V(s))``; named like the other agents' TD
        losses (the fault-injection tests patch ``critic_loss``)."""
        y = naf_target(self.q_target, batch)
        q, v, _ = self.q(batch.obs, batch.action)
        loss, td = weighted_td_loss(q.unsqueeze(0), y, batch.weights)
        return loss, td, q, v

    def update(self, batch: Batch) -> dict[str, Tensor]:
        """One iteration of Algorithm 1's inner loop on a real batch; with imagination, that
        of Algorithm 2: fit the model to the real batch, learn from it, roll the model out
        when due, then learn from imagined minibatches."""
        if not self.cfg.imagination:
            return self.q_step(batch)
        model_loss = fit_model(self.model, self.model_optimizer, batch)
        metrics = self.q_step(batch)
        self.model_steps += 1
        if (self.model_steps >= self.cfg.model_warmup
                and self.model_steps % self.cfg.imagination_every == 0):
            self.imagine_from(batch.obs[: self.cfg.imagination_branches])
        if len(self.imagined):
            metrics["imagined_critic"] = self.learn_from_imagination()
        metrics["model_loss"] = model_loss
        metrics["imagined_size"] = torch.tensor(float(len(self.imagined)), device=self.device)
        return metrics

    def q_step(self, batch: Batch) -> dict[str, Tensor]:
        """A gradient step on ``L(Q)``, then the soft target update."""
        # The per-sample TD errors go back to the sampler (prioritized replay).
        loss, batch.td_errors, q, v = self.critic_loss(batch)
        metrics = {"critic": loss.detach(), "q_mean": q.detach().mean(),
                   "v_mean": v.detach().mean()}
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.cfg.max_grad_norm > 0:
            norm = self.optimizer.clip_grad_norm_(self.cfg.max_grad_norm)
            metrics["grad_norm"] = norm.detach()  # before clipping
        self.optimizer.step()
        soft_update_(self.q_target, self.q, self.cfg.tau)
        return metrics

    def learn_from_imagination(self) -> Tensor:
        """``imagined_updates`` NAF steps on imagined minibatches; their mean loss."""
        losses = [self.q_step(self.imagined.sample(self.cfg.batch_size))["critic"]
                  for _ in range(self.cfg.imagined_updates)]
        return torch.stack(losses).mean()

    def imagine_from(self, start: Tensor) -> None:
        """Branched rollouts of the exploration policy in the model from the real
        observations ``start``, into the imagined buffer (``agents/imagination.py``)."""
        cfg, generator = self.cfg, self.imagination_generator
        explore = branch_exploration(cfg.noise, cfg.noise_std, cfg.ou_theta, start.shape[0],
                                     self.act_dim, generator)
        store(self.imagined, imagine(self.model, self.q.mu, explore, start,
                                     cfg.imagination_horizon, generator))

    def state_dict(self) -> dict[str, Any]:
        state = {**save_parts(self, self.parts), **self.exploration.state_dict()}
        if self.cfg.imagination:
            state["imagination_generator"] = self.imagination_generator.get_state()
            state["model_steps"] = self.model_steps
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_parts(self, state, self.parts)
        self.exploration.load_state_dict(state)
        if self.cfg.imagination:
            self.imagination_generator.set_state(state["imagination_generator"])
            self.model_steps = int(state["model_steps"])
