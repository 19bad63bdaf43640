"""Imagination rollouts (Gu et al. 2016, "Continuous Deep Q-Learning with Model-based
Acceleration", Sec. 5, Algorithm 2) as small functions the NAF agent calls: fit the
dynamics model (``nets.dynamics.DynamicsEnsemble``) on a real batch, roll the exploration
policy out in the model from real states, and store the imagined transitions in their own
replay buffer.

A rollout branches from real observations ``s_0`` and runs ``horizon`` model steps

    a_t = clip(mu(s_t) + noise_t, -1, 1),    (s_{t+1}, r_t, d_t) ~ M(s_t, a_t),

with the configured exploration noise (Gaussian, or OU with one process per branch that
starts at zero), one random ensemble member per branch and step, and a branch stops after
the first step the model predicts terminal (``d_t = 1``, stored with ``terminated = 1``, so
its target does not bootstrap). The last step of a branch that reaches the horizon is cut,
not terminal: it bootstraps from ``s_H`` like a time limit (docs/architecture.md,
principle 1).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import torch
from torch import Tensor

from drlzoo.agents.common import gaussian_exploration, optimize, ou_exploration
from drlzoo.buffers import Batch, ReplayBuffer
from drlzoo.nets.dynamics import DynamicsEnsemble
from drlzoo.ops.optim import FlatAdam


class Transitions(NamedTuple):
    """Imagined one-step transitions, one row each."""

    obs: Tensor
    action: Tensor
    reward: Tensor
    next_obs: Tensor
    terminated: Tensor  # float 0/1


def fit_model(model: DynamicsEnsemble, optimizer: FlatAdam, batch: Batch) -> Tensor:
    """One gradient step of the model on a batch of *real* transitions (its statistics
    first take the batch in); returns the members' mean loss, detached. Unweighted: a
    prioritized batch's importance weights correct the Q-learning loss, not the model's."""
    model.update_statistics(batch.obs, batch.action, batch.next_obs, batch.reward)
    loss = model.loss(batch.obs, batch.action, batch.next_obs, batch.reward, batch.terminated)
    optimize(optimizer, loss)
    return loss.detach() / len(model.members)


def branch_exploration(
    noise: str, std: float, ou_theta: float, branches: int, act_dim: int,
    generator: torch.Generator,
) -> Callable[[Tensor], Tensor]:
    """``a -> clip(a + noise, -1, 1)`` for a ``(branches, act_dim)`` batch of actions: the
    agent's exploration (``agents.common.ActionNoise``) with one OU process per branch,
    each starting at zero as at an episode start."""
    if noise == "gaussian":
        return lambda action: gaussian_exploration(action, std, generator)
    ou_state = torch.zeros(branches, act_dim, device=generator.device)
    return lambda action: ou_exploration(action, ou_state, ou_theta, std, generator)


@torch.no_grad()
def imagine(
    model: DynamicsEnsemble, policy: Callable[[Tensor], Tensor],
    explore: Callable[[Tensor], Tensor], start: Tensor, horizon: int,
    generator: torch.Generator,
) -> Transitions:
    """Branched rollouts of ``horizon`` model steps from the observations ``start`` (module
    docstring). Returns the transitions of the branches still running at each step, step by
    step; a branch contributes at most ``horizon`` rows and none after its terminal one."""
    obs = start
    running = torch.ones(start.shape[0], dtype=torch.bool, device=start.device)
    steps: list[Transitions] = []
    for _ in range(horizon):
        action = explore(policy(obs))
        next_obs, reward, terminated = model.sample(obs, action, generator)
        keep = running.nonzero().squeeze(-1)
        steps.append(Transitions(obs[keep], action[keep], reward[keep], next_obs[keep],
                                 terminated[keep].float()))
        running = running & ~terminated
        if not bool(running.any()):
            break
        obs = next_obs
    return Transitions(*(torch.cat(column) for column in zip(*steps, strict=True)))


def store(buffer: ReplayBuffer, imagined: Transitions) -> None:
    """Add imagined transitions to ``buffer`` (the imagined buffer, one-step, so each is
    stored with ``discount = gamma``) through its ordinary ``add``."""
    rewards, terminals = imagined.reward.tolist(), imagined.terminated.tolist()
    for i, (reward, terminated) in enumerate(zip(rewards, terminals, strict=True)):
        buffer.add(imagined.obs[i], imagined.action[i], reward, imagined.next_obs[i],
                   bool(terminated))
