"""PPO's update against Schulman, Wolski, Dhariwal, Radford & Klimov (2017), "Proximal Policy
Optimization Algorithms" (arXiv:1707.06347), eq. 7 and eq. 9 trained as in Algorithm 1:

    r_t = pi(a_t|s_t) / pi_old(a_t|s_t),  L^CLIP = mean min(r_t A_t, clip(r_t, 1-eps, 1+eps) A_t)
    loss = -L^CLIP + vf_coef mean (V - R)^2 - ent_coef mean H,  K epochs of minibatch Adam steps

with SB3's options: the clipped value prediction ``V_old + clip(V - V_old, -c, c)``, the
early stop at ``mean((r - 1) - log r) > 1.5 target_kl`` before a minibatch's step, advantages
standardised per minibatch, and linear schedules of the learning rate and of eps.

The ratios are constructed: ``old_log_probs = log pi(a|s) - log r`` with ``r`` chosen inside
and outside ``[1 - eps, 1 + eps]`` for positive and negative advantages, so the clipped
objective and its gradient are known by hand. The reference update is written from the
definitions with ``torch.distributions`` and ``torch.optim.Adam`` on copies of the networks.
"""

from __future__ import annotations

import copy
import logging
import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import Tensor, nn
from torch.distributions import Categorical, Normal

import drlzoo.agents.ppo as ppo_module
from drlzoo.agents.ppo import (
    PPO,
    PPOConfig,
    approx_kl,
    clip_fraction,
    clipped_surrogate_loss,
    explained_variance,
    scheduled,
    value_loss,
)
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.errors import ConfigError
from drlzoo.loops.on_policy import OnPolicyLoop
from drlzoo.nets.policies import CategoricalPolicy, ValueHead
from drlzoo.runs.lifecycle import build
from drlzoo.runs.logger import RunLogger
from tests.conftest import train_config

OBS_DIM, N_ACTIONS, ACT_DIM, B = 3, 3, 2, 8
EPS, VF_COEF, ENT_COEF = 0.2, 0.5, 0.05
DT = torch.float64

# Ratios inside and outside [0.8, 1.2], each sign of advantage, and min(r A, clip(r) A) by hand.
RATIOS = [0.5, 0.5, 0.9, 1.0, 1.1, 1.5, 1.5, 1.25]
ADVANTAGES = [2.0, -2.0, 1.0, 0.5, -1.0, 2.0, -2.0, 1.0]
# r=0.5,A=2: min(1.0, 1.6) = 1.0 (unclipped)   r=0.5,A=-2: min(-1.0, -1.6) = -1.6 (clipped)
# r=0.9,A=1: 0.9   r=1.0,A=0.5: 0.5   r=1.1,A=-1: -1.1   (inside: no clipping)
# r=1.5,A=2: min(3.0, 2.4) = 2.4 (clipped)     r=1.5,A=-2: min(-3.0, -2.4) = -3.0 (unclipped)
# r=1.25,A=1: min(1.25, 1.2) = 1.2 (clipped)
SURROGATE = [1.0, -1.6, 0.9, 0.5, -1.1, 2.4, -3.0, 1.2]  # sum 0.3, mean 0.0375
# d(-L^CLIP)/d log pi_i = -r_i A_i / B where the unclipped term is the minimum, 0 where clipped.
GRAD = [-1.0 / B, 0.0, -0.9 / B, -0.5 / B, 1.1 / B, 0.0, 3.0 / B, 0.0]
CLIPPED = 5 / 8  # |r - 1| > 0.2: samples 0, 1, 5, 6, 7


def make_agent(discrete: bool = True, **overrides: Any) -> PPO:
    values: dict[str, Any] = dict(
        name="ppo", num_envs=2, n_steps=B // 2, gamma=0.9, gae_lambda=0.95, hidden_sizes=[8],
        ortho_init=False, lr=0.01, batch_size=B, n_epochs=1, clip_range=EPS,
        ent_coef=ENT_COEF, vf_coef=VF_COEF, max_grad_norm=1e9, normalize_advantage=False,
    )
    values.update(overrides)
    torch.manual_seed(0)
    obs_space = gym.spaces.Box(-1.0, 1.0, (OBS_DIM,), np.float32)
    act_space: gym.Space = (gym.spaces.Discrete(N_ACTIONS) if discrete
                            else gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32))
    agent = PPO(PPOConfig(**values), obs_space, act_space, torch.device("cpu"), seed=7)
    if not discrete:
        with torch.no_grad():  # a non-trivial, per-dimension standard deviation
            agent.policy.log_std.copy_(torch.tensor([-0.4, 0.3]))
    return agent


def hand_log_prob_entropy(policy: nn.Module, obs: Tensor, actions: Tensor
                          ) -> tuple[Tensor, Tensor]:
    """``log pi(a|s)`` and ``H[pi(.|s)]`` from ``torch.distributions`` on the net's output."""
    if hasattr(policy, "log_std"):
        mean = policy.mean(obs)
        dist = Normal(mean, policy.log_std.exp().expand_as(mean))
        return dist.log_prob(actions).sum(-1), dist.entropy().sum(-1)
    dist = Categorical(logits=policy.logits(obs))
    return dist.log_prob(actions), dist.entropy()


def hand_batch(agent: PPO, ratios: list[float] = RATIOS, discrete: bool = True,
               value_offsets: Tensor | None = None) -> RolloutBatch:
    """A rollout whose first-step ratios are ``ratios``: old log-probs = log pi - log r.
    ``value_offsets``: the stored V_old is the current V(s) minus them."""
    g = torch.Generator().manual_seed(1)
    obs = torch.randn(B, OBS_DIM, generator=g)
    actions = (torch.randint(N_ACTIONS, (B,), generator=g) if discrete
               else torch.randn(B, ACT_DIM, generator=g))
    with torch.no_grad():
        logp, _ = hand_log_prob_entropy(agent.policy, obs, actions)
        v = agent.value(obs)
    offsets = torch.zeros(B) if value_offsets is None else value_offsets
    return RolloutBatch(
        obs=obs, actions=actions,
        old_log_probs=logp - torch.log(torch.tensor(ratios)),
        advantages=torch.tensor(ADVANTAGES),
        returns=torch.tensor([1.0, 0.5, -1.0, 2.0, 0.0, 1.5, -0.5, 0.3]),
        values=v - offsets,
    )


# -- the loss functions, by hand -------------------------------------------------------------
def test_clipped_surrogate_inside_and_outside_the_clip_range_both_signs() -> None:
    log_prob = torch.log(torch.tensor(RATIOS, dtype=DT)).requires_grad_()
    old = torch.zeros(B, dtype=DT)
    loss, log_ratio = clipped_surrogate_loss(log_prob, old, torch.tensor(ADVANTAGES, dtype=DT),
                                             EPS)
    assert float(loss.detach()) == pytest.approx(-0.0375, abs=1e-12)
    assert float(loss.detach()) == pytest.approx(-sum(SURROGATE) / B, abs=1e-12)
    (grad,) = torch.autograd.grad(loss, log_prob)
    torch.testing.assert_close(grad, torch.tensor(GRAD, dtype=DT))
    # The clip is what makes it PPO: without it the gradient is -r A / B everywhere.
    assert not torch.allclose(grad, -torch.tensor(RATIOS, dtype=DT)
                              * torch.tensor(ADVANTAGES, dtype=DT) / B)
    log_ratio = log_ratio.detach()
    assert float(clip_fraction(log_ratio, EPS)) == CLIPPED
    kl = sum(r - 1 - math.log(r) for r in RATIOS) / B
    assert float(approx_kl(log_ratio)) == pytest.approx(kl, rel=1e-12)
    assert kl > 0


def test_value_loss_clips_the_prediction_as_sb3() -> None:
    """``(V_old + clip(V - V_old, -c, c) - R)^2``, c = 0.2, by hand; not baselines' max form."""
    old = torch.tensor([1.0, 1.0, 1.0, 1.0], dtype=DT)
    v = torch.tensor([1.5, 0.6, 1.1, 2.0], dtype=DT, requires_grad=True)
    r = torch.tensor([2.0, 0.0, 1.0, 1.1], dtype=DT)
    # clipped predictions: 1.2, 0.8, 1.1 (inside), 1.2; squared errors 0.64, 0.64, 0.01, 0.01
    clipped = value_loss(v, old, r, 0.2)
    assert float(clipped.detach()) == pytest.approx((0.64 + 0.64 + 0.01 + 0.01) / 4, abs=1e-12)
    (grad,) = torch.autograd.grad(clipped, v)
    # Only the unclipped prediction (the third) gets a gradient: 2 (1.1 - 1.0) / 4.
    torch.testing.assert_close(grad, torch.tensor([0.0, 0.0, 0.05, 0.0], dtype=DT))
    # Baselines' PPO2 would take max((V - R)^2, (V_clip - R)^2): 0.81 for the last sample.
    assert float(clipped.detach()) != pytest.approx((0.64 + 0.64 + 0.01 + 0.81) / 4)
    plain = value_loss(v, old, r, None)
    assert float(plain.detach()) == pytest.approx((0.25 + 0.36 + 0.01 + 0.81) / 4, abs=1e-12)


def test_explained_variance() -> None:
    returns = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert float(explained_variance(returns, returns)) == 1.0
    assert float(explained_variance(torch.full((4,), 2.5), returns)) == pytest.approx(0.0)
    # var(R - V) = var([1, 1, 0, 0]) = 0.25, var(R) = 1.25: 1 - 0.2
    assert float(explained_variance(torch.tensor([0.0, 1.0, 3.0, 4.0]), returns)) == \
        pytest.approx(0.8)
    assert float(explained_variance(returns, torch.ones(4))) == 0.0  # undefined: 0, not NaN


def test_schedules_are_functions_of_progress() -> None:
    for p in (0.0, 0.25, 0.5, 1.0):
        assert scheduled(0.2, "constant", p) == 0.2
        assert scheduled(0.2, "linear", p) == pytest.approx(0.2 * (1 - p))
    agent = make_agent(lr=0.01, lr_schedule="linear", clip_range_schedule="linear")
    batch = hand_batch(agent)
    agent.set_progress(0.25)
    assert agent.optimizer.param_groups[0]["lr"] == pytest.approx(0.0075)
    metrics = agent.update(batch)
    assert float(metrics["train/clip_range"]) == pytest.approx(0.15)
    assert float(metrics["train/lr"]) == pytest.approx(0.0075)
    # A last rollout past total_steps: the schedules stop at 0, never below.
    agent.set_progress(1.3)
    assert agent.optimizer.param_groups[0]["lr"] == 0.0
    assert float(agent.update(batch)["train/clip_range"]) == 0.0
    constant = make_agent(lr=0.01)
    constant.set_progress(0.6)
    assert constant.optimizer.param_groups[0]["lr"] == 0.01
    assert float(constant.update(batch)["train/clip_range"]) == pytest.approx(EPS)


def test_the_loop_sets_the_progress_after_each_rollout(tmp_path) -> None:
    """Before every update, the fraction of total_steps done *after* that rollout (SB3's
    progress_remaining = 1 - that), from the step counter a checkpoint restores."""
    tc = train_config("algo=ppo", "env=CartPole", "algo.num_envs=2", "algo.n_steps=16",
                      "algo.batch_size=16", "algo.n_epochs=1", "algo.hidden_sizes=[8]",
                      "total_steps=128", "eval.every=0", "eval.episodes=1",
                      "log.progress=false", "algo.lr_schedule=linear")
    envs, eval_env, agent, rollout = build(tc, torch.device("cpu"))
    seen: list[tuple[float, float]] = []
    real_update = agent.update

    def update(batch: RolloutBatch) -> dict[str, Tensor]:
        seen.append((agent.progress, agent.optimizer.param_groups[0]["lr"]))
        return real_update(batch)

    agent.update = update  # type: ignore[method-assign]
    logger = RunLogger(tmp_path, tc.total_steps, progress=False)
    OnPolicyLoop(tc, agent, envs, eval_env, rollout, logger, torch.device("cpu")).run()
    logger.close()
    assert [p for p, _ in seen] == [0.25, 0.5, 0.75, 1.0]
    assert [lr for _, lr in seen] == pytest.approx([tc.algo.lr * f for f in (0.75, 0.5, 0.25, 0)])


# -- the agent's update against a reference written from the definitions ------------------------
def reference_update(agent: PPO, batch: RolloutBatch, epochs_of_indices: list[list[Tensor]],
                     clip_vf: float | None = None, normalize: bool = False
                     ) -> tuple[nn.Module, nn.Module, list[Tensor]]:
    """Algorithm 1's inner loop on copies: per minibatch the loss of eq. 9 from
    ``torch.distributions``, clip_grad_norm_, one torch.optim.Adam step (eps 1e-5)."""
    cfg = agent.cfg
    policy, value = copy.deepcopy(agent.policy), copy.deepcopy(agent.value)
    params = [*policy.parameters(), *value.parameters()]
    adam = torch.optim.Adam(params, lr=cfg.lr, eps=1e-5)
    losses = []
    for minibatches in epochs_of_indices:
        for idx in minibatches:
            obs, act = batch.obs[idx], batch.actions[idx]
            logp, ent = hand_log_prob_entropy(policy, obs, act)
            adv = batch.advantages[idx]
            if normalize:
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            r = torch.exp(logp - batch.old_log_probs[idx])
            surrogate = torch.min(r * adv, torch.clamp(r, 1 - EPS, 1 + EPS) * adv).mean()
            v, v_old = value(obs), batch.values[idx]
            if clip_vf is not None:
                v = v_old + torch.clamp(v - v_old, -clip_vf, clip_vf)
            vf = ((v - batch.returns[idx]) ** 2).mean()
            loss = -surrogate + VF_COEF * vf - ENT_COEF * ent.mean()
            adam.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
            adam.step()
            losses.append(loss.detach())
    return policy, value, losses


def assert_same_weights(agent: PPO, policy: nn.Module, value: nn.Module) -> None:
    for a, b in zip([*agent.policy.parameters(), *agent.value.parameters()],
                    [*policy.parameters(), *value.parameters()], strict=True):
        torch.testing.assert_close(a.detach(), b.detach(), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("discrete", [True, False], ids=["categorical", "gaussian"])
def test_first_step_loss_terms_with_constructed_ratios(discrete: bool) -> None:
    agent = make_agent(discrete)
    batch = hand_batch(agent, discrete=discrete)
    with torch.no_grad():
        _, ent = hand_log_prob_entropy(agent.policy, batch.obs, batch.actions)
        v = agent.value(batch.obs)
    before = [p.detach().clone() for p in agent.policy.parameters()]

    metrics = agent.update(batch)  # one epoch, one minibatch: the ratios are RATIOS

    assert float(metrics["actor"]) == pytest.approx(-0.0375, abs=1e-6)
    assert float(metrics["critic"]) == pytest.approx(float(((v - batch.returns) ** 2).mean()),
                                                     rel=1e-6)
    assert float(metrics["entropy"]) == pytest.approx(float(ent.mean()), rel=1e-6)
    assert float(metrics["train/clip_fraction"]) == CLIPPED
    kl = sum(r - 1 - math.log(r) for r in RATIOS) / B
    assert float(metrics["train/approx_kl"]) == pytest.approx(kl, rel=1e-5)
    assert float(metrics["train/epochs"]) == 1.0
    assert float(metrics["train/explained_variance"]) == pytest.approx(
        float(1 - (batch.returns - batch.values).var(unbiased=False)
              / batch.returns.var(unbiased=False)), rel=1e-6)
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.policy.parameters(),
                                                     strict=True))


@pytest.mark.parametrize("discrete", [True, False], ids=["categorical", "gaussian"])
@pytest.mark.parametrize("clip_vf", [None, 0.1], ids=["vf_unclipped", "vf_clipped"])
@pytest.mark.parametrize("max_grad_norm", [1e9, 0.05], ids=["unclipped", "clipped"])
def test_update_is_k_epochs_of_shuffled_minibatch_adam_steps(
    discrete: bool, clip_vf: float | None, max_grad_norm: float,
) -> None:
    """3 epochs of minibatches of 3 (3 + 3 + 2: the last one smaller), advantages normalised
    per minibatch, in the order the agent's generator draws: the same weights as the
    reference. pi_old stays the rollout's through all epochs (the ratios move away from
    RATIOS after the first step)."""
    agent = make_agent(discrete, n_epochs=3, batch_size=3, normalize_advantage=True,
                       clip_range_vf=clip_vf, max_grad_norm=max_grad_norm)
    offsets = torch.tensor([0.5, -0.4, 0.05, 1.0, -0.02, 0.3, -0.2, 0.0])
    batch = hand_batch(agent, discrete=discrete, value_offsets=offsets)
    g = torch.Generator()
    g.set_state(agent.generator.get_state())
    epochs = [list(torch.randperm(B, generator=g).split(3)) for _ in range(3)]
    assert [len(i) for i in epochs[0]] == [3, 3, 2]
    policy, value, _ = reference_update(agent, batch, epochs, clip_vf=clip_vf, normalize=True)

    metrics = agent.update(batch)

    assert_same_weights(agent, policy, value)
    assert float(metrics["train/epochs"]) == 3.0
    # The test can fail: batch-wide normalisation (A2C's) gives other weights.
    whole = [[torch.arange(B)]] * 3
    p2, _, _ = reference_update(make_agent(discrete, n_epochs=3, batch_size=B,
                                            clip_range_vf=clip_vf), batch, whole,
                                 clip_vf=clip_vf, normalize=True)
    assert not all(torch.allclose(a, b, atol=1e-6) for a, b in
                   zip(agent.policy.parameters(), p2.parameters(), strict=True))


# -- target_kl --------------------------------------------------------------------------------
def test_target_kl_threshold_is_checked_before_the_step() -> None:
    """KL on the first minibatch is known (the constructed ratios): just above 1.5 target_kl,
    no step is taken; just below, the step is."""
    kl = sum(r - 1 - math.log(r) for r in RATIOS) / B
    stopped = make_agent(target_kl=0.99 * kl / 1.5, n_epochs=4)
    batch = hand_batch(stopped)
    before = [p.detach().clone() for p in stopped.params]
    m = stopped.update(batch)
    assert all(torch.equal(a, b) for a, b in zip(before, stopped.params, strict=True))
    assert float(m["train/epochs"]) == 0.0 and float(m["grad_norm"]) == 0.0
    assert float(m["train/approx_kl"]) == pytest.approx(kl, rel=1e-5)

    taken = make_agent(target_kl=1.01 * kl / 1.5, n_epochs=1)
    before = [p.detach().clone() for p in taken.params]
    m = taken.update(hand_batch(taken))
    assert float(m["train/epochs"]) == 1.0
    assert any(not torch.equal(a, b) for a, b in zip(before, taken.params, strict=True))


def test_target_kl_stops_the_remaining_epochs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Scripted KLs: the 6th minibatch measures 1.6 target_kl: its step and everything after
    it (the rest of epoch 2 and epochs 3-4) are skipped; 5 steps = 1.25 epochs of 4."""
    target = 0.01
    kls = iter([0.0, 0.5, 1.0, 1.4, 1.49, 1.6, 0.0, 0.0])
    monkeypatch.setattr(ppo_module, "approx_kl",
                        lambda log_ratio: torch.tensor(next(kls) * target))
    agent = make_agent(target_kl=target, n_epochs=4, batch_size=2)
    steps = 0
    real_step = agent.optimizer.step

    def counting_step(*args: Any, **kwargs: Any) -> Any:
        nonlocal steps
        steps += 1
        return real_step(*args, **kwargs)

    agent.optimizer.step = counting_step  # type: ignore[method-assign]
    m = agent.update(hand_batch(agent))
    assert steps == 5
    assert float(m["train/epochs"]) == 5 / 4
    # SB3's train/approx_kl: the mean over the last epoch's minibatches (1.49 and 1.6 target).
    assert float(m["train/approx_kl"]) == pytest.approx((1.49 + 1.6) / 2 * target)
    assert next(kls) == 0.0  # nothing was measured after the stop


# -- batch_size handling (SB3's) and the config checks ------------------------------------------
@pytest.mark.parametrize("batch_size,sizes", [(3, [3, 3, 2]), (64, [8]), (8, [8])])
def test_minibatches_cover_the_rollout_once_per_epoch(batch_size: int, sizes: list[int]) -> None:
    agent = make_agent(batch_size=batch_size, n_epochs=2, normalize_advantage=True)
    batch = hand_batch(agent)
    seen: list[Tensor] = []
    real = agent.minibatch_loss

    def recording(mb: RolloutBatch, clip_range: float) -> Any:
        seen.append(mb.obs)
        return real(mb, clip_range)

    agent.minibatch_loss = recording  # type: ignore[method-assign]
    agent.update(batch)
    assert [len(o) for o in seen] == sizes * 2
    for epoch in (seen[: len(sizes)], seen[len(sizes):]):
        rows = torch.cat(epoch)
        assert sorted(map(tuple, rows.tolist())) == sorted(map(tuple, batch.obs.tolist()))


def test_batch_size_not_dividing_the_rollout_warns_naming_both(caplog) -> None:
    with caplog.at_level(logging.WARNING, logger="drlzoo"):
        PPOConfig(**config_values(batch_size=3)).check()  # rollout 4 x 2 = 8
    assert "algo.batch_size=3" in caplog.text and "= 8" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="drlzoo"):
        PPOConfig(**config_values(batch_size=4)).check()
    assert caplog.text == ""


def config_values(**overrides: Any) -> dict[str, Any]:
    values: dict[str, Any] = dict(
        name="ppo", num_envs=2, n_steps=4, gamma=0.99, gae_lambda=0.95, lr=3e-4,
        batch_size=4, n_epochs=10, clip_range=0.2, ent_coef=0.0, vf_coef=0.5,
        max_grad_norm=0.5,
    )
    values.update(overrides)
    return values


@pytest.mark.parametrize("overrides,key", [
    ({"batch_size": 1}, "algo.batch_size"),
    ({"batch_size": 0, "normalize_advantage": False}, "algo.batch_size"),
    ({"n_steps": 1, "num_envs": 1, "batch_size": 2}, "algo.n_steps * algo.num_envs"),
    ({"n_epochs": 0}, "algo.n_epochs"),
    ({"clip_range": 0.0}, "algo.clip_range"),
    ({"clip_range": 1.0}, "algo.clip_range"),
    ({"clip_range_vf": 0.0}, "algo.clip_range_vf"),
    ({"target_kl": 0.0}, "algo.target_kl"),
    ({"target_kl": -0.01}, "algo.target_kl"),
    ({"lr": 0.0}, "algo.lr"),
    ({"max_grad_norm": 0.0}, "algo.max_grad_norm"),
    ({"ent_coef": -0.1}, "algo.ent_coef"),
    ({"vf_coef": -1.0}, "algo.vf_coef"),
    ({"lr_schedule": "cosine"}, "algo.lr_schedule"),
    ({"clip_range_schedule": "exp"}, "algo.clip_range_schedule"),
    ({"activation": "gelu"}, "algo.activation"),
])
def test_check_refuses_naming_the_key(overrides: dict[str, Any], key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace("*", r"\*")):
        PPOConfig(**config_values(**overrides)).check()


def test_a_minibatch_of_one_is_not_normalised() -> None:
    """normalize_advantage=false allows batch_size 1; even with it on, a last minibatch of one
    sample (rollout 9, batch 4) keeps its raw advantage instead of becoming NaN."""
    agent = make_agent(batch_size=4, n_steps=9, num_envs=1, normalize_advantage=True)
    batch = hand_batch(agent)
    batch = RolloutBatch(*(torch.cat([x, x[:1]]) for x in (
        batch.obs, batch.actions, batch.old_log_probs, batch.advantages, batch.returns,
        batch.values)))
    m = agent.update(batch)
    assert all(torch.isfinite(v) for v in m.values())


# -- networks ---------------------------------------------------------------------------------
def test_relu_and_log_std_init_give_the_network_built_with_them() -> None:
    agent = make_agent(discrete=True, activation="relu", hidden_sizes=[8, 8])
    torch.manual_seed(0)  # as make_agent: the policy first, then the value net
    policy = CategoricalPolicy(OBS_DIM, N_ACTIONS, [8, 8], activation=nn.ReLU)
    value = ValueHead(OBS_DIM, [8, 8], activation=nn.ReLU)
    assert not any(isinstance(m, nn.Tanh) for m in [*agent.policy.modules(),
                                                     *agent.value.modules()])
    obs = torch.randn(5, OBS_DIM)
    torch.testing.assert_close(agent.policy.logits(obs), policy.logits(obs), rtol=0, atol=0)
    torch.testing.assert_close(agent.value(obs), value(obs), rtol=0, atol=0)

    gaussian = make_agent(discrete=False, log_std_init=-2.0)
    fresh = PPO(gaussian.cfg, gym.spaces.Box(-1.0, 1.0, (OBS_DIM,), np.float32),
                gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32), torch.device("cpu"), seed=0)
    assert torch.equal(fresh.policy.log_std, torch.full((ACT_DIM,), -2.0))
