"""Fingerprint the final checkpoint of fixed-seed runs, to show that a refactoring changed
no computation: every tensor of ``checkpoints/last.pt`` (networks, optimizer states, replay
buffer, RNG and generator states, metric sums) is hashed under its key path.

    python benchmarks/checkpoint_identity.py --out fingerprints.json      # record
    python benchmarks/checkpoint_identity.py --compare fingerprints.json  # run again, compare
    python benchmarks/checkpoint_identity.py --compare results/checkpoint_identity_f72b814.json \
        --report results/checkpoint_identity.md                          # ... and write a report

Runs (one torch thread, CPU): TD3 Pendulum 3,000 steps (1,000 random), DQN CartPole 3,000
steps, A2C CartPole 20,000 steps. ``--compare`` exits 1 and names every tensor that differs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from benchmarks.common import git_commit, machine

# The references were written before tuned/td3_Pendulum.yaml and tuned/a2c_CartPole.yaml
# (SB3 rl-zoo's settings) existed: `~tuned` drops a pair's tuned file, so these runs keep
# the algorithms' own defaults and stay comparable with the reference files; td3_paper is
# what algo=td3 was then (configs/algo/td3.yaml).
RUNS: dict[str, list[str]] = {
    "td3_Pendulum_3000": ["algo=td3_paper", "env=Pendulum", "~tuned", "total_steps=3000",
                          "algo.learning_starts=1000"],
    "dqn_CartPole_3000": ["algo=dqn", "env=CartPole", "total_steps=3000"],
    "a2c_CartPole_20000": ["algo=a2c", "env=CartPole", "~tuned", "total_steps=20000"],
}
COMMON = ["seed=0", "threads=1", "device=cpu", "log.progress=false"]


def tensors(obj: Any, prefix: str = "") -> dict[str, torch.Tensor]:
    """Every tensor of a nested container, by dotted key path."""
    out: dict[str, torch.Tensor] = {}
    if isinstance(obj, torch.Tensor):
        out[prefix] = obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            out.update(tensors(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            out.update(tensors(v, f"{prefix}.{i}"))
    return out


def digest(t: torch.Tensor) -> str:
    t = t.detach().cpu().contiguous().reshape(-1)
    h = hashlib.sha256(f"{t.dtype}{tuple(t.shape)}".encode())
    h.update(t.view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return h.hexdigest()[:16]


def fingerprint(overrides: list[str]) -> dict[str, str]:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "drlzoo.train", *overrides, *COMMON, f"hydra.run.dir={tmp}"]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        state = torch.load(Path(tmp) / "checkpoints" / "last.pt", weights_only=True)
    return {k: digest(v) for k, v in sorted(tensors(state).items())}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, help="write the fingerprints here")
    p.add_argument("--compare", type=Path, help="compare with fingerprints written earlier")
    p.add_argument("--runs", nargs="*", default=list(RUNS), choices=list(RUNS))
    p.add_argument("--report", type=Path, help="with --compare: write a Markdown report here")
    args = p.parse_args()
    t0 = time.time()
    result = {name: fingerprint(RUNS[name]) for name in args.runs}
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")
    if args.compare:
        ref = json.loads(args.compare.read_text())
        lines = []
        bad = 0
        for name, fp in result.items():
            old = ref[name]
            diff = sorted(k for k in set(fp) | set(old) if fp.get(k) != old.get(k))
            lines.append(f"{name}: {len(fp)} tensors, "
                         + ("bit-identical" if not diff else f"{len(diff)} differ: "
                            f"{', '.join(diff)}"))
            bad += bool(diff)
        print("\n".join(lines))
        if args.report:
            cmd = " ".join(["python benchmarks/checkpoint_identity.py", *sys.argv[1:]])
            runs = ", ".join("`" + " ".join(RUNS[n] + COMMON) + "`" for n in args.runs)
            args.report.write_text("\n".join([
                "# Final checkpoints against a reference commit", "",
                f"- command: `{cmd}`",
                f"- reference: `{args.compare.name}`; this tree: commit {git_commit()}",
                f"- runs: {runs}",
                f"- machine: {machine()}; wall time {time.time() - t0:.0f} s", "",
                *[f"- {line}" for line in lines], "",
            ]))
        sys.exit(1 if bad else 0)
    for name, fp in result.items():
        print(f"{name}: {len(fp)} tensors")


if __name__ == "__main__":
    main()
