"""TD3's updates against the equations of Fujimoto, van Hoof & Meger (2018), "Addressing
Function Approximation Error in Actor-Critic Methods" (ICML), computed by hand:

- the clipped double-Q target (eq. 10 with the smoothing of eq. 15, Algorithm 1):
      y = r + gamma^m (1 - terminated) min_{i=1,2} Q'_i(s', a~),
      a~ = clip(mu'(s') + clip(eps, -c, c), -1, 1),   eps ~ N(0, sigma~^2);
- the delayed policy updates (Sec. 5.1, Algorithm 1): the actor and both target networks
  change only every ``policy_delay``-th critic update;
- the actor loss, the deterministic policy gradient through the first critic only
  (Algorithm 1): L(mu) = -mean_b Q_1(s, mu(s)), which trains no critic weight.

The hand computations apply each network's weights with plain tensor ops, draw the noise
from a copy of the agent's own generator, and never call the agent's loss helpers.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest
import torch
from torch import Tensor, nn

from drlzoo.agents.td3 import TD3, TD3Config, smoothed_target_action
from tests.unit.agents.hand import (
    B,
    actor_by_hand,
    box_spaces,
    hand_batch,
    perturb_,
    relu_mlp,
)


def make_agent(**overrides: Any) -> TD3:
    values: dict[str, Any] = dict(
        name="td3", learning_starts=0, batch_size=B, buffer_size=100, gamma=0.9, tau=0.5,
        train_freq=1, gradient_steps=1, hidden_sizes=[8], actor_lr=1e-2, critic_lr=1e-2,
        exploration_noise=0.1, policy_noise=0.2, noise_clip=0.5, policy_delay=2,
    )
    values.update(overrides)
    torch.manual_seed(0)
    obs_space, act_space = box_spaces()
    return TD3(TD3Config(**values), obs_space, act_space, torch.device("cpu"), seed=7)


def critics_by_hand(critic: nn.Module, obs: Tensor, action: Tensor) -> Tensor:
    """``(Q_1(s, a), Q_2(s, a))`` stacked, each ``MLP_i([s, a])``."""
    x = torch.cat([obs, action], dim=-1)
    return torch.stack([relu_mlp(q, x).squeeze(-1) for q in critic.qs])


def generator_copy(g: torch.Generator) -> torch.Generator:
    twin = torch.Generator()
    twin.set_state(g.get_state())
    return twin


def flat(net: nn.Module) -> Tensor:
    return torch.cat([p.detach().reshape(-1) for p in net.parameters()])


def test_critic_target_is_the_min_of_the_twin_target_critics_at_the_smoothed_action() -> None:
    sigma, c = 1.0, 0.3
    agent = make_agent(policy_noise=sigma, noise_clip=c)
    # Targets that differ from the online networks, so using the wrong ones shows; a target
    # actor pushed towards +-1 so that the clip of a~ to [-1, 1] is active too.
    perturb_(agent.critic_target, 0.5, seed=2)
    perturb_(agent.actor_target, 0.3, seed=3)
    with torch.no_grad():
        agent.actor_target.net[-2].bias.copy_(torch.tensor([1.8, -1.8]))
    batch = hand_batch()
    noise_gen = generator_copy(agent.generator)

    loss, td, q = agent.critic_loss(batch)

    with torch.no_grad():
        mu = actor_by_hand(agent.actor_target, batch.next_obs)
        eps = (torch.randn(mu.shape, generator=noise_gen) * sigma).clamp(-c, c)
        smoothed = (mu + eps).clamp(-1.0, 1.0)
        assert (mu + eps).abs().max() > 1.0  # the action clip matters in this batch
        q_next = critics_by_hand(agent.critic_target, batch.next_obs, smoothed)
        bootstrap = batch.discount * (1.0 - batch.terminated)
        y = batch.reward + bootstrap * q_next.min(dim=0).values
        q_online = critics_by_hand(agent.critic, batch.obs, batch.action)

    def weighted_loss(target: Tensor) -> Tensor:
        """``sum_i mean_b w_b (Q_i(s, a) - y)^2`` over both critics."""
        return (batch.weights * (q_online - target) ** 2).mean(dim=1).sum()

    torch.testing.assert_close(q, q_online)
    torch.testing.assert_close(loss, weighted_loss(y))
    torch.testing.assert_close(td, (q_online[0] - y).abs())

    # The test can fail: each plausible slip gives a different loss.
    with torch.no_grad():
        q_next_online = critics_by_hand(agent.critic, batch.next_obs, smoothed)
        mu_online = actor_by_hand(agent.actor, batch.next_obs)
        q_next_online_actor = critics_by_hand(
            agent.critic_target, batch.next_obs, (mu_online + eps).clamp(-1, 1))
    slips = {
        "max instead of min": batch.reward + bootstrap * q_next.max(dim=0).values,
        "Q'_1 only": batch.reward + bootstrap * q_next[0],
        "online critics": batch.reward + bootstrap * q_next_online.min(dim=0).values,
        "online actor": batch.reward + bootstrap * q_next_online_actor.min(dim=0).values,
        "no smoothing": batch.reward + bootstrap * critics_by_hand(
            agent.critic_target, batch.next_obs, mu).min(dim=0).values,
        "bootstrap after termination": batch.reward + batch.discount * q_next.min(dim=0).values,
    }
    for name, wrong in slips.items():
        assert not torch.allclose(weighted_loss(wrong), loss, rtol=1e-3), name


@pytest.mark.parametrize("sigma", [1e3, 0.05])
def test_smoothed_target_action_clips_the_noise_then_the_action(sigma: float) -> None:
    c = 0.5
    target_action = torch.tensor([[0.9, -0.9, 0.0], [0.6, -0.2, -0.7], [-0.99, 0.99, 0.3]])
    if sigma < 1:
        target_action = 0.5 * target_action  # small noise, far from the bounds: no clip
    got = smoothed_target_action(target_action, sigma, c, torch.Generator().manual_seed(5))

    eps = torch.randn(target_action.shape, generator=torch.Generator().manual_seed(5)) * sigma
    expected = torch.clamp(target_action + torch.clamp(eps, -c, c), -1.0, 1.0)
    torch.testing.assert_close(got, expected)
    assert bool((got - target_action).abs().le(c + 1e-6).all())
    assert bool(got.abs().le(1.0).all())
    if sigma > 1:
        # Every noise sample is clipped to +-c, so every a~ is clip(mu' +- c, -1, 1) ...
        assert bool((eps.abs() > c).all())
        shifted = target_action + c * eps.sign()
        torch.testing.assert_close(got, shifted.clamp(-1.0, 1.0))
        # ... and the action clip is active where mu' +- c leaves [-1, 1].
        assert bool((shifted.abs() > 1).any())
    else:
        # Neither clip is active: a~ = mu' + eps exactly.
        assert bool((eps.abs() < c).all())
        torch.testing.assert_close(got, target_action + eps)


def test_actor_and_targets_update_every_policy_delay_critic_updates() -> None:
    agent = make_agent(policy_delay=3, tau=0.5)
    batch = hand_batch()
    nets = ("actor", "critic", "actor_target", "critic_target")
    changed: dict[str, list[int]] = {n: [] for n in nets}
    actor_metric: list[int] = []
    for update in range(1, 7):
        before = {n: flat(getattr(agent, n)) for n in nets}
        online_before = {n: flat(getattr(agent, n)) for n in ("actor", "critic")}
        metrics = agent.update(batch)
        for n in nets:
            if not torch.equal(before[n], flat(getattr(agent, n))):
                changed[n].append(update)
        if "actor" in metrics:
            actor_metric.append(update)
            for n in ("actor", "critic"):  # Polyak step towards the freshly updated online net
                expected = 0.5 * before[f"{n}_target"] + 0.5 * flat(getattr(agent, n))
                torch.testing.assert_close(flat(getattr(agent, f"{n}_target")), expected)
                assert not torch.equal(online_before[n], flat(getattr(agent, n)))
    assert changed == {"actor": [3, 6], "critic": [1, 2, 3, 4, 5, 6],
                       "actor_target": [3, 6], "critic_target": [3, 6]}
    assert actor_metric == [3, 6]


def test_actor_loss_is_minus_mean_q1_and_leaves_critic_gradients_untouched() -> None:
    agent = make_agent()
    perturb_(agent.critic.qs[1], 0.5, seed=4)  # make Q_2 clearly differ from Q_1
    batch = hand_batch()
    actor_params = list(agent.actor.parameters())

    mu = actor_by_hand(agent.actor, batch.obs)
    q = critics_by_hand(agent.critic, batch.obs, mu)
    expected = -q[0].mean()
    expected_grads = torch.autograd.grad(expected, actor_params)
    # Q_2 or the min would be different losses (the test can tell them apart).
    assert not torch.allclose(expected, -q[1].mean(), rtol=1e-3)
    assert not torch.allclose(expected, -q.min(dim=0).values.mean(), rtol=1e-3)

    # Gradients already sitting in the critic (e.g. from its own loss) must survive.
    sentinel = [torch.full_like(p, 7.0) for p in agent.critic.parameters()]
    for p, s in zip(agent.critic.parameters(), sentinel, strict=True):
        p.grad = s.clone()
    agent.actor.zero_grad(set_to_none=True)
    critic_before = copy.deepcopy(agent.critic.state_dict())

    loss = agent.actor_loss(batch)
    torch.testing.assert_close(loss, expected)
    loss.backward()
    for p, s in zip(agent.critic.parameters(), sentinel, strict=True):
        assert torch.equal(p.grad, s)
        assert p.requires_grad
    for p, g in zip(actor_params, expected_grads, strict=True):
        torch.testing.assert_close(p.grad, g)
    assert all(torch.equal(v, critic_before[k]) for k, v in agent.critic.state_dict().items())


def test_ou_exploration_is_the_ou_process_by_hand_restarted_by_each_training_episode() -> None:
    """``algo.noise=ou``: ``x <- (1 - theta) x + sigma N(0, 1)``, ``a = clip(mu(s) + x, -1, 1)``
    (DDPG's process, rl-zoo's MountainCarContinuous setting), its state zeroed by a training
    episode's ``reset`` but not by an evaluation's, and carried by the checkpoint."""
    theta, sigma = 0.3, 0.4
    agent = make_agent(noise="ou", ou_theta=theta, exploration_noise=sigma)
    obs = torch.randn(1, 3)
    g = generator_copy(agent.generator)
    mu = actor_by_hand(agent.actor, obs)
    x = torch.zeros(mu.shape[-1])
    for _ in range(3):
        x = (1.0 - theta) * x + sigma * torch.randn(x.shape, generator=g)
        assert torch.allclose(agent.act(obs), (mu + x).clamp(-1.0, 1.0), atol=1e-6)
    kept = agent.exploration.ou_state.clone()
    assert kept.abs().sum() > 0
    agent.reset(evaluation=True)
    assert torch.equal(agent.exploration.ou_state, kept)
    resumed = make_agent(noise="ou", ou_theta=theta, exploration_noise=sigma)
    resumed.load_state_dict(copy.deepcopy(agent.state_dict()))
    assert torch.equal(resumed.exploration.ou_state, kept)
    assert torch.equal(resumed.act(obs), agent.act(obs))
    agent.reset()
    assert torch.equal(agent.exploration.ou_state, torch.zeros_like(kept))


def test_gaussian_exploration_keeps_no_state_and_old_checkpoints_load() -> None:
    agent = make_agent()
    g = generator_copy(agent.generator)
    obs = torch.randn(2, 3)
    act_dim = agent.exploration.ou_state.shape[0]
    expected = (actor_by_hand(agent.actor, obs)
                + 0.1 * torch.randn((2, act_dim), generator=g)).clamp(-1, 1)
    assert torch.allclose(agent.act(obs), expected, atol=1e-6)
    assert torch.equal(agent.exploration.ou_state, torch.zeros_like(agent.exploration.ou_state))
    old = {k: v for k, v in agent.state_dict().items() if k != "ou_state"}
    make_agent().load_state_dict(copy.deepcopy(old))  # written before algo.noise existed


@pytest.mark.parametrize("bad, message", [
    ({"noise": "pink"}, "algo.noise must be 'ou' or 'gaussian', got 'pink'"),
    ({"exploration_noise": -0.1}, "algo.exploration_noise must be >= 0, got -0.1"),
    ({"noise": "ou", "ou_theta": 1.5}, "algo.ou_theta"),
])
def test_bad_noise_keys_name_the_key(bad: dict[str, Any], message: str) -> None:
    from drlzoo.errors import ConfigError
    values: dict[str, Any] = dict(
        name="td3", learning_starts=0, batch_size=B, buffer_size=100, gamma=0.9, tau=0.5,
        train_freq=1, gradient_steps=1, hidden_sizes=[8], actor_lr=1e-2, critic_lr=1e-2,
        exploration_noise=0.1, policy_noise=0.2, noise_clip=0.5, policy_delay=2,
    )
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(".", r"\.")):
        TD3Config(**{**values, **bad}).check()
