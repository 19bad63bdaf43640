"""Where an on-policy agent's env step goes: acting, env, storage, update and the loop.

    python benchmarks/profile_rollout.py            # TRPO and PPO on HalfCheetah, A2C on CartPole

Issue 18 asks, for a speed goal not reached (TRPO: 1.25x SB3 against 1.5x), where the time
goes. An on-policy step is mostly not the update: at one env, each of the rollout's 2,048
steps pays one policy forward at batch 1, one env step and one storage write, and the
update runs once per rollout. For each spec (``algo=... env=...`` overrides; by default
``speed.py``'s own settings), one training run of ``--steps`` env steps in this process,
one torch thread, ``eval.every=0``, with timers around:

- **acting:** ``agent.step`` (the policy's sample and log-probability; observation
  statistics where enabled);
- **env:** ``envs.step`` (the vector env, its sub-envs and their wrappers);
- **storage:** ``storage.add``;
- **values + GAE:** the batched value pass after each rollout and
  ``compute_returns_and_advantages``;
- **update:** ``agent.update`` (and, where the agent has them, its ``policy_step`` and
  ``value_step`` separately);
- **loop:** the rest of ``OnPolicyLoop.run``: turning observations into tensors, the
  action clip, episode bookkeeping, logging.

Each share is of the loop's wall time (start-up, the final evaluation and the final
checkpoint excluded); the microseconds are per env step. A timer costs about a
microsecond per call, which the loop's share absorbs. **Floor:** the env alone, stepped
with the same vector env and zero actions for 2,000 steps in the same process: no
implementation can step faster than that.

The report goes to ``benchmarks/results/profile_rollout.md``.
"""

from __future__ import annotations

import argparse
import functools
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine

RESULTS = Path(__file__).resolve().parent / "results"
PARTS = ("acting", "env", "storage", "values + GAE", "update", "loop")


def speed_specs() -> dict[str, list[str]]:
    """``speed.py``'s drlzoo overrides for its on-policy MuJoCo/CartPole specs."""
    from benchmarks import speed

    return {s.key: speed.drlzoo_overrides(s) for s in speed.SPECS.values()
            if s.key in ("trpo", "ppo", "a2c")}


def profile(spec: list[str], steps: int) -> dict[str, Any]:
    """Seconds per part of one training run of ``spec`` (see the module doc)."""
    import numpy as np
    import torch
    from tests.conftest import compose_config, train_config

    from drlzoo.buffers.rollout import RolloutBuffer
    from drlzoo.envs.make import make_vector_env
    from drlzoo.loops.on_policy import OnPolicyLoop
    from drlzoo.registry import spec_of
    from drlzoo.runs.lifecycle import train

    torch.set_num_threads(1)
    spent: dict[str, float] = defaultdict(float)

    def timed(part: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[part] += time.perf_counter() - t
        return wrapper

    overrides = [*spec, f"total_steps={steps}", "seed=0", "threads=1", "eval.every=0",
                 "eval.episodes=1", "checkpoint.every=0", "log.progress=false"]
    cfg = compose_config(*overrides)
    agent_cls: Any = spec_of(cfg.algo.name).agent
    patches: list[tuple[Any, str, str]] = [
        (agent_cls, "step", "acting"), (agent_cls, "update", "update"),
        (agent_cls, "values", "values + GAE"),
        (RolloutBuffer, "add", "storage"),
        (RolloutBuffer, "compute_returns_and_advantages", "values + GAE"),
        (OnPolicyLoop, "run", "total"),
        # The final evaluation and checkpoint run inside ``run``: not a training step's.
        (OnPolicyLoop, "finish", "finish"),
    ]
    for name in ("policy_step", "value_step"):
        if hasattr(agent_cls, name):
            patches.append((agent_cls, name, f"update: {name}"))
    originals = [(owner, attr, owner.__dict__.get(attr)) for owner, attr, _ in patches]
    for owner, attr, part in patches:
        setattr(owner, attr, timed(part, getattr(owner, attr)))
    # The env's step is an instance's method: wrap it where the loop makes its env.
    import drlzoo.loops.on_policy as on_policy_module

    def make_timed_env(*args: Any, **kwargs: Any) -> Any:
        envs = make_vector_env(*args, **kwargs)
        envs.step = timed("env", envs.step)
        return envs

    on_policy_module.make_vector_env = make_timed_env
    try:
        with tempfile.TemporaryDirectory() as tmp:
            train(cfg, Path(tmp))
    finally:
        on_policy_module.make_vector_env = make_vector_env
        for owner, attr, original in originals:
            if original is None:
                delattr(owner, attr)
            else:
                setattr(owner, attr, original)
    # The floor: the same vector env alone.
    tc = train_config(*overrides)
    envs = make_vector_env(tc.env, tc.algo.num_envs, 0)
    envs.reset(seed=0)
    zeros = np.zeros(envs.action_space.shape, dtype=envs.action_space.dtype)
    t = time.perf_counter()
    for _ in range(2000):
        envs.step(zeros)
    floor = (time.perf_counter() - t) / (2000 * envs.num_envs)
    envs.close()
    total = spent.pop("total") - spent.pop("finish")
    parts = {k: v for k, v in spent.items() if not k.startswith("update: ")}
    parts["loop"] = total - sum(parts.values())
    return {"total": total, "parts": parts, "floor": floor, "steps": steps,
            "sub": {k: v for k, v in spent.items() if k.startswith("update: ")}}


def time_gae(shape: tuple[int, int], reps: int = 7) -> dict[str, float]:
    """ms per GAE backward recursion over a ``(n_steps, num_envs)`` rollout, torch's loop
    against the NumPy one the CPU uses (the same bits), interleaved, medians of ``reps``."""
    import statistics

    import torch

    from drlzoo.buffers.rollout import _backward_recursion_numpy, _backward_recursion_torch

    deltas, carry = torch.randn(shape), torch.full(shape, 0.99 * 0.95)
    times: dict[str, list[float]] = {"torch": [], "numpy": []}
    for _ in range(reps):
        for side, fn in (("torch", _backward_recursion_torch),
                         ("numpy", _backward_recursion_numpy)):
            t = time.perf_counter()
            for _ in range(20):
                fn(deltas, carry)
            times[side].append((time.perf_counter() - t) / 20 * 1e3)
    return {side: statistics.median(v) for side, v in times.items()}


def report(results: dict[str, dict[str, Any]], argv: list[str]) -> str:
    lines = [
        "# Where an on-policy env step goes",
        "",
        f"- Command: `{' '.join(['python', 'benchmarks/profile_rollout.py', *argv])}`",
        f"- drlzoo commit {git_commit()}; machine: {machine()}; one torch thread",
        "- One training run per spec (seed 0, `eval.every=0`); shares of the loop's wall "
        "time, µs per env step. Floor: the same vector env alone, zero actions, 2,000 "
        "steps.",
        "",
        "| spec | env steps/s | µs per step | " + " | ".join(PARTS) + " | env floor µs |",
        "|---|---|---|" + "---|" * len(PARTS) + "---|",
    ]
    for key, r in results.items():
        per = r["total"] / r["steps"] * 1e6
        cells = [f"{r['parts'].get(p, 0.0) / r['total']:.0%} "
                 f"({r['parts'].get(p, 0.0) / r['steps'] * 1e6:.0f})" for p in PARTS]
        lines.append(f"| {key} | {r['steps'] / r['total']:,.0f} | {per:.0f} | "
                     + " | ".join(cells) + f" | {r['floor'] * 1e6:.0f} |")
    lines += ["", "Inside the update, where the agent has the parts (µs per env step):", ""]
    for key, r in results.items():
        if r["sub"]:
            lines.append(f"- {key}: " + ", ".join(
                f"{k.removeprefix('update: ')} {v / r['steps'] * 1e6:.0f}"
                for k, v in r["sub"].items()))
    lines += ["", "GAE's backward recursion, ms per rollout (torch's loop; the NumPy loop the "
              "CPU runs, same bits; interleaved, medians of 7):", ""]
    for shape in ((2048, 1), (5, 8)):
        g = time_gae(shape)
        lines.append(f"- {shape[0]:,} steps x {shape[1]} envs: torch {g['torch']:.3f}, "
                     f"NumPy {g['numpy']:.3f}")
    lines += ["", "Specs:", ""]
    for key, r in results.items():
        lines.append(f"- {key}: `{' '.join(r['spec'])}`")
    return "\n".join(lines) + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--algos", nargs="+", default=["trpo", "ppo", "a2c"],
                   help="speed.py's spec keys (trpo, ppo, a2c)")
    p.add_argument("--steps", type=int, default=16384)
    p.add_argument("--results", type=Path, default=RESULTS)
    args = p.parse_args()
    specs = speed_specs()
    unknown = sorted(set(args.algos) - set(specs))
    if unknown:
        p.error(f"unknown --algos {unknown}; choose from {sorted(specs)}")
    results = {}
    for key in args.algos:
        r = profile(specs[key], args.steps)
        r["spec"] = specs[key]
        results[key] = r
        print(f"{key}: {args.steps / r['total']:,.0f} env steps/s", flush=True)
    args.results.mkdir(parents=True, exist_ok=True)
    path = args.results / "profile_rollout.md"
    path.write_text(report(results, sys.argv[1:]))
    print(f"report: {path}")


if __name__ == "__main__":
    main()
