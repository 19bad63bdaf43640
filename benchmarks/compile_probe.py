"""Lever probe (issue 18): TD3's update with its two losses under ``torch.compile``, against
the same update in eager mode, in one process, interleaved.

    python benchmarks/compile_probe.py --reps 5 --updates 100

TD3 on HalfCheetah at the speed table's sizes (256-256, batch 256), built as the trainer
builds it, its replay filled with 3,000 random steps, one fixed batch. Three variants of
one update, each timed over ``--updates`` calls per rep, the variants alternating:

- ``agent``: ``TD3.update`` as it ships;
- ``eager``: the same update written out here, the smoothing noise drawn outside the loss
  (so that the loss is a pure function of tensors, as a compiled region needs);
- ``compiled``: that update with the critic loss and the actor loss each under
  ``torch.compile`` (inductor, ``dynamic=False``; AOTAutograd compiles each loss's
  backward too). Backward is called eagerly, FlatAdam steps eagerly.

The whole step (losses, backward and the optimizer step in one graph) does not compile:
inductor refuses ``_fused_adam_`` on parameter views ("mutating a non-functional tensor
with a functional tensor is not allowed"), which is why this probe compiles the losses.
Prints the compile time, the median ms per update of each variant, and dynamo's graph
count (2 graphs = no recompilation).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import machine, replay_agent

SPEC = ["algo=td3", "env=HalfCheetah", "algo.hidden_sizes=[256,256]", "algo.batch_size=256"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--updates", type=int, default=100)
    args = p.parse_args()

    import torch
    import torch._dynamo

    from drlzoo.agents.common import bellman_target, frozen, optimize
    from drlzoo.ops.targets import soft_update_

    _tc, _env, agent, storage, _ = replay_agent(SPEC, 3000)
    batch = storage.sample(256)
    cfg = agent.cfg

    def critic_loss(obs, action, reward, terminated, discount, next_obs, weights, eps):  # type: ignore[no-untyped-def]
        with torch.no_grad():
            noise = (eps * cfg.policy_noise).clamp(-cfg.noise_clip, cfg.noise_clip)
            next_action = (agent.actor_target(next_obs) + noise).clamp(-1.0, 1.0)
            next_q = agent.critic_target(next_obs, next_action).min(dim=0).values
            y = bellman_target(reward, terminated, discount, next_q)
        td = agent.critic(obs, action) - y.unsqueeze(0)
        return (weights * td.pow(2)).mean(dim=-1).sum()

    def actor_loss(obs):  # type: ignore[no-untyped-def]
        return -agent.critic.q1(obs, agent.actor(obs)).mean()

    compiled = (torch.compile(critic_loss, dynamic=False), torch.compile(actor_loss, dynamic=False))

    def update(losses) -> None:  # type: ignore[no-untyped-def]
        b = batch
        eps = torch.randn(b.action.shape, generator=agent.generator)
        optimize(agent.critic_opt, losses[0](b.obs, b.action, b.reward, b.terminated,
                                             b.discount, b.next_obs, b.weights, eps))
        agent.updates += 1
        if agent.updates % cfg.policy_delay == 0:
            with frozen(agent.critic):
                loss = losses[1](b.obs)
            optimize(agent.actor_opt, loss)
            soft_update_(agent.critic_target, agent.critic, cfg.tau)
            soft_update_(agent.actor_target, agent.actor, cfg.tau)

    t = time.perf_counter()
    for _ in range(4):
        update(compiled)
    compile_s = time.perf_counter() - t
    variants = {"agent": lambda: agent.update(batch),
                "eager": lambda: update((critic_loss, actor_loss)),
                "compiled": lambda: update(compiled)}
    for f in variants.values():
        for _ in range(20):
            f()
    ms: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(args.reps):
        for k, f in variants.items():
            t = time.perf_counter()
            for _ in range(args.updates):
                f()
            ms[k].append((time.perf_counter() - t) / args.updates * 1e3)
    print(f"machine: {machine()}; {torch.get_num_threads()} torch thread(s)")
    print(f"compile (first 4 updates): {compile_s:.1f} s; dynamo: "
          f"{dict(torch._dynamo.utils.counters['stats'])}")
    for k, v in ms.items():
        print(f"{k:9s} median {statistics.median(v):.3f} ms/update  reps: "
              + ", ".join(f"{x:.2f}" for x in v))


if __name__ == "__main__":
    main()
