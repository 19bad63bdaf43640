"""Export a run's policy, then evaluate the exported file, episode by episode next to the
run's own policy.

    python scripts/export_and_evaluate.py <run dir> [--format onnx|torchscript]
        [--checkpoint best|last|<file.pt>] [--episodes 10] [--seed <k>] [--out <file>]

1. ``drlzoo.export`` writes the deterministic policy (``<run>/export/policy.onnx`` or
   ``policy.pt`` unless ``--out``; an existing file is replaced only with ``--overwrite``).
2. Two copies of the run's evaluation env (``drlzoo.load(run).env()``) are seeded alike;
   the exported file (onnxruntime, or ``torch.jit.load``) acts in one, ``Policy.predict``
   in the other, for ``--episodes`` deterministic episodes.
3. It prints both returns per episode and their mean ± std, and exits 1 if any episode's
   return differs (beyond 1e-4), so a deployment can check the file it ships.

The episodes are deterministic (no ``eval.epsilon``): an exported file holds no sampler.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

import drlzoo
from drlzoo.errors import DrlzooError
from drlzoo.export import export
from drlzoo.policy import EVAL_SEED_OFFSET

Act = Callable[[np.ndarray], np.ndarray]


def exported_actor(path: Path, fmt: str) -> Act:
    """``obs -> action`` of one observation through the exported file (a batch of one)."""
    if fmt == "onnx":
        import onnxruntime as ort

        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        return lambda obs: np.asarray(session.run(None, {"obs": obs[None]})[0][0])
    import torch

    module = torch.jit.load(str(path))
    return lambda obs: module(torch.as_tensor(obs[None])).numpy()[0]


def episode_returns(act: Act, env: object, episodes: int, seed: int) -> np.ndarray:
    """Returns of ``episodes`` episodes, the first reset seeded (as ``drlzoo.evaluate``)."""
    returns = np.zeros(episodes)
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed if ep == 0 else None)  # type: ignore[attr-defined]
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))  # type: ignore[attr-defined]
            returns[ep] += float(reward)
            done = terminated or truncated
    return returns


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", type=Path)
    p.add_argument("--format", choices=["onnx", "torchscript"], default="onnx")
    p.add_argument("--checkpoint", default="last")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=None, help="env seed (default: the run's + 20000)")
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--overwrite", action="store_true")
    args = p.parse_args(argv)
    try:
        path = export(args.run, args.format, args.checkpoint, args.out, overwrite=args.overwrite)
        policy = drlzoo.load(args.run, args.checkpoint)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        return 2
    seed = policy.config.seed + EVAL_SEED_OFFSET if args.seed is None else args.seed

    def own(obs: np.ndarray) -> np.ndarray:
        return np.asarray(policy.predict(obs, deterministic=True))

    exported = episode_returns(exported_actor(path, args.format), policy.env(seed), args.episodes,
                               seed)
    original = episode_returns(own, policy.env(seed), args.episodes, seed)
    print(f"exported {path}")
    print("episode  exported  predict")
    for i, (a, b) in enumerate(zip(exported, original, strict=True)):
        print(f"{i:7d}  {a:8.2f}  {b:7.2f}")
    print(f"mean ± std: exported {exported.mean():.2f} ± {exported.std():.2f}, "
          f"predict {original.mean():.2f} ± {original.std():.2f} ({args.episodes} episodes)")
    if not np.allclose(exported, original, atol=1e-4, rtol=0):
        print("the exported policy's returns differ from the run's own", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
