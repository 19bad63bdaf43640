"""The contract suite for the on-policy agents (A2C, TRPO, A3C), over both action spaces.

A new on-policy agent joins by adding one line to AGENTS. Its rollouts are collected as its
loop collects them: a vector env's for the on-policy loop, one worker's (one env, up to
``n_steps`` steps) for A3C's asynchronous loop.
"""

from __future__ import annotations

import io

import pytest
import torch

from drlzoo.loops.asynchronous import AsyncLoop, WorkerEnv, collect
from drlzoo.loops.on_policy import OnPolicyLoop
from drlzoo.registry import ALGOS
from drlzoo.runs.lifecycle import build
from drlzoo.runs.logger import RunLogger
from tests.conftest import train_config

AGENTS = [
    ("a2c", "CartPole", []),
    # Pendulum's tuned files (rl-zoo's) explore with gSDE; use_sde=false: the plain Gaussian.
    ("a2c", "Pendulum", []),
    ("trpo", "CartPole", ["algo.n_steps=256"]),
    ("trpo", "Pendulum", ["algo.n_steps=256"]),
    ("trpo", "Pendulum", ["algo.n_steps=256", "algo.use_sde=false"]),
    ("a2c", "Pendulum", ["algo.normalize_obs=true", "algo.normalize_reward=true",
                         "algo.use_sde=false"]),
    ("trpo", "CartPole", ["algo.n_steps=256", "algo.normalize_obs=true"]),
    ("ppo", "CartPole", ["algo.n_steps=16", "algo.batch_size=32", "algo.n_epochs=2"]),
    ("ppo", "Pendulum", ["algo.n_steps=64", "algo.batch_size=64", "algo.n_epochs=2"]),
    ("ppo", "Pendulum", ["algo.n_steps=64", "algo.batch_size=48", "algo.n_epochs=2",
                         "algo.clip_range_vf=0.2", "algo.target_kl=0.01",
                         "algo.normalize_obs=true", "algo.normalize_reward=true",
                         "algo.lr_schedule=linear", "algo.clip_range_schedule=linear",
                         "algo.use_sde=false"]),
    ("a3c", "CartPole", []),
    ("a3c", "Pendulum", ["algo.normalize_obs=true"]),
    # Frames: the Nature CNN (shared by policy and value in A2C/A3C, one each in TRPO).
    ("a2c", "Pong", ["algo.num_envs=2"]),
    ("trpo", "Pong", ["algo.num_envs=2", "algo.n_steps=16", "algo.vf_batch_size=16"]),
    ("a3c", "Pong", []),
    ("ppo", "Pong", ["algo.num_envs=2", "algo.n_steps=16", "algo.batch_size=16",
                     "algo.n_epochs=1"]),
]
# A3C's runs are asynchronous: two runs with one seed need not be equal, so the same-seed
# test leaves it out (loops/asynchronous.py). tests/unit/agents/test_a3c.py checks instead
# that one worker's update is A2C's, bit for bit.
# (Frames too: 1,024 Pong steps twice cost a minute; tests/cli/test_atari.py runs them.)
REPRODUCIBLE = [a for a in AGENTS if ALGOS[a[0]].loop is not AsyncLoop and a[1] != "Pong"]
SMALL = ["algo.hidden_sizes=[16,16]", "eval.episodes=1", "log.progress=false"]


def make(algo: str, env: str, extra: list[str], *more: str):
    tc = train_config(f"algo={algo}", f"env={env}", *SMALL, *extra, *more)
    return tc, *build(tc, torch.device("cpu"))


def rollout_batch(tc, envs, agent, rollout, tmp_path):
    """One real rollout collected by the algorithm's loop, with advantages computed."""
    if ALGOS[tc.algo.name].loop is AsyncLoop:  # one worker's rollout: its env, its steps
        last, _ = collect(agent, WorkerEnv(envs, seed=0), rollout, tc.algo.n_steps)
        rollout.compute_returns_and_advantages(last, tc.algo.gamma, tc.algo.gae_lambda)
        return rollout.get()
    logger = RunLogger(tmp_path, 10**6, progress=False)
    loop = OnPolicyLoop(tc, agent, envs, None, rollout, logger, torch.device("cpu"))
    obs, _ = envs.reset(seed=0)
    rollout.reset(fresh_episodes=True)
    n = envs.num_envs
    obs, last = loop.collect(obs, torch.zeros(n).numpy(),
                             torch.zeros(n, dtype=torch.int64).numpy())
    # collect values the observation after the rollout in the same batch as the rollout's
    torch.testing.assert_close(last, agent.values(torch.as_tensor(obs).float()))
    rollout.compute_returns_and_advantages(last, tc.algo.gamma, tc.algo.gae_lambda)
    logger.close()
    return rollout.get()


@pytest.fixture(params=AGENTS, ids=lambda p: f"{p[0]}-{p[1]}")
def setup(request, tmp_path):
    tc, envs, _eval_env, agent, rollout = make(*request.param)
    return tc, request.param, agent, rollout_batch(tc, envs, agent, rollout, tmp_path)


def test_update_runs_and_reports_finite_metrics(setup) -> None:
    _, _, agent, batch = setup
    metrics = agent.update(batch)
    assert "critic" in metrics
    assert all(torch.isfinite(v) and v.dim() == 0 for v in metrics.values())
    assert all(not v.requires_grad for v in metrics.values())


def test_policy_loss_leaves_the_value_net_alone(setup) -> None:
    """Advantages are constants: the policy objective sends no gradient into the critic
    (into the value's own parameters: a torso shared with the policy does get it)."""
    _, _, agent, batch = setup
    agent.value.zero_grad(set_to_none=True)
    agent.policy.zero_grad(set_to_none=True)
    logp = agent.policy.distribution(batch.obs).log_prob(batch.actions)
    (-(batch.advantages * logp).mean()).backward()
    shared = {id(p) for p in agent.policy.parameters()}
    own = [p for p in agent.value.parameters() if id(p) not in shared]
    assert own and all(p.grad is None or not p.grad.any() for p in own)
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.policy.parameters())


def test_state_dict_round_trips(setup) -> None:
    _, params, agent, batch = setup
    agent.update(batch)
    blob = io.BytesIO()
    torch.save(agent.state_dict(), blob)
    blob.seek(0)
    state = torch.load(blob, weights_only=True)
    _, _, _, twin, _ = make(*params, "seed=123")
    twin.load_state_dict(state)
    obs = batch.obs[:16]
    assert torch.equal(agent.act(obs, deterministic=True), twin.act(obs, deterministic=True))
    assert torch.equal(agent.act(obs), twin.act(obs))  # sampling generator restored
    m1, m2 = agent.update(batch), twin.update(batch)  # optimizer state restored too
    assert m1.keys() == m2.keys() and all(torch.equal(m1[k], m2[k]) for k in m1)


@pytest.mark.parametrize("algo,env_name,extra", REPRODUCIBLE)
def test_same_seed_same_run(algo, env_name, extra, tmp_path) -> None:
    results = []
    for i in range(2):
        tc, envs, eval_env, agent, rollout = make(algo, env_name, extra, "seed=3",
                                                  "total_steps=1024", "eval.every=0",
                                                  "log.every=256")
        logger = RunLogger(tmp_path / str(i), tc.total_steps, progress=False)
        OnPolicyLoop(tc, agent, envs, eval_env, rollout, logger, torch.device("cpu")).run()
        logger.close()
        results.append([p.detach().clone() for p in agent.policy.parameters()])
    assert all(torch.equal(a, b) for a, b in zip(*results, strict=True))


@pytest.mark.parametrize("env_name", ["CartPole", "Pendulum"])
def test_trpo_update_respects_the_trust_region(env_name, tmp_path) -> None:
    """After each TRPO update the measured mean KL <= 1.5 max_kl and the surrogate improved
    (when a step was accepted; a rejected step leaves the policy unchanged)."""
    tc, envs, _e, agent, rollout = make("trpo", env_name, ["algo.n_steps=512"])
    accepted = 0
    for i in range(4):
        batch = rollout_batch(tc, envs, agent, rollout, tmp_path / str(i))
        before = [p.detach().clone() for p in agent.policy.parameters()]
        m = agent.update(batch)
        if m["step_accepted"]:
            accepted += 1
            assert m["kl"] <= 1.5 * tc.algo.max_kl and m["surrogate_gain"] > 0
        else:
            assert all(torch.equal(a, p) for a, p in zip(before, agent.policy.parameters(),
                                                          strict=True))
    assert accepted > 0


def test_observation_statistics_update_in_rollouts_only(tmp_path) -> None:
    """Normalisation statistics move while collecting, stay frozen while acting for an
    evaluation, and travel in the agent's state_dict."""
    tc, envs, _e, agent, rollout = make("a2c", "Pendulum", ["algo.normalize_obs=true"])
    rollout_batch(tc, envs, agent, rollout, tmp_path)
    rms = agent.obs_norm.rms
    assert rms.count > 40 and not torch.all(rms.mean == 0)
    frozen = {k: v.clone() for k, v in rms.state_dict().items()}
    agent.act(torch.randn(5, 3) * 100, deterministic=True)
    agent.values(torch.randn(5, 3) * 100)
    assert all(torch.equal(frozen[k], v) for k, v in rms.state_dict().items())
    assert torch.equal(agent.state_dict()["obs_norm"]["rms.mean"], rms.mean)
