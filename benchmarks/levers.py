"""A/B of an update-speed lever: one agent's ``update`` at a git revision against the working
tree, side by side, and whether the two compute the same bits.

    python benchmarks/levers.py --name flat_adam --base 0c46da2 --reps 5

Issue 18 asks for every lever tried with its measured effect. A lever is a code change, so
the comparison is two checkouts of drlzoo: ``--base`` (a revision, checked out with
``git worktree`` into a temporary directory) and the working tree (``new``). For each spec
(``--specs``: ``algo=... env=...`` override strings), each rep runs one fresh process per
side, alternating base, new, base, new, ... so that a shared machine's drift hits both:

- the agent is built as the trainer builds it (``threads=1``), its storage filled with
  3,000 random-policy steps, and one batch sampled;
- 30 warm-up updates, then ``--updates`` timed updates on that same batch (the update
  alone: no env step, no sampling, which the lever does not touch);
- after them, a SHA-1 of every tensor in ``agent.state_dict()`` (networks, optimizer
  state, counters): equal hashes mean the lever changed the speed and not one bit of the
  run.

With ``--steps N`` a rep is instead one whole training run of N env steps (``drlzoo.train``'s
``train`` in the fresh process: the loop's acting, env stepping, replay writes and sampling
as well as the updates), for levers outside ``update``; the figure is its wall time per
1,000 env steps and the hash covers every tensor of the final checkpoint, replay buffer
included (``checkpoint.buffer=true``).

The report (``benchmarks/results/levers_<name>.md``) gives the median of each side, the
ratio new/base, and whether the hashes matched.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine, replay_agent, time_updates

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"
DEFAULT_SPECS = [
    "algo=dqn env=CartPole algo.batch_size=32 algo.hidden_sizes=[64,64]",  # SB3's DQN sizes
    "algo=dqn env=CartPole",
    "algo=td3 env=HalfCheetah",
    "algo=sac env=HalfCheetah",
    "algo=naf env=Pendulum",
]


def measure(spec: list[str], updates: int, steps: int = 0) -> dict:
    """ms per update of ``spec`` (``steps`` = 0) or ms per 1,000 env steps of a whole run of
    ``steps``, with the drlzoo this process imports, and the hash of the state after it."""
    import hashlib

    import torch

    import drlzoo

    if steps:
        ms, state = whole_run(spec, steps)
    else:
        tc, _env, agent, storage, _ = replay_agent(spec, 3000)
        ms = time_updates(agent, storage.sample(tc.algo.batch_size), updates)
        state = agent.state_dict()
    digest = hashlib.sha1()

    def walk(x: object) -> None:
        if isinstance(x, torch.Tensor):
            digest.update(x.detach().cpu().contiguous().numpy().tobytes())
        elif isinstance(x, dict):
            for k in sorted(x, key=str):
                walk(x[k])
        elif isinstance(x, list | tuple):
            for v in x:
                walk(v)

    walk(state)
    return {"ms": ms, "hash": digest.hexdigest()[:16], "drlzoo": drlzoo.__file__}


def whole_run(spec: list[str], steps: int) -> tuple[float, dict]:
    """ms per 1,000 env steps of one training run (seed 0, one thread, no evaluation but
    the final one-episode one) and its final checkpoint, replay buffer included."""
    import time

    import torch
    from tests.conftest import compose_config

    from drlzoo.runs.checkpoint import checkpoint_path, load_checkpoint
    from drlzoo.runs.lifecycle import train

    torch.set_num_threads(1)
    cfg = compose_config(*spec, f"total_steps={steps}", "seed=0", "threads=1",
                         "eval.every=0", "eval.episodes=1", "checkpoint.every=0",
                         "checkpoint.buffer=true", "log.progress=false")
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        train(cfg, Path(tmp))
        ms = (time.perf_counter() - t) / steps * 1e6
        state = load_checkpoint(checkpoint_path(Path(tmp)))
    return ms, state


def run_side(tree: Path, spec: str, updates: int, steps: int = 0) -> dict:
    """One measurement in a fresh process importing the drlzoo (and tests) of ``tree``."""
    env = {**os.environ, "PYTHONPATH": f"{tree / 'src'}:{tree}"}
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--one", spec,
                          "--updates", str(updates), "--steps", str(steps)],
                         capture_output=True, text=True, cwd=tree, env=env)
    if out.returncode != 0:
        raise RuntimeError(f"{spec} in {tree}:\n{out.stderr[-3000:]}")
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    if not rec["drlzoo"].startswith(str(tree)):
        raise RuntimeError(f"imported {rec['drlzoo']}, not the drlzoo of {tree}")
    return rec


def paired_ratio(base: list[float], new: list[float]) -> float:
    """The median of ``new[k] / base[k]``: rep k's two sides ran back to back."""
    return statistics.median(n / b for b, n in zip(base, new, strict=True))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--name", help="the lever's name: results/levers_<name>.md")
    p.add_argument("--base", help="the git revision without the lever")
    p.add_argument("--specs", nargs="+", default=DEFAULT_SPECS)
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--updates", type=int, default=300)
    p.add_argument("--steps", type=int, default=0,
                   help="time whole training runs of this many env steps instead of updates")
    p.add_argument("--results", type=Path, default=RESULTS, help="where the report goes")
    p.add_argument("--one", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(measure(args.one.split(), args.updates, args.steps)))
        return
    if not (args.name and args.base):
        p.error("--name and --base are required")
    base_commit = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=ROOT,
                                 capture_output=True, text=True, check=True).stdout.strip()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", str(base_tree), args.base],
                       cwd=ROOT, check=True, capture_output=True)
        try:
            for spec in args.specs:
                ms: dict[str, list[float]] = {"base": [], "new": []}
                hashes: dict[str, set[str]] = {"base": set(), "new": set()}
                for rep in range(args.reps):
                    for side, tree in (("base", base_tree), ("new", ROOT)):
                        rec = run_side(tree, spec, args.updates, args.steps)
                        ms[side].append(rec["ms"])
                        hashes[side].add(rec["hash"])
                        print(f"{spec} rep {rep} {side}: {rec['ms']:.3f} ms", flush=True)
                rows.append((spec, ms, hashes))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base_tree)], cwd=ROOT,
                           check=False, capture_output=True)
    unit = "ms/1k steps" if args.steps else "ms/update"
    lines = [
        f"# Lever: {args.name}",
        "",
        f"- Command: `python benchmarks/levers.py {shlex.join(sys.argv[1:])}`",
        f"- base: {base_commit}; new: the working tree at {git_commit()} (with the lever)",
        f"- Machine: {machine()}; one torch thread per process; fresh processes alternating "
        "base, new, base, ...",
        (f"- Each figure: ms per 1,000 env steps of a whole training run of {args.steps:,} "
         "steps (seed 0, `eval.every=0`, the final one-episode evaluation and checkpoint "
         "included); the median of the reps. Same bits: the SHA-1 of every tensor of the "
         "final checkpoint (agent, replay buffer, counters) is equal on both sides."
         if args.steps else
         f"- Each figure: ms per `agent.update` over {args.updates} updates on one fixed "
         "batch after 30 warm-up updates; the median of the reps. Same bits: the SHA-1 of "
         "the agent's whole state after the updates is equal on both sides."),
        "",
        "Paired: the median over reps of rep k's new / rep k's base (the two ran one after "
        "the other, so a drift of the machine's speed between reps cancels).",
        "",
        f"| spec | base {unit} | new {unit} | new / base | paired | per rep (base; new) "
        "| same bits |",
        "|---|---|---|---|---|---|---|",
    ]
    for spec, ms, hashes in rows:
        b, n = statistics.median(ms["base"]), statistics.median(ms["new"])
        same = len(hashes["base"]) == 1 and hashes["base"] == hashes["new"]
        reps = (", ".join(f"{x:.2f}" for x in ms["base"]) + "; "
                + ", ".join(f"{x:.2f}" for x in ms["new"]))
        lines.append(f"| `{spec}` | {b:.3f} | {n:.3f} | {n / b:.2f} "
                     f"| {paired_ratio(ms['base'], ms['new']):.2f} | {reps} "
                     f"| {'yes' if same else 'no'} |")
    lines.append("")
    args.results.mkdir(parents=True, exist_ok=True)
    path = args.results / f"levers_{args.name}.md"
    path.write_text("\n".join(lines))
    print(f"report: {path}")


if __name__ == "__main__":
    main()
