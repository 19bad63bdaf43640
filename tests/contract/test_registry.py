"""The plug point: every registered algorithm builds through its registry entry alone, its
agent satisfies its loop's protocol and its storage the storage protocol, and the layers
keep their import direction (config imports no algorithm; the command line dispatches on
no algorithm family)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import torch

from drlzoo.buffers.frames import FrameStackReplayBuffer
from drlzoo.buffers.replay import ReplayBuffer
from drlzoo.buffers.rollout import RolloutBuffer
from drlzoo.loops.off_policy import OffPolicyLoop
from drlzoo.protocols import Agent, ReplayStorage
from drlzoo.registry import ALGOS
from drlzoo.runs.lifecycle import build
from tests.conftest import train_config

SRC = Path(__file__).resolve().parents[2] / "src" / "drlzoo"


def env_for(name: str) -> str:
    """A small env with an action space the entry handles (Pendulum or CartPole)."""
    return "CartPole" if gym.spaces.Discrete in ALGOS[name].action_spaces else "Pendulum"


@pytest.mark.parametrize("name", sorted(ALGOS))
def test_every_algorithm_builds_from_its_registry_entry(name: str) -> None:
    spec = ALGOS[name]
    replay = "buffer_size" in spec.config.__dataclass_fields__
    tc = train_config(f"algo={name}", f"env={env_for(name)}",
                      *(["algo.buffer_size=100"] if replay else []))
    env, eval_env, agent, storage = build(tc, torch.device("cpu"))
    assert isinstance(tc.algo, spec.config)
    assert isinstance(agent, Agent) and isinstance(agent, spec.loop.agent_protocol)
    if spec.loop is OffPolicyLoop:
        assert isinstance(storage, ReplayStorage)
    else:
        assert isinstance(storage, RolloutBuffer)
    env.close()
    eval_env.close()


def test_both_replay_buffers_satisfy_the_storage_protocol() -> None:
    assert isinstance(ReplayBuffer(10, (3,), (1,)), ReplayStorage)
    assert isinstance(FrameStackReplayBuffer(64, (4, 8, 8)), ReplayStorage)


def test_config_imports_no_algorithm() -> None:
    code = ("import sys, drlzoo.config; "
            "bad = [m for m in sys.modules if m.startswith(('drlzoo.agents', 'drlzoo.registry'))]; "
            "assert not bad, bad")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("module", ["train.py", "runs/lifecycle.py", "runs/checkpoint.py"])
def test_the_run_machinery_dispatches_on_no_algorithm_family(module: str) -> None:
    """The registry entry says which loop and storage an algorithm has: nothing above it
    asks what kind of config or buffer it holds."""
    text = (SRC / module).read_text()
    if module == "train.py":  # the command line: `grep isinstance src/drlzoo/train.py` finds none
        assert "isinstance" not in text
    for family in ("OnPolicyConfig", "OffPolicyConfig", "ReplayBuffer", "RolloutBuffer",
                   "FrameStack", "OnPolicyLoop", "OffPolicyLoop", "agents."):
        assert family not in text, family


def test_register_configs_stores_what_the_config_store_lacks() -> None:
    """It skips schemas already stored (each store costs ~0.1 s), but not one the
    ConfigStore has lost (Hydra's launchers can replace its contents)."""
    from hydra.core.config_store import ConfigStore

    from drlzoo.registry import register_configs

    register_configs()
    algos = ConfigStore.instance().repo["schema"]["algo"]
    assert {f"{name}.yaml" for name in ALGOS} <= set(algos)
    del algos["td3.yaml"]
    register_configs()
    assert "td3.yaml" in ConfigStore.instance().repo["schema"]["algo"]
