"""An off-policy update in fp32 against the same update under ``precision=bf16`` (bf16
autocast, fp32 master weights), interleaved in one process.

    python benchmarks/bf16_update.py                                  # TD3 and SAC, HalfCheetah
    python benchmarks/bf16_update.py --specs "algo=td3 env=Hopper" --reps 7

Issue 18 lists bf16 autocast as a lever where the CPU multiplies bf16 natively (AMX,
AVX512-BF16). For each spec, the agent is built as the trainer builds it (one torch
thread), its replay filled with 3,000 random-policy steps and one batch sampled; each rep
then times ``--updates`` updates in fp32 and ``max(1, updates // 10)`` under
``drlzoo.ops.precision.update_autocast("bf16")`` (fewer: emulated bf16 is an order of
magnitude slower), after 3 warm-up updates of each. Prints the machine, whether its CPU has
native bf16, the median ms per update of each and their ratio.
"""

from __future__ import annotations

import argparse
import shlex
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine, replay_agent

DEFAULT_SPECS = [
    "algo=td3 env=HalfCheetah algo.batch_size=256 algo.hidden_sizes=[256,256]",
    "algo=sac env=HalfCheetah",
]


def ms_per_update(agent: Any, batch: Any, precision: str, updates: int) -> float:
    import torch

    from drlzoo.ops.precision import update_autocast

    with update_autocast(precision, torch.device("cpu")):
        for _ in range(3):
            agent.update(batch)
        t = time.perf_counter()
        for _ in range(updates):
            agent.update(batch)
    return (time.perf_counter() - t) / updates * 1e3


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--specs", nargs="+", default=DEFAULT_SPECS, help="train overrides, quoted")
    p.add_argument("--updates", type=int, default=50, help="fp32 updates per rep")
    p.add_argument("--reps", type=int, default=3)
    args = p.parse_args()

    import torch

    from drlzoo.ops.precision import native_bf16

    native = native_bf16(torch.device("cpu"))
    print(f"machine: {machine()}; commit {git_commit()}; native bf16: {native or 'none'}; "
          f"{args.reps} alternating reps, one thread")
    for spec in args.specs:
        tc, _env, agent, storage, _ = replay_agent(shlex.split(spec), 3000)
        batch = storage.sample(tc.algo.batch_size)
        ms: dict[str, list[float]] = {"fp32": [], "bf16": []}
        for _ in range(args.reps):
            ms["fp32"].append(ms_per_update(agent, batch, "fp32", args.updates))
            ms["bf16"].append(ms_per_update(agent, batch, "bf16", max(1, args.updates // 10)))
        med = {k: statistics.median(v) for k, v in ms.items()}
        print(f"{spec}: fp32 {med['fp32']:.2f} ms, bf16 {med['bf16']:.2f} ms per update, "
              f"bf16 / fp32 {med['bf16'] / med['fp32']:.1f}x; reps fp32 "
              + ", ".join(f"{x:.1f}" for x in ms["fp32"]) + "; bf16 "
              + ", ".join(f"{x:.1f}" for x in ms["bf16"]), flush=True)


if __name__ == "__main__":
    main()
