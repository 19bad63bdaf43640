"""``python -m drlzoo.evaluate run=<run dir> episodes=N``: load a run's checkpoint and report
the mean ± std return over N deterministic episodes.

Arguments are ``key=value`` like the trainer's: ``run`` (required), ``episodes`` (10),
``seed`` (evaluation env seed, default: the run's seed + 20000), ``device`` (cpu),
``checkpoint`` (a path, default ``<run>/checkpoints/last.pt``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import MISSING, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from drlzoo.agents import build_agent
from drlzoo.checkpoint import checkpoint_path, load_checkpoint
from drlzoo.config import load_train_config
from drlzoo.envs import make_env
from drlzoo.errors import DrlzooError
from drlzoo.loops.evaluation import run_episodes


@dataclass
class EvaluateConfig:
    run: str = MISSING
    episodes: int = 10
    seed: int | None = None
    device: str = "cpu"
    checkpoint: str | None = None


def parse_args(argv: list[str]) -> EvaluateConfig:
    try:
        node = OmegaConf.merge(OmegaConf.structured(EvaluateConfig), OmegaConf.from_dotlist(argv))
        cfg = OmegaConf.to_object(node)
    except OmegaConfBaseException as e:
        msg = str(e).splitlines()[0]
        if "not in" in msg:
            msg += f" (valid keys: {', '.join(EvaluateConfig.__dataclass_fields__)})"
        raise DrlzooError(msg) from None
    assert isinstance(cfg, EvaluateConfig)
    if cfg.episodes <= 0:
        raise DrlzooError(f"episodes must be a positive integer, got {cfg.episodes}")
    return cfg


def evaluate(args: EvaluateConfig) -> tuple[float, float, int]:
    """Returns ``(mean, std, episodes)`` of the checkpoint's deterministic policy."""
    run_dir = Path(args.run)
    path = Path(args.checkpoint) if args.checkpoint else checkpoint_path(run_dir)
    if not run_dir.is_dir() and args.checkpoint is None:
        raise DrlzooError(f"run dir {run_dir} does not exist")
    state = load_checkpoint(path, map_location=args.device)
    tc = load_train_config(state["config"])
    device = torch.device(args.device)
    env = make_env(tc.env, tc.seed + 20_000 if args.seed is None else args.seed, training=False)
    agent = build_agent(tc.algo, env.observation_space, env.action_space, device, tc.seed,
                        tc.env.id)
    agent.load_state_dict(state["agent"])
    seed = tc.seed + 20_000 if args.seed is None else args.seed
    returns = run_episodes(agent, env, args.episodes, device, seed=seed)
    env.close()
    return float(returns.mean()), float(returns.std()), args.episodes


def main(argv: list[str] | None = None) -> None:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        mean, std, n = evaluate(args)
    except DrlzooError as e:
        print(f"drlzoo: error: {e}", file=sys.stderr)
        sys.exit(2)
    print(f"return: {mean:.2f} ± {std:.2f} over {n} deterministic episodes ({args.run})")


if __name__ == "__main__":
    main()
