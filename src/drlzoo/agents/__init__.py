"""Algorithm registry: name -> (config schema, agent class, action spaces it handles).

A new algorithm joins by adding one ``AlgoSpec`` here and one ``configs/algo/<name>.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch

from drlzoo.agents.a2c import A2C, A2CConfig
from drlzoo.agents.common import Agent
from drlzoo.agents.ddpg import DDPG, DDPGConfig
from drlzoo.agents.dqn import DQN, DQNConfig
from drlzoo.agents.sac import SAC, SACConfig
from drlzoo.agents.td3 import TD3, TD3Config
from drlzoo.agents.trpo import TRPO, TRPOConfig
from drlzoo.errors import ConfigError


@dataclass(frozen=True)
class AlgoSpec:
    config: type
    agent: type
    action_spaces: tuple[type[gym.Space], ...]  # the action space types this algorithm handles
    image_obs: bool = True  # False: flat observations only (no CNN torso yet)


ALGOS: dict[str, AlgoSpec] = {
    "ddpg": AlgoSpec(DDPGConfig, DDPG, (gym.spaces.Box,)),
    "td3": AlgoSpec(TD3Config, TD3, (gym.spaces.Box,)),
    "sac": AlgoSpec(SACConfig, SAC, (gym.spaces.Box,)),
    # One agent, four presets (configs/algo/*.yaml); every switch composes with every other.
    "dqn": AlgoSpec(DQNConfig, DQN, (gym.spaces.Discrete,)),
    "double_dqn": AlgoSpec(DQNConfig, DQN, (gym.spaces.Discrete,)),
    "dueling_dqn": AlgoSpec(DQNConfig, DQN, (gym.spaces.Discrete,)),
    "per_dqn": AlgoSpec(DQNConfig, DQN, (gym.spaces.Discrete,)),
    # On-policy actor-critics over vector envs (loops/on_policy.py).
    "a2c": AlgoSpec(A2CConfig, A2C, (gym.spaces.Discrete, gym.spaces.Box), image_obs=False),
    "trpo": AlgoSpec(TRPOConfig, TRPO, (gym.spaces.Discrete, gym.spaces.Box), image_obs=False),
}


def _kind(space: type[gym.Space]) -> str:
    return {gym.spaces.Box: "continuous (Box)", gym.spaces.Discrete: "discrete (Discrete)"}.get(
        space, space.__name__
    )


def check_spaces(name: str, obs_space: gym.Space, action_space: gym.Space, env_id: str) -> None:
    """Refuse an env whose spaces the algorithm cannot handle, naming what would work."""
    spec = ALGOS[name]
    if not isinstance(action_space, spec.action_spaces):
        wanted = " or ".join(_kind(s) for s in spec.action_spaces)
        fitting = sorted(n for n, s in ALGOS.items() if isinstance(action_space, s.action_spaces))
        raise ConfigError(
            f"algo={name} needs a {wanted} action space, but {env_id} has {action_space}. "
            f"Algorithms for this action space: {', '.join(fitting) or 'none yet'}"
        )
    if not isinstance(obs_space, gym.spaces.Box) or obs_space.shape is None:
        raise ConfigError(
            f"algo={name} needs a Box observation space, but {env_id} has {obs_space}"
        )
    if not spec.image_obs and len(obs_space.shape) > 1:
        fitting = sorted(n for n, s in ALGOS.items()
                         if s.image_obs and isinstance(action_space, s.action_spaces))
        raise ConfigError(
            f"algo={name} needs a flat (vector) observation space, but {env_id} has "
            f"{obs_space}. Algorithms for image observations: {', '.join(fitting)}"
        )


def build_agent(
    algo_cfg: Any, obs_space: gym.Space, action_space: gym.Space, device: torch.device,
    seed: int, env_id: str = "the env",
) -> Agent:
    """Construct the agent named by ``algo_cfg.name`` after checking the env's spaces."""
    check_spaces(algo_cfg.name, obs_space, action_space, env_id)
    agent: Agent = ALGOS[algo_cfg.name].agent(algo_cfg, obs_space, action_space, device, seed)
    return agent


__all__ = ["ALGOS", "Agent", "AlgoSpec", "build_agent", "check_spaces"]
