"""The DQN family over one agent, each improvement a switch.

- DQN: Mnih et al. 2015, "Human-level control through deep reinforcement learning", Nature.
- ``double``: van Hasselt, Guez & Silver 2016, "Deep Reinforcement Learning with Double
  Q-learning": the online network selects the next action, the target network values it.
- ``dueling``: Wang et al. 2016, "Dueling Network Architectures for Deep RL", eq. 9
  (``nets/critics.py: dueling_aggregate``).
- ``prioritized``: Schaul et al. 2016, "Prioritized Experience Replay" — a sampler
  (``buffers/prioritized.py``); the loss below is already importance weighted.
- ``n_step``: n-step returns, accumulated at insertion time (``buffers/nstep.py``).

Target, with the batch's per-sample ``gamma^m`` (``gamma`` for one-step transitions):

    a* = argmax_a Q_target(s', a)      (DQN)       a* = argmax_a Q(s', a)   (Double DQN)
    y  = R + gamma^m * (1 - terminated) * Q_target(s', a*)

Loss, importance weighted (``w = 1`` without prioritized replay):

    L = mean_b  w_b * huber(Q(s_b, a_b) - y_b)

(Huber: the Nature paper's clipping of the error term to [-1, 1]), gradients clipped to
``max_grad_norm``, and the target network copied (``tau = 1``) or Polyak-averaged every
``target_update_interval`` gradient steps. Exploration: epsilon-greedy, epsilon linear from
``exploration_initial_eps`` to ``exploration_final_eps`` over the first
``exploration_fraction`` of training. ``lr_schedule=linear`` lets the learning rate fall
linearly to 0 at the end of training (off by default; the papers keep it constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch
import torch.nn.functional as F
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.agents.common import (
    OffPolicyConfig,
    adam,
    bellman_target,
    load_parts,
    make_generator,
    obs_normalizer,
    save_parts,
)
from drlzoo.buffers import Batch
from drlzoo.config import require_positive, require_probability
from drlzoo.errors import ConfigError
from drlzoo.nets import DiscreteQNetwork, mlp_torso
from drlzoo.ops.optim import FlatAdam
from drlzoo.ops.targets import hard_update_, make_target, soft_update_

LR_SCHEDULES = ("constant", "linear")


@dataclass
class DQNConfig(OffPolicyConfig):
    lr: float = MISSING
    double: bool = False  # Double DQN target
    dueling: bool = False  # dueling value/advantage head
    target_update_interval: int = MISSING  # gradient steps between target updates
    exploration_fraction: float = MISSING  # share of total_steps over which epsilon decays
    exploration_initial_eps: float = 1.0
    exploration_final_eps: float = MISSING
    max_grad_norm: float = 10.0
    huber: bool = True  # Huber loss; false: squared error
    adam_eps: float = 1e-8
    # Running mean/std of vector observations, updated by training-stream ``act`` calls and
    # frozen in evaluation; the buffer keeps raw observations, normalised when sampled with
    # the current statistics (SB3's VecNormalize with replay; rl-zoo normalizes CartPoleNoVel).
    normalize_obs: bool = False
    # constant, or linear: the learning rate falls linearly from ``lr`` to 0 at total_steps
    # (SB3 rl-zoo's ``lin_<lr>``), a function of the restored step, so resume stays exact.
    lr_schedule: str = "constant"

    def check(self) -> None:
        super().check()
        if self.lr_schedule not in LR_SCHEDULES:
            raise ConfigError(f"algo.lr_schedule must be one of {', '.join(LR_SCHEDULES)}, "
                              f"got {self.lr_schedule!r}")
        require_positive("algo", lr=self.lr, target_update_interval=self.target_update_interval,
                         max_grad_norm=self.max_grad_norm, adam_eps=self.adam_eps)
        require_probability("algo", exploration_fraction=self.exploration_fraction,
                            exploration_initial_eps=self.exploration_initial_eps,
                            exploration_final_eps=self.exploration_final_eps)


def linear_epsilon(progress: float, fraction: float, start: float, end: float) -> float:
    """Epsilon after ``progress`` (in [0, 1]) of training: linear, then flat at ``end``."""
    if fraction <= 0:
        return end
    return start + (end - start) * min(progress / fraction, 1.0)


def follow_progress(cfg: DQNConfig, optimizer: FlatAdam, progress: float) -> float:
    """Sets the scheduled learning rate for ``progress`` and returns the scheduled epsilon."""
    if cfg.lr_schedule == "linear":  # a constant lr stays as Adam was built with it
        for group in optimizer.param_groups:
            group["lr"] = cfg.lr * (1.0 - progress)
    return linear_epsilon(progress, cfg.exploration_fraction, cfg.exploration_initial_eps,
                          cfg.exploration_final_eps)


def q_network(obs_space: gym.Space, n_actions: int, cfg: DQNConfig) -> DiscreteQNetwork:
    """The Nature CNN for uint8 frame stacks, an MLP for vector observations."""
    assert obs_space.shape is not None
    if len(obs_space.shape) == 3:
        from drlzoo.nets.cnn import cnn_torso

        torso, features = cnn_torso(obs_space.shape[0])
    else:
        torso, features = mlp_torso(math.prod(obs_space.shape), cfg.hidden_sizes)
    return DiscreteQNetwork(torso, features, n_actions, cfg.dueling)


class QLearner:
    """What DQN and DRQN share: the Q-network and its target, Adam, epsilon-greedy acting
    with the epsilon and lr schedules, the optional running observation statistics, the
    gradient step with its target refresh, and the checkpointed state."""

    PARTS = ("q", "q_target", "optimizer")
    # What checkpoints/best.pt keeps (runs/checkpoint.py): the greedy policy, its running
    # statistics, and the exploration epsilon reached, for non-deterministic acting.
    ACTING_PARTS = ("q", "obs_norm", "epsilon")
    cfg: DQNConfig

    def __init__(self, cfg: DQNConfig, q: nn.Module, n_actions: int, obs_space: gym.Space,
                 device: torch.device, seed: int) -> None:
        self.cfg, self.device, self.n_actions = cfg, device, n_actions
        self.q = q.to(device)
        self.q_target = make_target(self.q)
        self.optimizer = adam(self.q.parameters(), cfg.lr, eps=cfg.adam_eps)
        self.generator = make_generator(seed, device)
        self.updates = 0
        self.epsilon = cfg.exploration_initial_eps
        self.obs_norm = obs_normalizer(cfg.normalize_obs, obs_space, device)

    def normalize(self, obs: Tensor) -> Tensor:
        return obs if self.obs_norm is None else self.obs_norm(obs)

    def observe(self, obs: Tensor, deterministic: bool) -> Tensor:
        """The network's input for acting. Training steps update the running statistics
        first; evaluation (``deterministic``) leaves them frozen."""
        if self.obs_norm is not None and not deterministic:
            self.obs_norm.rms.update(obs)
        return self.normalize(obs)

    def explore(self, greedy: Tensor) -> Tensor:
        return epsilon_greedy(greedy, self.epsilon, self.n_actions, self.generator)

    def set_progress(self, fraction: float) -> None:
        """Epsilon and lr follow the restored step counter, so a resumed run continues them."""
        self.epsilon = follow_progress(self.cfg, self.optimizer, fraction)

    def gradient_step(self, loss: Tensor) -> Tensor:
        """One step on ``loss``: gradients clipped to ``max_grad_norm``, then the target
        network copied (``tau = 1``) or Polyak-averaged every ``target_update_interval``
        steps. Returns the gradient norm before clipping."""
        cfg = self.cfg
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        grad_norm = self.optimizer.clip_grad_norm_(cfg.max_grad_norm)
        self.optimizer.step()
        self.updates += 1
        if self.updates % cfg.target_update_interval == 0:
            if cfg.tau >= 1.0:
                hard_update_(self.q_target, self.q)
            else:
                soft_update_(self.q_target, self.q, cfg.tau)
        return grad_norm

    def state_dict(self) -> dict[str, Any]:
        """Its parts, RNG, counters, epsilon and running statistics."""
        state = {
            **save_parts(self, self.PARTS),
            "generator": self.generator.get_state(),
            "updates": self.updates,
            "epsilon": self.epsilon,
        }
        if self.obs_norm is not None:
            state["obs_norm"] = self.obs_norm.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_parts(self, state, self.PARTS)
        self.generator.set_state(state["generator"])
        self.updates = int(state["updates"])
        self.epsilon = float(state["epsilon"])
        if self.obs_norm is not None:
            self.obs_norm.load_state_dict(state["obs_norm"])


class DQN(QLearner):
    """One class for DQN, Double, Dueling, prioritized and n-step DQN (see the docstring)."""

    q: DiscreteQNetwork

    def __init__(
        self, cfg: DQNConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        assert isinstance(action_space, gym.spaces.Discrete)
        n_actions = int(action_space.n)
        super().__init__(cfg, q_network(obs_space, n_actions, cfg), n_actions, obs_space,
                         device, seed)

    def reset(self, evaluation: bool = False) -> None:
        """Epsilon-greedy keeps no per-episode state."""

    @torch.no_grad()
    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        greedy = self.q(self.observe(obs, deterministic)).argmax(dim=-1)
        return greedy if deterministic else self.explore(greedy)

    def td_target(self, batch: Batch) -> Tensor:
        with torch.no_grad():
            next_obs = self.normalize(batch.next_obs)
            next_q = self.q_target(next_obs)
            # Double DQN decouples selection (online net) from evaluation (target net),
            # which removes the max operator's upward bias.
            selector = self.q(next_obs) if self.cfg.double else next_q
            next_action = selector.argmax(dim=-1, keepdim=True)
            next_value = next_q.gather(1, next_action).squeeze(1)
            return bellman_target(batch.reward, batch.terminated, batch.discount, next_value)

    def critic_loss(self, batch: Batch) -> tuple[Tensor, Tensor, Tensor]:
        """Returns ``(loss, |TD error| per sample, Q(s, a))``: the Q-network's TD loss."""
        y = self.td_target(batch)
        q = self.q(self.normalize(batch.obs)).gather(1, batch.action.long().unsqueeze(1)).squeeze(1)
        td = q - y
        per_sample = F.huber_loss(q, y, reduction="none", delta=1.0) if self.cfg.huber else (
            td.pow(2)
        )
        return (batch.weights * per_sample).mean(), td.detach().abs(), q

    def update(self, batch: Batch) -> dict[str, Tensor]:
        # The per-sample TD errors go back to the sampler (prioritized replay).
        loss, batch.td_errors, q = self.critic_loss(batch)
        grad_norm = self.gradient_step(loss)
        return {
            "critic": loss.detach(),
            "q_mean": q.detach().mean(),
            "grad_norm": grad_norm.detach(),
            "epsilon": torch.tensor(self.epsilon),
        }


def epsilon_greedy(greedy: Tensor, epsilon: float, n_actions: int,
                   generator: torch.Generator) -> Tensor:
    """Each action replaced, with probability ``epsilon``, by a uniformly random one."""
    b, device = greedy.shape[0], greedy.device
    explore = torch.rand(b, generator=generator, device=device) < epsilon
    random = torch.randint(n_actions, (b,), generator=generator, device=device)
    return torch.where(explore, random, greedy)
