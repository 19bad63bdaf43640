"""One suite over every agent. A new agent joins by adding one line to AGENTS."""

from __future__ import annotations

import copy
import io

import pytest
import torch
from torch import nn

from drlzoo.buffers import Batch
from drlzoo.loops.off_policy import OffPolicyLoop
from drlzoo.runs.lifecycle import build
from drlzoo.runs.logger import RunLogger
from tests.conftest import train_config

# (algo, env, extra overrides): small networks keep the suite fast; the maths is unchanged.
AGENTS = [
    ("ddpg", "Pendulum", ["algo.noise=gaussian"]),
    ("ddpg", "Pendulum", ["algo.noise=ou"]),
    ("td3", "Pendulum", []),
    ("sac", "Pendulum", []),
    ("sac", "HalfCheetah", []),
    ("sac", "MountainCarContinuous", []),  # gSDE (tuned file: use_sde=true)
    ("dqn", "CartPole", ["algo.target_update_interval=2"]),
    ("dqn", "CartPole", ["algo.target_update_interval=2", "algo.double=true",
                         "algo.dueling=true", "algo.prioritized=true", "algo.n_step=3"]),
    ("sac", "Pendulum", ["algo.prioritized=true", "algo.n_step=3"]),
    ("drqn", "CartPoleNoVel", ["algo.target_update_interval=2", "algo.recurrent_hidden=16"]),
    ("drqn", "CartPoleNoVel", ["algo.target_update_interval=2", "algo.recurrent_hidden=16",
                               "algo.cell=gru", "algo.double=true", "algo.dueling=true",
                               "algo.n_step=3", "algo.burn_in=2", "algo.normalize_obs=true"]),
    ("naf", "Pendulum", ["algo.noise=ou"]),
    ("naf", "Pendulum", ["algo.noise=gaussian", "algo.prioritized=true", "algo.n_step=3",
                         "algo.max_grad_norm=10"]),
    ("td3", "Pendulum", ["algo.noise=ou"]),
]
# The 2000-step determinism check: one of each family and the buffers' variants. NAF with
# one gradient step per env step: its default 5 only makes the run 5 times longer.
DETERMINISM = [AGENTS[1], AGENTS[2], AGENTS[3], AGENTS[5], AGENTS[7], AGENTS[8],
               ("naf", "Pendulum", ["algo.noise=ou", "algo.gradient_steps=1"])]
SMALL = ["algo.hidden_sizes=[32,32]", "algo.batch_size=16", "algo.buffer_size=5000"]


def make(algo: str, env: str, extra: list[str], *more: str):
    tc = train_config(f"algo={algo}", f"env={env}", *SMALL, *extra, *more)
    return tc, *build(tc, torch.device("cpu"))


def filled(agent_env, buffer, n: int = 200) -> None:
    obs, _ = agent_env.reset(seed=0)
    for _ in range(n):
        a = agent_env.action_space.sample()
        nxt, r, term, trunc, _ = agent_env.step(a)
        buffer.add(obs, a, float(r), nxt, bool(term), bool(trunc))
        obs = agent_env.reset()[0] if term or trunc else nxt


def target_pairs(agent) -> list[tuple[nn.Module, nn.Module]]:
    """(target, online) pairs, by the naming convention ``<net>_target`` / ``<net>``."""
    names = [n for n in vars(agent) if n.endswith("_target")]
    assert names, "every agent has target networks"
    return [(getattr(agent, n), getattr(agent, n.removesuffix("_target"))) for n in names]


def actor_loss(agent, batch: Batch) -> torch.Tensor:
    out = agent.actor_loss(batch)
    return out[0] if isinstance(out, tuple) else out


@pytest.fixture(params=AGENTS, ids=lambda p: f"{p[0]}-{p[1]}-{'-'.join(p[2]) or 'default'}")
def setup(request):
    algo, env_name, extra = request.param
    tc, env, _eval_env, agent, buffer = make(algo, env_name, extra)
    filled(env, buffer)
    return tc, request.param, agent, buffer


def test_update_runs_and_reports_finite_metrics(setup) -> None:
    _, _, agent, buffer = setup
    for _ in range(3):
        metrics = agent.update(buffer.sample(16))
    assert {"critic", "q_mean"} <= metrics.keys()
    assert all(torch.isfinite(v) and v.dim() == 0 for v in metrics.values())
    assert all(not v.requires_grad for v in metrics.values())


def test_actor_loss_leaves_critic_gradients_at_zero(setup) -> None:
    _, _, agent, buffer = setup
    if not hasattr(agent, "actor"):
        pytest.skip("a value-based agent has no actor loss")
    agent.critic.zero_grad(set_to_none=True)
    agent.actor.zero_grad(set_to_none=True)
    loss = actor_loss(agent, buffer.sample(16))
    loss.backward()
    for p in agent.critic.parameters():
        assert p.grad is None or torch.count_nonzero(p.grad) == 0
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.actor.parameters())
    assert all(p.requires_grad for p in agent.critic.parameters())  # unfrozen afterwards


def test_targets_get_no_gradients_and_move_only_by_the_target_update(setup) -> None:
    tc, _, agent, buffer = setup
    tau = tc.algo.tau
    moved = 0
    for _ in range(4):
        before = [copy.deepcopy(t.state_dict()) for t, _ in target_pairs(agent)]
        agent.update(buffer.sample(16))
        for (target, online), old in zip(target_pairs(agent), before, strict=True):
            assert all(p.grad is None and not p.requires_grad for p in target.parameters())
            new = target.state_dict()
            unchanged = all(torch.equal(new[k], old[k]) for k in old)
            on = online.state_dict()
            polyak = all(
                torch.allclose(new[k], (1 - tau) * old[k] + tau * on[k], atol=1e-6) for k in old
            )
            assert unchanged or polyak, "a target changed other than by soft_update_"
            moved += not unchanged
    assert moved > 0


def test_state_dict_round_trips(setup) -> None:
    _, params, agent, buffer = setup
    agent.update(buffer.sample(16))
    # Round-trip through bytes exactly as a checkpoint does; weights_only proves the state
    # holds nothing but tensors and plain containers.
    blob = io.BytesIO()
    torch.save(agent.state_dict(), blob)
    blob.seek(0)
    state = torch.load(blob, weights_only=True)
    _, _, _, twin, _ = make(*params, "seed=123")  # differently initialised
    twin.load_state_dict(state)
    sampled = buffer.sample(16)
    obs = sampled.obs[:, 0] if hasattr(sampled, "mask") else sampled.obs  # windows: 1st steps
    assert torch.equal(agent.act(obs, deterministic=True), twin.act(obs, deterministic=True))
    assert torch.equal(agent.act(obs), twin.act(obs))  # exploration RNG state restored too
    batch = buffer.sample(16)
    for _ in range(3):  # optimizer moments and counters restored: updates stay identical
        m1, m2 = agent.update(batch), twin.update(batch)
        assert m1.keys() == m2.keys() and all(torch.equal(m1[k], m2[k]) for k in m1)


class Recorder:
    """Wraps an agent and records every action and every update's metrics."""

    def __init__(self, agent) -> None:
        self.agent, self.actions, self.losses = agent, [], []

    def act(self, obs, deterministic=False):
        a = self.agent.act(obs, deterministic)
        if not deterministic:
            self.actions.append(a.clone())
        return a

    def update(self, batch):
        m = self.agent.update(batch)
        self.losses.append({k: v.clone() for k, v in m.items()})
        return m

    def reset(self, evaluation: bool = False) -> None:
        self.agent.reset(evaluation)

    def set_progress(self, fraction: float) -> None:
        self.agent.set_progress(fraction)


@pytest.mark.parametrize("algo,env_name,extra", DETERMINISM)
def test_same_seed_same_actions_and_losses_for_2000_steps(algo, env_name, extra, tmp_path) -> None:
    runs = []
    for i in range(2):
        tc, env, eval_env, agent, buffer = make(
            algo, env_name, extra, "seed=3", "total_steps=2000", "algo.learning_starts=500",
            "eval.every=0", "eval.episodes=1", "log.progress=false",
        )
        rec = Recorder(agent)
        logger = RunLogger(tmp_path / str(i), tc.total_steps, progress=False)
        OffPolicyLoop(tc, rec, env, eval_env, buffer, logger, torch.device("cpu")).run()
        logger.close()
        runs.append(rec)
    a, b = runs
    assert len(a.actions) == 1500 and len(a.losses) == len(b.losses) > 0
    assert all(torch.equal(x, y) for x, y in zip(a.actions, b.actions, strict=True))
    for la, lb in zip(a.losses, b.losses, strict=True):
        assert la.keys() == lb.keys() and all(torch.equal(la[k], lb[k]) for k in la)
