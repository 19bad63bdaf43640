"""The algorithm registry: the one plug point (docs/architecture.md, "Adding an algorithm").

Each entry names everything the trainer needs to run an algorithm, so a new algorithm joins
by its own files (agent, config dataclass, YAML) and one ``AlgoSpec`` line here:

- ``config``: its config dataclass (stored in Hydra's ConfigStore as ``schema/algo/<name>``,
  validated by its ``check()``);
- ``agent``: the class, built as ``agent(cfg, obs_space, action_space, device, seed)``;
- ``action_spaces`` / ``image_obs``: the env spaces it handles (others are refused, naming
  the algorithms that would fit);
- ``loop``: the training loop class (``loops/``), which makes the training env(s);
- ``storage``: how its experience store is made, ``storage(cfg, obs_space, action_space,
  device, seed)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from drlzoo.agents.a2c import A2C, A2CConfig
from drlzoo.agents.a3c import A3C, A3CConfig
from drlzoo.agents.ddpg import DDPG, DDPGConfig
from drlzoo.agents.dqn import DQN, DQNConfig
from drlzoo.agents.drqn import DRQN, DRQNConfig
from drlzoo.agents.naf import NAF, NAFConfig
from drlzoo.agents.ppo import PPO, PPOConfig
from drlzoo.agents.sac import SAC, SACConfig
from drlzoo.agents.td3 import TD3, TD3Config
from drlzoo.agents.trpo import TRPO, TRPOConfig
from drlzoo.buffers.make import make_replay_buffer, make_sequence_buffer
from drlzoo.buffers.rollout import make_rollout
from drlzoo.config import TrainConfig, env_short_name, sweep_variant
from drlzoo.errors import ConfigError
from drlzoo.loops.asynchronous import AsyncLoop
from drlzoo.loops.common import LoopBase
from drlzoo.loops.off_policy import OffPolicyLoop
from drlzoo.loops.on_policy import OnPolicyLoop
from drlzoo.protocols import Agent

StorageFactory = Callable[[Any, gym.Space, gym.Space, torch.device, int], Any]

BOX: tuple[type[gym.Space], ...] = (gym.spaces.Box,)
DISCRETE: tuple[type[gym.Space], ...] = (gym.spaces.Discrete,)
BOTH = DISCRETE + BOX


@dataclass(frozen=True)
class AlgoSpec:
    config: type
    agent: Callable[..., Agent]
    action_spaces: tuple[type[gym.Space], ...]  # the action space types it handles
    loop: type[LoopBase]
    storage: StorageFactory
    image_obs: bool = True  # False: flat observations only (an algorithm without a CNN torso)


# Replay-based learners over one env, and rollout-based ones over a vector env.
def _off_policy(config: type, agent: Callable[..., Agent], spaces: tuple[type[gym.Space], ...]
                ) -> AlgoSpec:
    return AlgoSpec(config, agent, spaces, OffPolicyLoop, make_replay_buffer)


def _on_policy(config: type, agent: Callable[..., Agent]) -> AlgoSpec:
    return AlgoSpec(config, agent, BOTH, OnPolicyLoop, make_rollout)


ALGOS: dict[str, AlgoSpec] = {
    "ddpg": _off_policy(DDPGConfig, DDPG, BOX),
    "td3": _off_policy(TD3Config, TD3, BOX),
    "td3_paper": _off_policy(TD3Config, TD3, BOX),
    "sac": _off_policy(SACConfig, SAC, BOX),
    # Continuous Q-learning: one network whose greedy action is known in closed form.
    "naf": _off_policy(NAFConfig, NAF, BOX),
    # One agent, five presets (configs/algo/*.yaml); every switch composes with every other.
    "dqn": _off_policy(DQNConfig, DQN, DISCRETE),
    "double_dqn": _off_policy(DQNConfig, DQN, DISCRETE),
    "dueling_dqn": _off_policy(DQNConfig, DQN, DISCRETE),
    "per_dqn": _off_policy(DQNConfig, DQN, DISCRETE),
    # Rainbow's non-distributional parts together (configs/algo/rainbow_lite.yaml).
    "rainbow_lite": _off_policy(DQNConfig, DQN, DISCRETE),
    # Recurrent Q-learning from windows of consecutive steps (sequence replay).
    "drqn": AlgoSpec(DRQNConfig, DRQN, DISCRETE, OffPolicyLoop, make_sequence_buffer),
    "a2c": _on_policy(A2CConfig, A2C),
    "trpo": _on_policy(TRPOConfig, TRPO),
    "ppo": _on_policy(PPOConfig, PPO),
    # A2C's update by Hogwild worker processes into shared parameters: the third loop. The
    # storage is one worker's rollout store (each worker makes its own).
    "a3c": AlgoSpec(A3CConfig, A3C, BOTH, AsyncLoop, make_rollout),
}


def spec_of(name: str) -> AlgoSpec:
    if name not in ALGOS:
        raise ConfigError(f"unknown algo {name!r}; valid: {', '.join(sorted(ALGOS))}")
    return ALGOS[name]


def _kind(space: type[gym.Space]) -> str:
    return {gym.spaces.Box: "continuous (Box)", gym.spaces.Discrete: "discrete (Discrete)"}.get(
        space, space.__name__
    )


def check_spaces(name: str, obs_space: gym.Space, action_space: gym.Space, env_id: str) -> None:
    """Refuse an env whose spaces the algorithm cannot handle, naming what would work."""
    spec = spec_of(name)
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
    return spec_of(algo_cfg.name).agent(algo_cfg, obs_space, action_space, device, seed)


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore and the resolvers the YAMLs use
    (idempotent)."""
    if not OmegaConf.has_resolver("env_name"):
        OmegaConf.register_new_resolver("env_name", env_short_name)
    if not OmegaConf.has_resolver("sweep_variant"):
        OmegaConf.register_new_resolver("sweep_variant", sweep_variant)
    # Each store converts a dataclass to a structured config (0.1-0.3 s for all of them),
    # and a command composes two or three times: only a schema the ConfigStore does not hold
    # already is stored (a new ALGOS entry, e.g. a plug-in's, or one a launcher's restored
    # ConfigStore lacks).
    cs = ConfigStore.instance()
    wanted: dict[tuple[str | None, str], type] = {(None, "drlzoo_schema"): TrainConfig}
    wanted.update({("schema/algo", name): spec.config for name, spec in ALGOS.items()})
    for (group, name), node in wanted.items():
        if _stored_schema(cs, group, name) is not node:
            cs.store(group=group, name=name, node=node)


def _stored_schema(cs: ConfigStore, group: str | None, name: str) -> type | None:
    """The dataclass the ConfigStore holds as ``group/name``, or None."""
    repo: Any = cs.repo
    for part in group.split("/") if group else []:
        repo = repo.get(part, {})
    entry = repo.get(f"{name}.yaml")
    return None if entry is None else OmegaConf.get_type(entry.node)


def load_train_config(data: dict[str, Any]) -> TrainConfig:
    """Rebuild a typed TrainConfig (with its algo dataclass) from a plain dict, e.g. the
    resolved config stored in a checkpoint."""
    spec = spec_of(data["algo"]["name"])
    rest = {k: v for k, v in data.items() if k != "algo"}
    node = OmegaConf.merge(OmegaConf.structured(TrainConfig), rest)
    node.algo = OmegaConf.merge(OmegaConf.structured(spec.config), data["algo"])
    cfg = OmegaConf.to_object(node)
    assert isinstance(cfg, TrainConfig)
    return cfg
