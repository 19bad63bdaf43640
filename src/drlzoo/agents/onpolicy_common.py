"""Pieces shared by the on-policy actor-critics (A2C, TRPO, A3C): config keys, the
policy/value networks for either action space and for vectors or frames, and acting for
rollouts."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import torch
from omegaconf import MISSING
from torch import Tensor, nn

from drlzoo.agents.common import (
    check_hidden_sizes,
    check_sde_sample_freq,
    gsde_redraw_due,
    load_parts,
    make_generator,
    obs_normalizer,
    save_parts,
)
from drlzoo.buffers.rollout import RolloutBatch
from drlzoo.config import AlgoConfig, require_positive, require_probability
from drlzoo.errors import ConfigError
from drlzoo.nets.cnn import cnn_torso
from drlzoo.nets.mlp import orthogonal_init
from drlzoo.nets.policies import (
    CategoricalPolicy,
    DiagGaussianPolicy,
    Policy,
    StateDependentGaussianPolicy,
    Torso,
    ValueHead,
)


@dataclass
class OnPolicyConfig(AlgoConfig):
    """Keys every rollout-based algorithm has, named as in SB3. Values come from the YAMLs."""

    num_envs: int = MISSING  # parallel environments (Gymnasium vector env)
    n_steps: int = MISSING  # steps per env per rollout
    gamma: float = MISSING
    gae_lambda: float = MISSING  # 1.0 = n-step returns (A2C), < 1 = GAE(lambda)
    hidden_sizes: list[int] = field(default_factory=lambda: [64, 64])
    vector: str = "sync"  # sync | async (AsyncVectorEnv: one process per env)
    normalize_obs: bool = False  # running mean/std of observations, frozen in evaluation
    normalize_reward: bool = False  # scale rewards by the std of the discounted return
    normalize_advantage: bool = False
    ortho_init: bool = True  # orthogonal initialisation, as baselines/SB3 (nets/mlp.py)
    # Box actions: the Gaussian's initial log-std (SB3's log_std_init), or with use_sde the
    # initial log sigma of gSDE's noise matrix.
    log_std_init: float = 0.0
    use_sde: bool = False  # gSDE exploration (nets/policies.py), Box actions only
    sde_sample_freq: int = -1  # gSDE: new noise every k steps; -1: once per rollout (SB3)

    def check(self) -> None:
        super().check()
        require_positive("algo", num_envs=self.num_envs, n_steps=self.n_steps)
        require_probability("algo", gamma=self.gamma, gae_lambda=self.gae_lambda)
        if self.vector not in ("sync", "async"):
            raise ConfigError(f"algo.vector must be sync or async, got {self.vector!r}")
        check_hidden_sizes(self.hidden_sizes)
        check_sde_sample_freq(self.sde_sample_freq, "once per rollout")


def is_image(obs_space: gym.Space) -> bool:
    """Frames (``(C, H, W)``, e.g. the Atari stacks of ``envs/atari.py``) rather than a
    vector: the networks then start with the Nature CNN."""
    return obs_space.shape is not None and len(obs_space.shape) == 3


def policy_and_value(
    obs_space: gym.Space, action_space: gym.Space, hidden_sizes: list[int],
    ortho_init: bool = True, share_torso: bool = True,
    activation: type[nn.Module] = nn.Tanh, log_std_init: float = 0.0,
    use_sde: bool = False, n_envs: int = 1,
) -> tuple[Policy, ValueHead]:
    """A categorical policy for Discrete actions, a diagonal Gaussian for Box actions (with
    ``use_sde``, gSDE's state-dependent one, ``n_envs`` noise matrices), and a value network,
    initialised orthogonally (gains sqrt(2) / 0.01 / 1, see ``orthogonal_init``) unless
    ``ortho_init`` is false (then PyTorch's default init).

    Vector observations: separate tanh MLPs of ``hidden_sizes`` (SB3's default MlpPolicy).
    Frames: the Nature CNN torso (``nets/cnn.py``, shared with DQN) under a linear output
    each; with ``share_torso`` one torso serves both (Mnih et al. 2016, Sec. 4: "all
    non-output layers shared"; SB3's CnnPolicy), else each has its own (TRPO: a value step
    through a shared torso would move the policy outside its trust region)."""
    assert obs_space.shape is not None
    obs_dim = math.prod(obs_space.shape)
    torso: Torso | None = None
    value_torso: Torso | None = None
    if is_image(obs_space):
        channels, side = obs_space.shape[0], obs_space.shape[1]
        torso = cnn_torso(channels, side)
        value_torso = torso if share_torso else cnn_torso(channels, side)
    policy: Policy
    if use_sde and not isinstance(action_space, gym.spaces.Box):
        raise ConfigError("algo.use_sde=true needs Box actions (gSDE perturbs a Gaussian's "
                          f"mean), the env has {type(action_space).__name__}")
    if use_sde and torso is not None:
        raise ConfigError("algo.use_sde=true needs vector observations (an MLP policy), "
                          "the env gives frames")
    if isinstance(action_space, gym.spaces.Discrete):
        policy = CategoricalPolicy(obs_dim, int(action_space.n), hidden_sizes, activation,
                                   torso=torso)
    elif use_sde:
        assert isinstance(action_space, gym.spaces.Box) and action_space.shape is not None
        policy = StateDependentGaussianPolicy(obs_dim, int(action_space.shape[0]),
                                              hidden_sizes, activation, log_std_init, n_envs)
    else:
        assert isinstance(action_space, gym.spaces.Box) and action_space.shape is not None
        policy = DiagGaussianPolicy(obs_dim, int(action_space.shape[0]), hidden_sizes,
                                    activation, log_std_init, torso=torso)
    value = ValueHead(obs_dim, hidden_sizes, activation, torso=value_torso)
    if ortho_init:
        orthogonal_init(policy, math.sqrt(2), 0.01)
        # A shared torso was initialised with the policy: only the value's output layer here.
        shared = torso is not None and torso is value_torso
        orthogonal_init(value.v[-1] if shared else value, math.sqrt(2), 1.0)
    return policy, value


class RolloutActor:
    """``act`` for evaluation and ``step`` for rollouts, over a policy and a value net.

    Every method takes raw observations. With ``normalize_obs`` the agent owns the running
    statistics: ``step`` (rollouts only) updates them, everything else uses them frozen, so
    evaluation and ``drlzoo.evaluate`` see the policy exactly as trained, and the statistics
    travel in the agent's ``state_dict``. ``step`` returns the normalised observation it
    acted on: the rollout stores that one, so the update's log-probabilities are those of
    the acting policy.
    """

    PARTS: tuple[str, ...] = ("policy", "value")  # + each algorithm's optimizer(s)
    ACTING_PARTS = ("policy", "obs_norm")  # what checkpoints/best.pt keeps
    SHARE_TORSO = True  # on frames: one CNN for policy and value (``policy_and_value``)
    ACTIVATION: type[nn.Module] = nn.Tanh  # of the MLPs' hidden layers (SB3's MlpPolicy)

    def __init__(
        self, cfg: OnPolicyConfig, obs_space: gym.Space, action_space: gym.Space,
        device: torch.device, seed: int,
    ) -> None:
        self.cfg, self.device = cfg, device
        policy, value = policy_and_value(obs_space, action_space, cfg.hidden_sizes,
                                         cfg.ortho_init, self.SHARE_TORSO,
                                         self.hidden_activation(), cfg.log_std_init,
                                         cfg.use_sde, cfg.num_envs)
        self.policy, self.value = policy.to(device), value.to(device)
        self.generator = make_generator(seed, device)
        self.obs_norm = obs_normalizer(cfg.normalize_obs, obs_space, device)
        self.rollout_steps = 0  # step() calls since the run (or its resume) began

    def hidden_activation(self) -> type[nn.Module]:
        """The MLPs' hidden activation (``ACTIVATION``; PPO's ``algo.activation``)."""
        return self.ACTIVATION

    def normalize(self, obs: Tensor) -> Tensor:
        """``obs`` normalised with the frozen running statistics (as is without them)."""
        return obs if self.obs_norm is None else self.obs_norm(obs)

    @torch.no_grad()
    def act(self, obs: Tensor, deterministic: bool = False) -> Tensor:
        obs = self.normalize(obs)
        if deterministic:
            out: Tensor = self.policy.greedy(obs)
            return out
        sampled: Tensor = self.policy.sample(self.policy.distribution(obs), self.generator)
        return sampled

    @torch.inference_mode()
    def step(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """``(action, log pi(action|s), normalised s)`` for one step of every env. The
        values ``V(s)`` are not computed here: the loop asks for a whole rollout's at once
        (``values(..., normalized=True)``), which is one forward pass instead of n_steps.

        Inference mode, not ``no_grad``: the rollout's dozen small ops per step skip the
        autograd bookkeeping (version counters, views), the same arithmetic (issue 18). The
        outputs are inference tensors, which the rollout store copies."""
        if self.obs_norm is not None:
            self.obs_norm.rms.update(obs)
        obs = self.normalize(obs)
        if isinstance(self.policy, StateDependentGaussianPolicy):
            self.resample_sde_noise()
        action, log_prob = self.policy.sample_with_log_prob(obs, self.generator)
        return action, log_prob, obs

    def resample_sde_noise(self) -> None:
        """gSDE's schedule, SB3's: new noise matrices at the first step of every rollout,
        and every ``sde_sample_freq`` steps within it when that is set. A rollout's step
        index is ``rollout_steps mod n_steps``: the loop checkpoints (and so resumes) only at
        rollout boundaries, where a fresh agent's count of 0 is a rollout's first step, so
        the matrices need not be saved: they are redrawn there from the saved generator."""
        assert isinstance(self.policy, StateDependentGaussianPolicy)
        if gsde_redraw_due(self.rollout_steps, self.cfg.n_steps, self.cfg.sde_sample_freq):
            self.policy.resample(self.generator)
        self.rollout_steps += 1

    @torch.no_grad()
    def values(self, obs: Tensor, normalized: bool = False) -> Tensor:
        """``V(s)``; ``normalized=True`` when ``obs`` is already normalised (as stored)."""
        out: Tensor = self.value(obs if normalized else self.normalize(obs))
        return out

    def advantages(self, batch: RolloutBatch) -> Tensor:
        """The rollout's advantages, standardised with ``normalize_advantage``."""
        adv = batch.advantages
        if self.cfg.normalize_advantage:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        return adv

    def state_dict(self) -> dict[str, Any]:
        state = {**save_parts(self, self.PARTS), "generator": self.generator.get_state()}
        if self.obs_norm is not None:
            state["obs_norm"] = self.obs_norm.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        load_parts(self, state, self.PARTS)
        self.generator.set_state(state["generator"])
        if self.obs_norm is not None:
            self.obs_norm.load_state_dict(state["obs_norm"])

    def reset(self, evaluation: bool = False) -> None:
        """Rollout agents keep no per-episode state."""

    def set_progress(self, fraction: float) -> None:
        """No schedules."""
