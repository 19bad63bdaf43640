"""Where a replay agent's training step spends its time, next to the physical limit.

    python benchmarks/profile_update.py                 # TD3, SAC, DQN (the defaults below)

Issue 18: if a speed goal is not reached, the profile must say where the time goes (the
share of matmul, elementwise, optimizer, Python and env) and compare it with the physical
limit. For each spec (``algo=... env=...`` overrides), in this process with one torch
thread:

- **Env:** the mean wall time of one ``env.step`` (random actions, 2,000 steps).
- **Sample:** the mean wall time of one ``storage.sample(batch_size)``.
- **Update:** the mean wall time of one ``agent.update`` on a fixed batch (``--updates``
  of them after 30 warm-up updates), without the profiler.
- **Shares of the update**, from ``torch.profiler`` over the same number of updates: the
  *self* CPU time of every operator, grouped as matmul (``mm``, ``addmm``, ``bmm``,
  ``baddbmm``), optimizer (the fused Adam kernel, ``Optimizer.*``, the gradient-norm and
  zeroing ops) and elementwise (every other ``aten::`` operator: activations, losses,
  copies, reductions, their backward kernels), each as a share of the profiled wall time.
  The rest of the profiled wall time, outside every operator, is Python and dispatch.
  The profiler adds its own cost per operator, so these are shares, not absolute times.
- **FLOPs and the limit:** ``torch.utils.flop_counter.FlopCounterMode`` counts the
  floating-point operations of two updates, halved (matmuls and convolutions, forward and
  backward; two, so TD3's actor step, taken every other update, counts by half); the
  machine's matmul rate is measured in-process (256 x 256 x 256 fp32 ``mm``, the hidden
  size of the MuJoCo nets) and the limit is FLOPs / that rate: the time one update would
  take if every matmul ran at that rate and nothing else cost anything.

The report goes to ``benchmarks/results/profile_update.md``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine, replay_agent, time_updates

RESULTS = Path(__file__).resolve().parent / "results"
MATMUL = {"aten::mm", "aten::addmm", "aten::bmm", "aten::baddbmm", "aten::addbmm"}
OPTIMIZER_PREFIXES = ("Optimizer.", "aten::_fused_adam", "aten::_foreach_norm",
                      "aten::linalg_vector_norm", "aten::zero_", "aten::_foreach_mul_")
DEFAULT_SPECS = ["algo=td3 env=HalfCheetah", "algo=sac env=HalfCheetah",
                 "algo=dqn env=CartPole algo.batch_size=32 algo.hidden_sizes=[64,64]"]


def matmul_rate(n: int = 256, reps: int = 200) -> float:
    """FLOP/s of an n x n x n fp32 matmul on one thread."""
    import torch

    a, b = torch.randn(n, n), torch.randn(n, n)
    for _ in range(20):
        a @ b
    t = time.perf_counter()
    for _ in range(reps):
        a @ b
    return 2 * n**3 * reps / (time.perf_counter() - t)


def category(name: str) -> str | None:
    if name in MATMUL:
        return "matmul"
    if name.startswith(OPTIMIZER_PREFIXES):
        return "optimizer"
    if name.startswith("aten::"):
        return "elementwise"
    return None  # profiler ranges (autograd nodes, record_function): their ops are counted


def profile(spec: list[str], updates: int) -> dict:
    from torch.profiler import ProfilerActivity
    from torch.profiler import profile as torch_profile
    from torch.utils.flop_counter import FlopCounterMode

    tc, _env, agent, storage, env_ms = replay_agent(spec, 2000)
    batch_size = tc.algo.batch_size
    t = time.perf_counter()
    for _ in range(200):
        storage.sample(batch_size)
    sample_ms = (time.perf_counter() - t) / 200 * 1e3
    batch = storage.sample(batch_size)
    update_ms = time_updates(agent, batch, updates)
    with FlopCounterMode(display=False) as counter:  # two: TD3's actor steps every other
        agent.update(batch)
        agent.update(batch)
    flops = counter.get_total_flops() / 2
    with torch_profile(activities=[ProfilerActivity.CPU]) as prof:
        t = time.perf_counter()
        for _ in range(updates):
            agent.update(batch)
        profiled_us = (time.perf_counter() - t) * 1e6
    shares = {"matmul": 0.0, "optimizer": 0.0, "elementwise": 0.0}
    for event in prof.key_averages():
        cat = category(event.key)
        if cat is not None:
            shares[cat] += event.self_cpu_time_total / profiled_us
    shares["python"] = max(0.0, 1.0 - sum(shares.values()))
    rate = matmul_rate()
    return {"spec": " ".join(spec), "env_ms": env_ms, "sample_ms": sample_ms,
            "update_ms": update_ms, "shares": shares, "gflop": flops / 1e9,
            "matmul_gflops": rate / 1e9, "limit_ms": flops / rate * 1e3}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--specs", nargs="+", default=DEFAULT_SPECS)
    p.add_argument("--updates", type=int, default=200)
    p.add_argument("--results", type=Path, default=RESULTS)
    args = p.parse_args()
    rows = []
    for spec in args.specs:
        rec = profile(spec.split(), args.updates)
        rows.append(rec)
        s = rec["shares"]
        print(f"{spec}: update {rec['update_ms']:.2f} ms (limit {rec['limit_ms']:.2f}), "
              + ", ".join(f"{k} {v:.0%}" for k, v in s.items()), flush=True)
    lines = [
        "# Where the training step's time goes",
        "",
        f"- Command: `python benchmarks/profile_update.py --updates {args.updates} --specs "
        + " ".join(f'"{s}"' for s in args.specs) + "`",
        f"- drlzoo commit {git_commit()}; machine: {machine()}; one torch thread",
        "- env: one `env.step` with a random action plus `storage.add`; sample: one "
        "`storage.sample`; update: one `agent.update` on a fixed batch, without the profiler. "
        "Shares: self CPU time of the operators per group over the profiled wall time "
        "(`torch.profiler`); Python: the rest. GFLOP: per update, the mean of two "
        "(`FlopCounterMode`: matmuls, forward and backward). Limit: GFLOP at the measured "
        "256³ fp32 matmul rate.",
        "",
        "| spec | env ms | sample ms | update ms | matmul | elementwise | optimizer "
        "| Python, dispatch | GFLOP per update | matmul GFLOP/s | limit ms | update / limit |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        s = r["shares"]
        lines.append(
            f"| `{r['spec']}` | {r['env_ms']:.3f} | {r['sample_ms']:.3f} | {r['update_ms']:.2f} "
            f"| {s['matmul']:.0%} | {s['elementwise']:.0%} | {s['optimizer']:.0%} "
            f"| {s['python']:.0%} | {r['gflop']:.3f} | {r['matmul_gflops']:.1f} "
            f"| {r['limit_ms']:.2f} | {r['update_ms'] / r['limit_ms']:.2f} |")
    lines.append("")
    args.results.mkdir(parents=True, exist_ok=True)
    path = args.results / "profile_update.md"
    path.write_text("\n".join(lines))
    print(f"report: {path}")


if __name__ == "__main__":
    main()
