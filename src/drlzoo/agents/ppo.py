"""PPO: Schulman, Wolski, Dhariwal, Radford & Klimov 2017, "Proximal Policy Optimization
Algorithms" (arXiv:1707.06347): the clipped surrogate (Sec. 3, eq. 7) in the actor-critic
form of Sec. 5 (eq. 9), trained as in Algorithm 1, with the details of OpenAI baselines'
PPO2 and SB3's PPO that the paper leaves open.

Algorithm 1 (PPO, Actor-Critic Style)::

    for iteration = 1, 2, ...
        for actor = 1..N: run pi_old for T timesteps; compute advantages A_1..A_T
        optimise the surrogate L wrt theta, with K epochs and minibatch size M <= N T
        theta_old <- theta

The on-policy loop does the first line (``num_envs`` = N actors, ``n_steps`` = T, GAE(lambda)
advantages, ``buffers/rollout.py``); ``PPO.update`` does the rest: ``n_epochs`` = K passes
over the rollout in shuffled minibatches of ``batch_size`` = M, one Adam step each (eps
1e-5, as baselines and SB3) on the loss (the negative of eq. 9, minimised)

    r_t(theta) = pi_theta(a_t|s_t) / pi_old(a_t|s_t) = exp(log pi_theta - log pi_old)
    L^CLIP     = mean_t min(r_t A_t, clip(r_t, 1 - eps, 1 + eps) A_t)      eq. 7, eps = clip_range
    L^VF       = mean_t (V(s_t) - R_t)^2                                 R_t: the lambda-return
    loss       = -L^CLIP + vf_coef L^VF - ent_coef mean_t H[pi_theta(.|s_t)]

with the gradient clipped to a global norm ``max_grad_norm`` over policy and value together.

Options, all as in SB3's PPO:

- ``normalize_advantage`` (default on): A_t standardised within each minibatch (not over the
  rollout), skipped for a minibatch of one sample (it has no standard deviation).
- ``clip_range_vf = c`` (null: off): the value *prediction* is clipped around the value the
  rollout stored, ``V_clip = V_old + clip(V - V_old, -c, c)``, and L^VF = mean (V_clip - R)^2.
  That is SB3's form. OpenAI baselines' PPO2 takes instead the larger of the clipped and the
  unclipped squared errors, ``max((V - R)^2, (V_clip - R)^2)``; this file implements SB3's.
- ``target_kl`` (null: off): before each minibatch's step, the approximate KL of the rollout
  policy to the current one on that minibatch, ``mean((r - 1) - log r)`` (an unbiased,
  non-negative estimator of KL(pi_old || pi_theta), SB3's), is compared with
  ``1.5 * target_kl``; above it, that step is skipped and the remaining epochs are dropped.
- ``lr_schedule`` / ``clip_range_schedule``: ``constant``, or ``linear`` (SB3 rl-zoo's
  ``lin_<x>``: ``x * (1 - progress)``, down to 0 at ``total_steps``), functions of the
  fraction of ``total_steps`` done that the loop passes to ``set_progress`` before each
  update (the restored step counter's, so a resumed run repeats them exactly).

Networks: ``onpolicy_common.policy_and_value``, i.e. SB3's MlpPolicy (separate 64-64 tanh
policy and value nets, orthogonal init, state-independent log-std) on vectors, the Nature CNN
shared by policy and value on frames (SB3's CnnPolicy, the paper's Atari setting).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.agents.common import adam
from drlzoo.agents.onpolicy_common import OnPolicyConfig, RolloutActor
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.config import require_nonnegative, require_positive
from drlzoo.errors import ConfigError
from drlzoo.nets.policies import unique_parameters

log = logging.getLogger("drlzoo")

SCHEDULES = ("constant", "linear")
ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU}
ADAM_EPS = 1e-5  # baselines' PPO2 and SB3 (PyTorch's default 1e-8)


@dataclass
class PPOConfig(OnPolicyConfig):
    lr: float = MISSING  # Adam step size
    lr_schedule: str = "constant"  # constant | linear (to 0 at total_steps)
    batch_size: int = MISSING  # minibatch size M
    n_epochs: int = MISSING  # K passes over each rollout
    clip_range: float = MISSING  # epsilon of eq. 7
    clip_range_schedule: str = "constant"  # constant | linear (to 0 at total_steps)
    clip_range_vf: float | None = None  # value-prediction clip around V_old; None: off
    ent_coef: float = MISSING  # c_2 of eq. 9
    vf_coef: float = MISSING  # c_1 of eq. 9
    max_grad_norm: float = MISSING  # global gradient-norm clip
    target_kl: float | None = None  # stop the epochs at approx KL > 1.5 target_kl; None: off
    normalize_advantage: bool = True  # per minibatch (SB3); overrides OnPolicyConfig's False
    # SB3's policy_kwargs activation_fn, which rl-zoo's MuJoCo entries set (log_std_init is
    # every on-policy algorithm's key, OnPolicyConfig); the default is SB3's MlpPolicy.
    # Vector observations only: on frames the CNN is ReLU.
    activation: str = "tanh"  # tanh | relu, of the hidden layers of both MLPs

    def check(self) -> None:
        super().check()
        require_positive("algo", lr=self.lr, batch_size=self.batch_size,
                         n_epochs=self.n_epochs, clip_range=self.clip_range,
                         max_grad_norm=self.max_grad_norm)
        require_nonnegative("algo", ent_coef=self.ent_coef, vf_coef=self.vf_coef)
        if not self.clip_range < 1.0:  # 1 - eps <= 0: the lower clip could never act
            raise ConfigError(f"algo.clip_range must be in (0, 1), got {self.clip_range}")
        if self.clip_range_vf is not None:
            require_positive("algo", clip_range_vf=self.clip_range_vf)
        if self.target_kl is not None:
            require_positive("algo", target_kl=self.target_kl)
        for key in ("lr_schedule", "clip_range_schedule"):
            if getattr(self, key) not in SCHEDULES:
                raise ConfigError(f"algo.{key} must be one of {', '.join(SCHEDULES)}, "
                                  f"got {getattr(self, key)!r}")
        if self.activation not in ACTIVATIONS:
            raise ConfigError(f"algo.activation must be one of {', '.join(ACTIVATIONS)}, "
                              f"got {self.activation!r}")
        self.check_batch_size()

    def check_batch_size(self) -> None:
        """SB3's handling of a minibatch size that does not fit the rollout: refuse only what
        cannot be normalised (a minibatch or a rollout of one sample, SB3's assertions), and
        warn when ``batch_size`` does not divide ``n_steps * num_envs``: each epoch then ends
        with a smaller minibatch (a ``batch_size`` above the rollout gives one minibatch of
        the whole rollout, as rl-zoo's InvertedPendulum entry, 64 over 32 steps, relies on)."""
        rollout = self.n_steps * self.num_envs
        if self.normalize_advantage and self.batch_size < 2:
            raise ConfigError(
                f"algo.batch_size must be >= 2 with algo.normalize_advantage=true (a minibatch "
                f"of one advantage has no standard deviation), got {self.batch_size}")
        if self.normalize_advantage and rollout < 2:
            raise ConfigError(
                f"algo.n_steps * algo.num_envs must be >= 2 with algo.normalize_advantage="
                f"true, got {self.n_steps} * {self.num_envs} = {rollout}")
        if rollout % self.batch_size:
            full, rest = divmod(rollout, self.batch_size)
            log.warning(
                "algo.batch_size=%d does not divide the rollout (algo.n_steps * algo.num_envs "
                "= %d * %d = %d): each epoch takes %d minibatch(es) of %d and one of %d",
                self.batch_size, self.n_steps, self.num_envs, rollout, full, self.batch_size,
                rest)


# -- the losses (module docstring) -------------------------------------------------------------
def scheduled(value: float, schedule: str, progress: float) -> float:
    """``value`` after ``progress`` (in [0, 1]) of training: constant, or linear to 0."""
    return value * (1.0 - progress) if schedule == "linear" else value


def clipped_surrogate_loss(log_prob: Tensor, old_log_prob: Tensor, advantages: Tensor,
                           clip_range: float) -> tuple[Tensor, Tensor]:
    """``(-L^CLIP, log r)`` (eq. 7). The minimum makes L^CLIP a pessimistic bound: a ratio
    outside ``[1 - eps, 1 + eps]`` in the direction that the advantage rewards earns nothing
    more (zero gradient), while one in the direction it penalises is never clipped away."""
    log_ratio = log_prob - old_log_prob
    ratio = log_ratio.exp()
    unclipped = ratio * advantages
    clipped = ratio.clamp(1.0 - clip_range, 1.0 + clip_range) * advantages
    return -torch.min(unclipped, clipped).mean(), log_ratio


def value_loss(value: Tensor, old_value: Tensor, returns: Tensor, clip_range_vf: float | None
               ) -> Tensor:
    """``L^VF = mean (V - R)^2``, or with ``clip_range_vf = c`` SB3's clipped prediction
    ``mean (V_old + clip(V - V_old, -c, c) - R)^2`` (module docstring)."""
    if clip_range_vf is not None:
        value = old_value + (value - old_value).clamp(-clip_range_vf, clip_range_vf)
    return (value - returns).pow(2).mean()


def approx_kl(log_ratio: Tensor) -> Tensor:
    """``mean((r - 1) - log r)``: an unbiased estimate of KL(pi_old || pi_theta) from samples
    of pi_old, >= 0 for every sample (Schulman, "Approximating KL divergence", 2020; SB3)."""
    return (log_ratio.exp() - 1.0 - log_ratio).mean()


def clip_fraction(log_ratio: Tensor, clip_range: float) -> Tensor:
    """Share of samples whose ratio lies outside ``[1 - eps, 1 + eps]``."""
    return ((log_ratio.exp() - 1.0).abs() > clip_range).float().mean()


def explained_variance(values: Tensor, returns: Tensor) -> Tensor:
    """``1 - Var[R - V] / Var[R]``: 1 for a perfect critic, 0 for a constant one. 0 where the
    returns have no variance (undefined there, and a NaN would stop the run)."""
    var_returns = returns.var(unbiased=False)
    ev = 1.0 - (returns - values).var(unbiased=False) / var_returns
    return torch.where(var_returns > 0, ev, torch.zeros_like(ev))


def normalized(advantages: Tensor) -> Tensor:
    """Standardised within the minibatch; a single sample is left as is (no std)."""
    if advantages.numel() < 2:
        return advantages
    return (advantages - advantages.mean()) / (advantages.std() + 1e-8)


def minibatch(batch: RolloutBatch, idx: Tensor) -> RolloutBatch:
    return RolloutBatch(obs=batch.obs[idx], actions=batch.actions[idx],
                        old_log_probs=batch.old_log_probs[idx],
                        advantages=batch.advantages[idx], returns=batch.returns[idx],
                        values=batch.values[idx])


class PPO(RolloutActor):
    PARTS = ("policy", "value", "optimizer")

    def hidden_activation(self) -> type[nn.Module]:
        return ACTIVATIONS[self.cfg.activation]  # rl-zoo's activation_fn
    SHARE_TORSO = True  # frames: one Nature CNN for policy and value (SB3's CnnPolicy)

    def __init__(
        self, cfg: PPOConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        super().__init__(cfg, obs_space, action_space, device, seed)  # sets cfg first
        self.cfg: PPOConfig = cfg
        # One optimizer for the one loss of eq. 9 (a torso shared on frames listed once).
        self.params = unique_parameters(self.policy, self.value)
        self.optimizer = adam(self.params, cfg.lr, eps=ADAM_EPS)
        self.progress = 0.0

    def set_progress(self, fraction: float) -> None:
        """The share of ``total_steps`` done (after the rollout just collected, as SB3):
        sets the scheduled learning rate; ``update`` reads the scheduled clip range."""
        # A last rollout may overshoot total_steps: the schedules stop at 0, not below.
        self.progress = min(max(fraction, 0.0), 1.0)
        lr = scheduled(self.cfg.lr, self.cfg.lr_schedule, self.progress)
        for group in self.optimizer.param_groups:
            group["lr"] = lr

    def minibatch_loss(self, mb: RolloutBatch, clip_range: float
                       ) -> tuple[Tensor, dict[str, Tensor]]:
        """The loss of the module docstring on one minibatch, and its detached terms."""
        cfg = self.cfg
        log_prob, entropy = self.policy.log_prob_entropy(mb.obs, mb.actions)
        adv = normalized(mb.advantages) if cfg.normalize_advantage else mb.advantages
        policy_loss, log_ratio = clipped_surrogate_loss(log_prob, mb.old_log_probs, adv,
                                                        clip_range)
        v_loss = value_loss(self.value(mb.obs), mb.values, mb.returns, cfg.clip_range_vf)
        mean_entropy = entropy.mean()
        loss = policy_loss + cfg.vf_coef * v_loss - cfg.ent_coef * mean_entropy
        with torch.no_grad():
            terms = {"actor": policy_loss.detach(), "critic": v_loss.detach(),
                     "entropy": mean_entropy.detach(), "approx_kl": approx_kl(log_ratio),
                     "clip_fraction": clip_fraction(log_ratio, clip_range)}
        return loss, terms

    def update(self, batch: RolloutBatch) -> dict[str, Tensor]:
        """Algorithm 1's optimisation: K epochs of shuffled minibatches, one clipped Adam
        step each, stopped early by ``target_kl``. theta_old <- theta needs no copy: the
        next rollout stores the log-probabilities of the policy that collects it."""
        cfg, n = self.cfg, len(batch)
        clip_range = scheduled(cfg.clip_range, cfg.clip_range_schedule, self.progress)
        kl_limit = None if cfg.target_kl is None else 1.5 * cfg.target_kl
        terms: list[dict[str, Tensor]] = []
        grad_norms: list[Tensor] = []
        last_epoch_kl: list[Tensor] = []
        stop = False
        for _ in range(cfg.n_epochs):
            last_epoch_kl = []
            perm = torch.randperm(n, generator=self.generator, device=self.generator.device)
            for idx in perm.to(self.device).split(cfg.batch_size):
                loss, mb_terms = self.minibatch_loss(minibatch(batch, idx), clip_range)
                terms.append(mb_terms)
                last_epoch_kl.append(mb_terms["approx_kl"])
                # The only host sync per minibatch, and only with target_kl set.
                if kl_limit is not None and float(mb_terms["approx_kl"]) > kl_limit:
                    stop = True  # this minibatch's step is not taken, as in SB3
                    break
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                # One norm over policy and value together; the norm before clipping is kept.
                grad_norms.append(self.optimizer.clip_grad_norm_(cfg.max_grad_norm))
                self.optimizer.step()
            if stop:
                break
        per_epoch = -(-n // cfg.batch_size)  # minibatches per epoch (the last one smaller)

        def mean(key: str) -> Tensor:
            return torch.stack([t[key] for t in terms]).mean()

        def scalar(x: float) -> Tensor:  # on the metrics' device: the loop stacks them all
            return torch.tensor(x, dtype=torch.float32, device=self.device)

        return {
            "actor": mean("actor"),  # -L^CLIP
            "critic": mean("critic"),  # L^VF
            "entropy": mean("entropy"),
            "grad_norm": torch.stack(grad_norms).mean() if grad_norms else scalar(0.0),
            # Diagnostics, not loss terms: TensorBoard's train/ section (loops/common.py).
            "train/approx_kl": torch.stack(last_epoch_kl).mean(),  # SB3: the last epoch's
            "train/clip_fraction": mean("clip_fraction"),
            "train/explained_variance": explained_variance(batch.values, batch.returns),
            "train/epochs": scalar(len(grad_norms) / per_epoch),  # < n_epochs: stopped early
            "train/clip_range": scalar(clip_range),
            "train/lr": scalar(self.optimizer.param_groups[0]["lr"]),
        }
