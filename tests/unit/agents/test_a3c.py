"""A3C (Mnih et al. 2016, "Asynchronous Methods for Deep Reinforcement Learning", Sec. 4 and
Algorithm S3) against the three bugs A3C ports are known for, and against A2C:

- shared RMSProp (Sec. 4, Supplementary 7): the statistics and the step count live in
  shared memory before any worker starts, so two worker processes step the same tensors,
  not private copies made lazily after the fork;
- one torch thread per worker;
- each worker's update is A2C's update (``a2c_step``) at its copy theta', applied to theta:
  with one worker its first update equals A2C's on the same rollout, bit for bit.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import torch.multiprocessing as mp

from drlzoo.agents.a2c import A2C, A2CConfig
from drlzoo.agents.a3c import A3C, A3CConfig
from drlzoo.buffers.rollout import make_rollout
from drlzoo.config import TrainConfig
from drlzoo.loops.asynchronous import AsyncLoop, WorkerEnv, collect, worker_seed
from drlzoo.runs.lifecycle import build
from drlzoo.runs.logger import RunLogger
from tests.conftest import train_config

CPU = torch.device("cpu")
OBS = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
ACTIONS = gym.spaces.Discrete(2)
A2C_VALUES: dict[str, Any] = dict(
    name="a2c", num_envs=1, n_steps=5, gamma=0.99, gae_lambda=1.0, hidden_sizes=[16],
    lr=0.0007, ent_coef=0.01, vf_coef=0.5, max_grad_norm=40.0, rms_prop_alpha=0.99,
    rms_prop_eps=0.1,
)


def a3c_config(**overrides: Any) -> A3CConfig:
    return A3CConfig(**{**A2C_VALUES, "name": "a3c", "workers": 2, **overrides})


def step_once(index: int, shared: dict[str, Any], cfg: A3CConfig, grad: torch.Tensor,
              after: Any, done: Any, results: Any) -> None:
    """A worker process: attach to the shared state, wait for ``after`` (the other worker's
    step), apply ``grad`` with the shared RMSprop, report what it saw before and after."""
    torch.set_num_threads(1)
    agent = A3C(cfg, OBS, ACTIONS, CPU, seed=100 + index)  # its own init: sync overwrites it
    agent.attach(shared)
    if after is not None:
        assert after.wait(120)
    opt = agent.optimizer
    # Sent back as numpy arrays: a tensor would travel as a handle to this process's memory,
    # which ends with it.
    before = (opt.square_avg.numpy().copy(), opt.steps, opt.flat.numpy().copy())
    agent.sync()  # theta' <- theta, as before each rollout
    opt.grads.copy_(grad)  # the gradient the worker computed at its copy
    opt.step()
    results.put((index, *before, opt.square_avg.numpy().copy(), opt.steps,
                 opt.flat.numpy().copy(), opt.square_avg.is_shared() and opt.flat.is_shared()))
    done.set()


def test_two_worker_processes_step_the_same_shared_parameters_and_statistics() -> None:
    cfg = a3c_config()
    torch.manual_seed(0)
    main = A3C(cfg, OBS, ACTIONS, CPU, seed=1)
    torch.manual_seed(0)
    reference = A3C(cfg, OBS, ACTIONS, CPU, seed=1)  # the same two steps, in one process
    theta0 = main.optimizer.flat.clone()
    shared = main.share_memory_()
    g = torch.Generator().manual_seed(3)
    grads = [torch.randn(theta0.shape, generator=g) for _ in range(2)]

    ctx = mp.get_context("spawn")
    results, done = ctx.Queue(), [ctx.Event(), ctx.Event()]
    procs = [ctx.Process(target=step_once, args=(i, shared, cfg, grads[i],
                                                 done[0] if i == 1 else None, done[i], results))
             for i in range(2)]
    for p in procs:
        p.start()
    seen = {r[0]: [torch.as_tensor(x) if isinstance(x, np.ndarray) else x for x in r[1:]]
            for r in (results.get(timeout=120) for _ in procs)}
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    (sq0_before, n0_before, flat0_before, sq0, n0, flat0, shared0) = seen[0]
    (sq1_before, n1_before, flat1_before, sq1, n1, flat1, shared1) = seen[1]
    assert shared0 and shared1

    # One storage: worker 1 started from what worker 0 left, statistics and step count
    # included, and the main process sees both steps.
    assert n0_before == 0 and torch.equal(sq0_before, torch.zeros_like(theta0))
    assert torch.equal(flat0_before, theta0)
    assert torch.equal(sq1_before, sq0) and n1_before == n0 == 1
    assert torch.equal(flat1_before, flat0) and not torch.equal(flat0, theta0)
    assert n1 == 2 and main.optimizer.steps == 2
    assert torch.equal(main.optimizer.square_avg, sq1)
    assert torch.equal(main.optimizer.flat, flat1)
    # The parameters the main process evaluates with are the shared ones.
    assert torch.equal(torch.cat([p.detach().reshape(-1) for p in main.policy.parameters()]),
                       flat1[: sum(p.numel() for p in main.policy.parameters())])
    # Both steps, as one optimizer would take them one after the other.
    for grad in grads:
        reference.optimizer.grads.copy_(grad)
        reference.optimizer.step()
    assert torch.equal(main.optimizer.square_avg, reference.optimizer.square_avg)
    assert torch.equal(main.optimizer.flat, reference.optimizer.flat)


def test_with_one_worker_the_first_update_equals_a2cs_on_the_same_rollout() -> None:
    """Algorithm S3 with one actor-learner is A2C with one env: the worker's rollout, its
    gradient at theta' and its shared-RMSprop step of theta give A2C's parameters exactly."""
    env = gym.make("CartPole-v1")
    torch.manual_seed(0)
    a2c = A2C(A2CConfig(**A2C_VALUES), env.observation_space, env.action_space, CPU, seed=5)
    torch.manual_seed(0)
    main = A3C(a3c_config(workers=1), env.observation_space, env.action_space, CPU, seed=5)
    shared = main.share_memory_()
    seed = worker_seed(0, 0, 0)
    worker = A3C(a3c_config(workers=1), env.observation_space, env.action_space, CPU, seed)
    worker.attach(shared)
    rollout = make_rollout(worker.cfg, env.observation_space, env.action_space, CPU, seed)
    last_value, _ = collect(worker, WorkerEnv(env, seed), rollout, worker.cfg.n_steps)
    rollout.compute_returns_and_advantages(last_value, 0.99, 1.0)
    batch = rollout.get()
    assert len(batch) == 5  # CartPole does not end within 5 steps of a reset

    worker_metrics = worker.update(batch)
    a2c_metrics = a2c.update(batch)

    for a, b in zip(a2c.policy.parameters(), main.policy.parameters(), strict=True):
        assert torch.equal(a, b)
    for a, b in zip(a2c.value.parameters(), main.value.parameters(), strict=True):
        assert torch.equal(a, b)
    assert torch.equal(a2c.optimizer.square_avg, main.optimizer.square_avg)
    assert a2c.optimizer.steps == main.optimizer.steps == 1
    assert all(torch.equal(a2c_metrics[k], worker_metrics[k]) for k in a2c_metrics)
    # theta' stays as it was until the worker's next sync (Algorithm S3).
    assert not torch.equal(worker.optimizer.local, main.optimizer.flat)
    worker.sync()
    assert torch.equal(worker.optimizer.local, main.optimizer.flat)
    env.close()


def run_loop(tc: TrainConfig, run_dir: Path) -> tuple[AsyncLoop, torch.Tensor]:
    """Build the run of ``tc`` and run the real loop in this process (also for the Ray
    backend's test); returns the loop (its agent, its state) and theta before training."""
    env, eval_env, agent, storage = build(tc, CPU)
    theta0 = agent.optimizer.flat.clone()
    logger = RunLogger(run_dir, tc.total_steps, progress=False)
    loop = AsyncLoop(tc, agent, env, eval_env, storage, logger, CPU)
    try:
        loop.run()
    finally:
        logger.close()
        env.close()
        eval_env.close()
    return loop, theta0


def test_the_loop_runs_one_torch_thread_per_worker_and_shares_obs_statistics(
    tmp_path: Path,
) -> None:
    """A short run of the real loop in this process: two spawned workers, each with one torch
    thread; they learn into the main process's parameters and observation statistics, and
    none is left running afterwards."""
    tc = train_config("algo=a3c", "env=CartPole", "algo.workers=2", "algo.hidden_sizes=[16]",
                      "algo.normalize_obs=true", "total_steps=400", "eval.every=0",
                      "eval.episodes=1", "log.every=100", "log.progress=false")
    loop, theta0 = run_loop(tc, tmp_path)
    s, agent = loop.state, loop.agent
    assert loop.worker_threads == [1, 1]
    assert 400 <= s.step < 400 + 2 * 5 and s.updates >= 400 // 5
    assert 0 < agent.optimizer.steps <= s.updates  # Hogwild: a rare race may lose a count
    assert not torch.equal(agent.optimizer.flat, theta0)
    assert agent.obs_norm is not None and agent.obs_norm.rms.count > 200  # both workers' steps
    assert s.eval_rounds == 1 and s.episodes > 0
    assert len(loop.worker_pids) == 2 and not loop.workers._procs  # type: ignore[attr-defined]
    for pid in loop.worker_pids:
        assert not Path(f"/proc/{pid}").exists() or " Z " in Path(f"/proc/{pid}/stat").read_text()


def test_a3c_config_is_a2cs_plus_workers_and_backend_and_ray_address() -> None:
    cfg = train_config("algo=a3c", "env=CartPole").algo
    assert isinstance(cfg, A3CConfig)
    assert set(asdict(cfg)) - set(A2CConfig.__dataclass_fields__) == {"workers", "backend",
                                                                       "ray_address"}
