"""TRPO: Schulman, Levine, Moritz, Jordan & Abbeel 2015, "Trust Region Policy Optimization"
(the single-path variant, Sec. 5.1, with the practical algorithm of Sec. 6 / Appendix C).

Each rollout maximises the importance-sampled surrogate under a KL trust region:

    max_theta  L(theta) = mean( pi_theta(a|s) / pi_old(a|s) * A(s, a) )
    s.t.       mean( KL(pi_old(.|s) || pi_theta(.|s)) ) <= max_kl

Solved as in Appendix C (``trust_region.py``): the natural-gradient direction
``x = F^-1 g`` by conjugate gradient on Fisher-vector products (``F``: the Hessian of the
mean KL, damped), the full step ``sqrt(2 max_kl / x^T F x) x``, then a backtracking line
search that accepts only a step which improves L and keeps the measured mean KL <= max_kl.
The value function is fitted separately, by its own Adam optimizer (``vf_epochs`` passes of
minibatch regression on the returns); advantages are GAE(lambda) (Schulman et al. 2016).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import torch
import torch.nn.functional as F
from omegaconf import MISSING
from torch import Tensor
from torch.distributions import kl_divergence

from drlzoo.agents.common import adam
from drlzoo.agents.onpolicy_common import OnPolicyConfig, RolloutActor
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.config import require_nonnegative, require_positive
from drlzoo.errors import ConfigError
from drlzoo.ops.trust_region import (
    backtracking_line_search,
    fisher_vector_product,
    flat_grad,
    flat_params,
    set_flat_params_,
    trust_region_step,
)


@dataclass
class TRPOConfig(OnPolicyConfig):
    max_kl: float = MISSING  # delta, the trust-region radius in mean KL
    cg_iters: int = MISSING  # conjugate-gradient iterations
    cg_damping: float = MISSING  # added to F's diagonal: keeps CG stable
    line_search_shrink: float = MISSING  # step multiplier per backtrack
    line_search_max_backtracks: int = MISSING
    vf_lr: float = MISSING  # the value function's own Adam learning rate
    vf_epochs: int = MISSING  # passes over the rollout per update
    vf_batch_size: int = MISSING

    def check(self) -> None:
        super().check()
        require_positive("algo", max_kl=self.max_kl, cg_iters=self.cg_iters,
                         vf_lr=self.vf_lr, vf_epochs=self.vf_epochs,
                         vf_batch_size=self.vf_batch_size)
        require_nonnegative("algo", cg_damping=self.cg_damping,
                            line_search_max_backtracks=self.line_search_max_backtracks)
        if not 0.0 < self.line_search_shrink < 1.0:
            raise ConfigError(
                f"algo.line_search_shrink must be in (0, 1), got {self.line_search_shrink}"
            )


class TRPO(RolloutActor):
    PARTS = ("policy", "value", "vf_optimizer")
    # On frames, a value step through a CNN shared with the policy would move the policy
    # after its trust-region step: policy and value get a torso each.
    SHARE_TORSO = False

    def __init__(
        self, cfg: TRPOConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        super().__init__(cfg, obs_space, action_space, device, seed)
        self.cfg: TRPOConfig = cfg
        self.vf_optimizer = adam(self.value.parameters(), cfg.vf_lr)

    def policy_step(self, batch: RolloutBatch, adv: Tensor) -> dict[str, Tensor]:
        """One trust-region step of the policy (Appendix C)."""
        cfg, params = self.cfg, list(self.policy.parameters())
        with torch.no_grad():  # pi_old: fixed while the step is chosen
            old = self.policy.distribution(batch.obs)

        def surrogate() -> Tensor:
            logp = self.policy.distribution(batch.obs).log_prob(batch.actions)
            return (torch.exp(logp - batch.old_log_probs) * adv).mean()

        def mean_kl() -> Tensor:
            return kl_divergence(old, self.policy.distribution(batch.obs)).mean()

        g = flat_grad(surrogate(), params)
        fvp = fisher_vector_product(mean_kl, params, cfg.cg_damping)  # built at theta_old
        full_step, expected = trust_region_step(g, fvp, cfg.max_kl, cfg.cg_iters)

        def evaluate(x: Tensor) -> tuple[float, float]:
            set_flat_params_(params, x)
            with torch.no_grad():
                return float(surrogate()), float(mean_kl())

        x0 = flat_params(params)
        before, _ = evaluate(x0)
        accepted, x, backtracks = backtracking_line_search(
            evaluate, x0, full_step, float(expected), cfg.max_kl,
            max_backtracks=cfg.line_search_max_backtracks, shrink=cfg.line_search_shrink,
        )
        set_flat_params_(params, x)  # the search leaves the last candidate in place
        after, kl = evaluate(x)
        return {
            "surrogate_gain": torch.tensor(after - before),
            "kl": torch.tensor(kl),
            "backtracks": torch.tensor(float(backtracks)),
            "step_accepted": torch.tensor(float(accepted)),
        }

    def value_step(self, batch: RolloutBatch) -> Tensor:
        """``vf_epochs`` passes of minibatch regression of V(s) on the returns."""
        n, losses = batch.obs.shape[0], []
        for _ in range(self.cfg.vf_epochs):
            perm = torch.randperm(n, generator=self.generator, device=self.device)
            for idx in perm.split(self.cfg.vf_batch_size):
                loss = F.mse_loss(self.value(batch.obs[idx]), batch.returns[idx])
                self.vf_optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.vf_optimizer.step()
                losses.append(loss.detach())
        return torch.stack(losses).mean()

    def update(self, batch: RolloutBatch) -> dict[str, Tensor]:
        adv = self.advantages(batch)
        metrics = self.policy_step(batch, adv.detach())
        metrics["critic"] = self.value_step(batch)
        return metrics
