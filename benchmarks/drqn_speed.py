"""DRQN's update speed next to DQN's, one torch thread, in one run.

    python benchmarks/drqn_speed.py --reps 3

Each measurement is a fresh subprocess that builds the agent as the trainer does
(``algo=<a> env=CartPoleNoVel`` with its tuned values, ``threads=1``), fills its storage with
5,000 random-policy steps and times ``--updates`` gradient steps, each on a freshly sampled
batch (sampling included). The variants alternate (A B C A B C ...) so that drift in a shared
machine's speed hits all of them, and the report quotes medians.

- ``drqn``: 32 windows x seq_len 10, the LSTM unrolled by one ``nn.LSTM`` call per window;
- ``drqn_gru``: the same with ``algo.cell=gru``;
- ``drqn_burn_in``: ``algo.stored_state=true algo.burn_in=4`` (two calls: burn-in, then the
  rest);
- ``dqn_b32``: DQN at batch 32 on the same observations with the same MLP torso ([64]);
- ``dqn``: DQN with its own CartPole values (batch 64, [256, 256]).

Results go to ``benchmarks/results/drqn_speed.md``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine, replay_agent

RESULTS = Path(__file__).resolve().parent / "results"

VARIANTS: dict[str, list[str]] = {
    "drqn": ["algo=drqn"],
    "drqn_gru": ["algo=drqn", "algo.cell=gru"],
    "drqn_burn_in": ["algo=drqn", "algo.stored_state=true", "algo.burn_in=4"],
    "dqn_b32": ["algo=dqn", "algo.batch_size=32", "algo.hidden_sizes=[64]"],
    "dqn": ["algo=dqn"],
}


def measure(variant: str, updates: int) -> dict:
    """Updates/s of one variant, in this process."""
    tc, _env, agent, storage, _ = replay_agent([*VARIANTS[variant], "env=CartPoleNoVel"], 5000)
    batch_size = tc.algo.batch_size
    for _ in range(20):  # warm-up: allocator, oneDNN primitives
        agent.update(storage.sample(batch_size))
    t = time.perf_counter()
    for _ in range(updates):
        agent.update(storage.sample(batch_size))
    dt = time.perf_counter() - t
    steps = getattr(tc.algo, "seq_len", 1)
    return {"variant": variant, "updates_per_s": updates / dt, "batch": batch_size,
            "seq_len": steps, "ms_per_update": 1e3 * dt / updates}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--updates", type=int, default=500)
    p.add_argument("--one", choices=list(VARIANTS), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(measure(args.one, args.updates)))
        return
    root = Path(__file__).resolve().parent.parent
    rates: dict[str, list[float]] = {v: [] for v in VARIANTS}
    for rep in range(args.reps):
        for v in VARIANTS:
            out = subprocess.run([sys.executable, __file__, "--one", v, "--updates",
                                  str(args.updates)], capture_output=True, text=True, cwd=root)
            if out.returncode != 0:
                raise RuntimeError(out.stderr[-3000:])
            rec = json.loads(out.stdout.strip().splitlines()[-1])
            rates[v].append(rec["updates_per_s"])
            print(f"rep {rep} {v}: {rec['updates_per_s']:.0f} updates/s", flush=True)
    med = {v: statistics.median(r) for v, r in rates.items()}
    lines = [
        "# DRQN update speed next to DQN's",
        "",
        f"- Command: `python benchmarks/drqn_speed.py --reps {args.reps} --updates "
        f"{args.updates}`; drlzoo commit {git_commit()}",
        f"- Machine: {machine()}; one torch thread; CartPoleNoVel (2 observations)",
        "- Each rate: updates per second over the timed updates, a fresh batch sampled for "
        "each (sampling included); the median of the reps, which alternate between variants.",
        "",
        "| variant | overrides | batch | updates/s (median) | per rep | ms per update "
        "| vs DQN at batch 32 |",
        "|---|---|---|---|---|---|---|",
    ]
    for v, r in rates.items():
        overrides = " ".join(VARIANTS[v])
        batch = "32 x 10 steps" if v.startswith("drqn") else ("32" if v == "dqn_b32" else "64")
        lines.append(f"| {v} | `{overrides}` | {batch} | {med[v]:.0f} "
                     f"| {', '.join(f'{x:.0f}' for x in r)} | {1e3 / med[v]:.2f} "
                     f"| {med[v] / med['dqn_b32']:.2f}x |")
    lines.append("")
    (RESULTS / "drqn_speed.md").write_text("\n".join(lines))
    print((RESULTS / "drqn_speed.md").read_text())


if __name__ == "__main__":
    main()
