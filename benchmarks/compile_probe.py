"""Lever probe (issue 18): TD3's update under ``torch.compile``, against the update as it
ships, in one process, interleaved.

    python benchmarks/compile_probe.py --reps 5 --updates 100
    python benchmarks/compile_probe.py --variants agent whole --cpp-wrapper

TD3 on HalfCheetah at the speed table's sizes (256-256, batch 256), built as the trainer
builds it, its replay filled with 3,000 random steps, one fixed batch. The variants of one
update, each timed over ``--updates`` calls per rep, the variants alternating:

- ``agent``: ``TD3.update`` as it ships (eager, FlatAdam's fused step);
- ``eager``: the same update written out here, the smoothing noise drawn outside the loss
  (so that the loss is a pure function of tensors, as a compiled region needs);
- ``compiled``: that update with the critic loss and the actor loss each under
  ``torch.compile`` (inductor, ``dynamic=False``; AOTAutograd compiles each loss's
  backward too). Backward is called eagerly, FlatAdam steps eagerly;
- ``whole_eager`` and ``whole``: the *whole* update as two functions, a critic step (target,
  loss, gradient by ``torch.func.grad_and_value``, Adam written as elementwise in-place
  ops) and an actor step (loss, gradient, Adam, both Polyak lerps), run eagerly and under
  ``torch.compile(fullgraph=True)``: every kernel of an update in two compiled graphs, the
  form in which inductor can fuse all the elementwise work and no op is dispatched from
  Python. It runs on its own copies of the networks (not views of a flat buffer: parameter
  views that a graph mutates are what made inductor refuse ``_fused_adam_`` on them).
  Its arithmetic is Adam's, not bitwise torch's fused kernel.

``--mode`` is passed to ``torch.compile`` (e.g. ``max-autotune-no-cudagraphs``, which also
times inductor's C++ GEMM templates against ATen's); ``--cpp-wrapper`` sets inductor's
``cpp_wrapper`` (the generated graph called from C++ instead of a Python wrapper).
Prints the compile time, the median ms per update of each variant, and dynamo's graph
count (2 graphs per compiled variant = no recompilation).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import machine, replay_agent

SPEC = ["algo=td3", "env=HalfCheetah", "algo.hidden_sizes=[256,256]", "algo.batch_size=256"]
VARIANTS = ("agent", "eager", "compiled", "whole_eager", "whole")



class WholeUpdate:
    """TD3's update as two pure-tensor steps on private copies of the agent's networks:
    ``critic_step`` (target with smoothing, clipped double-Q loss, gradient, Adam) and
    ``actor_step`` (deterministic policy gradient, Adam, both targets' lerp), TD3
    Algorithm 1's lines in the order the agent runs them."""

    def __init__(self, agent: Any, cfg: Any, batch: Any) -> None:
        import torch

        from drlzoo.nets import DeterministicActor, QEnsemble
        from drlzoo.ops.targets import make_target

        obs_dim, act_dim = batch.obs.shape[-1], batch.action.shape[-1]
        self.actor = DeterministicActor(obs_dim, act_dim, cfg.hidden_sizes)
        self.critic = QEnsemble(obs_dim, act_dim, cfg.hidden_sizes, n=2)
        self.actor.load_state_dict(agent.actor.state_dict())
        self.critic.load_state_dict(agent.critic.state_dict())
        self.actor_t, self.critic_t = make_target(self.actor), make_target(self.critic)
        self.p = {n: dict(m.named_parameters()) for n, m in
                  (("a", self.actor), ("c", self.critic), ("at", self.actor_t),
                   ("ct", self.critic_t))}
        self.m = {n: {k: torch.zeros_like(v) for k, v in self.p[n].items()} for n in "ac"}
        self.v = {n: {k: torch.zeros_like(v) for k, v in self.p[n].items()} for n in "ac"}
        self.t = {n: torch.zeros(()) for n in "ac"}
        self.lr = {"a": cfg.actor_lr, "c": cfg.critic_lr}
        self.cfg, self.batch = cfg, batch
        self.generator = torch.Generator().manual_seed(0)
        self.updates = 0

    def adam_(self, net: str, grads: dict[str, Any]) -> None:
        """Adam (Kingma & Ba 2015, Algorithm 1) as elementwise in-place ops."""
        b1, b2, eps = 0.9, 0.999, 1e-8
        t = self.t[net].add_(1)
        bc1, bc2 = 1 - b1**t, 1 - b2**t
        for k, p in self.p[net].items():
            g, m, v = grads[k], self.m[net][k], self.v[net][k]
            m.mul_(b1).add_(g, alpha=1 - b1)
            v.mul_(b2).addcmul_(g, g, value=1 - b2)
            p.sub_(self.lr[net] * m / bc1 / (v.sqrt() / bc2.sqrt()).add_(eps))

    def critic_step(self, obs: Any, action: Any, reward: Any, terminated: Any, discount: Any,
                    next_obs: Any, weights: Any, noise: Any) -> Any:
        import torch
        from torch.func import functional_call, grad_and_value

        cfg, p = self.cfg, self.p
        with torch.no_grad():
            smooth = (noise * cfg.policy_noise).clamp(-cfg.noise_clip, cfg.noise_clip)
            next_a = (functional_call(self.actor_t, p["at"], (next_obs,)) + smooth).clamp(-1, 1)
            next_q = functional_call(self.critic_t, p["ct"], (next_obs, next_a)).min(0).values
            y = reward + discount * (1.0 - terminated) * next_q

        def loss(params: dict[str, Any]) -> Any:
            td = functional_call(self.critic, params, (obs, action)) - y.unsqueeze(0)
            return (weights * td.pow(2)).mean(dim=-1).sum()

        grads, value = grad_and_value(loss)({k: v.detach() for k, v in p["c"].items()})
        with torch.no_grad():
            self.adam_("c", grads)
        return value.detach()

    def actor_step(self, obs: Any) -> Any:
        import torch
        from torch.func import functional_call, grad_and_value

        critic = {k: v.detach() for k, v in self.p["c"].items()}  # the actor's loss only

        def loss(params: dict[str, Any]) -> Any:
            action = functional_call(self.actor, params, (obs,))
            return -functional_call(self.critic, critic, (obs, action))[0].mean()

        grads, value = grad_and_value(loss)({k: v.detach() for k, v in self.p["a"].items()})
        with torch.no_grad():
            self.adam_("a", grads)
            for online, target in (("c", "ct"), ("a", "at")):
                torch._foreach_lerp_(list(self.p[target].values()),
                                     list(self.p[online].values()), self.cfg.tau)
        return value.detach()

    def _run(self, critic_step: Any, actor_step: Any) -> None:
        import torch

        b = self.batch
        noise = torch.randn(b.action.shape, generator=self.generator)
        critic_step(b.obs, b.action, b.reward, b.terminated, b.discount, b.next_obs,
                    b.weights, noise)
        self.updates += 1
        if self.updates % self.cfg.policy_delay == 0:
            actor_step(b.obs)

    def run_eager(self) -> None:
        self._run(self.critic_step, self.actor_step)

    def compiled(self, mode: dict[str, str]) -> Any:
        import torch

        c = torch.compile(self.critic_step, dynamic=False, fullgraph=True, **mode)
        a = torch.compile(self.actor_step, dynamic=False, fullgraph=True, **mode)
        return lambda: self._run(c, a)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--updates", type=int, default=100)
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    p.add_argument("--mode", default=None, help="torch.compile mode (default: inductor's)")
    p.add_argument("--cpp-wrapper", action="store_true", help="inductor's cpp_wrapper")
    args = p.parse_args()

    import torch
    import torch._dynamo
    import torch._inductor.config

    torch._inductor.config.cpp_wrapper = args.cpp_wrapper
    mode = {} if args.mode is None else {"mode": args.mode}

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

    compiled = (torch.compile(critic_loss, dynamic=False, **mode),
                torch.compile(actor_loss, dynamic=False, **mode))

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

    whole = WholeUpdate(agent, cfg, batch)
    whole_c = whole.compiled(mode)
    variants = {"agent": lambda: agent.update(batch),
                "eager": lambda: update((critic_loss, actor_loss)),
                "compiled": lambda: update(compiled),
                "whole_eager": whole.run_eager, "whole": whole_c}
    variants = {k: variants[k] for k in args.variants}
    compile_s: dict[str, float] = {}
    for k, f in variants.items():  # the first calls of a compiled variant compile it
        t = time.perf_counter()
        for _ in range(4):
            f()
        compile_s[k] = time.perf_counter() - t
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
    print(f"compile mode {args.mode or 'default'}, cpp_wrapper {args.cpp_wrapper}; first 4 "
          "updates: " + ", ".join(f"{k} {v:.1f} s" for k, v in compile_s.items())
          + f"; dynamo: {dict(torch._dynamo.utils.counters['stats'])}")
    for k, v in ms.items():
        print(f"{k:9s} median {statistics.median(v):.3f} ms/update  reps: "
              + ", ".join(f"{x:.2f}" for x in v))


if __name__ == "__main__":
    main()
